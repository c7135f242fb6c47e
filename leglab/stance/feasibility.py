"""Is a planned stance physically possible? Finite outputs, a realizable spring, every joint above ground.

The toe is the origin on the ground (z = 0, z up). A plan whose hip, knee or ankle goes below the
ground at any sample, whose spring stiffness is not positive and finite, or any of whose output
signals is not finite describes no stance; :func:`problems` names what is wrong per plan, and
:func:`check` raises :class:`~leglab.errors.PlanError` with it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.errors import PlanError
from leglab.model import kinematics
from leglab.model.params import Params

JOINTS = ("ankle", "knee", "hip")  # the toe is the origin
GROUND_TOL = 1e-9  # m: rounding of a joint that touches the ground


def problems(p: Params, stance) -> np.ndarray:
    """Per plan (the stance's leading axes): "" if possible, else the first thing that is not [str array]."""
    return findings(p, stance)[0]


def findings(p: Params, stance) -> tuple[np.ndarray, dict[tuple, dict[str, Any]]]:
    """:func:`problems`, and per flagged plan (its index) what it names: quantity, value [SI], unit and
    time_s [s] (:class:`~leglab.errors.PlanError`'s keyword attributes)."""
    t = np.asarray(stance.t)
    shape = np.shape(stance.k)[:-1]
    out = np.full(shape, "", dtype=object)
    named: dict[tuple, dict[str, Any]] = {}

    def flag(bad: np.ndarray, quantity: str, values: np.ndarray, unit: str | None, text) -> None:
        """Where ``bad`` (..., N) holds anywhere and nothing was flagged yet, note text(value, time) and
        what it names (the first bad sample's value of ``values`` and its time)."""
        hit = np.any(bad, axis=-1)
        first = np.argmax(bad, axis=-1)
        for idx in zip(*np.nonzero(hit & (out == ""))) if shape else ([()] if hit and out[()] == "" else []):
            i = int(first[idx])
            value, when = float(values[idx][i]), float(t[i])
            out[idx] = text(value, when)
            named[idx] = {"quantity": quantity, "value": value, "unit": unit, "time_s": when}

    for name, values in stance.columns().items():
        v = np.broadcast_to(values, np.shape(stance.k))
        flag(~np.isfinite(v), name, v, None, lambda value, when, name=name: f"the plan's {name} is not finite at "
                                                                            f"t = {when:.6g} s")
    k = np.asarray(stance.k)
    flag(np.isfinite(k) & (k <= 0), "k", k, "N/m",
         lambda value, when: f"the plan needs a spring stiffness k = {value:.6g} N/m at t = {when:.6g} s; allowed: "
                             "k > 0 (no spring realizes it; check Td, s, phi_m and the initial state)")
    coeffs = kinematics.coefficients(p)
    q = np.nan_to_num(np.asarray(stance.q))
    for joint in reversed(JOINTS):  # the hip first: a wrong phi10 shows there first
        z = kinematics.point(coeffs[joint], q)[0][1]
        flag(z < -GROUND_TOL, f"z[{joint}]", z, "m",
             lambda value, when, joint=joint: f"the plan puts the {joint} below the ground (z = {value:.4g} m at "
                                              f"t = {when:.6g} s); allowed: every joint above the toe's ground "
                                              "(check phi10_deg and Eq. 11's phi2)")
    return out.astype(str), named


def check(p: Params, stance) -> None:
    """PlanError naming the first problem of a single plan (see :func:`findings`), with what it names."""
    if not np.size(stance.k):
        return
    messages, named = findings(p, stance)
    first = next(np.ndindex(messages.shape))
    if messages[first]:
        raise PlanError(str(messages[first]), **named[first])
