"""Equations of motion of the leg with the toe free: Q = (toe_x, toe_z, phi1, phi2, phi3).

Every point of the leg is ``toe + point(c, q)`` (:mod:`leglab.model.kinematics`), so a point mass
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
(:func:`leglab.model.consistent.mass_matrix`), h's last three rows the pinned centrifugal + gravity
terms, and the top rows with Q''_t = 0 are the centroid theorem (all tested).
"""

from __future__ import annotations

import numpy as np

from leglab.model import consistent
from leglab.model import kinematics as kin
from leglab.model.params import Params

N_DOF = 5
TOE_X, TOE_Z, PHI1, PHI2, PHI3 = range(N_DOF)


def mass_moments(p: Params) -> tuple[float, np.ndarray, np.ndarray]:
    """(M_tot [kg], sum_j m_j c_j (3,) [kg m], sum_j m_j c_j c_j^T (3, 3) [kg m^2]) over the point masses."""
    coeffs = kin.coefficients(p)
    pts = [(m, coeffs[name]) for name, m in kin.segment_masses(p).items()]
    return (sum(m for m, _ in pts), sum(m * c for m, c in pts), sum(m * np.outer(c, c) for m, c in pts))


def equations(p: Params, q: np.ndarray, qd: np.ndarray, moments=None) -> tuple[np.ndarray, np.ndarray]:
    """(M (5, 5), h (5,)) at (q, q'), q = (phi1, phi2, phi3) [rad] (the toe position does not enter).

    With e_i the segment unit vectors, D = (de_1, de_2, de_3) (2x3) and E = (e_1, e_2, e_3), a point
    c has J = D diag(c) and a0 = -E diag(c) q'^2, so the sums over point masses close in the
    moments mc = sum m c and C2 = sum m c c^T:

        M = [[M_tot I, D diag(mc)], [., (D^T D) o C2 + diag(J_i)]]
        h = [-E (mc o q'^2) + M_tot g e_z ;  -((D^T E) o C2) q'^2 + g (D^T e_z) o mc]
    """
    mt, mc, c2 = mass_moments(p) if moments is None else moments
    s, c = np.sin(q), np.cos(q)
    sign = kin.SIGN
    d = np.array([sign * c, -s])  # de_i/dphi_i, columns
    e = np.array([sign * s, c])  # e_i, columns
    m = np.zeros((N_DOF, N_DOF))
    m[0, 0] = m[1, 1] = mt
    m[:2, 2:] = d * mc
    m[2:, :2] = m[:2, 2:].T
    leg = p.leg
    m[2:, 2:] = (d.T @ d) * c2 + np.diag([leg.J1, leg.J2, leg.J3])
    w = qd**2
    h = np.zeros(N_DOF)
    h[:2] = -e @ (mc * w)
    h[1] += mt * leg.g
    h[2:] = -((d.T @ e) * c2) @ w + leg.g * d[1] * mc
    return m, h


def mass_matrix(p: Params, q: np.ndarray) -> np.ndarray:
    """M(q) (5x5) of the free-toe leg [kg, kg m, kg m^2]."""
    return equations(p, q, np.zeros(3))[0]


def bias(p: Params, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """h(q, q') (5,): velocity-product and gravity terms [N, N m] (no spring)."""
    return equations(p, q, qd)[1]


def spring(p: Params, q: np.ndarray, k: float) -> np.ndarray:
    """s = dVs/dQ (5,) [N m]: the ankle spring (either law) does not touch the toe rows."""
    out = np.zeros(N_DOF)
    out[2:] = consistent.spring(p, q, k)
    return out


def damping(p: Params, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """d = dR/dQ' (5,) [N m]: the ankle damper (Rayleigh, :func:`leglab.model.consistent.damping`); zero without one."""
    out = np.zeros(N_DOF)
    if p.spring.damping:
        out[2:] = consistent.damping(p, q, qd)
    return out


def energy(p: Params, q, qd, toe_z: float, toe_v: np.ndarray, k: float) -> float:
    """Kinetic + gravity + spring energy [J] of the free-toe leg (toe at height toe_z, velocity toe_v)."""
    qv = np.concatenate([toe_v, qd])
    kinetic = 0.5 * qv @ mass_matrix(p, q) @ qv
    coeffs = kin.coefficients(p)
    height = sum(m * (toe_z + kin.point(coeffs[name], q)[0][1]) for name, m in kin.segment_masses(p).items())
    return float(kinetic + p.leg.g * height + consistent.spring_energy(p, q, k))
