"""The free-toe leg's energy (leglab.model.freetoe.energy) against an independent route.

Expected values: Pinocchio (independent rigid-body code) for the kinetic and gravity energy of the chain
(computeKineticEnergy, computePotentialEnergy), and the spring's closed form, 1/2 k l30^2 (phi3 - phi1)^2
(torsional) or 1/2 k (|T - H| - l2)^2 with T and H placed by Pinocchio's forward kinematics (linear).
The chain is tests/leglab/pinocchio_leg.py's, whose M and h tests/leglab/contact/test_contact.py checks against leglab's.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin  # a pinned test dependency: its absence fails, never skips
import pytest

from leglab.model import freetoe
from leglab.model.params import default_params
from tests.leglab.pinocchio_leg import free_toe_chain

RNG = np.random.default_rng(11)


def _states(n: int = 5):
    for _ in range(n):
        yield (RNG.uniform(-1.0, 1.0, 3), RNG.uniform(-10.0, 10.0, 3), RNG.uniform(-0.1, 0.1, 2),
               RNG.uniform(-1.0, 1.0, 2), RNG.uniform(1e4, 4e4))


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_free_toe_energy_is_pinocchios_plus_the_spring(law):
    """Kinetic + gravity energy of the chain (Pinocchio) plus the spring's closed form, at random states with
    the toe off the ground and moving; the gravity datum is z = 0 in both."""
    p = default_params().replace(spring={"law": law})
    model, ids, t = free_toe_chain(p)
    foot, thigh = ids["foot"], ids["thigh"]
    data = model.createData()
    l30, l2, l3 = p.spring.l30, p.leg.l2, p.leg.l3
    for q, qd, toe, toe_v, k in _states():
        big_q, big_v = t @ np.concatenate([toe, q]), t @ np.concatenate([toe_v, qd])
        kinetic = pin.computeKineticEnergy(model, data, big_q, big_v)
        gravity = pin.computePotentialEnergy(model, data, big_q)
        if law == "torsional":
            spring = 0.5 * k * l30**2 * (q[2] - q[0]) ** 2
        else:  # T on the thigh l30 above the knee, H on the foot's extension l30 beyond the ankle (models/leg.xml)
            pin.forwardKinematics(model, data, big_q)
            T = data.oMi[thigh].act(np.array([0.0, 0.0, l30]))
            H = data.oMi[foot].act(np.array([0.0, 0.0, l3 + l30]))
            spring = 0.5 * k * (np.linalg.norm(T - H) - l2) ** 2
        got = freetoe.energy(p, q, qd, toe[1], toe_v, k)
        assert got == pytest.approx(kinetic + gravity + spring, rel=1e-12, abs=1e-12)


def test_free_toe_energy_counts_the_toe_height_once_per_kilogram():
    """Raising the whole leg by dz at rest adds M_tot g dz (M_tot = m + m1 + m2 + m3): the gravity term's
    datum and scale, separately from the chain's shape."""
    p = default_params()
    q, qd, v0 = np.array([0.6, 0.3, 0.5]), np.zeros(3), np.zeros(2)
    k = 3e4
    dz = 0.05
    rise = freetoe.energy(p, q, qd, dz, v0, k) - freetoe.energy(p, q, qd, 0.0, v0, k)
    leg = p.leg
    assert rise == pytest.approx((leg.m + leg.m1 + leg.m2 + leg.m3) * leg.g * dz, rel=1e-12)
