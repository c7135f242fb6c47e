"""Equations of motion of the leg with the toe free: Q = (toe_x, toe_z, phi1, phi2, phi3).

Every point of the leg is ``toe + point(c, q)`` (:mod:`leglab.kinematics`), so a point mass
m_j at coefficients c_j has velocity v_t + J_j(q) q' with J_j = d point / dq (2x3). The rack is
the point mass m at the hip (it never rotates); segment i also has the rotational inertia J_i
about its COM, with angular rate +-phi_i'. Lagrange's equations then read

    M(q) Q'' + h(q, q') + s(q, k) + d(q, q') = (F_x, F_z, tau1, tau2, tau_ankle),

    M = sum_j m_j [[I, J_j], [J_j^T, J_j^T J_j]] + diag(0, 0, J1, J2, J3)       (5x5 [kg, kg m, kg m^2])
    h = sum_j m_j [I; J_j^T] (a0_j + g e_z),   a0_j = J_j' q' (point acceleration at q'' = 0)

with (F_x, F_z) the ground reaction on the leg at the toe [N] (the toe's own coordinates are
its position, so the GRF enters those two rows as is), tau1, tau2 the motor torques and
tau_ankle whatever acts at the passive ankle besides the spring s = dVs/dq and the damper
d = dR/dq' (zero, or a residual torque). The lower-right 3x3 block of M is the pinned mass matrix
(:func:`leglab.dynamics.mass_matrix`), h's last three rows the pinned centrifugal + gravity
terms, and the top rows with Q''_t = 0 are the centroid theorem (all tested).
"""

from __future__ import annotations

import numpy as np

from leglab import dynamics
from leglab import kinematics as kin
from leglab.params import Params

N_DOF = 5
TOE_X, TOE_Z, PHI1, PHI2, PHI3 = range(N_DOF)


def _mass_points(p: Params) -> list[tuple[float, np.ndarray]]:
    coeffs = kin.coefficients(p)
    return [(m, coeffs[name]) for name, m in kin.segment_masses(p).items()]


def mass_matrix(p: Params, q: np.ndarray) -> np.ndarray:
    """M(q) (5x5) of the free-toe leg; q = (phi1, phi2, phi3) [rad] (toe position does not enter)."""
    out = np.zeros((N_DOF, N_DOF))
    for m, c in _mass_points(p):
        jac = kin.jacobian(c, q)  # (2, 3)
        out[:2, :2] += m * np.eye(2)
        out[:2, 2:] += m * jac
        out[2:, 2:] += m * jac.T @ jac
    out[2:, :2] = out[:2, 2:].T
    leg = p.leg
    out[2:, 2:] += np.diag([leg.J1, leg.J2, leg.J3])
    return out


def bias(p: Params, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """h(q, q') (5,): velocity-product and gravity terms [N, N m] (no spring)."""
    out = np.zeros(N_DOF)
    g = np.array([0.0, p.leg.g])
    zero = np.zeros(3)
    for m, c in _mass_points(p):
        _, _, a0 = kin.point(c, q, qd, zero)
        f = m * (a0 + g)
        out[:2] += f
        out[2:] += kin.jacobian(c, q).T @ f
    return out


def spring(p: Params, q: np.ndarray, k: float) -> np.ndarray:
    """s = dVs/dQ (5,) [N m]: the ankle spring (either law) does not touch the toe rows."""
    out = np.zeros(N_DOF)
    out[2:] = dynamics.spring(p, q, k)
    return out


def damping(p: Params, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """d = dR/dQ' (5,) [N m]: the ankle damper (Rayleigh, :func:`leglab.dynamics.damping`); zero without one."""
    out = np.zeros(N_DOF)
    if p.spring.damping:
        out[2:] = dynamics.damping(p, q, qd)
    return out


def energy(p: Params, q, qd, toe_z: float, toe_v: np.ndarray, k: float) -> float:
    """Kinetic + gravity + spring energy [J] of the free-toe leg (toe at height toe_z, velocity toe_v)."""
    qv = np.concatenate([toe_v, qd])
    kinetic = 0.5 * qv @ mass_matrix(p, q) @ qv
    coeffs = kin.coefficients(p)
    height = sum(m * (toe_z + kin.point(coeffs[name], q)[0][1]) for name, m in kin.segment_masses(p).items())
    return float(kinetic + p.leg.g * height + dynamics.spring_energy(p, q, k))
