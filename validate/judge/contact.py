"""The contact judge: an engine's run on frictional ground against the analytic contact reference.

An engine agrees with :func:`leglab.contact.reference.simulate` run on the same plan (the toe sticks,
slides or lifts as Coulomb friction and the normal constraint say) when, over [CONTACT_REFERENCE_SETTLE,
the earlier lift-off or te]:

- every signal of CONTACT_SIGNALS is within its bounds: RMS |engine - reference| <= rms_rel x scale and
  max |engine - reference| <= max_rel x scale (:func:`reference_signal_metrics`);
- every contact figure of CONTACT_EVENTS (:mod:`validate.judge.contact_metrics`, metrics.json's ``contact``)
  is within max(tol_abs, tol_rel |reference|) of the reference's (:func:`agreement`);
- the toe leaves the floor on no more than MAX_STEPS_OFF_FLOOR steps while the reference presses.

The validation run (:func:`judge_case`) holds each engine to the reference run with the engines' servo
law (kp, kv and the feed-forward of the plan's inverse dynamics); validate.studies.contact holds MuJoCo's
settings to it and to the ideal-servo reference. The reference's numbers come from leglab, the engines'
from the engines (their replays' own outputs): nothing is shared but the plan.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.contact import reference as contact
from leglab.model.params import Params
from validate.judge.cases import Case
from validate.judge.compare import scale_for
from validate.judge.contact_metrics import engine_metrics, reference_metrics
from validate.judge.tolerances import CONTACT_EVENTS, CONTACT_REFERENCE_SETTLE, CONTACT_SIGNALS, MAX_STEPS_OFF_FLOOR

ROUTES = ("reference", "mujoco", "drake")
# series shown per route in the figures and the recording (the GRF, then the toe): name -> unit
CONTACT_SERIES = {"Ff": "N", "Fn": "N", "toe_x": "m", "toe_v": "m/s", "mode": "-"}


def reference(p: Params, stance: Any) -> contact.ContactResult:
    """The plan on frictional ground with the engines' servo law, on the stance's time base."""
    return contact.simulate(p, stance, servo=(p.sim.kp, p.sim.kv))


def reference_signals(ref: contact.ContactResult) -> dict[str, np.ndarray]:
    """The reference's signals under the replays' names (toe_x displacement, toe_v velocity)."""
    out = {k: np.asarray(v, float) for k, v in ref.columns().items() if k not in ("t", "toe_dx", "toe_dz")}
    out["toe_v"] = np.asarray(ref.toe_dx, float)
    return out


def engine_signals(sim: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """An engine replay's signals plus toe_x (displacement along the ground from touch-down [m]),
    toe_v (its rate [m/s]: the engine's toe velocity if given, else the displacement's gradient)
    and mode (0 on the floor, 2 off it: an engine has no stick/slide flag)."""
    out = {k: np.asarray(v) for k, v in sim.items() if isinstance(v, np.ndarray) and np.ndim(v) == 1}
    t = np.asarray(sim["t"], float)
    out["toe_x"] = np.asarray(sim["toe_dx"], float) - float(sim["toe_dx"][0])
    out["toe_v"] = np.asarray(sim["toe_vx"], float) if "toe_vx" in sim else np.gradient(out["toe_x"], t)
    out["mode"] = np.where(np.asarray(sim["contact"]) > 0.5, 0.0, float(contact.FLIGHT))
    return out


def bounds_met(max_abs_err: float, rms_err: float, scale: float, tol_rms_rel: float | None,
               tol_abs: float) -> dict[str, bool]:
    """A signal's two bounds: "rms": RMS error <= tol_rms_rel x scale (always met without one), "max":
    max |error| <= tol_abs (the max bound in SI, max_rel x scale)."""
    return {"rms": tol_rms_rel is None or rms_err <= tol_rms_rel * scale, "max": max_abs_err <= tol_abs}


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
        met = bounds_met(max_abs, rms, scale, rms_rel, max_limit)
        ok = finite and met["max"] and met["rms"]
        # tol_abs / tol_rel: the max bound in the pinned cases' form (tol_abs + tol_rel x scale)
        out[name] = {"max_abs_err": max_abs, "rms_err": rms, "scale": scale, "max_rel_err": max_abs / scale,
                     "rms_rel_err": rms / scale, "tol_rms_rel": rms_rel, "tol_abs": max_limit, "tol_rel": 0.0,
                     "n_samples": int(mask.sum()), "pass": bool(ok)}
    return out


def agreement(ref: dict[str, Any], eng: dict[str, Any], tol: dict[str, tuple[float, float]]) -> dict[str, Any]:
    """Per contact figure |engine - reference| within max(tol_abs, tol_rel |reference|); null agrees only with null."""
    out = {}
    for key, (tol_abs, tol_rel) in tol.items():
        a, b = ref.get(key), eng.get(key)
        if a is None or b is None:
            out[key] = {"reference": a, "engine": b, "pass": a is None and b is None}
            continue
        err, limit = abs(b - a), max(tol_abs, tol_rel * abs(a))
        out[key] = {"reference": a, "engine": b, "abs_err": err, "limit": limit, "pass": bool(err <= limit)}
    return out


def floor_ok(figures: dict[str, Any]) -> bool:
    """The engine's toe left the floor on no more than MAX_STEPS_OFF_FLOOR steps while the reference pressed."""
    return figures["steps_off_floor"] <= MAX_STEPS_OFF_FLOOR


def judge_engine(p: Params, t: np.ndarray, ref: contact.ContactResult, ref_figures: dict[str, Any],
                 sim: dict[str, np.ndarray], te: float | None = None) -> dict[str, Any]:
    """One engine run against the reference: {"contact": its figures, "signals", "events", "pass", "series"}.

    Args:
        t: the samples [s] of ``sim`` and ``ref``; ref_figures: :func:`reference_metrics` of ``ref``
            (up to the same ``te``); sim: the engine's forward replay on frictional ground;
        te: the end of the stance [s] when neither lifts off (default the plan's te).
    """
    eng = engine_signals(sim)
    bw = p.body_weight
    figures = engine_metrics(t, eng["toe_x"], eng["mode"] == 0, eng["Ff"], eng["Fn"], p.plan.te if te is None else te,
                             ref=ref, body_weight=bw, toe_vx=eng["toe_v"])
    lifts = [v for v in (ref_figures["liftoff_s"], figures["liftoff_s"]) if v is not None]
    signals = reference_signal_metrics(t, eng, reference_signals(ref), p, min(lifts) if lifts else None)
    events = agreement(ref_figures, figures, CONTACT_EVENTS)
    ok = all(s["pass"] for s in signals.values()) and all(e["pass"] for e in events.values()) and floor_ok(figures)
    return {"contact": figures, "signals": signals, "events": events, "pass": bool(ok), "series": eng}


def judge_case(case: Case, p: Params, stance: Any, engines: dict[str, dict[str, np.ndarray]]) -> Case:
    """Fill a frictional-ground case's ``contact`` (metrics.json), ``contact_checks`` and pass flag.

    ``engines`` maps an engine name to its forward replay's output on the case's time base; the
    case passes when MuJoCo agrees with the reference (Drake's verdict is kept beside it).
    """
    ref = reference(p, stance)
    ref_figures = reference_metrics(ref, p.plan.te)
    case.reference = reference_signals(ref)
    case.contact = {"reference": ref_figures}
    case.contact_checks = {}
    for name, sim in engines.items():
        verdict = judge_engine(p, np.asarray(case.t), ref, ref_figures, sim)
        case.contact[name] = verdict["contact"]
        case.contact_checks[name] = {k: v for k, v in verdict.items() if k not in ("contact", "series")}
        for key in CONTACT_SERIES:
            case.contact_series.setdefault(key, {})[name] = np.asarray(verdict["series"][key], float)
    for key in CONTACT_SERIES:
        case.contact_series.setdefault(key, {})["reference"] = case.reference[key]
    case.contact_meta = {"servo": ref.meta["servo"], "transitions": ref.transitions, "solver": ref.meta["solver"]}
    if "mujoco" in case.contact_checks:
        case.passed = case.contact_checks["mujoco"]["pass"]
    return case
