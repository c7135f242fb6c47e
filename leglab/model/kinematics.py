"""Toe-rooted planar kinematics of the leg (docs/design.md sec. 2).

x forward, z up, toe at the origin. q = (phi1, phi2, phi3) are the elevation angles of thigh,
shank and foot from the vertical [rad]. Every point of the leg is a sum of segment vectors

    point = c1 e1(phi1) + c2 e2(phi2) + c3 e3(phi3),
    e1 = (-sin phi1, cos phi1), e2 = (sin phi2, cos phi2), e3 = (-sin phi3, cos phi3),

so ankle = l3 e3, knee = ankle + l2 e2, hip = knee + l1 e1: the zig-zag whose Lagrangian gives
the printed M (Eq. 2) and C (Eq. 3). Arrays broadcast: q has shape (3, ...) and every result
keeps the trailing shape, so whole trajectories go through in one call. Complex inputs are
allowed (the planner differentiates by complex step).
"""

from __future__ import annotations

import numpy as np

from leglab.model.params import Params

# Sign of sin in e_i: thigh and foot lean one way, the shank the other.
SIGN = np.array([-1.0, 1.0, -1.0])

POINT_NAMES = ("toe", "ankle", "knee", "hip", "com1", "com2", "com3", "T", "H")


def coefficients(p: Params) -> dict[str, np.ndarray]:
    """(c1, c2, c3) [m] of every named point: COM i is ls_i from its upper joint; T is l30 from
    the knee toward the hip on the thigh; H is l30 beyond the ankle on the foot line."""
    leg, l30 = p.leg, p.spring.l30
    l1, l2, l3 = leg.l1, leg.l2, leg.l3
    table = {
        "toe": (0.0, 0.0, 0.0),
        "ankle": (0.0, 0.0, l3),
        "knee": (0.0, l2, l3),
        "hip": (l1, l2, l3),
        "com1": (l1 - leg.ls1, l2, l3),
        "com2": (0.0, l2 - leg.ls2, l3),
        "com3": (0.0, 0.0, l3 - leg.ls3),
        "T": (l30, l2, l3),
        "H": (0.0, 0.0, l3 + l30),
    }
    return {k: np.array(v) for k, v in table.items()}


def unit_vectors(q: np.ndarray) -> np.ndarray:
    """e_i(phi_i), shape (3, 2, ...): segment i's unit vector (x, z)."""
    q = np.asarray(q)
    return np.stack([np.stack([SIGN[i] * np.sin(q[i]), np.cos(q[i])]) for i in range(3)])


def _derivs(q: np.ndarray):
    """de_i/dphi_i and d2e_i/dphi_i^2, each shape (3, 2, ...)."""
    d1 = np.stack([np.stack([SIGN[i] * np.cos(q[i]), -np.sin(q[i])]) for i in range(3)])
    d2 = -unit_vectors(q)
    return d1, d2


def point(c: np.ndarray, q: np.ndarray, qd: np.ndarray | None = None, qdd: np.ndarray | None = None):
    """Position, velocity, acceleration (each shape (2, ...)) of the point with coefficients c.

    Velocity and acceleration are None when qd (or qdd) is not given. Written out term by term
    (sin and cos once per angle, zero coefficients skipped): the planner calls it over grids.
    """
    q = np.asarray(q)
    terms = [(i, float(c[i]) * SIGN[i], float(c[i]), np.sin(q[i]), np.cos(q[i])) for i in range(3) if c[i] != 0]
    zero = np.zeros_like(q[0])
    pos = np.array([sum((cs * s for _, cs, _, s, _ in terms), zero), sum((ci * co for _, _, ci, _, co in terms), zero)])
    if qd is None:
        return pos, None, None
    vel = np.array([sum((cs * co * qd[i] for i, cs, _, _, co in terms), zero),
                    sum((-ci * s * qd[i] for i, _, ci, s, _ in terms), zero)])
    if qdd is None:
        return pos, vel, None
    acc = np.array([sum((cs * (co * qdd[i] - s * qd[i] ** 2) for i, cs, _, s, co in terms), zero),
                    sum((-ci * (s * qdd[i] + co * qd[i] ** 2) for i, _, ci, s, co in terms), zero)])
    return pos, vel, acc


def jacobian(c: np.ndarray, q: np.ndarray) -> np.ndarray:
    """d(point)/dq, shape (2, 3, ...)."""
    d1, _ = _derivs(np.asarray(q))
    return np.stack([c[i] * d1[i] for i in range(3)], axis=1)


def points(p: Params, q, qd=None, qdd=None) -> dict[str, tuple]:
    """Every named point: name -> (pos, vel, acc), see :func:`point`."""
    return {name: point(c, q, qd, qdd) for name, c in coefficients(p).items()}


def segment_masses(p: Params) -> dict[str, float]:
    """Point masses at their COM points: the rack m at the hip and the three segments [kg]."""
    leg = p.leg
    return {"hip": leg.m, "com1": leg.m1, "com2": leg.m2, "com3": leg.m3}


def total_com(p: Params, q, qd=None, qdd=None):
    """Position, velocity, acceleration of the whole leg's COM (rack included)."""
    coeffs = coefficients(p)
    masses = segment_masses(p)
    c = sum(m * coeffs[name] for name, m in masses.items()) / p.total_mass
    return point(c, q, qd, qdd)


def knee_angle(q) -> np.ndarray:
    """theta1 = pi - phi1 - phi2 [rad] (Sec. 2.2)."""
    return np.pi - q[0] - q[1]


def deflection(q) -> np.ndarray:
    """Ankle deflection phi = phi3 - phi1 [rad]: zero when foot and thigh are parallel."""
    return q[2] - q[0]
