"""Flight and touch-down physics of the stride (leglab.stride.flight, leglab.contact.reference's flight mode and impact).

Expected values: the rest-to-rest minimum-jerk profile of Flash & Hogan (1985),
y0 + (y1 - y0)(10 s^3 - 15 s^4 + 6 s^5); physics for the free flight (COM acceleration -g,
horizontal momentum and energy conserved with the motors locked, the energy lost = the integral
of c v^2 with a damper); momentum balances for the impact (the ground's impulse = M_tot times the
COM's velocity change; the passive ankle's generalized momentum dT/dphi3' unchanged), both from
point velocities computed here (kinematics.points), not from the free-toe mass matrix.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from leglab.contact import reference as contact
from leglab.model import consistent, kinematics
from leglab.model.params import default_params
from leglab.stride import flight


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



def test_bounded_minimum_jerk_meets_the_ends_and_stays_inside():
    """The paper stance's k ends (N/m, N/m/s, N/m/s^2 as leglab.stride.stride takes them): the plain
    quintic dips below the lower bound; the bounded one meets the same six values (checked against
    the ends given) and never leaves [lo, hi); its rate is the derivative of its value (finite
    differences of the returned y, an independent check of the chain rule)."""
    start, end, T, lo, hi = (28874.0, -14132.0, 0.0), (27768.0, 88629.0, 0.0), 0.3, 27504.0, 30300.0
    t = np.linspace(0.0, T, 3001)
    assert flight.minimum_jerk(t, T, start, end)[0].min() < lo  # the case the bounded form exists for
    y, v, a = flight.bounded_minimum_jerk(t, T, start, end, lo, hi)
    assert lo <= y.min() and y.max() < hi  # lo itself where the path rests on the bound (sigmoid rounds to 0)
    for i, ref in ((0, start), (-1, end)):
        np.testing.assert_allclose((y[i], v[i], a[i]), ref, rtol=1e-9, atol=1e-3)  # a ~ 1e6 N/m/s^2 inside
    np.testing.assert_allclose(np.gradient(y, t)[5:-5], v[5:-5], rtol=2e-3, atol=1.0)
    np.testing.assert_allclose(np.gradient(v, t)[5:-5], a[5:-5], rtol=2e-2, atol=2e3)
    with pytest.raises(ValueError, match="not inside"):
        flight.bounded_minimum_jerk(t, T, (lo, 0.0, 0.0), end, lo, hi)

def _kinetic(p, v_toe, q, qd):
    """Kinetic energy from the point velocities (rack, segment COMs) and the segment inertias."""
    pts = kinematics.points(p, q, qd)
    leg = p.leg
    t = sum(0.5 * m * np.sum((np.asarray(v_toe) + pts[name][1]) ** 2) for name, m in kinematics.segment_masses(p).items())
    return t + 0.5 * (leg.J1 * qd[0] ** 2 + leg.J2 * qd[1] ** 2 + leg.J3 * qd[2] ** 2)


class _Locked:
    """A drive holding the motors at q12 (ideal servos) with the spring at k."""

    servo, residual = None, False

    def __init__(self, q12, k):
        self.q12, self.k = np.asarray(q12, float), k

    def __call__(self, t):
        return self.q12, np.zeros(2), np.zeros(2), self.k, 0.0, None


def _locked_flight(p, k, y0, t_end=0.25):
    """contact's flight mode from y0 = (toe_x, toe_z, phi3, toe_x', toe_z', phi3'), plus the damper's
    dissipated energy integrated alongside."""
    q12 = np.array([0.6, 0.4])
    hy = contact.Hybrid(p, _Locked(q12, k))
    rhs = hy.rhs(contact.FLIGHT)

    def aug(t, y):
        full = np.array([y[0], y[1], *q12, y[2], y[3], y[4], 0.0, 0.0, y[5]])
        d = rhs(t, full)
        return np.array([d[0], d[1], d[4], d[5], d[6], d[9],
                         consistent.dissipation(p, [*q12, y[2]], [0.0, 0.0, y[5]])])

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
        spring = consistent.spring_energy(p, q, k)
        energy.append(_kinetic(p, y[3:5, i], q, qd) + p.body_weight * pos[1] + spring)
    vcom, energy = np.array(vcom), np.array(energy)
    # The COM: horizontal velocity constant, vertical falling at g.
    np.testing.assert_allclose(vcom[:, 0], vcom[0, 0], atol=1e-8)
    np.testing.assert_allclose(vcom[:, 1], vcom[0, 1] - p.leg.g * t, atol=1e-8)
    np.testing.assert_allclose(energy[0] - energy, y[6], atol=1e-8 * abs(energy[0]))
    if c:
        assert y[6, -1] > 1e-3  # J: the damper works, far above the tolerance
    assert np.ptp(y[2]) > 0.01  # the ankle really swings


def _impact_case(seed=0):
    rng = np.random.default_rng(seed)
    q = np.array([0.6, 0.35, 0.6]) + rng.normal(0, 0.05, 3)
    qd = rng.normal(0, 3, 3)
    v_toe = np.array([rng.normal(0, 0.3), -abs(rng.normal(1.0, 0.2))])
    return q, qd, v_toe


def _ankle_momentum(p, v_toe, q, qd, h=1e-20):
    qc = qd.astype(complex)
    qc[2] += 1j * h
    return _kinetic(p, v_toe, q, qc).imag / h


@pytest.mark.parametrize("mu,mode", [(5.0, contact.STICK), (0.05, None)])
def test_impact_balances_momentum(mu, mode):
    p = _p(mu_s=mu, mu_k=mu)
    for seed in range(4):
        q, qd, v_toe = _impact_case(seed)
        v_after, P, got = contact.impact(p, q, np.concatenate([v_toe, qd]))
        assert got == mode if mode is not None else got in (contact.SLIDE_FWD, contact.SLIDE_BACK)
        toe_after, qd_after = v_after[:2], v_after[2:]
        v_before = flight.com_state(p, [0, 0], v_toe, q, qd)[1]
        v_com_after = flight.com_state(p, [0, 0], toe_after, q, qd_after)[1]
        np.testing.assert_allclose(P, p.total_mass * (v_com_after - v_before), atol=1e-12)
        assert _ankle_momentum(p, toe_after, q, qd_after) == pytest.approx(_ankle_momentum(p, v_toe, q, qd), abs=1e-12)
        np.testing.assert_allclose(qd_after[:2], qd[:2])  # the motors hold their rates
        assert toe_after[1] == pytest.approx(0.0, abs=1e-14) and P[1] > 0  # plastic, pushing
        if mode == contact.STICK:
            assert toe_after[0] == pytest.approx(0.0, abs=1e-14) and abs(P[0]) <= mu * P[1]
        else:
            assert abs(P[0]) == pytest.approx(mu * P[1], rel=1e-12)
            assert np.sign(toe_after[0]) == got and np.sign(P[0]) == -got  # friction opposes the slide after
