"""Per-signal agreement of a plan with what MuJoCo produced."""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.model.params import Params
from validate.judge.cases import Case
from validate.judge.tolerances import CONTACT_REFERENCE_SETTLE, CONTACT_SETTLE_TIME, CONTACT_SIGNALS, STICKING_PLANS, tolerance


def scale_for(signal: str, plan: np.ndarray, p: Params) -> float:
    """Normalization: forces by body weight, torques and phi by their planned peak, x and z by
    the leg length l1 + l2 + l3."""
    if signal in ("Ff", "Fn"):
        return p.body_weight
    if signal in ("x", "z"):
        return p.leg.l1 + p.leg.l2 + p.leg.l3
    peak = float(np.max(np.abs(plan)))
    return peak if peak > 0 else 1.0


def compare_window(case: Case) -> np.ndarray:
    """Boolean mask of the samples compared: all, or after the first 10 ms on contact ground."""
    if case.ground == "contact":
        return case.t >= CONTACT_SETTLE_TIME
    return np.ones_like(case.t, dtype=bool)


def signal_metrics(case: Case, p: Params) -> dict[str, dict[str, Any]]:
    """max/RMS error, scale, relative error, tolerances and status of every compared signal."""
    mask = compare_window(case)
    out: dict[str, dict[str, Any]] = {}
    for name in case.compared:
        plan, sim = np.asarray(case.plan[name]), np.asarray(case.mujoco[name])
        err = (sim - plan)[mask]
        finite = bool(np.all(np.isfinite(err)))
        max_abs = float(np.max(np.abs(err))) if finite else float("inf")
        rms = float(np.sqrt(np.mean(err**2))) if finite else float("inf")
        scale = scale_for(name, plan, p)
        sticks = case.formulation in STICKING_PLANS and case.replay == "forward"
        tol_abs, tol_rel = tolerance(case.replay, "pinned" if sticks else case.ground, name)
        out[name] = {
            "max_abs_err": max_abs,
            "rms_err": rms,
            "scale": scale,
            "max_rel_err": max_abs / scale,
            "tol_abs": tol_abs,
            "tol_rel": tol_rel,
            "pass": bool(finite and max_abs <= tol_abs + tol_rel * scale),
        }
    return out


def fill_metrics(case: Case, p: Params) -> Case:
    """Compute ``case.signals`` and ``case.passed`` in place; returns the case."""
    case.signals = signal_metrics(case, p)
    case.passed = all(s["pass"] for s in case.signals.values())
    return case


def reference_signal_metrics(t: np.ndarray, engine: dict[str, np.ndarray], reference: dict[str, np.ndarray],
                             p: Params, end: float | None = None) -> dict[str, dict[str, Any]]:
    """An engine's frictional-ground signals against the analytic contact reference over
    [settle time, ``end``] (the earlier lift-off: after it the flight and a new touch-down are
    another stance): RMS and max error, each relative to the signal's scale, with their limits
    (:data:`validate.judge.tolerances.CONTACT_SIGNALS`)."""
    t = np.asarray(t)
    mask = (t >= CONTACT_REFERENCE_SETTLE) & (t <= (t[-1] if end is None else end))
    out: dict[str, dict[str, Any]] = {}
    for name, (rms_rel, max_tol) in CONTACT_SIGNALS.items():
        if name not in engine or name not in reference:
            continue
        ref = np.asarray(reference[name])
        if not mask.any():  # lift-off before the settle time: the events are the whole comparison
            nan = float("nan")  # null in metrics.json, "nan" in the report
            out[name] = {"max_abs_err": nan, "rms_err": nan, "scale": nan, "max_rel_err": nan, "rms_rel_err": nan,
                         "tol_rms_rel": rms_rel, "tol_abs": nan, "tol_rel": 0.0, "n_samples": 0, "pass": True,
                         "note": f"no samples between the settle time ({CONTACT_REFERENCE_SETTLE} s) and the lift-off "
                                 f"at {end} s: judged by the contact events alone"}
            continue
        err = (np.asarray(engine[name]) - ref)[mask]
        finite = bool(np.all(np.isfinite(err)))
        max_abs = float(np.max(np.abs(err))) if finite else float("inf")
        rms = float(np.sqrt(np.mean(err**2))) if finite else float("inf")
        scale = scale_for(name, ref, p) if rms_rel is not None else 1.0
        max_limit = max_tol * scale
        ok = finite and max_abs <= max_limit and (rms_rel is None or rms <= rms_rel * scale)
        # tol_abs / tol_rel: the max bound in the pinned cases' form (tol_abs + tol_rel x scale)
        out[name] = {"max_abs_err": max_abs, "rms_err": rms, "scale": scale, "max_rel_err": max_abs / scale,
                     "rms_rel_err": rms / scale, "tol_rms_rel": rms_rel, "tol_abs": max_limit, "tol_rel": 0.0,
                     "n_samples": int(mask.sum()), "pass": bool(ok)}
    return out
