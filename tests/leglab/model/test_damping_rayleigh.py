"""The ankle damper's generalized forces, from its Rayleigh function R = c v^2 / 2 differentiated here.

Torsional law: v = phi' = phi3' - phi1', so d = dR/dq' = c (phi3' - phi1') (-1, 0, 1).
Linear law: v = dL/dt, L = |T - H| the spring's length with T l30 from the knee toward the hip and H l30
beyond the ankle on the foot line (docs/design.md sec. 2); d = c v dL/dq, with L written out from the chain
here and dL/dq by central differences. The power taken out is q' . d = c v^2.

Expected values: that derivation (geometry typed from docs/design.md, not from leglab.model.kinematics),
never a reading of leglab.model.consistent.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model import consistent
from leglab.model.params import default_params

RNG = np.random.default_rng(19)
C = 0.5  # damper [N m s/rad] (torsional) or [N s/m] (linear)


def _length(p, q) -> float:
    leg, l30 = p.leg, p.spring.l30
    foot = np.array([-np.sin(q[2]), np.cos(q[2])])
    shank = np.array([np.sin(q[1]), np.cos(q[1])])
    thigh = np.array([-np.sin(q[0]), np.cos(q[0])])
    ankle = leg.l3 * foot
    knee = ankle + leg.l2 * shank
    return float(np.linalg.norm((knee + l30 * thigh) - (ankle + l30 * foot)))


def _grad_length(p, q, h=1e-6) -> np.ndarray:
    return np.array([(_length(p, q + h * e) - _length(p, q - h * e)) / (2 * h) for e in np.eye(3)])


def _states(n=5):
    return [(np.array([0.6, 0.5, 0.6]) + RNG.uniform(-0.3, 0.3, 3), RNG.uniform(-3.0, 3.0, 3)) for _ in range(n)]


@pytest.mark.parametrize("q, qd", _states())
def test_torsional_damper_is_c_phi_rate_on_phi1_and_phi3(q, qd):
    p = default_params().replace(spring={"law": "torsional", "damping": C})
    rate = qd[2] - qd[0]
    np.testing.assert_allclose(consistent.damping(p, q, qd), C * rate * np.array([-1.0, 0.0, 1.0]), atol=1e-15)
    assert consistent.dissipation(p, q, qd) == pytest.approx(C * rate**2, rel=1e-12)


@pytest.mark.parametrize("q, qd", _states())
def test_linear_damper_is_the_gradient_of_its_rayleigh_function(q, qd):
    p = default_params().replace(spring={"law": "linear", "damping": C})
    grad = _grad_length(p, q)
    v = grad @ qd  # the spring's stretching rate [m/s]
    np.testing.assert_allclose(consistent.damping(p, q, qd), C * v * grad, rtol=1e-7, atol=1e-12)
    assert consistent.damper_rate(p, q, qd) == pytest.approx(v, rel=1e-7, abs=1e-12)
    assert consistent.dissipation(p, q, qd) == pytest.approx(C * v**2, rel=1e-7, abs=1e-15)


def test_no_damper_no_force():
    for law in ("torsional", "linear"):
        p = default_params().replace(spring={"law": law, "damping": 0.0})
        q, qd = _states(1)[0]
        np.testing.assert_array_equal(consistent.damping(p, q, qd), np.zeros(3))
        assert consistent.damping_row3(p, q, qd) == 0.0


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_row3_damper_is_the_third_entry_of_the_derivation(law):
    """The ankle's (row 3) damper term alone, as the planner uses it: d_3 of the derivation above."""
    p = default_params().replace(spring={"law": law, "damping": C})
    for q, qd in _states(3):
        if law == "torsional":
            expected = C * (qd[2] - qd[0])
        else:
            grad = _grad_length(p, q)
            expected = C * (grad @ qd) * grad[2]
        assert float(consistent.damping_row3(p, q, qd)) == pytest.approx(expected, rel=1e-7, abs=1e-12)
