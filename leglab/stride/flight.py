"""Off the ground: the swing's minimum-jerk profile and the whole leg's ballistic COM.

The rack is held level by the rig (a torque, no force), so in flight the COM of rack and leg is
ballistic. The flight's equations of motion are :mod:`leglab.contact.reference`'s (its flight mode).
"""

from __future__ import annotations

import numpy as np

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


def com_state(p: Params, toe, v_toe, q, qd) -> tuple[np.ndarray, np.ndarray]:
    """World COM position and velocity [m, m/s] from the toe's and q, q'."""
    pos, vel, _ = kinematics.total_com(p, np.asarray(q, float), np.asarray(qd, float))
    return np.asarray(toe, float) + pos, np.asarray(v_toe, float) + vel
