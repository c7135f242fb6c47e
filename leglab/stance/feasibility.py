"""Is a planned stance physically possible? Finite outputs, a realizable spring, every joint above ground.

The toe is the origin on the ground (z = 0, z up). A plan whose hip, knee or ankle goes below the
ground at any sample, whose spring stiffness is not positive and finite, or any of whose output
signals is not finite describes no stance; :func:`problems` names what is wrong per plan, and
:func:`check` raises :class:`~leglab.errors.PlanError` with it.
"""

from __future__ import annotations

import numpy as np

from leglab.errors import PlanError
from leglab.model import kinematics
from leglab.model.params import Params

JOINTS = ("ankle", "knee", "hip")  # the toe is the origin
GROUND_TOL = 1e-9  # m: rounding of a joint that touches the ground


def problems(p: Params, stance) -> np.ndarray:
    """Per plan (the stance's leading axes): "" if possible, else the first thing that is not [str array]."""
    t = np.asarray(stance.t)
    shape = np.shape(stance.k)[:-1]
    out = np.full(shape, "", dtype=object)

    def flag(bad: np.ndarray, text) -> None:
        """Where ``bad`` (..., N) holds anywhere and nothing was flagged yet, note text(index, first sample)."""
        hit = np.any(bad, axis=-1)
        first = np.argmax(bad, axis=-1)
        for idx in zip(*np.nonzero(hit & (out == ""))) if shape else ([()] if hit and out[()] == "" else []):
            out[idx] = text(idx, int(first[idx]))

    for name, values in stance.columns().items():
        v = np.broadcast_to(values, np.shape(stance.k))
        flag(~np.isfinite(v), lambda idx, i, name=name: f"the plan's {name} is not finite at t = {t[i]:.6g} s")
    k = np.asarray(stance.k)
    flag(np.isfinite(k) & (k <= 0), lambda idx, i: f"the plan needs a spring stiffness k = {k[idx][i]:.6g} N/m at "
                                                   f"t = {t[i]:.6g} s; allowed: k > 0 (no spring realizes it; check Td, "
                                                   "s, phi_m and the initial state)")
    coeffs = kinematics.coefficients(p)
    q = np.nan_to_num(np.asarray(stance.q))
    for joint in reversed(JOINTS):  # the hip first: a wrong phi10 shows there first
        z = kinematics.point(coeffs[joint], q)[0][1]
        flag(z < -GROUND_TOL, lambda idx, i, joint=joint, z=z: f"the plan puts the {joint} below the ground (z = "
                                                               f"{z[idx][i]:.4g} m at t = {t[i]:.6g} s); allowed: "
                                                               "every joint above the toe's ground (check phi10_deg "
                                                               "and Eq. 11's phi2)")
    return out.astype(str)


def check(p: Params, stance) -> None:
    """PlanError naming the first problem of a single plan (see :func:`problems`)."""
    msg = str(problems(p, stance).ravel()[0]) if np.size(stance.k) else ""
    if msg:
        raise PlanError(msg)
