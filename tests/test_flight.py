"""Flight and touch-down (leglab.flight, leglab.impact).

Expected values: the rest-to-rest minimum-jerk profile of Flash & Hogan (1985),
y0 + (y1 - y0)(10 s^3 - 15 s^4 + 6 s^5); the vectorized consistent dynamics (leglab.dynamics,
checked against sympy in test_dynamics.py) for the scalar fast path; physics for the free flight
(COM acceleration -g, horizontal momentum and energy conserved with the motors locked, the energy
lost = the integral of c v^2 with a damper); momentum balances for the impact (the ground's impulse
= M_tot times the COM's velocity change; the passive ankle's generalized momentum dT/dphi3'
unchanged), both from point velocities computed here, not from M5.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from leglab import flight, kinematics
from leglab.impact import impact
from leglab.params import default_params


def _p(law="torsional", c=0.0, **plan):
    return default_params().replace(spring={"law": law, "damping": c}, plan=plan)


def test_minimum_jerk_rest_to_rest_is_flash_hogan():
    t = np.linspace(0.0, 0.3, 31)
    y, v, a = flight.minimum_jerk(t, 0.3, (0.2, 0.0, 0.0), (1.1, 0.0, 0.0))
    s = t / 0.3
    np.testing.assert_allclose(y, 0.2 + 0.9 * (10 * s**3 - 15 * s**4 + 6 * s**5), atol=1e-13)
    np.testing.assert_allclose(v, 0.9 / 0.3 * (30 * s**2 - 60 * s**3 + 30 * s**4), atol=1e-11)


def test_minimum_jerk_meets_all_six_boundary_values():
    start, end = (0.3, -2.0, 40.0), (-0.1, 5.0, -70.0)
    for tt, ref in ((0.0, start), (0.17, end)):
        np.testing.assert_allclose(flight.minimum_jerk(tt, 0.17, start, end), ref, atol=1e-9)


@pytest.mark.parametrize("law", ["torsional", "linear"])
@pytest.mark.parametrize("flying", [False, True])
def test_scalar_ankle_equals_the_vectorized_dynamics(law, flying):
    p = _p(law, 0.4 if law == "torsional" else 250.0)
    ankle = flight.Ankle(p)
    rng = np.random.default_rng(4)
    for _ in range(10):
        q, qd = rng.uniform(0.1, 1.2, 3), rng.normal(0, 4, 3)
        qdd12, k = rng.normal(0, 40, 2), rng.uniform(1e4, 4e4)
        qdd3, ff, fn = ankle.solve(q, qd, qdd12, k, flying)
        assert qdd3 == pytest.approx(flight.ankle_acceleration(p, q, qd, qdd12, k, flying), rel=1e-10)
        np.testing.assert_allclose([ff, fn], flight.grf_pinned(p, q, qd, np.array([*qdd12, qdd3])), rtol=1e-10)


def _kinetic(p, v_toe, q, qd):
    """Kinetic energy from the point velocities (rack, segment COMs) and the segment inertias."""
    pts = kinematics.points(p, q, qd)
    leg = p.leg
    t = sum(0.5 * m * np.sum((np.asarray(v_toe) + pts[name][1]) ** 2) for name, m in kinematics.segment_masses(p).items())
    return t + 0.5 * (leg.J1 * qd[0] ** 2 + leg.J2 * qd[1] ** 2 + leg.J3 * qd[2] ** 2)


def _locked_flight(p, k, y0, t_end=0.25):
    q12 = np.array([0.6, 0.4])
    ref = lambda t: (q12, np.zeros(2), np.zeros(2), k)  # noqa: E731  motors locked
    rhs = flight.flight_rhs(p, ref)
    aug = lambda t, y: np.append(rhs(t, y[:6]), flight.dynamics.dissipation(p, [*q12, y[2]], [0.0, 0.0, y[5]]))  # noqa: E731
    sol = solve_ivp(aug, (0.0, t_end), np.append(y0, 0.0), method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    assert sol.success
    t = np.linspace(0.0, t_end, 101)
    return t, sol.sol(t), q12


@pytest.mark.parametrize("law,c", [("torsional", 0.0), ("linear", 0.0), ("torsional", 0.3), ("linear", 300.0)])
def test_locked_flight_is_ballistic_and_conserves_energy(law, c):
    p = _p(law, c)
    k = 2.5e4
    t, y, q12 = _locked_flight(p, k, np.array([0.0, 0.05, 0.75, 0.4, 1.2, 6.0]))
    energy, vcom = [], []
    for i in range(len(t)):
        q, qd = np.array([*q12, y[2, i]]), np.array([0.0, 0.0, y[5, i]])
        pos, vel = flight.com_state(p, y[:2, i], y[3:5, i], q, qd)
        vcom.append(vel)
        spring = flight.dynamics.spring_energy(p, q, k)
        energy.append(_kinetic(p, y[3:5, i], q, qd) + p.total_mass * p.leg.g * pos[1] + spring)
    vcom, energy = np.array(vcom), np.array(energy)
    # The COM: horizontal velocity constant, vertical falling at g.
    np.testing.assert_allclose(vcom[:, 0], vcom[0, 0], atol=1e-8)
    np.testing.assert_allclose(vcom[:, 1], vcom[0, 1] - p.leg.g * t, atol=1e-8)
    np.testing.assert_allclose(energy[0] - energy, y[6], atol=1e-8 * abs(energy[0]))
    if c:
        assert y[6, -1] > 1e-3  # J: the damper works, far above the tolerance
    assert np.ptp(y[2]) > 0.01  # the ankle really swings


def _impact_case(p, seed=0):
    rng = np.random.default_rng(seed)
    q = np.array([0.6, 0.35, 0.6]) + rng.normal(0, 0.05, 3)
    qd = rng.normal(0, 3, 3)
    v_toe = np.array([rng.normal(0, 0.3), -abs(rng.normal(1.0, 0.2))])
    return q, qd, v_toe


def _ankle_momentum(p, v_toe, q, qd, h=1e-20):
    qc = qd.astype(complex)
    qc[2] += 1j * h
    return _kinetic(p, v_toe, q, qc).imag / h


@pytest.mark.parametrize("mu,mode", [(5.0, "stick"), (0.05, "slide")])
def test_impact_balances_momentum(mu, mode):
    p = _p()
    for seed in range(4):
        q, qd, v_toe = _impact_case(p, seed)
        imp = impact(p, q, qd, v_toe, mu)
        assert imp.mode == mode
        v_before = flight.com_state(p, [0, 0], v_toe, q, qd)[1]
        v_after = flight.com_state(p, [0, 0], imp.v_toe, q, imp.qd)[1]
        np.testing.assert_allclose(imp.P, p.total_mass * (v_after - v_before), atol=1e-12)
        assert _ankle_momentum(p, imp.v_toe, q, imp.qd) == pytest.approx(_ankle_momentum(p, v_toe, q, qd), abs=1e-12)
        np.testing.assert_allclose(imp.qd[:2], qd[:2])  # the motors hold their rates
        assert imp.v_toe[1] == pytest.approx(0.0, abs=1e-14) and imp.P[1] > 0  # plastic, pushing
        if mode == "stick":
            assert imp.v_toe[0] == pytest.approx(0.0, abs=1e-14) and abs(imp.P[0]) <= mu * imp.P[1]
        else:
            assert abs(imp.P[0]) == pytest.approx(mu * imp.P[1], rel=1e-12)
            assert np.sign(imp.P[0]) == -np.sign(imp.v_toe[0])  # friction opposes the slide


@pytest.mark.parametrize("sigma", [1.0, -1.0])
def test_sliding_toe_solves_the_5dof_equations(sigma):
    """Ankle.solve_sliding vs the free chain's five equations solved here with M5 and the bias from
    leglab.dynamics: unknowns X'', phi3'', Fn, tau1, tau2 with Z'' = 0 and Ff = -sigma mu Fn."""
    from leglab import dynamics
    from leglab.impact import mass_matrix5

    p, mu = _p(), 0.6
    ankle = flight.Ankle(p)
    rng = np.random.default_rng(9)
    for _ in range(5):
        q, qd, qdd12, k = rng.uniform(0.2, 1.0, 3), rng.normal(0, 3, 3), rng.normal(0, 30, 2), 2e4
        xdd, qdd3, ff, fn = ankle.solve_sliding(q, qd, qdd12, k, sigma, mu)
        m5 = mass_matrix5(p, q)
        ac0 = kinematics.total_com(p, q, qd, np.zeros(3))[2]
        h = np.concatenate([p.total_mass * (ac0 + np.array([0.0, p.leg.g])),
                            dynamics.centrifugal(p, q, qd) + dynamics.gravity(p, q) + dynamics.spring(p, q, k)])
        a = np.zeros((5, 5))
        a[:, 0], a[:, 1] = m5[:, 0], m5[:, 4]
        a[0, 2], a[1, 2], a[2, 3], a[3, 4] = sigma * mu, -1.0, -1.0, -1.0
        b = -h - m5[:, 2] * qdd12[0] - m5[:, 3] * qdd12[1]
        x = np.linalg.solve(a, b)
        np.testing.assert_allclose([xdd, qdd3, fn], x[:3], rtol=1e-9, atol=1e-9)
        assert ff == pytest.approx(-sigma * mu * fn)
