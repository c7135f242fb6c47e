"""The contact modes' local laws at single states, each against its derivation (leglab/contact/reference.py's
docstring, Coulomb friction and a plastic impact):

- the stick -> slide events change sign exactly on the friction cone |F_x| = mu_s F_z (positive inside it),
  the one that fires being the slide against the friction the toe needed (F_x > 0 -> slide-, F_x < 0 -> slide+);
- a plastic touch-down: M (Q'+ - Q'-) = (P_x, P_z, I1, I2, 0) with phi1', phi2' kept and toe_z'+ = 0; sticking
  (toe_x'+ = 0) inside the cone, else sliding with |P_x| = mu_k P_z against the toe's motion;
- a finite servo gives the torque of its law, kp (phi_plan - phi) + kv (phi_plan' - phi') + feed-forward.

Expected values: from those laws (the free-toe mass matrix of leglab.model.freetoe, itself checked against
Pinocchio in test_contact.py, is the only leglab quantity used), never a reading of the code under test.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.contact import modes
from leglab.model import freetoe
from leglab.model.params import default_params

ANGLES = np.array([0.65, 0.5, 0.67])  # a stance-like pose (phi1, phi2, phi3) [rad]
RATES = np.array([1.0, -2.0, 1.1])  # [rad/s]


class Drive:
    """Constant servo inputs: plan (phi1, phi2), rates, accelerations, k [N/m], ankle torque, feed-forward."""

    def __init__(self, add, servo=None, a=ANGLES[:2], ad=RATES[:2], ff=None):
        self.servo, self.motor_limits = servo, False
        self.inputs = (np.asarray(a, float), np.asarray(ad, float), np.asarray(add, float), 28000.0, 0.0, ff)

    def __call__(self, t: float):
        return self.inputs


def _state() -> np.ndarray:
    return np.concatenate([[0.0, 0.0], ANGLES, [0.0, 0.0], RATES])


# phi2'' = +40 rad/s^2 needs F_x > 0 to hold the toe, -40 needs F_x < 0 (both with F_z > 0)
@pytest.mark.parametrize("add, fires", [((0.0, 40.0), modes.SLIDE_BACK), ((0.0, -40.0), modes.SLIDE_FWD)])
def test_stick_ends_exactly_on_the_friction_cone(add, fires):
    p = default_params()
    _, force, _, _, _ = modes.Hybrid(p, Drive(add)).evaluate(0.0, _state(), modes.STICK)
    fx, fz = force
    assert fz > 0 and np.sign(fx) == (1 if fires == modes.SLIDE_BACK else -1)
    edge = abs(fx) / fz
    for scale, inside in ((1.01, True), (0.99, False)):
        mu = edge * scale
        hy = modes.Hybrid(p.replace(plan={"mu_s": mu, "mu_k": mu}), Drive(add))
        values = {to: fn(0.0, _state()) for fn, to in hy.events(modes.STICK)}
        assert values[modes.FLIGHT] > 0  # still pressed on the ground
        other = modes.SLIDE_FWD if fires == modes.SLIDE_BACK else modes.SLIDE_BACK
        assert values[other] > 0
        assert (values[fires] > 0) == inside, (scale, values)
        # the event's value is the cone's slack mu_s F_z - |F_x|: zero on the cone, so located there
        assert values[fires] == pytest.approx(mu * fz - abs(fx), abs=1e-9 * fz)


def _impact_checks(p, v):
    after, impulse, mode = modes.impact(p, ANGLES, v)
    jump = freetoe.mass_matrix(p, ANGLES) @ (after - v)
    assert after[1] == 0.0  # the toe stops sinking
    np.testing.assert_array_equal(after[2:4], v[2:4])  # the servos keep phi1', phi2'
    np.testing.assert_allclose(jump[:2], impulse, rtol=1e-12, atol=1e-12)  # the impulse on the toe
    assert abs(jump[4]) <= 1e-12 * np.abs(jump).max()  # the ankle gets none
    assert impulse[1] > 0  # the ground pushes
    return after, impulse, mode


def test_plastic_touchdown_sticks_inside_the_cone():
    p = default_params().replace(plan={"mu_s": 5.0, "mu_k": 5.0})
    v = np.array([0.3, -0.5, *RATES])
    after, impulse, mode = _impact_checks(p, v)
    assert mode == modes.STICK and after[0] == 0.0
    assert abs(impulse[0]) <= 5.0 * impulse[1]


def test_plastic_touchdown_slides_outside_the_cone():
    p = default_params().replace(plan={"mu_s": 0.05, "mu_k": 0.04})
    v = np.array([0.3, -0.5, *RATES])
    after, impulse, mode = _impact_checks(p, v)
    assert mode in (modes.SLIDE_FWD, modes.SLIDE_BACK) and after[0] != 0.0
    assert np.sign(after[0]) == mode  # slides the way it goes
    assert impulse[0] == pytest.approx(-mode * 0.04 * impulse[1], rel=1e-12)  # kinetic friction against it


def test_finite_servo_torque_is_its_law():
    p = default_params()
    kp, kv, ff = 2.0e4, 20.0, np.array([1.5, -0.7])
    plan_a, plan_ad = ANGLES[:2] + np.array([1e-3, -2e-3]), RATES[:2] + np.array([0.05, 0.02])
    hy = modes.Hybrid(p, Drive((0.0, 0.0), servo=(kp, kv), a=plan_a, ad=plan_ad, ff=ff))
    _, _, tau, _, _ = hy.evaluate(0.0, _state(), modes.STICK)
    np.testing.assert_allclose(tau, kp * (plan_a - ANGLES[:2]) + kv * (plan_ad - RATES[:2]) + ff, rtol=1e-12)


def _accelerations_for(p, fx: float, fz: float) -> np.ndarray:
    """The servo accelerations (phi1'', phi2'') at which the held toe needs the GRF (fx, fz) [N]: the GRF is
    affine in them (the 9x9 solve is linear), so two probes and a 2x2 solve give them."""
    def grf(add):
        return modes.Hybrid(p, Drive(add)).evaluate(0.0, _state(), modes.STICK)[1]

    base = grf((0.0, 0.0))
    jac = np.column_stack([grf((1.0, 0.0)) - base, grf((0.0, 1.0)) - base])
    return np.linalg.solve(jac, np.array([fx, fz]) - base)


@pytest.mark.parametrize("mu, expected", [(5.0, modes.STICK), (0.5, modes.SLIDE_BACK)])
def test_a_toe_at_rest_under_a_light_load_settles_by_the_cone(mu, expected):
    """F_z = 0.4 N, F_x = 1 N: inside the cone at mu_s = 5 (1 <= 2), outside at 0.5 (1 > 0.2; the toe then slides
    back, against the friction it needed); a light load is a load (any F_z > 0 counts, not F_z > 1 N)."""
    p = default_params().replace(plan={"mu_s": mu, "mu_k": mu})
    add = _accelerations_for(p, 1.0, 0.4)
    hy = modes.Hybrid(p, Drive(add))
    np.testing.assert_allclose(hy.evaluate(0.0, _state(), modes.STICK)[1], [1.0, 0.4], atol=1e-9)
    assert hy.settle(0.0, _state()) == expected


def test_a_slide_needs_the_toe_to_go_its_way_only_from_rest():
    """phi2'' = 40 rad/s^2 at mu = 0.3: sliding forward, the toe decelerates (toe_x'' < 0) while pressed
    (F_z > 0). Moving forward it keeps sliding (it decelerates until toe_x' = 0, the slide's event); from rest
    a forward slide that at once goes backwards is inconsistent (Painleve), so the toe does not slide forward."""
    p = default_params().replace(plan={"mu_s": 0.3, "mu_k": 0.3})
    moving = _state()
    moving[5] = 0.1  # toe_x' [m/s]
    hy = modes.Hybrid(p, Drive((0.0, 40.0)))
    acc, (_, fz) = hy.evaluate(0.0, moving, modes.SLIDE_FWD)[:2]
    assert acc[0] < 0 and fz > 0
    assert hy.slide(0.0, moving, modes.SLIDE_FWD) == modes.SLIDE_FWD
    at_rest = modes.Hybrid(p, Drive((0.0, 40.0)))
    assert at_rest.evaluate(0.0, _state(), modes.SLIDE_FWD)[0][0] < 0
    assert at_rest.slide(0.0, _state(), modes.SLIDE_FWD) in (modes.FLIGHT, modes.JAM)
