"""The frictional-ground targets of an engine run against the analytic contact reference.

The metrics are :mod:`validate.judge.contact_metrics`'s (metrics.json's ``contact``). Targets
(:data:`TARGETS`), after the first 5 ms: slip onset within 1 ms, end of sliding within 2 ms,
the toe's displacement at lift-off or te within 5 % (or 0.2 mm), lift-off within 2 ms, Ff and
Fn within 3 % of body weight RMS and 10 % max over [5 ms, the earlier lift-off or te], and no
step with the toe off the floor while the reference presses harder than 5 % of body weight.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from validate.judge import contact_metrics as cm
from validate.judge.tolerances import CONTACT_EVENTS, CONTACT_SIGNALS, MAX_STEPS_OFF_FLOOR

SETTLE = cm.SETTLE
# the numbers live in validate/judge/tolerances.py (the one place for tolerances)
TARGETS = {"slip_onset_s": CONTACT_EVENTS["slip_onset_s"][0], "slip_end_s": CONTACT_EVENTS["slip_end_s"][0],
           "slip_final_rel": CONTACT_EVENTS["slip_final_m"][1], "slip_final_abs_m": CONTACT_EVENTS["slip_final_m"][0],
           "liftoff_s": CONTACT_EVENTS["liftoff_s"][0], "rms_bw": CONTACT_SIGNALS["Fn"][0],
           "max_bw": CONTACT_SIGNALS["Fn"][1], "steps_off_floor": MAX_STEPS_OFF_FLOOR}


def _dt(a: float | None, b: float | None, tol: float) -> dict[str, Any]:
    if a is None or b is None:
        return {"value": None, "pass": a is None and b is None}
    return {"value": abs(a - b), "pass": abs(a - b) <= tol}


def compare(ref: Any, out: dict[str, np.ndarray], bw: float) -> dict[str, Any]:
    """Every target of one engine run (forward_replay's outputs on the reference's samples): each
    entry {"value", "pass"}; plus ``all_pass`` and the two metric sets ``reference``, ``engine``."""
    t = np.asarray(out["t"])
    te = float(t[-1])
    toe = np.asarray(out["toe_dx"]) - out["toe_dx"][0]
    r = cm.reference_metrics(ref, te)
    e = cm.engine_metrics(t, toe, np.asarray(out["contact"]) > 0.5, out["Ff"], out["Fn"], te, ref, bw)
    res: dict[str, Any] = {"reference": r, "engine": e}
    for key in ("slip_onset_s", "slip_end_s", "liftoff_s"):
        res[key] = _dt(e[key], r[key], TARGETS[key])
    d = abs(e["slip_final_m"] - r["slip_final_m"])
    res["slip_final_m"] = {"value": d, "pass": d <= max(TARGETS["slip_final_rel"] * abs(r["slip_final_m"]),
                                                           TARGETS["slip_final_abs_m"])}
    ends = [v for v in (r["liftoff_s"], e["liftoff_s"]) if v is not None]
    w = (t >= SETTLE) & (t <= (min(ends) if ends else te))
    for name in ("Ff", "Fn"):
        err = (np.asarray(out[name]) - np.asarray(getattr(ref, name)))[w] / bw
        if not err.size:  # the engine's toe left the floor before SETTLE: nothing comparable
            res[f"{name}_rms_bw"] = res[f"{name}_max_bw"] = {"value": None, "pass": False}
            continue
        rms, mx = float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err)))
        res[f"{name}_rms_bw"] = {"value": rms, "pass": rms <= TARGETS["rms_bw"]}
        res[f"{name}_max_bw"] = {"value": mx, "pass": mx <= TARGETS["max_bw"]}
    res["steps_off_floor"] = {"value": e["steps_off_floor"], "pass": e["steps_off_floor"] <= TARGETS["steps_off_floor"]}
    res["all_pass"] = all(v["pass"] for v in res.values() if isinstance(v, dict) and "pass" in v)
    return res
