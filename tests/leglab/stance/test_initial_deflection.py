"""The ankle's state at touch-down (plan.phi0_deg, plan.dphi0) in the planner, both formulations.

Expected values: Eq. 9 from rest (the paper's phi = phi_m (sin wt - s sin(wt/s))) for the
default 0, 0; the initial conditions themselves and the ODE Mv phi'' + Kv phi = F0 sin(wt)
(Eq. 8-9, the forced vibration whose free term the touch-down state sets) otherwise.
"""

import numpy as np
import pytest

from leglab.model.params import default_params
from leglab.stance.planner import plan_stance


@pytest.mark.parametrize("formulation", ["consistent", "printed"])
def test_zero_touchdown_state_is_eq9_from_rest(formulation):
    p = default_params().replace(plan={"formulation": formulation})
    st = plan_stance(p)
    w, s, phi_m = np.pi / p.plan.Td, p.plan.s, np.deg2rad(p.plan.phi_m_deg)
    assert np.array_equal(st.phi, phi_m * (np.sin(w * st.t) - s * np.sin(w / s * st.t)))
    assert st.phi[0] == 0.0 and st.qd[2, 0] - st.qd[0, 0] == 0.0


@pytest.mark.parametrize("formulation", ["consistent", "printed"])
def test_plan_starts_at_the_touchdown_state(formulation):
    base = default_params().replace(plan={"formulation": formulation})
    p = base.replace(plan={"phi0_deg": 2.0, "dphi0": 0.5})
    st, st0 = plan_stance(p), plan_stance(base)
    assert st.phi[0] == pytest.approx(np.deg2rad(2.0), abs=1e-15)
    assert st.qd[2, 0] - st.qd[0, 0] == pytest.approx(0.5, abs=1e-12)
    assert st.q[2, 0] - st.q[0, 0] == pytest.approx(np.deg2rad(2.0), abs=1e-15)
    # The phi1 ODE (Eq. 8, first line) does not involve phi: the thigh's plan is unchanged.
    assert np.array_equal(st.q[0], st0.q[0])
    # phi still solves Mv phi'' + Kv phi = F0 sin(w t), with Kv / Mv = (w / s)^2.
    w0 = np.pi / (p.plan.Td * p.plan.s)
    ddphi = st.qdd[2] - st.qdd[0]
    lhs = ddphi + w0**2 * st.phi
    # sin(0) = 0: the forcing vanishes at touch-down, so the free term alone balances there
    assert lhs[0] == pytest.approx(0.0, abs=1e-9 * w0**2 * abs(st.phi[0]))
    forcing = st.meta["F0"] / st.meta["Mv"] * np.sin(np.pi / p.plan.Td * st.t)
    np.testing.assert_allclose(lhs, forcing, atol=1e-9 * np.abs(forcing).max())
    # The rate is the derivative of the deflection (central differences, O(dt^2)).
    dt = st.t[1] - st.t[0]
    fd = np.gradient(st.phi, dt)[1:-1]
    np.testing.assert_allclose(fd, (st.qd[2] - st.qd[0])[1:-1], atol=2e-3 * np.abs(fd).max())
