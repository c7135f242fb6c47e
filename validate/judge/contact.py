"""Frictional-ground cases judged against the physics of their plan (the analytic contact reference).

A frictional-ground case passes when the engine agrees with :func:`leglab.contact.reference.simulate` run
on the same plan with the engines' servo law (kp, kv and the feed-forward of the plan's inverse
dynamics; the toe sticks, slides or lifts as Coulomb friction and the normal constraint say):
signal by signal (:func:`validate.judge.compare.reference_signal_metrics`) and on the contact figures
of metrics.json (:mod:`validate.judge.contact_metrics`). The reference's numbers come from leglab; the
engines' from the engines (their replays' own outputs): nothing is shared but the plan.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.contact import reference as contact
from leglab.model.params import Params
from validate.judge.cases import Case
from validate.judge.compare import reference_signal_metrics
from validate.judge.contact_metrics import agreement, engine_metrics, reference_metrics
from validate.judge.tolerances import CONTACT_EVENTS, MAX_STEPS_OFF_FLOOR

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


def judge_engine(p: Params, t: np.ndarray, ref: contact.ContactResult, ref_figures: dict[str, Any],
                 sim: dict[str, np.ndarray]) -> dict[str, Any]:
    """One engine against the reference: {"contact": figures, "signals", "events", "pass"}."""
    eng = engine_signals(sim)
    bw = p.body_weight
    figures = engine_metrics(t, eng["toe_x"], eng["mode"] == 0, eng["Ff"], eng["Fn"], p.plan.te, ref=ref,
                             body_weight=bw, toe_vx=eng["toe_v"])
    lifts = [v for v in (ref_figures["liftoff_s"], figures["liftoff_s"]) if v is not None]
    signals = reference_signal_metrics(t, eng, reference_signals(ref), p, min(lifts) if lifts else None)
    events = agreement(ref_figures, figures, CONTACT_EVENTS)
    floor_ok = figures["steps_off_floor"] <= MAX_STEPS_OFF_FLOOR
    ok = all(s["pass"] for s in signals.values()) and all(e["pass"] for e in events.values()) and floor_ok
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
