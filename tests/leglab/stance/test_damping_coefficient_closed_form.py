"""Dv = dR3/dphi3' (Eq. 7's damping coefficient) in closed form, for the torsional ankle damper c:

- consistent formulation: the damper's row-3 term is c (phi3' - phi1') (Rayleigh R = c phi'^2 / 2), so Dv = c;
- printed formulation: Eq. 6's form on the rates, -sin(phi1 + phi2) c (phi1' - phi3'), so Dv = c sin(phi1 + phi2);
- no damper: Dv = 0.

Expected values: those derivatives by hand. Also Eq. 11's coefficients given to phi1's acceleration are the
ones used (not the parameter set's): the same call with them set in the parameter set gives the same phi1''.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model.params import default_params
from leglab.stance import planner

Q = np.array([0.62, 0.48, 0.66])
QD = np.array([1.2, -2.5, 0.7])
C = 0.4


def test_consistent_torsional_damper_coefficient_is_c():
    p = default_params().replace(spring={"law": "torsional", "damping": C}, plan={"formulation": "consistent"})
    assert float(planner.damping_coefficient(p, Q, QD)) == pytest.approx(C, rel=1e-12)


def test_printed_torsional_damper_coefficient_is_c_sin_phi1_plus_phi2():
    p = default_params().replace(spring={"law": "torsional", "damping": C}, plan={"formulation": "printed"})
    assert float(planner.damping_coefficient(p, Q, QD)) == pytest.approx(C * np.sin(Q[0] + Q[1]), rel=1e-12)


def test_no_damper_no_coefficient():
    assert float(planner.damping_coefficient(default_params(), Q, QD)) == 0.0


def test_phi1_acceleration_uses_the_coefficients_it_is_given():
    p = default_params()
    other = [c * 1.1 + 0.5 for c in p.plan.phi2_coeffs_deg]
    t, p1, p1d, forcing = 0.05, 0.6, -1.5, 0.3
    given = planner.phi1_acceleration(p, t, p1, p1d, forcing, coeffs_deg=np.array(other))
    from_params = planner.phi1_acceleration(p.replace(plan={"phi2_coeffs_deg": other}), t, p1, p1d, forcing)
    own = planner.phi1_acceleration(p, t, p1, p1d, forcing)
    np.testing.assert_allclose(given, from_params, rtol=1e-14)
    assert abs(float(given) - float(own)) > 1e-6 * abs(float(own))  # the change of coefficients shows
