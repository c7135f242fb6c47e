"""The ``printed`` formulation: Eq. 1-6 exactly as the paper prints them, and a term-by-term
comparison with the consistent one (:mod:`leglab.model.consistent`).

    tau = M q'' + C[q'^2] + G_q (m1 g, m2 g, m3 g) + F_q (Ff, Fn) + M_sq k l30^2 (phi1 - phi3)
          + M_sq c_r (phi1' - phi3')

The last term is the ankle's damping in the style of Eq. 6 (the paper has none): the same moment
arm and signs, c_r = spring.damping for the torsional law [N m s/rad], c_r = spring.damping l30^2
for the linear law (as Eq. 6 turns k [N/m] into k l30^2).

with (Ff, Fn) from the centroid theorem (:func:`leglab.model.consistent.grf`). Where it departs from
the consistent form (docs/design.md sec. 3):

- M and C (Eq. 2-3): identical to the consistent ones.
- G_q (Eq. 4): the gravity of a chain hung from the hip, without the rack mass m; the consistent
  gravity is that of the toe-rooted chain with m at the hip.
- F_q (Eq. 5): maps the GRF into the equations; in the toe-rooted chain the pinned toe does no
  work, so the consistent counterpart is zero. Through the GRF's dependence on q'' this term
  also roughly doubles the generalized mass of row 3 (Mv).
- M_sq (Eq. 6): moment arm sin(phi1 + phi2) once, on rows 1-3 with signs (+, +, -); the
  consistent torsional law gives k l30^2 phi on rows 1 and 3 only (signs -, +), the linear law
  k l30^2 sin^2(phi1 + phi2) phi to first order.
"""

from __future__ import annotations

import numpy as np

from leglab.model import consistent, kinematics
from leglab.model.params import Params


def gravity(p: Params, q) -> np.ndarray:
    """G_q (m1 g, m2 g, m3 g), Eq. 4 [N m]."""
    q = np.asarray(q)
    leg = p.leg
    s1, s2, s3 = np.sin(q[0]), np.sin(q[1]), np.sin(q[2])
    w1, w2, w3 = leg.m1 * leg.g, leg.m2 * leg.g, leg.m3 * leg.g
    return np.array([
        leg.ls1 * s1 * w1 + leg.l1 * s1 * w2 + leg.l1 * s1 * w3,
        leg.ls2 * s2 * w2 + (leg.l2 * s2 - leg.ls3 * s3) * w3,
        leg.ls3 * s3 * w3,
    ])


def grf_term(p: Params, q, force) -> np.ndarray:
    """F_q (Ff, Fn), Eq. 5 [N m]; ``force`` has shape (2, ...)."""
    q = np.asarray(q)
    l1, l2, l3 = p.leg.l1, p.leg.l2, p.leg.l3
    c1, c2, c3 = np.cos(q[0]), np.cos(q[1]), np.cos(q[2])
    s1, s2, s3 = np.sin(q[0]), np.sin(q[1]), np.sin(q[2])
    ff, fn = force[0], force[1]
    return np.array([
        -l1 * c1 * ff - l1 * s1 * fn,
        (l2 * c2 + l3 * c3) * ff + (-l2 * s2 + l3 * s3) * fn,
        -l3 * c3 * ff - l3 * s3 * fn,
    ])


def spring(p: Params, q, k) -> np.ndarray:
    """M_sq k l30^2 (phi1 - phi3), Eq. 6 [N m] (k in N/m, as Eq. 1 has it)."""
    q = np.asarray(q)
    arm = np.sin(q[0] + q[1])
    tau = k * p.spring.l30**2 * (q[0] - q[2])
    return np.array([arm * tau, arm * tau, -arm * tau])


def rotational_damping(p: Params) -> float:
    """c_r [N m s/rad]: spring.damping (torsional) or spring.damping l30^2 (linear, as Eq. 6 does k)."""
    c = p.spring.damping
    return c if p.spring.law == "torsional" else c * p.spring.l30**2


def damping(p: Params, q, qd) -> np.ndarray:
    """M_sq c_r (phi1' - phi3') [N m]: Eq. 6's arm and signs applied to the damper."""
    q, qd = np.asarray(q), np.asarray(qd)
    f = np.sin(q[0] + q[1]) * rotational_damping(p) * (qd[0] - qd[2])
    return np.array([f, f, -f])


def terms(p: Params, q, qd, qdd, k) -> dict[str, np.ndarray]:
    """Each printed term of Eq. 1 moved to the torque side, shape (3, ...) [N m]."""
    q, qd, qdd = np.asarray(q), np.asarray(qd), np.asarray(qdd)
    return {
        "inertia": np.einsum("ij...,j...->i...", consistent.mass_matrix(p, q), qdd),
        "centrifugal": consistent.centrifugal(p, q, qd),
        "gravity": gravity(p, q),
        "grf": grf_term(p, q, consistent.grf(p, q, qd, qdd)),
        "spring": spring(p, q, k),
        "damping": damping(p, q, qd),
    }


def consistent_terms(p: Params, q, qd, qdd, k) -> dict[str, np.ndarray]:
    """The consistent counterpart of each printed term, same keys and shapes [N m]."""
    q, qd, qdd = np.asarray(q), np.asarray(qd), np.asarray(qdd)
    inertia = np.einsum("ij...,j...->i...", consistent.mass_matrix(p, q), qdd)
    return {
        "inertia": inertia,
        "centrifugal": consistent.centrifugal(p, q, qd),
        "gravity": consistent.gravity(p, q),
        "grf": np.zeros_like(inertia),
        "spring": consistent.spring(p, q, k),
        "damping": consistent.damping(p, q, qd),
    }


def generalized_forces(p: Params, q, qd, qdd, k) -> np.ndarray:
    """(tau1, tau2, tau_ankle) of Eq. 1 as printed [N m], shape (3, ...)."""
    return sum(terms(p, q, qd, qdd, k).values())


def term_comparison(p: Params, q, qd, qdd, k) -> dict[str, dict[str, np.ndarray]]:
    """Per term: printed value, consistent value and printed - consistent, each (3, ...) [N m].

    Summed over terms the differences give printed minus consistent generalized forces, so the
    validator can say which printed terms account for a disagreement with MuJoCo.
    """
    pr, co = terms(p, q, qd, qdd, k), consistent_terms(p, q, qd, qdd, k)
    return {name: {"printed": pr[name], "consistent": co[name], "diff": pr[name] - co[name]} for name in pr}


def row3(p: Params, q, qd, qdd, k) -> np.ndarray:
    """Row 3 of Eq. 1 as printed, in closed form [N m]; equals ``generalized_forces(...)[2]``.

    The F_q row (-l3 cos phi3, -l3 sin phi3) applied to the centroid-theorem GRF
    M_tot a_G + (0, M_tot g), with a_G = sum_i b_i (e_i'' phi_i'^2 + e_i' phi_i'') / M_tot, reduces to
    -l3 [b1 (sin(phi1 - phi3) phi1'^2 - cos(phi1 - phi3) phi1'') + b2 (cos(phi2 + phi3) phi2''
    - sin(phi2 + phi3) phi2'^2) - b3 phi3'' + M_tot g sin phi3].
    """
    a = consistent.inertia_constants(p)
    leg = p.leg
    c13, s13 = np.cos(q[0] - q[2]), np.sin(q[0] - q[2])
    c23, s23 = np.cos(q[1] + q[2]), np.sin(q[1] + q[2])
    s3 = np.sin(q[2])
    w1, w2 = qd[0] ** 2, qd[1] ** 2
    b = kinematics_com(p)
    grf = (b[0] * (s13 * w1 - c13 * qdd[0]) + b[1] * (c23 * qdd[1] - s23 * w2) - b[2] * qdd[2]
           + p.total_mass * leg.g * s3)
    return (a["A3"] * c13 * qdd[0] - a["A2"] * c23 * qdd[1] + a["M33"] * qdd[2]
            - a["A3"] * s13 * w1 + a["A2"] * s23 * w2
            + leg.ls3 * s3 * leg.m3 * leg.g - leg.l3 * grf
            + spring_row3(p, q, k) + damping_row3(p, q, qd))


def damping_row3(p: Params, q, qd):
    """The damper's part of :func:`row3` [N m], -sin(phi1 + phi2) c_r (phi1' - phi3')."""
    c = rotational_damping(p)
    return -np.sin(q[0] + q[1]) * c * (qd[0] - qd[2]) if c else 0.0


def spring_row3(p: Params, q, k) -> np.ndarray:
    """The M_sq part of :func:`row3` [N m] (the only part that depends on k)."""
    return -np.sin(q[0] + q[1]) * k * p.spring.l30**2 * (q[0] - q[2])


def kinematics_com(p: Params) -> np.ndarray:
    """M_tot times the total COM's coefficients (b1, b2, b3) [kg m] (see leglab.model.kinematics)."""
    coeffs = kinematics.coefficients(p)
    return sum(m * coeffs[name] for name, m in kinematics.segment_masses(p).items())
