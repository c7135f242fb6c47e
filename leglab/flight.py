"""The leg off the ground and on it with a passive ankle: the consistent equations of the free chain.

Coordinates: the toe's position (X, Z) [m] in the world and q = (phi1, phi2, phi3) [rad]. The
rack is held level by the rig (a torque, no force), so the whole leg's COM is ballistic in flight.
With r_com = (X, Z) + c(q), Jc = dc/dq, the kinetic energy T = 1/2 M (V + Jc q')^2 + (the toe-
rooted T minus its COM part) gives the 5-DoF equations (the cross terms in V cancel):

    rows X, Z:  M_tot (V' + a_c) + M_tot g e_z = F_toe,       a_c = Jc q'' + Jc' q'^2
    rows q:     M_tot Jc^T V' + Mq q'' + c + g(q) + s + d = Q,

Mq, c, g, s, d the toe-rooted terms of :mod:`leglab.dynamics`. In flight F_toe = 0, so V' = -g e_z
- a_c, and the passive ankle's row (Q3 = 0) becomes

    R3(q, q', q'', k) - [Jc^T F(q, q', q'')]_3 = 0,   F = M_tot (a_c + g e_z) = dynamics.grf,

linear in phi3''. With the toe pinned (V = 0) the ankle row is R3 = 0 and F is the GRF. The motors
are ideal position sources: phi1, phi2 follow a reference (:class:`leglab.stride.Reference`).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from leglab import dynamics, kinematics
from leglab.params import Params

RefFn = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray, float]]


def minimum_jerk(t, T: float, start, end) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic on [0, T] with position, rate and acceleration ``start`` at 0 and ``end`` at T.

    ``start``, ``end``: (y, y', y'') each; the minimum-jerk family (the unique quintic meeting six
    boundary values minimizes the integral of y'''^2). Returns y, y', y'' at ``t`` (clipped to [0, T]).
    """
    y0, v0, a0 = (np.asarray(v, float) for v in start)
    y1, v1, a1 = (np.asarray(v, float) for v in end)
    s = np.clip(np.asarray(t, float), 0.0, T)
    # Coefficients of y0 + v0 s + a0/2 s^2 + c3 s^3 + c4 s^4 + c5 s^5 meeting the end values.
    d0 = y1 - (y0 + v0 * T + 0.5 * a0 * T**2)
    d1 = v1 - (v0 + a0 * T)
    d2 = a1 - a0
    c3 = (10 * d0 - 4 * d1 * T + 0.5 * d2 * T**2) / T**3
    c4 = (-15 * d0 + 7 * d1 * T - d2 * T**2) / T**4
    c5 = (6 * d0 - 3 * d1 * T + 0.5 * d2 * T**2) / T**5
    y = y0 + v0 * s + 0.5 * a0 * s**2 + c3 * s**3 + c4 * s**4 + c5 * s**5
    v = v0 + a0 * s + 3 * c3 * s**2 + 4 * c4 * s**3 + 5 * c5 * s**4
    a = a0 + 6 * c3 * s + 12 * c4 * s**2 + 20 * c5 * s**3
    return y, v, a


def com_jacobian(p: Params, q) -> np.ndarray:
    """Jc = d(COM - toe)/dq, shape (2, 3) [m/rad]."""
    coeffs = kinematics.coefficients(p)
    masses = kinematics.segment_masses(p)
    c = sum(m * coeffs[name] for name, m in masses.items()) / p.total_mass
    return kinematics.jacobian(c, np.asarray(q, float))


def _ankle_row(p: Params, q, qd, qdd, k, flying: bool) -> float:
    r = dynamics.row3(p, q, qd, qdd, k)
    if flying:
        r = r - com_jacobian(p, q)[:, 2] @ dynamics.grf(p, q, qd, qdd)
    return float(r)


def ankle_acceleration(p: Params, q, qd, qdd12, k, flying: bool) -> float:
    """phi3'' [rad/s^2] of the passive ankle (Q3 = 0), given phi1'', phi2'' (the row is linear in it)."""
    qdd0 = np.array([qdd12[0], qdd12[1], 0.0])
    qdd1 = np.array([qdd12[0], qdd12[1], 1.0])
    r0 = _ankle_row(p, q, qd, qdd0, k, flying)
    return -r0 / (_ankle_row(p, q, qd, qdd1, k, flying) - r0)


class Ankle:
    """The same passive-ankle row and GRF in scalar closed form (an ODE's right-hand side calls it
    thousands of times; :func:`ankle_acceleration` and :func:`leglab.dynamics.grf` are the
    vectorized originals it is tested against).

    With b_i = M_tot times the COM's coefficient on e_i (kinematics), the GRF is
    F = sum_i b_i (e_i' phi_i'' - e_i phi_i'^2) + (0, M_tot g), and in flight the ankle row loses
    (b3 / M_tot) e3' . F, so its phi3'' coefficient is M33 - b3^2 / M_tot.
    """

    def __init__(self, p: Params):
        a = dynamics.inertia_constants(p)
        leg = p.leg
        coeffs, masses = kinematics.coefficients(p), kinematics.segment_masses(p)
        self.b = sum(m * coeffs[name] for name, m in masses.items())
        self.mt, self.g = p.total_mass, leg.g
        self.a1, self.a2, self.a3, self.m33 = a["A1"], a["A2"], a["A3"], a["M33"]
        self.g3 = leg.g * ((leg.m + leg.m1 + leg.m2) * leg.l3 + leg.m3 * (leg.l3 - leg.ls3))
        self.law, self.l30, self.l2, self.c = p.spring.law, p.spring.l30, leg.l2, p.spring.damping

    def _spring_damper3(self, q, qd, k) -> float:
        l30 = self.l30
        if self.law == "torsional":
            return k * l30 * l30 * (q[2] - q[0]) + self.c * (qd[2] - qd[0])
        s1, c1, s2, c2, s3, c3 = math.sin(q[0]), math.cos(q[0]), math.sin(q[1]), math.cos(q[1]), math.sin(q[2]), math.cos(q[2])
        # d = T - H = l30 e1 + l2 e2 - l30 e3; its phi3 column -l30 e3'; e_i' = (sign_i cos, -sin).
        dx, dz = -l30 * s1 + self.l2 * s2 + l30 * s3, l30 * c1 + self.l2 * c2 - l30 * c3
        length = math.hypot(dx, dz)
        ux, uz = dx / length, dz / length
        j3 = ux * (l30 * c3) + uz * (l30 * s3)  # (d/L) . (-l30 e3.)
        rate = (ux * (-l30 * c1 * qd[0] + self.l2 * c2 * qd[1] + l30 * c3 * qd[2])
                + uz * (-l30 * s1 * qd[0] - self.l2 * s2 * qd[1] + l30 * s3 * qd[2]))
        return (k * (length - self.l2) + self.c * rate) * j3

    def solve(self, q, qd, qdd12, k, flying: bool) -> tuple[float, float, float]:
        """(phi3'', Ff, Fn): the passive ankle's acceleration [rad/s^2] and the GRF [N] a pinned toe
        would carry (in flight the toe carries none; the value is then M_tot (a_com + g e_z) = 0)."""
        s1, c1, s2, c2, s3, c3 = math.sin(q[0]), math.cos(q[0]), math.sin(q[1]), math.cos(q[1]), math.sin(q[2]), math.cos(q[2])
        c13, s13 = math.cos(q[0] - q[2]), math.sin(q[0] - q[2])
        c23, s23 = math.cos(q[1] + q[2]), math.sin(q[1] + q[2])
        w1, w2, w3 = qd[0] ** 2, qd[1] ** 2, qd[2] ** 2
        r0 = (self.a3 * c13 * qdd12[0] - self.a2 * c23 * qdd12[1] - self.a3 * s13 * w1 + self.a2 * s23 * w2
              - self.g3 * s3 + self._spring_damper3(q, qd, k))
        b1, b2, b3 = self.b
        # F without phi3'': e1 = (-s, c), e2 = (s, c), e3 = (-s, c); e' = (-c, -s), (c, -s), (-c, -s).
        fx = b1 * (-c1 * qdd12[0] + s1 * w1) + b2 * (c2 * qdd12[1] - s2 * w2) + b3 * s3 * w3
        fz = b1 * (-s1 * qdd12[0] - c1 * w1) + b2 * (-s2 * qdd12[1] - c2 * w2) - b3 * c3 * w3 + self.mt * self.g
        a = self.m33
        if flying:  # minus (b3 / M_tot) e3' . F, F = F0 + b3 e3' phi3''
            r0 -= b3 / self.mt * (-c3 * fx - s3 * fz)
            a -= b3 * b3 / self.mt
        qdd3 = -r0 / a
        return qdd3, fx - b3 * c3 * qdd3, fz - b3 * s3 * qdd3

    def solve_sliding(self, q, qd, qdd12, k, sigma: float, mu: float) -> tuple[float, float, float, float]:
        """(X'', phi3'', Ff, Fn) with the toe sliding on the floor (Z = 0) in direction sigma = sign(X'):
        Ff = -sigma mu Fn. Rows X and phi3 of the free chain with V' = (X'', 0):
        M_tot X'' + F_x(phi3'') = Ff,  R3 + M_tot Jc[:, 2] . V' = R3 - b3 cos(phi3) X'' = 0, Fn = F_z(phi3'')."""
        qdd3_pin, fx0, fz0 = self.solve(q, qd, qdd12, k, False)
        b3, c3, s3 = self.b[2], math.cos(q[2]), math.sin(q[2])
        # With the pinned solution (X'' = 0): R3 = m33 (qdd3 - qdd3_pin); F(qdd3) = F_pin + b3 e3' (qdd3 - qdd3_pin).
        # Unknowns u = X'', w = qdd3 - qdd3_pin:  m33 w - b3 c3 u = 0;  M u + fx0 - b3 c3 w = -sigma mu (fz0 - b3 s3 w).
        a = np.array([[-b3 * c3, self.m33], [self.mt, -b3 * c3 - sigma * mu * b3 * s3]])
        rhs = np.array([0.0, -sigma * mu * fz0 - fx0])
        u, w = np.linalg.solve(a, rhs)
        fn = fz0 - b3 * s3 * w
        return float(u), qdd3_pin + float(w), -sigma * mu * fn, fn


def pinned_rhs(p: Params, ref: RefFn) -> Callable[[float, np.ndarray], np.ndarray]:
    """d/dt (phi3, phi3') with the toe pinned, motors on ``ref`` (t -> q12, q12', q12'', k)."""
    ankle = Ankle(p)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q12, qd12, qdd12, k = ref(t)
        qdd3 = ankle.solve((q12[0], q12[1], y[0]), (qd12[0], qd12[1], y[1]), qdd12, k, False)[0]
        return np.array([y[1], qdd3])

    return rhs


def flight_rhs(p: Params, ref: RefFn) -> Callable[[float, np.ndarray], np.ndarray]:
    """d/dt (X, Z, phi3, X', Z', phi3') in flight (toe free), motors on ``ref``."""
    ankle = Ankle(p)
    mt, g = p.total_mass, p.leg.g

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q12, qd12, qdd12, k = ref(t)
        qdd3, fx, fz = ankle.solve((q12[0], q12[1], y[2]), (qd12[0], qd12[1], y[5]), qdd12, k, True)
        # V' = -g e_z - a_c, and M_tot (a_c + g e_z) = F: V' = -F / M_tot.
        return np.array([y[3], y[4], y[5], -fx / mt, -fz / mt, qdd3])

    return rhs


def grf_pinned(p: Params, q, qd, qdd) -> np.ndarray:
    """(Ff, Fn) [N] on the leg at a pinned toe: M_tot (a_c + g e_z) (the centroid theorem)."""
    return dynamics.grf(p, q, qd, qdd)


def toe_velocity(p: Params, q, qd, v_com) -> np.ndarray:
    """The toe's world velocity [m/s] from the COM's and the joint rates: V = v_com - Jc q'."""
    return np.asarray(v_com, float) - com_jacobian(p, q) @ np.asarray(qd, float)


def com_state(p: Params, toe, v_toe, q, qd) -> tuple[np.ndarray, np.ndarray]:
    """World COM position and velocity [m, m/s] from the toe's and q, q'."""
    pos, vel, _ = kinematics.total_com(p, np.asarray(q, float), np.asarray(qd, float))
    return np.asarray(toe, float) + pos, np.asarray(v_toe, float) + vel
