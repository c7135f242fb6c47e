"""The design objectives' quantities of a planned stance, each by its definition computed here by another
route: the motors' work is the time integral of |tau1 phi1'| + |tau2 phi2'| (scipy's trapezoid), the normal-force
margin is min Fn over the body weight M g, the friction margin mu_s - max |Ff| / Fn, and the stiffness excess
is how far k(t) leaves Sec. 4.3's range 27.24-30.65 kN/m, over the range's width.

Expected values: those definitions (the range typed from the paper's Sec. 4.3) on the plan's own signals.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import trapezoid

from leglab.model.defaults import STANCES
from leglab.model.params import default_params
from leglab.stance import margins, planner


@pytest.fixture(scope="module")
def planned():
    p = default_params()
    return p, planner.plan_stance(p)


def test_objectives_by_their_definitions(planned):
    p, st = planned
    out = margins.stance_metrics(p, st, p.plan.mu_s)
    power = np.abs(st.tau1 * st.qd[0]) + np.abs(st.tau2 * st.qd[1])
    assert float(out["motor_work"]) == pytest.approx(trapezoid(power, st.t), rel=1e-12)
    weight = (p.leg.m + p.leg.m1 + p.leg.m2 + p.leg.m3) * p.leg.g
    assert float(out["margin_normal_force"]) == pytest.approx(st.Fn.min() / weight, rel=1e-12)
    assert float(out["margin_friction"]) == pytest.approx(p.plan.mu_s - np.max(np.abs(st.Ff) / st.Fn), rel=1e-12)
    lo, hi = 27.24e3, 30.65e3
    excess = max(lo - st.k.min(), st.k.max() - hi, 0.0) / (hi - lo)
    assert float(out["stiffness_excess"]) == pytest.approx(excess, rel=1e-12, abs=1e-15)


def test_stiffness_excess_outside_the_range(planned):
    """k scaled to 0.8x: its lowest value is below 27.24 kN/m by (27.24e3 - 0.8 min k), over the range's width."""
    p, st = planned
    out = margins.stance_metrics(p, st, p.plan.mu_s, k_scale=0.8)
    lo, hi = 27.24e3, 30.65e3
    expected = max(lo - 0.8 * st.k.min(), 0.8 * st.k.max() - hi, 0.0) / (hi - lo)
    assert expected > 0
    assert float(out["stiffness_excess"]) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("scale", [0.0, -1.0])
def test_a_stiffness_that_reaches_zero_caps_the_margin_below_zero(scale):
    """README "Design search": k(t) <= 0 anywhere caps the margin below 0 (no spring realizes it), whatever
    the Eq. 10 margins; k(t) = 0 itself counts (scale 0)."""
    p = default_params().replace(plan=STANCES["feasible"][0])  # the stance whose Eq. 10 margins are all > 0
    st = planner.plan_stance(p)
    out = margins.stance_metrics(p, st, p.plan.mu_s, k_scale=scale)
    assert all(float(out[f"margin_{n}"]) > 0 for n in margins.PREDICATES)
    assert float(out["margin"]) < 0 and str(out["binding"]) == "k_positive" and not bool(out["k_positive"])
    ok = margins.stance_metrics(p, st, p.plan.mu_s)
    assert bool(ok["k_positive"]) and float(ok["margin"]) > 0 and float(ok["margin"]) == min(float(ok[f"margin_{n}"]) for n in margins.PREDICATES)
