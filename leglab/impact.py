"""Touch-down: the impact at the toe, from the consistent 5-DoF impact equations.

Generalized velocity v = (V, q'), V the toe's world velocity. The mass matrix of the free chain
(:mod:`leglab.flight`) is

    M5 = [[M_tot I, M_tot Jc], [M_tot Jc^T, Mq]],

and an impact changes v by M5 (v+ - v-) = [I; 0] P + B lambda: P = (Px, Pz) the ground's impulse
on the toe [N s], lambda the motors' impulses on phi1, phi2 [N m s] (ideal position sources: phi1',
phi2' are continuous through the impact), the passive ankle none. Plastic in the normal direction
(Z'+ = 0); sticking (X'+ = 0) when the impulse lies in the friction cone |Px| <= mu Pz, else
sliding with Px = -mu Pz sign(X'+). phi3' then follows from the ankle's row alone:
M_tot Jc[:, 2] . dV + M33 dphi3' = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from leglab import dynamics
from leglab.errors import PlanError
from leglab.flight import com_jacobian
from leglab.params import Params


@dataclass
class Impact:
    """The impact's outcome (SI)."""

    qd: np.ndarray  # q' after [rad/s]
    v_toe: np.ndarray  # toe velocity after [m/s] (0 when sticking)
    P: np.ndarray  # ground impulse on the toe (Px, Pz) [N s]
    motor_impulse: np.ndarray  # on phi1, phi2 [N m s]
    mode: str  # "stick" or "slide"
    kinetic_before: float  # [J]
    kinetic_after: float


def mass_matrix5(p: Params, q) -> np.ndarray:
    """M5 of the free chain in v = (X', Z', phi1', phi2', phi3') [kg, kg m, kg m^2]."""
    mt, jc = p.total_mass, com_jacobian(p, q)
    m5 = np.zeros((5, 5))
    m5[:2, :2] = mt * np.eye(2)
    m5[:2, 2:] = mt * jc
    m5[2:, :2] = mt * jc.T
    m5[2:, 2:] = dynamics.mass_matrix(p, np.asarray(q, float))
    return m5


def impact(p: Params, q, qd_before, v_toe_before, mu: float) -> Impact:
    """The touch-down impact at configuration q with pre-impact q', toe velocity (X', Z')."""
    q = np.asarray(q, float)
    m5 = mass_matrix5(p, q)
    v_minus = np.concatenate([v_toe_before, qd_before])
    if v_toe_before[1] >= 0:
        raise PlanError(f"touch-down with the toe moving up (Z' = {v_toe_before[1]:.3g} m/s): no impact")
    # Sticking: dV = -V-, dphi1' = dphi2' = 0, dphi3' from the ankle row.
    dv = np.zeros(5)
    dv[:2] = -np.asarray(v_toe_before, float)
    dv[4] = -(m5[4, :2] @ dv[:2]) / m5[4, 4]
    imp = m5 @ dv
    mode = "stick"
    if not (imp[1] > 0 and abs(imp[0]) <= mu * imp[1]):
        # Sliding: unknowns dX', dphi3', Pz; Px = -sigma mu Pz, sigma = sign(X'+) (friction opposes it).
        sigma = -np.sign(imp[0]) if imp[0] != 0 else 1.0
        dz = -v_toe_before[1]
        a = np.array([[m5[0, 0], m5[0, 4], sigma * mu], [m5[1, 0], m5[1, 4], -1.0], [m5[4, 0], m5[4, 4], 0.0]])
        b = -np.array([m5[0, 1] * dz, m5[1, 1] * dz, m5[4, 1] * dz])
        dx, d3, pz = np.linalg.solve(a, b)
        dv = np.array([dx, dz, 0.0, 0.0, d3])
        imp = m5 @ dv
        mode = "slide"
        if pz <= 0 or np.sign(v_minus[0] + dx) not in (sigma, 0.0):
            raise PlanError(f"touch-down impact has no consistent sliding solution (Pz = {pz:.3g} N s)")
    v_plus = v_minus + dv
    kinetic = lambda v: 0.5 * float(v @ m5 @ v)  # noqa: E731
    return Impact(qd=v_plus[2:], v_toe=v_plus[:2], P=imp[:2], motor_impulse=imp[2:4], mode=mode,
                  kinetic_before=kinetic(v_minus), kinetic_after=kinetic(v_plus))
