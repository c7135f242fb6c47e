"""The periodic-gait search (leglab.gait, leglab.gait_screen).

Expected values: the stride itself (leglab.stride, tested in test_stride.py) evaluated at points the
search did not choose, for the claim the search makes about the default stance (the touch-down
jumps across the period end instead of reaching it); the single planner (leglab.planner.plan_stance)
for the screen's batched quantities (unloading time, ballistic reach, friction demand).
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab import gait, kinematics
from leglab.gait_screen import HORIZON_S, screen
from leglab.params import default_params
from leglab.planner import plan_stance


def test_default_stance_touchdown_jumps_across_the_period_end():
    """solve_swing brackets a sign change of (touch-down - period) that is a jump, not a root: at
    swing times across the bracket the touch-down is either late by tens of ms (the leg flies over
    the period end) or early by over 100 ms (the toe strikes mid-swing)."""
    p = default_params()
    swing, info = gait.solve_swing(p, 0.0, 0.0)
    assert swing is None
    grid, errs = np.array(info["swing_grid_s"]), np.array(info["phase_error_s"])
    k = next(i for i in range(len(grid) - 1) if np.isfinite(errs[i:i + 2]).all() and errs[i] * errs[i + 1] <= 0)
    late, early = [], []
    for s in np.linspace(grid[k], grid[k + 1], 7):
        e = gait.phase_error(p, 0.0, 0.0, s)
        (late if e > 0 else early).append(e)
    assert late and early
    assert min(late) > 0.02 and max(early) < -0.1  # s: no swing time near the period end


def test_screen_matches_the_single_planner():
    p = default_params()
    sc = screen(p, 64, seed=3)
    checked = 0
    for i in np.flatnonzero(np.isfinite(sc.unload_s))[:3]:
        values = {k: v for k, v in sc.plan_values(int(i)).items() if k != "te"}
        te = float(sc.unload_s[i]) + 0.001
        st = plan_stance(p.replace(plan={**values, "te": te}), t_eval=np.linspace(0.0, te, int(te / 1e-4) + 1))
        j = int(np.flatnonzero(st.Fn <= 0)[0])
        t_star = np.interp(0.0, [st.Fn[j], st.Fn[j - 1]], [st.t[j], st.t[j - 1]])
        assert sc.unload_s[i] == pytest.approx(t_star, abs=2e-4)  # s (the screen samples 1 ms)
        pos, vel, _ = kinematics.total_com(p, st.q, st.qd)
        reach = pos[1, j - 1] + max(vel[1, j - 1], 0.0) ** 2 / (2 * p.leg.g) - pos[1, 0]
        assert sc.reach_m[i] == pytest.approx(reach, abs=2e-3)  # m, at the screen's 1 ms sampling
        checked += 1
    assert checked >= 1
    counts = sc.counts()
    assert counts["designs"] == 64 and counts["unload"] >= counts["reach"] >= counts["stick"]
