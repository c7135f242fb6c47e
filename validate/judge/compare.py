"""Per-signal agreement of a plan with what an engine produced (frictional ground against the contact
reference: :mod:`validate.judge.contact`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.model.params import Params
from validate.judge.cases import Case
from validate.judge.tolerances import CONTACT_SETTLE_TIME, STICKING_PLANS, tolerance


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



def allowed_error(case: Case, signal: str) -> float | None:
    """The largest |engine - plan| that passes, in SI: ``tol_abs + tol_rel * scale``.

    The rule of :mod:`validate.judge.tolerances` (numpy.isclose style); None when the case carries no
    tolerances for the signal (e.g. before :func:`fill_metrics` filled ``case.signals``).
    """
    s = case.signals.get(signal) or {}
    try:
        return float(s.get("tol_abs") or 0.0) + float(s.get("tol_rel") or 0.0) * float(s.get("scale") or 0.0)
    except (TypeError, ValueError):
        return None
