"""The frictional-ground summary of one route (reference, MuJoCo or Drake): metrics.json's ``contact``.

Definitions (SI units; the toe's displacement is along the ground, from where it touched down):

- ``slip_onset_s``: the first time the toe has moved more than TOE_SLIP_LIMIT (0.5 mm);
- ``slip_end_s``: the reference's last slide -> stick transition (before lift-off); for an engine, the first time
  after onset that the toe's speed falls below STOP_SPEED (1 mm/s) and stays there for STOP_HOLD
  (10 ms); null when sliding never stops;
- ``slip_final_m``: the toe's displacement at lift-off, or at te when it does not lift off;
- ``liftoff_s``: the reference's Fn reaching 0; for an engine, the start of the first spell of at
  least LIFT_SPELL (5 ms) with the toe off the floor; null when none;
- ``max_Fn_N``, ``max_abs_Ff_N``: over [CONTACT_REFERENCE_SETTLE (5 ms), lift-off or te];
- engines only, ``steps_off_floor`` (:func:`steps_off_floor`): steps before lift-off with the toe off the floor
  while the reference's Fn exceeds OFF_FLOOR_FN (5 %) of body weight (without a reference: after the settle time).

How an engine's figures are judged against the reference's: :mod:`validate.judge.contact`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from validate.judge.tolerances import CONTACT_REFERENCE_SETTLE, TOE_SLIP_LIMIT

STOP_SPEED = 1e-3  # m/s: a toe slower than this has stopped sliding
STOP_HOLD = 0.010  # s: ... when it stays so for this long
LIFT_SPELL = 0.005  # s: an engine's lift-off is a spell off the floor at least this long
OFF_FLOOR_FN = 0.05  # of body weight: the reference presses at least this hard
KEYS = ("slip_onset_s", "slip_end_s", "slip_final_m", "liftoff_s", "max_Fn_N", "max_abs_Ff_N")


def _first(t: np.ndarray, mask: np.ndarray) -> float | None:
    return float(t[np.argmax(mask)]) if mask.any() else None


def _at(t: np.ndarray, x: np.ndarray, when: float) -> float:
    return float(np.interp(when, t, x))


def _maxima(t, Ff, Fn, end: float) -> tuple[float, float]:
    w = (t >= CONTACT_REFERENCE_SETTLE) & (t <= end)
    if not w.any():
        return float("nan"), float("nan")
    return float(np.max(Fn[w])), float(np.max(np.abs(Ff[w])))


def reference_metrics(ref: Any, te: float) -> dict[str, Any]:
    """The summary of a :class:`leglab.contact.reference.ContactResult` (its own transition list for end and lift-off)."""
    t, toe = np.asarray(ref.t), np.asarray(ref.toe_x)
    lifts = [tt for tt, _, b in ref.transitions if b == "flight"]
    liftoff = lifts[0] if lifts else None
    end = liftoff if liftoff is not None else te
    # the stance's sliding ends at its last slide -> stick before lift-off (a touch-down after it is another story)
    ends = [tt for tt, a, b in ref.transitions if a.startswith("slide") and b == "stick" and tt <= end]
    max_fn, max_ff = _maxima(t, np.asarray(ref.Ff), np.asarray(ref.Fn), end)
    return {"slip_onset_s": _first(t, np.abs(toe) > TOE_SLIP_LIMIT), "slip_end_s": ends[-1] if ends else None,
            "slip_final_m": _at(t, toe, end), "liftoff_s": liftoff, "max_Fn_N": max_fn, "max_abs_Ff_N": max_ff}


def _spell_start(t: np.ndarray, mask: np.ndarray, length: float) -> float | None:
    """Start of the first run of True lasting at least ``length`` (to the last sample's time)."""
    i, n = 0, len(t)
    while i < n:
        if mask[i]:
            j = i
            while j + 1 < n and mask[j + 1]:
                j += 1
            if t[j] - t[i] >= length - 1e-12:
                return float(t[i])
            i = j + 1
        else:
            i += 1
    return None


def engine_metrics(t, toe_x, on_floor, Ff, Fn, te: float, ref: Any = None, body_weight: float | None = None,
                   toe_vx=None) -> dict[str, Any]:
    """The summary of an engine's run: toe x displacement from the ground point [m] and its contact flag.

    Args:
        t: sample times [s]; toe_x: the toe's displacement along the ground [m]; on_floor: True
            where the engine's toe presses on the floor; Ff, Fn: its GRF [N];
        ref: the reference (for ``steps_off_floor``) with its body weight ``body_weight`` [N];
        toe_vx: the toe's velocity [m/s] if the engine gives it (else the gradient of toe_x).
    """
    t, toe = np.asarray(t, float), np.asarray(toe_x, float)
    off = ~np.asarray(on_floor, bool)
    speed = np.abs(np.gradient(toe, t) if toe_vx is None else np.asarray(toe_vx, float))
    onset = _first(t, np.abs(toe) > TOE_SLIP_LIMIT)
    slip_end = None
    if onset is not None:
        after = t > onset
        slow = speed < STOP_SPEED
        # slow from here on for STOP_HOLD (within the stance)
        for i in np.flatnonzero(after & slow):
            hold = (t >= t[i]) & (t <= t[i] + STOP_HOLD)
            if t[i] + STOP_HOLD <= t[-1] + 1e-12 and slow[hold].all():
                slip_end = float(t[i])
                break
    liftoff = _spell_start(t, off, LIFT_SPELL)
    end = liftoff if liftoff is not None else te
    max_fn, max_ff = _maxima(t, np.asarray(Ff, float), np.asarray(Fn, float), end)
    out = {"slip_onset_s": onset, "slip_end_s": slip_end, "slip_final_m": _at(t, toe, end), "liftoff_s": liftoff,
           "max_Fn_N": max_fn, "max_abs_Ff_N": max_ff}
    if ref is not None:
        ref_fn = np.interp(t, np.asarray(ref.t), np.asarray(ref.Fn))
        pressing = ref_fn > OFF_FLOOR_FN * body_weight
        out["steps_off_floor"] = steps_off_floor(t, off, end, pressing)
    return out


def steps_off_floor(t: np.ndarray, off: np.ndarray, end: float, pressing: np.ndarray | None = None) -> int:
    """Steps before ``end`` [s] (lift-off or te) with the toe off the floor (``off``) where it should press:
    where ``pressing`` (the reference's Fn > OFF_FLOOR_FN body weight) or, without a reference, after
    CONTACT_REFERENCE_SETTLE."""
    t = np.asarray(t, float)
    should_press = (t >= CONTACT_REFERENCE_SETTLE) if pressing is None else pressing
    return int(np.sum(off & should_press & (t < end)))

