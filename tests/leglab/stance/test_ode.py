"""leglab.stance.ode: the vectorized per-point RK45 against scipy's solve_ivp(method="RK45") itself.

Expected values: scipy's integrator on each point alone, same rtol/atol. Taking the same steps
(initial step, error norm, step factors) and the same quartic dense output, the two agree to
rounding; a different step sequence would differ at the tolerance (~1e-7 here), far above.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from leglab.stance import ode


def _rhs(t, y):
    """A damped, forced pendulum per point (elementwise over the columns)."""
    return np.stack([y[1], -np.sin(y[0]) - 0.3 * y[1] + 0.5 * np.cos(2.0 * t)])


def test_each_point_takes_scipys_rk45_steps():
    y0 = np.array([[0.1, 1.0, -2.0], [0.0, 3.0, 0.5]])
    t_eval = np.linspace(0.0, 5.0, 41)
    res = ode.solve(_rhs, 5.0, y0, t_eval, 1e-6, 1e-9, 100_000)
    for j in range(y0.shape[1]):
        sol = solve_ivp(lambda t, y: _rhs(np.array(t), y), (0.0, 5.0), y0[:, j], method="RK45", rtol=1e-6, atol=1e-9,
                        t_eval=t_eval)
        np.testing.assert_allclose(res.y[:, j], sol.y, rtol=0, atol=1e-12)
        assert res.nfev[j] == sol.nfev


def test_per_point_parameters_reach_the_right_points():
    """indexed=True: fun gets the active points' indices, so per-point parameters follow them."""
    w = np.array([1.0, 2.0, 5.0])
    y0 = np.array([[1.0, 1.0, 1.0], [0.0, 0.0, 0.0]])
    t_eval = np.linspace(0.0, 2.0, 9)
    res = ode.solve(lambda t, y, i: np.stack([y[1], -(w[i] ** 2) * y[0]]), 2.0, y0, t_eval, 1e-10, 1e-12, 100_000,
                    indexed=True)
    np.testing.assert_allclose(res.y[0], np.cos(np.outer(w, t_eval)), atol=1e-8)
