"""The printed formulation's ankle damper: Eq. 6's spring term M_sq k l30^2 (phi1 - phi3), with
M_sq = sin(phi1 + phi2) (1, 1, -1), applied to the damper as c_r (phi1' - phi3'); c_r = spring.damping for the
torsional law and spring.damping l30^2 for the linear one (as Eq. 6 scales k). Row 3 (the ankle's equation)
is its third entry.

Expected values: that form of Eq. 6 typed here (the paper prints no damper; leglab.model.printed's docstring
states how it extends Eq. 6), at random states.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model import printed
from leglab.model.params import default_params

RNG = np.random.default_rng(6)
C = 0.3


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_damper_is_eq6_form_on_the_rates(law):
    p = default_params().replace(spring={"law": law, "damping": C})
    c_r = C if law == "torsional" else C * p.spring.l30**2
    for _ in range(5):
        q, qd = RNG.uniform(-1.0, 1.0, 3), RNG.uniform(-3.0, 3.0, 3)
        expected = np.sin(q[0] + q[1]) * np.array([1.0, 1.0, -1.0]) * c_r * (qd[0] - qd[2])
        np.testing.assert_allclose(printed.damping(p, q, qd), expected, rtol=1e-13, atol=1e-18)
        assert printed.damping_row3(p, q, qd) == pytest.approx(expected[2], rel=1e-13, abs=1e-18)


def test_no_damper_no_torque():
    p = default_params().replace(spring={"damping": 0.0})
    q, qd = RNG.uniform(-1.0, 1.0, 3), RNG.uniform(-3.0, 3.0, 3)
    np.testing.assert_array_equal(printed.damping(p, q, qd), np.zeros(3))
    assert printed.damping_row3(p, q, qd) == 0.0
