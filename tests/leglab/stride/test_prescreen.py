"""The gait search's pre-screen against the single-design routes it stands in for.

Expected values: the single planner (leglab.stance.planner.plan_stance, one design at a time, its own
solve_ivp) for the k range and torques of the batched plan; the periodic reference's own knee check
(leglab.stride.stride.Reference raises ConfigError at the four-bar's toggle) for the knee; the leg's
bounds (spring.k_min, k_max, leg.motor_torque_max) for the verdicts."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import qmc

from leglab.errors import ConfigError, PlanError
from leglab.model.params import load_params
from leglab.stance.planner import plan_stance
from leglab.stride import prescreen, search
from leglab.stride.stride import Reference


def _designs(n: int, seed: int = 3) -> np.ndarray:
    sp = dict(search.WIDE_SPACE)
    lo, hi = (np.array([sp[k][i] for k in search.AXES]) for i in (0, 1))
    return lo + qmc.Sobol(len(search.AXES), seed=seed).random(n) * (hi - lo)


@pytest.fixture(scope="module")
def batch():
    p = load_params(None, [])
    x = _designs(64)
    why, v = prescreen.refusals(p, dict(zip(search.AXES, x.T)), search.WIDE_SPACE["spring.damping"])
    return p, x, why, v


def test_batched_k_and_torque_match_the_single_planner(batch):
    """Designs the batch plans (not refused as input): their k range and peak torque as the single planner
    gives them for the same design, within 0.5 % (the batch samples 201 points, the single plan 2001)."""
    p, x, why, v = batch
    checked = 0
    for i in np.flatnonzero(why != "input")[:6]:
        pd, _ = search.design_params(p, x[i])
        st = plan_stance(pd, t_eval=np.linspace(0.0, pd.plan.te, 2001))
        assert v["k_lo"][i] == pytest.approx(st.k.min(), rel=5e-3)
        assert v["k_hi"][i] == pytest.approx(st.k.max(), rel=5e-3)
        peak = max(np.abs(st.tau1).max(), np.abs(st.tau2).max())
        assert v["torque_Nm"][i] == pytest.approx(peak, rel=5e-3)
        checked += 1
    assert checked >= 3


def test_verdicts_follow_the_bounds(batch):
    """With one damper for every design (the default space) there is no guard: a design passes exactly when
    its planned k is inside [k_min, k_max], its torque within the motor's and its knee short of the toggle."""
    p, _, why, v = batch
    planned = why != "input"
    inside = (v["k_lo"] >= p.spring.k_min) & (v["k_hi"] <= p.spring.k_max) & (v["torque_Nm"] <= p.leg.motor_torque_max)
    assert np.array_equal(why[planned & (why != "knee")] == "", inside[planned & (why != "knee")])
    assert np.all(why[planned & ~inside & (why != "knee")] != "")


def test_knee_refusals_are_the_references(batch):
    """A design refused for the knee is one whose periodic reference refuses it (ConfigError naming theta1, or
    the single planner's PlanError when a joint of the same stance is below the ground, which it checks first);
    a design passing the pre-screen builds its reference."""
    p, x, why, _ = batch
    knee = np.flatnonzero(why == "knee")[:3]
    assert knee.size
    for i in knee:
        pd, swing = search.design_params(p, x[i])
        with pytest.raises((ConfigError, PlanError)) as caught:
            Reference(pd, swing)
        assert "theta1" in str(caught.value) or isinstance(caught.value, PlanError)
    for i in np.flatnonzero(why != "knee")[:3]:
        pd, swing = search.design_params(p, x[i])
        try:
            Reference(pd, swing)
        except ConfigError as exc:
            assert "theta1" not in str(exc)


def test_draw_is_reproducible_independent_of_blocks_and_capped():
    """The same seed draws the same designs; they are the first passing designs of the Sobol sequence
    (the pre-screen of the whole sequence at once picks the same); a space the limits close stops at
    draw_cap (a power of 2)."""
    p = load_params(None, [])
    a, ca = search.draw(p, dict(search.WIDE_SPACE), 3, 5)
    b, cb = search.draw(p, dict(search.WIDE_SPACE), 3, 5)
    assert np.array_equal(a, b) and ca == cb
    sp = dict(search.WIDE_SPACE)
    lo, hi = (np.array([sp[k][i] for k in search.AXES]) for i in (0, 1))
    x = lo + qmc.Sobol(len(search.AXES), seed=5).random(ca["drawn"]) * (hi - lo)
    why, _ = prescreen.refusals(p, dict(zip(search.AXES, x.T)), sp["spring.damping"])
    assert np.array_equal(x[why == ""], a) and why[-1] == ""  # the last drawn is the last kept
    closed = p.replace(spring={"k_min": 30.0e3, "k_max": 30.1e3})  # a 0.3 % range: no stance's k stays in it
    x, c = search.draw(closed, dict(search.WIDE_SPACE), 1, 0)
    assert x.shape == (0, len(search.AXES)) and c["drawn"] == prescreen.draw_cap(1) == 1024
