"""Tests for leglab.stance.planner (Sec. 3, Eq. 7-11) and leglab.stance.deflection (Eq. 9).

Expected values: Eq. 9 and Eq. 11 typed in from the paper; Mv by hand from Eq. 2 (and, for the
printed formulation, from Eq. 5 with the centroid theorem); the linearized row 3 re-evaluated
here from leglab.model.consistent / leglab.model.printed (checked against sympy in test_dynamics.py) at
phi = 0, Kv by central finite differences, the GRF from the COM trajectory by finite
differences, the motor torques by the power balance dE/dt = Q . q' + dVs/dk k'.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model import consistent, kinematics, printed
from leglab.model.formulation import generalized_forces
from leglab.model.params import default_params
from leglab.paper import tables
from leglab.stance import deflection, margins, planner
from leglab.stance.planner import integrate_phi1, plan_stance

CASES = [("consistent", "torsional"), ("consistent", "linear"), ("printed", "torsional")]


def _params(formulation="consistent", law="torsional", **plan):
    return default_params().replace(plan={"formulation": formulation, **plan}, spring={"law": law})


@pytest.fixture(scope="module")
def stances():
    """One default stance per (formulation, law) case, planned once for the module."""
    return {case: plan_stance(_params(*case)) for case in CASES}


def _mv_by_hand(p):
    """Mv = d(row 3)/d(phi''): M33 = 2 J33 of Eq. 2; printed adds Eq. 5's row 3 times d(Ff, Fn)/d(phi3'')."""
    L = p.leg
    m33 = L.J3 + L.m * L.l3**2 + L.m1 * L.l3**2 + L.m2 * L.l3**2 + L.m3 * (L.l3 - L.ls3) ** 2
    if p.plan.formulation == "consistent":
        return m33
    # (Ff, Fn) = sum m_i a_i + ...; d a_i/d phi3'' = c3_i (-cos phi3, -sin phi3); F_q row 3 = -l3 (cos, sin).
    return m33 + L.l3 * ((L.m + L.m1 + L.m2) * L.l3 + L.m3 * (L.l3 - L.ls3))


def _eq9_printed_form(t, p, mv):
    """Eq. 9 as printed, with F0 = phi_m (Kv - Mv w^2) (Eq. 8) and Kv = pi^2 Mv / (Td^2 s^2)."""
    plan = p.plan
    s, w = plan.s, np.pi / plan.Td
    kv = np.pi**2 * mv / (plan.Td**2 * s**2)
    f0 = np.deg2rad(plan.phi_m_deg) * (kv - mv * w**2)
    w0 = w / s
    return -f0 / kv * s / (1 - s**2) * np.sin(w0 * t) + f0 / kv / (1 - s**2) * np.sin(w * t)


def _row3_at_zero_deflection(p, st, k):
    """Row 3 of the formulation at phi = phi' = phi'' = 0 (phi3 := phi1), from the plan's phi1, phi2."""
    q = np.stack([st.q[0], st.q[1], st.q[0]])
    qd = np.stack([st.qd[0], st.qd[1], st.qd[0]])
    qdd = np.stack([st.qdd[0], st.qdd[1], st.qdd[0]])
    return generalized_forces(p.plan.formulation, p, q, qd, qdd, k)[2], (q, qd, qdd)


@pytest.mark.parametrize("case", CASES)
def test_deflection_equals_eq9(stances, case):
    p, st = _params(*case), stances[case]
    plan = p.plan
    w, phi_m = np.pi / plan.Td, np.deg2rad(plan.phi_m_deg)
    simplified = phi_m * (np.sin(w * st.t) - plan.s * np.sin(w * st.t / plan.s))
    np.testing.assert_allclose(st.phi, simplified, rtol=0, atol=1e-14)
    np.testing.assert_allclose(st.phi, _eq9_printed_form(st.t, p, _mv_by_hand(p)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(st.q[2] - st.q[0], st.phi, rtol=0, atol=1e-14)
    assert st.phi[0] == 0.0
    assert abs(st.qd[2][0] - st.qd[0][0]) < 1e-14  # phi'(0) = 0


def test_deflection_derivatives_match_finite_differences():
    t, h = np.linspace(0.01, 0.19, 19), 1e-6
    args = (np.deg2rad(20.0), 0.14, 0.947)
    fd1 = (deflection.deflection(t + h, *args) - deflection.deflection(t - h, *args)) / (2 * h)
    fd2 = (deflection.deflection(t + h, *args, order=1) - deflection.deflection(t - h, *args, order=1)) / (2 * h)
    np.testing.assert_allclose(deflection.deflection(t, *args, order=1), fd1, rtol=1e-7)
    np.testing.assert_allclose(deflection.deflection(t, *args, order=2), fd2, rtol=1e-7, atol=1e-5)


def test_deflection_amplitude_is_about_the_papers_3_3_deg(stances):
    """Sec. 4.1: with Td 0.14, te 0.2, s 0.947, phi_m 20 deg the deflection amplitude is 3.3 deg."""
    amp = np.rad2deg(np.max(np.abs(stances[("consistent", "torsional")].phi)))
    assert amp == pytest.approx(3.3, abs=0.05)


@pytest.mark.parametrize("case", CASES)
def test_phi2_equals_eq11(stances, case):
    t, st = stances[case].t, stances[case]
    phi2 = np.deg2rad(2124.4 * t**3 - 2082.2 * t**2 + 503.1346 * t + 18.6)
    dphi2 = np.deg2rad(3 * 2124.4 * t**2 - 2 * 2082.2 * t + 503.1346)
    ddphi2 = np.deg2rad(6 * 2124.4 * t - 2 * 2082.2)
    for got, want in ((st.q[1], phi2), (st.qd[1], dphi2), (st.qdd[1], ddphi2)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * np.max(np.abs(want)))


@pytest.mark.parametrize("case", CASES)
def test_initial_state_and_time_grid(stances, case):
    p, st = _params(*case), stances[case]
    assert st.t[0] == 0.0 and st.t[-1] == pytest.approx(0.2) and st.t.size == p.plan.n_samples
    assert st.q[0][0] == pytest.approx(np.deg2rad(37.0), abs=1e-15)
    assert st.qd[0][0] == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("formulation", ["consistent", "printed"])
def test_generalized_mass_by_hand(formulation):
    for law in ("torsional", "linear"):
        p = _params(formulation, law)
        assert planner.generalized_mass(p) == pytest.approx(_mv_by_hand(p), rel=1e-12)
    # it depends on the structure only (Eq. 8): not on the state at which it is evaluated
    p = _params(formulation)
    q = np.array([1.1, -0.4, 0.2])
    r0 = generalized_forces(formulation, p, q, np.zeros(3), np.zeros(3), 0.0)[2]
    r1 = generalized_forces(formulation, p, q, np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.0)[2]
    assert r1 - r0 == pytest.approx(_mv_by_hand(p), rel=1e-12)


@pytest.mark.parametrize("case", CASES)
def test_linearized_row3_holds_along_the_plan(stances, case):
    """Mv phi'' + Kv phi + Cv = 0 with Cv = -phi_m (Kv - Mv w^2) sin(w t) (Eq. 8) and Kv = pi^2 Mv/(Td s)^2."""
    p, st = _params(*case), stances[case]
    plan = p.plan
    mv = _mv_by_hand(p)
    kv = np.pi**2 * mv / (plan.Td**2 * plan.s**2)
    w = np.pi / plan.Td
    f0 = np.deg2rad(plan.phi_m_deg) * (kv - mv * w**2)
    assert st.meta["Mv"] == pytest.approx(mv, rel=1e-12)
    assert st.meta["Kv"] == pytest.approx(kv, rel=1e-12)
    assert st.meta["F0"] == pytest.approx(f0, rel=1e-12)
    assert np.ndim(st.meta["Kv"]) == np.ndim(st.meta["F0"]) == 0  # one stance: numbers (plan.json's), not arrays

    cv, (q0, qd0, qdd0) = _row3_at_zero_deflection(p, st, st.k)
    np.testing.assert_allclose(cv, -f0 * np.sin(w * st.t), rtol=0, atol=1e-9 * abs(f0))
    ddphi = st.qdd[2] - st.qdd[0]
    np.testing.assert_allclose(mv * ddphi + kv * st.phi + cv, 0.0, atol=1e-9 * abs(f0))

    # Kv is d(row 3)/d(phi) at phi = 0 with the planned k: central differences in phi3 only.
    h = 1e-6
    plus, minus = q0.copy(), q0.copy()
    plus[2] += h
    minus[2] -= h
    f = lambda qq: generalized_forces(plan.formulation, p, qq, qd0, qdd0, st.k)[2]  # noqa: E731
    np.testing.assert_allclose((f(plus) - f(minus)) / (2 * h), kv, rtol=1e-6)
    # No damping term (Eq. 7): d(row 3)/d(phi') = 0 at phi = 0.
    qd_p = qd0.copy()
    qd_p[2] += h
    assert np.max(np.abs(generalized_forces(plan.formulation, p, q0, qd_p, qdd0, st.k)[2] - cv)) < 1e-9 * abs(f0)


def _spring_ankle_torque(p, st):
    if p.plan.formulation == "printed":
        return printed.spring(p, st.q, st.k)[2]
    return consistent.spring(p, st.q, st.k)[2]


@pytest.mark.parametrize("case", CASES)
def test_ankle_residual_is_second_order_in_phi(stances, case):
    p, st = _params(*case), stances[case]
    res = np.max(np.abs(st.ankle_residual))
    assert res < 0.05 * np.max(np.abs(_spring_ankle_torque(p, st)))
    # Halving phi_m: a residual of second order in phi drops to ~1/4 (first order would give 1/2).
    half = plan_stance(_params(*case, phi_m_deg=10.0))
    assert 0.05 < np.max(np.abs(half.ankle_residual)) / res < 0.3


def test_batched_phi1_equals_one_at_a_time():
    p = _params()
    t = np.linspace(0.0, p.plan.te, 51)
    phi10 = np.deg2rad([37.0, 41.0, 46.0])
    dphi10 = np.array([-0.3, 0.0, 0.25])
    batch, batch_d, _ = integrate_phi1(p, phi10, dphi10, t)
    assert batch.shape == (3, 51)
    # The batched planner must agree to 1e-6 rad. The level the solver supports: the stacked and the single
    # RK45 solutions (rtol 1e-10, atol 1e-12) each carry a global error of at most ~100 rtol
    # times the signal's scale (|phi1| ~ 1 rad, |phi1'| < 10 rad/s), so they differ by < 1e-8 rad
    # and < 1e-7 rad/s.
    level = 100 * p.plan.rtol
    for i in range(3):
        one, one_d, _ = integrate_phi1(p, phi10[i], dphi10[i], t)
        assert np.abs(batch[i] - one[0]).max() < 1e-6  # the requirement
        np.testing.assert_allclose(batch[i], one[0], rtol=0, atol=level * np.abs(one[0]).max())
        np.testing.assert_allclose(batch_d[i], one_d[0], rtol=0, atol=level * np.abs(one_d[0]).max())
    assert np.ptp(batch[:, -1]) > 0.05  # the initial states really lead to different motions


def test_planner_is_deterministic():
    a, b = plan_stance(_params()), plan_stance(_params())
    for name, col in a.columns().items():
        np.testing.assert_array_equal(col, b.columns()[name], err_msg=name)


@pytest.mark.parametrize("case", CASES)
def test_body_point_is_the_hip(stances, case):
    """x, z, dx, dz of the plan are the hip (the rack mass m) relative to the toe."""
    p, st = _params(*case), stances[case]
    L = p.leg
    (s1, s2, s3), (c1, c2, c3) = np.sin(st.q), np.cos(st.q)
    np.testing.assert_allclose(st.x, -L.l3 * s3 + L.l2 * s2 - L.l1 * s1, atol=1e-15)
    np.testing.assert_allclose(st.z, L.l3 * c3 + L.l2 * c2 + L.l1 * c1, atol=1e-15)
    qd1, qd2, qd3 = st.qd
    np.testing.assert_allclose(st.dx, -L.l3 * c3 * qd3 + L.l2 * c2 * qd2 - L.l1 * c1 * qd1, atol=1e-14)
    np.testing.assert_allclose(st.dz, -L.l3 * s3 * qd3 - L.l2 * s2 * qd2 - L.l1 * s1 * qd1, atol=1e-14)


def test_plan_derivatives_and_grf_match_finite_differences():
    """q' and q'' are the time derivatives of q, and (Ff, Fn) is M_tot (a_G + g e_z) along the plan."""
    p = _params(n_samples=4001)
    st = plan_stance(p)
    dt = st.t[1] - st.t[0]
    inner = slice(1, -1)

    def central(y):
        return (y[..., 2:] - y[..., :-2]) / (2 * dt)

    np.testing.assert_allclose(st.qd[:, inner], central(st.q), rtol=0, atol=2e-6)
    np.testing.assert_allclose(st.qdd[:, inner], central(st.qd), rtol=0, atol=5e-5)
    pos = kinematics.total_com(p, st.q)[0]
    acc = (pos[:, 2:] - 2 * pos[:, 1:-1] + pos[:, :-2]) / dt**2
    weight = p.body_weight
    np.testing.assert_allclose(st.Ff[inner], p.total_mass * acc[0], rtol=0, atol=1e-5 * weight)
    np.testing.assert_allclose(st.Fn[inner], p.total_mass * (acc[1] + p.leg.g), rtol=0, atol=1e-5 * weight)


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_motor_torques_satisfy_the_power_balance(law):
    """Consistent plan: dE/dt = tau1 phi1' + tau2 phi2' + tau_ankle phi3' + (dVs/dk) k' (E at fixed k)."""
    p = _params("consistent", law, n_samples=4001)
    st = plan_stance(p)
    dt = st.t[1] - st.t[0]
    e = consistent.energy(p, st.q, st.qd, st.k)
    de = (e[2:] - e[:-2]) / (2 * dt)
    dk = (st.k[2:] - st.k[:-2]) / (2 * dt)
    dvs_dk = consistent.spring_energy(p, st.q, 1.0)[1:-1]
    power = (st.tau1 * st.qd[0] + st.tau2 * st.qd[1] + st.ankle_residual * st.qd[2])[1:-1] + dvs_dk * dk
    scale = np.max(np.abs(st.tau1 * st.qd[0])) + np.max(np.abs(st.tau2 * st.qd[1]))
    np.testing.assert_allclose(de, power, rtol=0, atol=1e-5 * scale)


def test_time_grid_rejects_times_outside_stance():
    from leglab.errors import PlanError

    with pytest.raises(PlanError, match=r"t_eval must be a non-empty 1-D array within \[0, te = 0.2\] s"):
        plan_stance(_params(), t_eval=[0.0, 0.3])


@pytest.mark.parametrize("damped", [False, True])
def test_every_consumer_of_the_stance_state_agrees_with_the_plan(damped):
    """drive (the contact reference's servo inputs), the batched planner of many stances and
    Eq. 10's grid fields give the plan's own state, bit for bit, with or without an ankle damper
    (whose force the forcing then covers, Eq. 8's first line)."""
    p = default_params()
    if damped:
        p = p.replace(spring={"damping": 0.02}, plan={"phi0_deg": 0.5, "dphi0": 0.3})
    st = plan_stance(p)
    q, qd, qdd, k, phi = planner.drive(p, st.t, st.q[0], st.qd[0])
    np.testing.assert_array_equal(q, st.q[:2])
    np.testing.assert_array_equal(qdd, st.qdd[:2])
    np.testing.assert_array_equal(k, st.k)
    np.testing.assert_array_equal(phi[0], st.phi)
    fields = tables.eq10_fields(p, st.t, st.q[0], st.qd[0])
    for name in ("dx", "z", "Ff", "Fn"):
        np.testing.assert_array_equal(fields[name], getattr(st, name))
    state = planner.stance_state(p, st.t, st.q[0], st.qd[0], with_k=False)
    assert state.k is None
    np.testing.assert_array_equal(state.qdd, st.qdd)
    v = {k_: np.atleast_1d(x) for k_, x in planner.plan_values(p).items() if k_ != "coeffs_deg"}
    v["coeffs_deg"] = np.asarray(p.plan.phi2_coeffs_deg, float)[:, None]
    v.update(phi10=np.atleast_1d(np.deg2rad(p.plan.phi10_deg)), dphi10=np.atleast_1d(p.plan.dphi10))
    many = margins.plan_many(p, v, p.plan.n_samples, rtol=p.plan.rtol, atol=p.plan.atol)
    np.testing.assert_allclose(many.k[0], st.k, rtol=1e-6)  # normalised time: same ODE, other steps
