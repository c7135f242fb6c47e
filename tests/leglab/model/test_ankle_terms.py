"""The ankle's spring and damper as the passive-ankle row and the spring law carry them.

Expected values: the damped row 3 from the full 3-row generalized forces (an independent route, checked against
sympy's Lagrange equations in test_dynamics.py; the row's own form is closed, written out separately); the
spring at zero deflection from its energy, Vs = 1/2 k l30^2 phi^2 with phi = phi3 - phi1, whose derivative
dVs/dq = k l30^2 phi (-1, 0, 1) is zero at phi = 0.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model import consistent, freetoe
from leglab.model.formulation import generalized_forces, row3
from leglab.model.params import default_params


@pytest.mark.parametrize("formulation", ["consistent", "printed"])
@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_damped_row3_equals_the_full_row(formulation, law):
    """With the ankle damper on (0.5 N m s/rad or N s/m), the closed row 3 carries the damper as the full forces do."""
    p = default_params().replace(spring={"law": law, "damping": 0.5})
    rng = np.random.default_rng(3)
    q, qd, qdd = rng.normal(size=(3, 3, 40))
    k = rng.uniform(1e4, 4e4, 40)
    full = generalized_forces(formulation, p, q, qd, qdd, k)[2]
    np.testing.assert_allclose(row3(formulation, p, q, qd, qdd, k), full, rtol=1e-12, atol=1e-12)
    undamped = generalized_forces(formulation, p.replace(spring={"damping": 0.0}), q, qd, qdd, k)[2]
    assert np.min(np.abs(full - undamped)) > 1e-6  # the damper is there to be carried


def test_torsional_spring_is_slack_at_zero_deflection():
    """phi3 = phi1 (zero deflection), any phi2 and k: no spring torque on any row, finite (the rows of the free-toe
    leg too), and the energy is zero."""
    p = default_params()
    for phi1, phi2, k in ((0.6, 0.3, 3e4), (0.0, 0.0, 2.7e4), (-0.4, 1.1, 1e3)):
        q = np.array([phi1, phi2, phi1])
        np.testing.assert_array_equal(consistent.spring(p, q, k), np.zeros(3))
        np.testing.assert_array_equal(freetoe.spring(p, q, k), np.zeros(5))
        assert consistent.spring_energy(p, q, k) == 0.0
