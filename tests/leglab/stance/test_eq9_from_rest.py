"""Eq. 9 from rest, as the paper states it: phi(t) = phi_m (sin(w t) - s sin(w t / s)), w = pi / Td, with
phi(0) = phi'(0) = 0 (the paper fixes both at 0; leglab.stance.deflection's docstring). The deflection's
touch-down state defaults to that rest.

Expected values: the paper's Eq. 9 typed here, and its time derivative by hand.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.stance import deflection

T = np.linspace(0.0, 0.2, 41)


@pytest.mark.parametrize("phi_m, Td, s", [(0.05, 0.14, 0.947), (-0.02, 0.1, 1.3)])
def test_deflection_defaults_to_eq9_from_rest(phi_m, Td, s):
    w = np.pi / Td
    np.testing.assert_allclose(deflection.deflection(T, phi_m, Td, s),
                               phi_m * (np.sin(w * T) - s * np.sin(w * T / s)), rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(deflection.deflection(T, phi_m, Td, s, order=1),
                               phi_m * w * (np.cos(w * T) - np.cos(w * T / s)), rtol=1e-13, atol=1e-14)
