"""Off the ground: the swing's minimum-jerk profile and the whole leg's ballistic COM.

The rack is held level by the rig (a torque, no force), so in flight the COM of rack and leg is
ballistic. The flight's equations of motion are :mod:`leglab.contact.reference`'s (its flight mode).
"""

from __future__ import annotations

import numpy as np
from scipy.special import expit

from leglab.model import kinematics
from leglab.model.params import Params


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


def bounded_minimum_jerk(t, T: float, start, end, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`minimum_jerk` in u, with y = lo + (hi - lo) / (1 + exp(-u)): y stays strictly inside (lo, hi).

    ``start``, ``end``: (y, y', y'') each, with y strictly inside (lo, hi). The same six boundary
    values are met (the map is smooth and monotone, so y, y', y'' follow u's by the chain rule),
    but no overshoot can leave the interval: the swing's return of the spring's stiffness stays
    in the device's range (spring.k_min, spring.k_max), which the plain quintic does not when the
    stance ends with a steep k' (it dips 7 kN/m below k_min on the paper's stance).
    """
    span = hi - lo

    def to_u(y, v, a):
        sig = (y - lo) / span
        g1 = span * sig * (1 - sig)
        g2 = g1 * (1 - 2 * sig)
        u1 = v / g1
        return np.log(sig / (1 - sig)), u1, (a - g2 * u1**2) / g1

    for name, (y, _, _) in (("start", start), ("end", end)):
        if not lo < y < hi:
            raise ValueError(f"bounded_minimum_jerk: {name} value {y} is not inside ({lo}, {hi})")
    u, u1, u2 = minimum_jerk(t, T, to_u(*start), to_u(*end))
    sig = expit(u)
    g1 = span * sig * (1 - sig)
    return lo + span * sig, g1 * u1, g1 * (1 - 2 * sig) * u1**2 + g1 * u2


def com_state(p: Params, toe, v_toe, q, qd) -> tuple[np.ndarray, np.ndarray]:
    """World COM position and velocity [m, m/s] from the toe's and q, q'."""
    pos, vel, _ = kinematics.total_com(p, np.asarray(q, float), np.asarray(qd, float))
    return np.asarray(toe, float) + pos, np.asarray(v_toe, float) + vel
