"""The ``consistent`` formulation: equations of motion of the toe-rooted chain from first principles.

Lagrangian of the chain pinned at the toe (the pin does no work, so the GRF does not enter):

    M(q) q'' + c(q, q') + g(q) + s(q, k) + d(q, q') = Q,    Q = (tau1, tau2, tau_ankle)

M and c equal the printed Eq. 2-3 (3x3 lower-right blocks); g = dV/dq includes the rack mass m
at the hip; s = dVs/dq for either spring law (docs/design.md sec. 2); d = dR/dq' the ankle's
damping from the Rayleigh function R = 1/2 c v^2, v = phi' (torsional, c in N m s/rad) or
v = d|T - H|/dt (linear, c in N s/m along the spring). Q are the generalized
forces: tau1, tau2 the motor torques [N m] (motor 2 through a parallelogram four-bar, so its
torque is the generalized force on phi2), tau_ankle the torque the passive ankle would need
(the passive-ankle residual; zero for a physically realizable plan).
GRF (Ff, Fn) on the leg at the toe [N] from the centroid theorem. Complex inputs allowed.
"""

from __future__ import annotations

import numpy as np

from leglab.model import kinematics as kin
from leglab.model.params import Params


def inertia_constants(p: Params) -> dict[str, float]:
    """Diagonal of M and the coupling constants A1..A3 of Eq. 2 [kg m^2]."""
    leg = p.leg
    m, m1, m2, m3 = leg.m, leg.m1, leg.m2, leg.m3
    l1, l2, l3 = leg.l1, leg.l2, leg.l3
    return {
        "M11": leg.J1 + m * l1**2 + m1 * (l1 - leg.ls1) ** 2,
        "M22": leg.J2 + (m + m1) * l2**2 + m2 * (l2 - leg.ls2) ** 2,
        "M33": leg.J3 + (m + m1 + m2) * l3**2 + m3 * (l3 - leg.ls3) ** 2,
        "A1": m * l1 * l2 + m1 * l2 * (l1 - leg.ls1),
        "A2": m * l2 * l3 + m1 * l2 * l3 + m2 * l3 * (l2 - leg.ls2),
        "A3": m * l1 * l3 + m1 * l3 * (l1 - leg.ls1),
    }


def mass_matrix(p: Params, q) -> np.ndarray:
    """M(q), shape (3, 3, ...) [kg m^2]: Eq. 2's lower-right block (= 2 J_ii on the diagonal)."""
    q = np.asarray(q)
    a = inertia_constants(p)
    one = np.ones_like(q[0])
    m12 = -a["A1"] * np.cos(q[0] + q[1])
    m13 = a["A3"] * np.cos(q[0] - q[2])
    m23 = -a["A2"] * np.cos(q[1] + q[2])
    return np.array([
        [a["M11"] * one, m12, m13],
        [m12, a["M22"] * one, m23],
        [m13, m23, a["M33"] * one],
    ])


def centrifugal(p: Params, q, qd) -> np.ndarray:
    """c(q, q') = C(q)[q'^2] of Eq. 3 [N m]; the Coriolis part B[q'q'] vanishes (Eq. 1)."""
    q, qd = np.asarray(q), np.asarray(qd)
    a = inertia_constants(p)
    s12, s13, s23 = np.sin(q[0] + q[1]), np.sin(q[0] - q[2]), np.sin(q[1] + q[2])
    w1, w2, w3 = qd[0] ** 2, qd[1] ** 2, qd[2] ** 2
    return np.array([
        a["A1"] * s12 * w2 + a["A3"] * s13 * w3,
        a["A1"] * s12 * w1 + a["A2"] * s23 * w3,
        -a["A3"] * s13 * w1 + a["A2"] * s23 * w2,
    ])


def gravity(p: Params, q) -> np.ndarray:
    """dV/dq of the toe-rooted chain, rack mass m included [N m]."""
    q = np.asarray(q)
    leg = p.leg
    m, m1, m2, m3, g = leg.m, leg.m1, leg.m2, leg.m3, leg.g
    return -g * np.array([
        (m * leg.l1 + m1 * (leg.l1 - leg.ls1)) * np.sin(q[0]),
        ((m + m1) * leg.l2 + m2 * (leg.l2 - leg.ls2)) * np.sin(q[1]),
        ((m + m1 + m2) * leg.l3 + m3 * (leg.l3 - leg.ls3)) * np.sin(q[2]),
    ])


def spring_length(p: Params, q):
    """Length |T - H| of the linear spring [m]; equals l2 when phi = 0 (pantograph)."""
    pts = kin.coefficients(p)
    d = kin.point(pts["T"] - pts["H"], q)[0]
    return np.sqrt(d[0] ** 2 + d[1] ** 2)


def spring_energy(p: Params, q, k) -> np.ndarray:
    """Vs [J]: torsional 1/2 k l30^2 phi^2, or linear 1/2 k (|T - H| - l2)^2; k in N/m."""
    q = np.asarray(q)
    if p.spring.law == "torsional":
        return 0.5 * k * p.spring.l30**2 * (q[2] - q[0]) ** 2
    return 0.5 * k * (spring_length(p, q) - p.leg.l2) ** 2


def spring(p: Params, q, k) -> np.ndarray:
    """s = dVs/dq [N m] for the law in ``p.spring.law``; k [N/m] (scalar or per sample)."""
    q = np.asarray(q)
    l30 = p.spring.l30
    if p.spring.law == "torsional":
        tau = k * l30**2 * (q[2] - q[0])
        return np.array([-tau, 0.0 * tau, tau])
    pts = kin.coefficients(p)
    c = pts["T"] - pts["H"]
    d = kin.point(c, q)[0]
    length = np.sqrt(d[0] ** 2 + d[1] ** 2)
    force = k * (length - p.leg.l2)  # tension > 0
    jac = kin.jacobian(c, q)  # (2, 3, ...)
    return force * np.einsum("j...,ji...->i...", d / length, jac)


def damper_rate(p: Params, q, qd) -> np.ndarray:
    """v, the damper's rate: phi' [rad/s] (torsional) or d|T - H|/dt [m/s] (linear)."""
    q, qd = np.asarray(q), np.asarray(qd)
    if p.spring.law == "torsional":
        return qd[2] - qd[0]
    c = kin.coefficients(p)
    c = c["T"] - c["H"]
    d, dd, _ = kin.point(c, q, qd)
    return (d[0] * dd[0] + d[1] * dd[1]) / np.sqrt(d[0] ** 2 + d[1] ** 2)


def damping(p: Params, q, qd) -> np.ndarray:
    """d = dR/dq' = c v dv/dq' [N m], R = 1/2 c v^2 (Rayleigh), c = ``p.spring.damping``."""
    q, qd = np.asarray(q), np.asarray(qd)
    c = p.spring.damping
    if p.spring.law == "torsional":
        f = c * (qd[2] - qd[0])
        return np.array([-f, 0.0 * f, f])
    pts = kin.coefficients(p)
    cc = pts["T"] - pts["H"]
    d = kin.point(cc, q)[0]
    length = np.sqrt(d[0] ** 2 + d[1] ** 2)
    grad = np.einsum("j...,ji...->i...", d / length, kin.jacobian(cc, q))  # dL/dq = dv/dq'
    return c * np.einsum("i...,i...->...", grad, qd) * grad


def dissipation(p: Params, q, qd) -> np.ndarray:
    """The power the damper takes out, c v^2 = q' . d [W] (>= 0)."""
    return p.spring.damping * damper_rate(p, q, qd) ** 2


def energy(p: Params, q, qd, k) -> np.ndarray:
    """Total mechanical energy [J] (kinetic + gravity + spring), for conservation tests."""
    q, qd = np.asarray(q), np.asarray(qd)
    kinetic = 0.5 * np.einsum("i...,ij...,j...->...", qd, mass_matrix(p, q), qd)
    z = {name: kin.point(c, q)[0][1] for name, c in kin.coefficients(p).items()}
    potential = p.leg.g * sum(m * z[name] for name, m in kin.segment_masses(p).items())
    return kinetic + potential + spring_energy(p, q, k)


def grf(p: Params, q, qd, qdd) -> np.ndarray:
    """(Ff, Fn) [N] on the leg at the toe by the centroid theorem: F = M_tot (a_G + g e_z)."""
    _, _, acc = kin.total_com(p, q, qd, qdd)
    mt = p.total_mass
    return np.array([mt * acc[0], mt * (acc[1] + p.leg.g)])


def generalized_forces(p: Params, q, qd, qdd, k) -> np.ndarray:
    """Q = M q'' + c + g + s + d = (tau1, tau2, tau_ankle) [N m], shape (3, ...)."""
    q, qd, qdd = np.asarray(q), np.asarray(qd), np.asarray(qdd)
    inertial = np.einsum("ij...,j...->i...", mass_matrix(p, q), qdd)
    out = inertial + centrifugal(p, q, qd) + gravity(p, q) + spring(p, q, k)
    return out + damping(p, q, qd) if p.spring.damping else out


def row3(p: Params, q, qd, qdd, k) -> np.ndarray:
    """Row 3 (the passive ankle) of :func:`generalized_forces` alone, in closed form [N m].

    The planner evaluates only this row, many times over grids; it equals
    ``generalized_forces(...)[2]`` (tested).
    """
    a = inertia_constants(p)
    leg = p.leg
    c13, s13 = np.cos(q[0] - q[2]), np.sin(q[0] - q[2])
    c23, s23 = np.cos(q[1] + q[2]), np.sin(q[1] + q[2])
    out = (a["A3"] * c13 * qdd[0] - a["A2"] * c23 * qdd[1] + a["M33"] * qdd[2]
           - a["A3"] * s13 * qd[0] ** 2 + a["A2"] * s23 * qd[1] ** 2
           - leg.g * ((leg.m + leg.m1 + leg.m2) * leg.l3 + leg.m3 * (leg.l3 - leg.ls3)) * np.sin(q[2]))
    return out + spring_row3(p, q, k) + damping_row3(p, q, qd)


def damping_row3(p: Params, q, qd):
    """The damper's part of :func:`row3` [N m] (zero without damping)."""
    if not p.spring.damping:
        return 0.0
    if p.spring.law == "torsional":
        return p.spring.damping * (qd[2] - qd[0])
    return damping(p, q, qd)[2]


def spring_row3(p: Params, q, k) -> np.ndarray:
    """The spring's part of :func:`row3` [N m] (the only part that depends on k)."""
    if p.spring.law == "torsional":
        return k * p.spring.l30**2 * (q[2] - q[0])
    return spring(p, q, k)[2]
