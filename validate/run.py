"""The headless validation run: plan with both formulations, replay each plan in
MuJoCo three ways, compare on one time base, write metrics.json, report.md, figures, a rerun
recording, the resolved config and the compiled MJCF."""

from __future__ import annotations

import time
from importlib.metadata import version
from pathlib import Path
from typing import Any, Callable

import mujoco
import numpy as np
from tqdm import tqdm

from leglab.errors import PlanError, SimulationError
from leglab.model import kinematics
from leglab.model.defaults import STANCES
from leglab.model.params import Params, default_params, to_toml
from leglab.outputs import staged_output, write_json
from leglab.stance import eq10
from leglab.stance.planner import Stance, plan_stance
from validate.engines import engine_record, replays
from validate.judge import diagnose
from validate.judge.cases import FORMULATIONS, REPLAYS, Case
from validate.judge.compare import fill_metrics
from validate.judge.contact import judge_case
from validate.judge.tolerances import EXPECTED_TO_AGREE, TOE_SLIP_LIMIT
from validate.mujoco.model import save_xml
from validate.mujoco.replay import forward_replay, inverse_replay, sim_times
from validate.output.figures import write_figures
from validate.output.record import write_recording
from validate.output.report import render

PLAN_POINTS = ("toe", "ankle", "knee", "hip", "T", "H")
# The run compares every formulation and ground by design; a setting of these would be dropped.
IGNORED_BY_RUN = {
    "plan.formulation": "python -m validate plans with both formulations (consistent and printed) and compares them; "
                        "for one formulation use python -m leglab plan",
    "sim.ground": "python -m validate replays on both grounds (pinned and contact) by design",
}


EXTRAS = ("track_phi1", "track_phi2", "loop_closure", "crank_error", "toe_dx", "toe_dz", "toe_drift", "contact",
          "spring_length", "tau1_ff", "tau2_ff")


def time_grid(p: Params) -> np.ndarray:
    """The MuJoCo step times over the stance [s]: the one time base of every comparison."""
    return sim_times(p)


def plan_points(p: Params, stance: Stance) -> dict[str, np.ndarray]:
    """Planned leg points, (N, 2) world (x, z) with the toe at the origin [m]."""
    coeffs = kinematics.coefficients(p)
    return {name: kinematics.point(coeffs[name], stance.q)[0].T for name in PLAN_POINTS}


def expectation_of(name: str, replay: str, ground: str) -> str:
    """What a case of plan ``name`` (a formulation or a named stance) is expected to do, the one rule of
    every case: "reference" (judged against the contact reference) on frictional ground, else "agree"
    for the plans of EXPECTED_TO_AGREE and "differ" for the others."""
    if replay == "forward" and ground == "contact":
        return "reference"
    return "agree" if name in EXPECTED_TO_AGREE else "differ"


def _plan_signals(stance: Stance) -> dict[str, np.ndarray]:
    return {k: v for k, v in stance.columns().items() if k != "t"}


def _inverse_case(p: Params, stance: Stance, replay: Callable[..., dict]) -> Case:
    sim = replay(p, stance)
    case = Case(p.plan.formulation, "inverse", "pinned", stance.t, plan=_plan_signals(stance),
                mujoco={k: np.asarray(v) for k, v in sim.items() if k not in ("t",)},
                expectation=expectation_of(p.plan.formulation, "inverse", "pinned"))
    case.ankle_residual_max = float(np.max(np.abs(sim["ankle_residual"])))
    case.plan_constraints = eq10.evaluate_stance(stance, p.plan.mu_s)
    if p.plan.formulation == "printed":
        case.diagnosis = diagnose.diagnose_torques(p, stance, sim)
    return _judge(fill_metrics(case, p))


def _forward_case(p: Params, stance: Stance, ground: str, replay: Callable[..., dict]) -> Case:
    sim = replay(p, stance, ground=ground)
    mujoco = {k: np.asarray(v) for k, v in sim.items() if isinstance(v, np.ndarray) and np.ndim(v) == 1}
    points = {k[len("xz_"):]: np.asarray(v) for k, v in sim.items() if k.startswith("xz_")}
    case = Case(p.plan.formulation, "forward", ground, stance.t, plan=_plan_signals(stance), mujoco=mujoco,
                points_plan=plan_points(p, stance), points_mujoco=points,
                extras={k: mujoco[k] for k in EXTRAS if k in mujoco},
                expectation=expectation_of(p.plan.formulation, "forward", ground))
    case.plan_constraints = eq10.evaluate_stance(stance, p.plan.mu_s)
    case.constraints = eq10.evaluate(stance.t, mujoco["dx"], mujoco["z"], mujoco["Ff"], mujoco["Fn"], p.plan.mu_s)
    if ground == "contact":
        drift = np.abs(mujoco["toe_drift"])
        case.constraints["toe_slip"] = {"rule": f"max toe displacement < {TOE_SLIP_LIMIT} m", "value": float(drift.max()),
                                        "limit": TOE_SLIP_LIMIT, "pass": bool(drift.max() < TOE_SLIP_LIMIT),
                                        "first_violation_t": _first(stance.t, drift >= TOE_SLIP_LIMIT)}
        lifted = mujoco["contact"] < 0.5
        case.constraints["toe_contact"] = {"rule": "the toe presses on the floor throughout", "value": float(lifted.mean()),
                                           "limit": 0.0, "pass": not bool(lifted.any()),
                                           "first_violation_t": _first(stance.t, lifted)}
    fill_metrics(case, p)
    case.engines["drake"] = engine_record(p, stance, case, "drake")  # beside MuJoCo, same comparison
    if case.expectation == "differ":
        phi_dev = float(np.degrees(np.max(np.abs(mujoco["phi"] - stance.phi))))
        case.diagnosis.setdefault("notes", []).append(
            "The servos' feed-forward is MuJoCo's inverse dynamics of the planned motion, including the planned phi3; "
            f"the passive ankle does not follow it (MuJoCo's phi is up to {phi_dev:.3g} deg off the plan's), so the "
            "feed-forward carries torques for a motion that does not happen and the servos correct them. This raises the "
            "GRF a little beyond the physics of the same phi1(t), phi2(t) (README: the printed friction demand).")
    if ground == "contact":  # judged against the physics of the plan, sticking or sliding
        case.plan_signals = case.signals
        engines = {"mujoco": sim}
        drake = _drake_contact(p, stance, case)
        if drake is not None:
            engines["drake"] = drake
        try:
            judge_case(case, p, stance, engines)
        except PlanError as exc:  # the reference itself has no answer (e.g. Painleve's case while sliding)
            case.diagnosis.setdefault("notes", []).append(f"contact reference: {exc}")
            case.passed = False
            return case
        case.signals = case.contact_checks["mujoco"]["signals"]
        if "drake" in case.contact_checks and "error" not in case.engines["drake"]:
            case.engines["drake"]["pass"] = case.contact_checks["drake"]["pass"]  # Drake judged the same way
            case.engines["drake"]["signals"] = case.contact_checks["drake"]["signals"]
        return case
    return _judge(case)


def _judge(case: Case) -> Case:
    """A case expected to differ from MuJoCo (:func:`expectation_of`: a formulation that is not the chain's
    physics, validate/judge/verdict.py) is as expected when some signal is outside tolerance."""
    if case.expectation == "differ":
        case.passed = not all(s["pass"] for s in case.signals.values())
    return case


def _drake_contact(p: Params, stance: Stance, case: Case) -> dict[str, np.ndarray] | None:
    """Drake's frictional-ground replay of the case's plan (its run beside MuJoCo when the case has
    one; None, with the reason in the case's diagnosis, when Drake diverges)."""
    rec = getattr(case, "engines", {}).get("drake", {})
    if "series" in rec:
        return {"t": np.asarray(case.t), **rec["series"]}
    if "error" in rec:  # the run beside MuJoCo already diverged: the same replay would again
        case.diagnosis.setdefault("notes", []).append(f"Drake on frictional ground: {rec['error']}")
        return None
    try:
        return replays("drake").forward(p, stance, ground="contact")  # Drake imported on first use (pydrake)
    except SimulationError as exc:
        case.diagnosis.setdefault("notes", []).append(f"Drake on frictional ground: {exc}")
        return None


def _diverged(exc: SimulationError) -> dict[str, Any]:
    """What a SimulationError says: the message, the time [s] and the quantity with its value as the
    message writes them (e.g. "qvel[knee] = 1140.62"), from its fields (None each where it names none)."""
    quantity = exc.quantity if exc.quantity is None or exc.value is None else f"{exc.quantity} = {exc.value:.6g}"
    return {"message": str(exc), "t_s": exc.time_s, "quantity": quantity}


def _guard(replay: Callable[..., dict], t: np.ndarray, record: list) -> Callable[..., dict]:
    """``replay`` whose divergence gives NaN signals (and is recorded) instead of ending the run."""

    def call(*args, **kwargs):
        try:
            return replay(*args, **kwargs)
        except SimulationError as exc:
            record.append(_diverged(exc))
            nan = np.full(t.size, np.nan)
            out = {k: nan.copy() for k in ("Ff", "Fn", "tau1", "tau2", "phi", "x", "z", "dx", "dz", "ankle_residual",
                                            "toe_drift", "contact", *EXTRAS)}
            out.update({f"xz_{name}": np.full((t.size, 2), np.nan) for name in PLAN_POINTS})
            out["t"] = t
            return out

    return call


def impossible_plan(exc: PlanError) -> dict[str, Any]:
    """What a PlanError says: the message, and the quantity, value [SI], unit and time [s] it names when it
    names one (e.g. "k = -5.9e+07 N/m at t = 0.35 s"), from its fields (None each where it names none)."""
    return {"message": str(exc), "quantity": exc.quantity, "value": exc.value, "unit": exc.unit, "t_s": exc.time_s}


def _impossible_case(name: str, pf: Params, replay: str, ground: str, why: dict[str, Any]) -> Case:
    """A case whose plan the planner refused: no replay, no signals, the PlanError as its result."""
    case = Case(name, replay, ground, time_grid(pf), plan={}, mujoco={})
    case.expectation = expectation_of(name, replay, ground)
    case.impossible, case.passed = why, False
    case.diagnosis = {"notes": [f"impossible plan: {why['message']}"]}
    return case


def _first(t: np.ndarray, bad: np.ndarray) -> float | None:
    return float(t[np.argmax(bad)]) if bad.any() else None


def planned_stances(p: Params) -> list[tuple[str, Params]]:
    """The plans a run replays: each formulation's plan of ``p``, then the named stance ``feasible``
    (leglab.model.defaults.STANCES: consistent, from the design search) with p's other sections. A named
    stance was found for the Table I leg: it is replayed only when p's leg and spring are the defaults'."""
    plans = [(f, p.replace(plan={"formulation": f})) for f in FORMULATIONS]
    if skipped_stances(p):
        return plans
    return plans + [(name, p.replace(plan=values)) for name, (values, _) in STANCES.items()]


def skipped_stances(p: Params) -> dict[str, str]:
    """The named stances a run of ``p`` does not replay, each with why (they were found for the default
    leg and spring); empty when p's leg and spring are the defaults'."""
    d = default_params()
    changed = sorted(f"{sec}.{k}" for sec in ("leg", "spring") for k, v in dict(getattr(p, sec)).items()
                     if dict(getattr(d, sec)).get(k) != v)
    if not changed:
        return {}
    why = f"found for the default leg and spring; this run changes {', '.join(changed)}"
    return {name: why for name in STANCES}


def run_cases(p: Params, progress: bool = True) -> tuple[list[Case], dict[str, Stance]]:
    """Plan every stance of :func:`planned_stances` and replay each plan; every case with its metrics."""
    cases: list[Case] = []
    stances: dict[str, Stance] = {}
    plans = planned_stances(p)
    steps = [(name, pf, r, g) for name, pf in plans for r, g in REPLAYS]
    bar = tqdm(steps, desc="validate", unit="case", disable=not progress)
    for name, why in skipped_stances(p).items():
        bar.write(f"validate: the named stance '{name}' is not replayed: {why}")
    refused: dict[str, dict[str, Any]] = {}  # plan name -> its PlanError (impossible_plan)
    for name, pf, replay, ground in bar:
        bar.set_postfix_str(f"{name}/{replay}/{ground}")
        if name not in stances and name not in refused:
            try:
                stances[name] = plan_stance(pf, t_eval=time_grid(pf))
            except PlanError as exc:  # one plan's answer; the other plans are still replayed
                refused[name] = impossible_plan(exc)
                bar.write(f"validate: the {name} plan is impossible: {exc}")
        if name in refused:
            cases.append(_impossible_case(name, pf, replay, ground, refused[name]))
            continue
        stance = stances[name]
        t = stance.t
        record: list[dict[str, Any]] = []
        if replay == "inverse":
            case = _inverse_case(pf, stance, _guard(inverse_replay, t, record))
        else:
            case = _forward_case(pf, stance, ground, _guard(forward_replay, t, record))
        case.formulation = name  # the plan's label (a formulation, or a named stance)
        if name != pf.plan.formulation and case.expectation == "agree":
            fill_metrics(case, pf)  # again under its label (a sticking plan's tolerances)
        if record:  # the run goes on; the case fails, with where and what diverged
            case.diverged, case.passed = record[0], False
            bar.write(f"validate: {case.id} diverged: {record[0]['message']}")
        cases.append(case)
    return cases, stances


def case_record(c: Case) -> dict[str, Any]:
    """One entry of metrics.json's ``cases``."""
    return {"id": c.id, "formulation": c.formulation, "replay": c.replay, "ground": c.ground,
            "signals": c.signals, "ankle_residual_max": c.ankle_residual_max, "constraints": c.constraints,
            "plan_constraints": c.plan_constraints, "expectation": c.expectation, "pass": c.passed,
            "diverged": c.diverged, "impossible": c.impossible,
            "diagnosis": {k: v for k, v in c.diagnosis.items()} if c.diagnosis else None,
            "engines": {name: {k: v for k, v in rec.items() if k != "series"} for name, rec in c.engines.items()},
            **({"contact": c.contact, "contact_checks": c.contact_checks, "contact_reference": c.contact_meta,
                "signals_vs_plan": c.plan_signals} if c.contact else {})}


def mujoco_settings(p: Params) -> dict[str, Any]:
    """The MuJoCo settings that produced the numbers (for report.md and metrics.json)."""
    s = dict(p.sim)
    s["mujoco_version"] = mujoco.__version__
    return s


def drake_settings(p: Params) -> dict[str, Any]:
    """The Drake settings beside MuJoCo's (metrics.json ``drake``)."""
    return {**dict(p.drake), "drake_version": version("drake")}


def write_outputs(out: Path, p: Params, cases: list[Case], elapsed: float, progress: bool = False) -> dict[str, Any]:
    """Everything the run writes, into ``out`` (a staging folder); ``progress``: a bar over the outputs
    (the figures and the recording take tens of seconds)."""
    settings = mujoco_settings(p)
    metrics = {"schema": 1, "parameters": p.to_dict(), "mujoco": settings, "drake": drake_settings(p),
               "cases": [case_record(c) for c in cases], "elapsed_s": elapsed,
               "units": "SI: N, N m, rad, m, s; max_rel_err = max_abs_err / scale"}
    if skipped_stances(p):  # said, never dropped in silence (absent from a default run's metrics.json)
        metrics["skipped_stances"] = skipped_stances(p)
    bar = tqdm(total=5, desc="writing", unit="output", disable=not progress)
    bar.set_postfix_str("metrics.json, config.toml")
    write_json(out / "metrics.json", metrics)
    (out / "config.toml").write_text(to_toml(p))
    bar.update()
    bar.set_postfix_str("model_pinned.xml, model_contact.xml")
    for ground in ("pinned", "contact"):
        save_xml(p, out / f"model_{ground}.xml", ground)
    bar.update()
    bar.set_postfix_str("figures/*.png")
    figures = write_figures(cases, out)  # an impossible plan's cases: a row of the verdicts, no curves
    bar.update()
    bar.set_postfix_str("report.md")
    report = render(p, cases, settings, [f.relative_to(out) for f in figures], {})
    (out / "report.md").write_text(report)
    bar.update()
    bar.set_postfix_str("validation.rrd")
    write_recording(out / "validation.rrd", replayed(cases), report, figures=figures)
    bar.update()
    bar.close()
    return metrics


def run(p: Params, out: Path, progress: bool = True, overwrite: bool = False) -> tuple[list[Case], dict[str, Any]]:
    """The whole run; outputs appear in ``out`` only when complete."""
    with staged_output(out, "validate", overwrite) as stage:
        start = time.perf_counter()
        cases, _ = run_cases(p, progress=progress)
        metrics = write_outputs(stage, p, cases, time.perf_counter() - start, progress=progress)
    return cases, metrics


def replayed(cases: list[Case]) -> list[Case]:
    """The cases with a plan that was replayed (the recording draws these; an impossible plan's cases
    are in metrics.json, report.md and the figures)."""
    return [c for c in cases if not c.impossible]


def impossible_cases(cases: list[Case]) -> list[str]:
    """Cases whose plan the planner refused (PlanError)."""
    return [c.id for c in cases if c.impossible]


def diverged_cases(cases: list[Case]) -> list[str]:
    """Cases whose MuJoCo replay diverged."""
    return [c.id for c in cases if c.diverged]


def check_failures(cases: list[Case]) -> list[str]:
    """Cases of the consistent formulation (expected to agree with the plan, toe pinned, or with the
    contact reference, frictional ground) that did not turn out as expected: outside tolerance,
    diverged, or with an impossible plan."""
    return [c.id for c in cases if c.formulation in EXPECTED_TO_AGREE and not c.passed]


__all__ = ["check_failures", "impossible_cases", "run", "run_cases", "time_grid"]
