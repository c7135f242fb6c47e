"""Frictional-ground metrics of an engine run and of the analytic contact reference, and the targets.

Definitions (SI units; the names are the ``contact`` keys of metrics.json):

- ``slip_onset_s``: the first time the toe has moved more than TOE_SLIP_LIMIT (0.5 mm) from where
  it touched down;
- ``slip_end_s``: the reference's last slide -> stick transition; for an engine, the first time
  after onset that the toe's speed falls below END_SPEED (1 mm/s) and stays there for END_HOLD
  (10 ms, or to the end of the run); None when it never does;
- ``slip_final_m``: the toe's displacement at lift-off, or at te when it does not lift off;
- ``liftoff_s``: the reference's Fn reaching 0 (its first flight); for an engine, the start of
  the first spell of at least LIFT_SPELL (5 ms) with the toe off the floor; None when none;
- ``max_Fn_N``, ``max_abs_Ff_N``: over [SETTLE, lift-off or te];
- ``steps_off_floor`` (engines): steps before lift-off with the toe off the floor while the
  reference's Fn exceeds 5 % of body weight.

Targets (:data:`TARGETS`), on [SETTLE, lift-off or te]: onset within 1 ms, end within 2 ms,
final displacement within 5 % (or 0.2 mm), lift-off within 2 ms, Ff and Fn within 3 % of body
weight RMS and 10 % max, no step off the floor.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from validate.tolerances import TOE_SLIP_LIMIT

SETTLE = 5e-3  # [s] compared after the first 5 ms
END_SPEED, END_HOLD = 1e-3, 10e-3  # [m/s], [s]
LIFT_SPELL = 5e-3  # [s]
OFF_FLOOR_FN = 0.05  # [BW] the reference presses harder than this: the engine's toe must touch
TARGETS = {"slip_onset_s": 1e-3, "slip_end_s": 2e-3, "slip_final_rel": 0.05, "slip_final_abs_m": 2e-4,
           "liftoff_s": 2e-3, "rms_bw": 0.03, "max_bw": 0.10, "steps_off_floor": 0}


def _first(t: np.ndarray, mask: np.ndarray) -> float | None:
    return float(t[np.argmax(mask)]) if mask.any() else None


def _at(t: np.ndarray, x: np.ndarray, when: float | None) -> float:
    return float(x[-1] if when is None else np.interp(when, t, x))


def _max(x: np.ndarray) -> float | None:
    return float(np.max(x)) if x.size else None


def _window(t: np.ndarray, end: float | None) -> np.ndarray:
    return (t >= SETTLE) & (t <= (t[-1] if end is None else end))


def reference_metrics(ref: Any) -> dict[str, Any]:
    """The metrics of a :func:`leglab.contact.simulate` result (t, Ff, Fn, toe_x, transitions)."""
    t, x = np.asarray(ref.t), np.asarray(ref.toe_x) - ref.toe_x[0]
    trans = list(ref.transitions)
    ends = [float(tt) for tt, a, b in trans if str(a).startswith("slide") and b == "stick"]
    lifts = [float(tt) for tt, a, b in trans if b == "flight"]
    lift = lifts[0] if lifts else None
    w = _window(t, lift)
    return {"slip_onset_s": _first(t, np.abs(x) > TOE_SLIP_LIMIT), "slip_end_s": ends[-1] if ends else None,
            "slip_final_m": _at(t, x, lift), "liftoff_s": lift,
            "max_Fn_N": _max(ref.Fn[w]), "max_abs_Ff_N": _max(np.abs(ref.Ff[w]))}


def engine_metrics(out: dict[str, np.ndarray], ref_fn: np.ndarray | None = None, bw: float = 1.0,
                   ref_liftoff: float | None = None) -> dict[str, Any]:
    """The metrics of an engine's forward replay (t, Ff, Fn, toe_dx, contact), on the reference's
    samples when ``ref_fn`` is given (for ``steps_off_floor``)."""
    t = np.asarray(out["t"])
    x = np.asarray(out["toe_dx"]) - out["toe_dx"][0]
    off = np.asarray(out["contact"]) < 0.5
    onset = _first(t, np.abs(x) > TOE_SLIP_LIMIT)
    end = None
    if onset is not None:
        speed = np.abs(np.gradient(x, t))
        fast = np.concatenate([[0], np.cumsum(speed >= END_SPEED)])  # fast samples in [0, k)
        n = len(t)
        j = np.minimum(np.arange(n) + int(round(END_HOLD / (t[1] - t[0]))), n - 1)
        ok = (fast[j + 1] - fast[:n] == 0) & (t > onset)  # slow from i through END_HOLD later (or the end)
        end = _first(t, ok)
    lift = None
    n_spell = int(round(LIFT_SPELL / (t[1] - t[0])))
    if off.any():
        run = np.convolve(off.astype(int), np.ones(n_spell, int), "valid") == n_spell
        lift = _first(t[:len(run)], run)
    w = _window(t, lift)
    res = {"slip_onset_s": onset, "slip_end_s": end, "slip_final_m": _at(t, x, lift), "liftoff_s": lift,
           "max_Fn_N": _max(out["Fn"][w]), "max_abs_Ff_N": _max(np.abs(out["Ff"][w]))}
    if ref_fn is not None:
        before = t <= (t[-1] if ref_liftoff is None else ref_liftoff)
        res["steps_off_floor"] = int(np.sum(off & before & (np.asarray(ref_fn) > OFF_FLOOR_FN * bw)))
    return res


def _dt_ok(a: float | None, b: float | None, tol: float) -> tuple[float | None, bool]:
    if a is None or b is None:
        return None, a is None and b is None
    return abs(a - b), abs(a - b) <= tol


def compare(ref: Any, out: dict[str, np.ndarray], bw: float) -> dict[str, Any]:
    """Every target of one engine run against the reference (same sample times): each entry is
    {"value", "pass"}; ``all_pass`` and the two metric sets are included."""
    r = reference_metrics(ref)
    e = engine_metrics(out, ref.Fn, bw, r["liftoff_s"])
    res: dict[str, Any] = {"reference": r, "engine": e}
    for key in ("slip_onset_s", "slip_end_s", "liftoff_s"):
        v, ok = _dt_ok(e[key], r[key], TARGETS[key])
        res[key] = {"value": v, "pass": ok}
    d = abs(e["slip_final_m"] - r["slip_final_m"])
    res["slip_final_m"] = {"value": d, "pass": d <= max(TARGETS["slip_final_rel"] * abs(r["slip_final_m"]),
                                                           TARGETS["slip_final_abs_m"])}
    ends = [v for v in (r["liftoff_s"], e["liftoff_s"]) if v is not None]
    w = _window(np.asarray(out["t"]), min(ends) if ends else None)
    for name in ("Ff", "Fn"):
        err = (np.asarray(out[name]) - np.asarray(getattr(ref, name)))[w] / bw
        if not err.size:  # the engine's toe left the floor before SETTLE: nothing comparable
            res[f"{name}_rms_bw"] = res[f"{name}_max_bw"] = {"value": None, "pass": False}
            continue
        rms, mx = float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err)))
        res[f"{name}_rms_bw"] = {"value": rms, "pass": rms <= TARGETS["rms_bw"]}
        res[f"{name}_max_bw"] = {"value": mx, "pass": mx <= TARGETS["max_bw"]}
    res["steps_off_floor"] = {"value": e["steps_off_floor"], "pass": e["steps_off_floor"] <= TARGETS["steps_off_floor"]}
    res["all_pass"] = all(v["pass"] for k, v in res.items() if isinstance(v, dict) and "pass" in v)
    return res
