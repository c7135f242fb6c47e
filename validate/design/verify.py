"""Physics verification of design candidates: each stance planned as ``python -m validate`` plans it
(:func:`leglab.stance.planner.plan_stance` on :func:`validate.mujoco.replay.sim_times`) and replayed forward in
MuJoCo, toe pinned and on frictional ground (:mod:`validate.mujoco.batch_replay`, MuJoCo's own
feed-forward), optionally in Drake (:mod:`validate.drake.replay`, when installed in the tree).

Eq. 10 is judged on each engine's output with the margins of :mod:`leglab.stance.margins`; on frictional
ground two more: ``toe_slip`` (0.5 mm - max toe displacement) / 0.5 mm and ``toe_contact`` (+1 when
the toe presses on the floor throughout, else minus the fraction of the stance it is off it). A
stance is feasible in physics when every margin of the plan and of MuJoCo on frictional ground
is positive. :func:`verify_job` is what a worker runs (picklable in and out).
"""

from __future__ import annotations

import importlib.util
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from leglab.errors import LeglabError, SimulationError
from leglab.model.params import Params, load_params
from leglab.stance import margins as mg
from leglab.stance.grid import plan_batch
from leglab.stance.planner import plan_stance
from validate.judge.tolerances import CONTACT_SETTLE_TIME, TOE_SLIP_LIMIT
from validate.mujoco.batch_replay import BatchReplay, judge
from validate.mujoco.replay import sim_times

GROUNDS = ("pinned", "contact")


@dataclass
class VerifyJob:
    """One candidate: the --config and --set items that reproduce it, and a label."""

    label: str
    config: str | None
    sets: list[str]
    drake: bool = False


def plan_margins(p: Params, stance) -> dict[str, Any]:
    """The plan's margins per predicate, the minimum and the binding predicate (JSON-ready)."""
    m = mg.stance_metrics(p, stance, p.plan.mu_s)
    out = {n: float(m[f"margin_{n}"]) for n in mg.PREDICATES}
    out.update({"minimum": float(m["margin"]), "binding": str(m["binding"]), "binding_t": float(m["binding_t"]),
                "k_min": float(m["k_min"]), "k_max": float(m["k_max"]), "peak_torque": float(m["peak_torque"]),
                "motor_work": float(m["motor_work"])})
    return out


def engine_margins(p: Params, out: dict[str, np.ndarray], ground: str) -> dict[str, Any]:
    """Eq. 10 margins on an engine's output (t, dx, z, Ff, Fn; on contact also toe_drift, contact)."""
    weight = p.body_weight
    m = mg.margins_arrays(out["t"], out["dx"], out["z"], out["Ff"], out["Fn"], p.plan.mu_s, weight)
    res = {n: float(m[n]) for n in mg.PREDICATES}
    times = {n: float(m[f"{n}_t"]) for n in mg.PREDICATES}
    if ground == "contact":
        drift = np.asarray(out["toe_drift"], float)
        res["toe_slip"] = float((TOE_SLIP_LIMIT - drift.max()) / TOE_SLIP_LIMIT)
        times["toe_slip"] = float(out["t"][int(np.argmax(drift))])
        lifted = np.asarray(out["contact"]) < 0.5
        res["toe_contact"] = 1.0 if not lifted.any() else -float(lifted.mean())
        times["toe_contact"] = float(out["t"][int(np.argmax(lifted))]) if lifted.any() else float(out["t"][-1])
        res["max_slip_mm"] = float(1e3 * drift.max())
    names = [k for k in res if k != "max_slip_mm"]
    low = min(names, key=lambda k: res[k])
    res.update({"minimum": res[low], "binding": low, "binding_t": times[low]})
    return res


def grf_agreement(p: Params, stance, out: dict[str, np.ndarray]) -> dict[str, float]:
    """max |engine - plan| of Ff, Fn after the contact settle time, in body weights."""
    weight = p.body_weight
    keep = np.asarray(out["t"]) >= CONTACT_SETTLE_TIME
    return {f"{k}_max_err_bw": float(np.max(np.abs(np.asarray(out[k])[keep] - np.asarray(getattr(stance, k))[keep])) / weight)
            for k in ("Ff", "Fn")}


def verify_job(job: VerifyJob) -> dict[str, Any]:
    """Plan one candidate and replay it (MuJoCo pinned and contact; Drake contact if asked)."""

    t0 = time.perf_counter()
    res: dict[str, Any] = {"label": job.label, "sets": job.sets}
    try:
        p = load_params(job.config, job.sets)
        stance = plan_stance(p, t_eval=sim_times(p))
    except LeglabError as exc:
        return {**res, "error": f"plan: {exc}", "feasible_physics": False}
    res["plan"] = plan_margins(p, stance)
    for ground in GROUNDS:
        try:
            with BatchReplay(p, ground) as br:
                out = br.run(stance, feedforward=True)
            one = {k: (v[0] if isinstance(v, np.ndarray) and v.ndim == 2 else v) for k, v in out.items()}
            res[f"mujoco_{ground}"] = engine_margins(p, one, ground)
            res[f"mujoco_{ground}"].update(grf_agreement(p, stance, one))
        except LeglabError as exc:
            res[f"mujoco_{ground}"] = {"error": str(exc), "minimum": mg.MARGIN_FLOOR, "binding": "diverged"}
    if job.drake and drake_available():
        from validate.drake.replay import forward_replay as drake_forward

        try:
            out = drake_forward(p, stance, "contact")
            res["drake_contact"] = engine_margins(p, {k: np.asarray(v) for k, v in out.items()}, "contact")
            res["drake_contact"].update(grf_agreement(p, stance, out))
        except (LeglabError, KeyError) as exc:
            res["drake_contact"] = {"error": str(exc), "minimum": mg.MARGIN_FLOOR, "binding": "failed"}
    res["feasible_plan"] = res["plan"]["minimum"] > 0
    res["feasible_physics"] = bool(res["feasible_plan"] and res["mujoco_contact"]["minimum"] > 0)
    res["seconds"] = time.perf_counter() - t0
    return res


def drake_available() -> bool:
    """True when validate/drake/replay.py (the second engine's replay) is in this tree."""
    return importlib.util.find_spec("validate.drake.replay") is not None


def row_job(args: tuple[str | None, list[str], list[float], float]) -> dict[str, Any]:
    """Table III row check: one (Td, te, s, phi_m) combination (in ``sets``), phi10 [deg] and a list
    of dphi10 values planned (:func:`leglab.stance.grid.plan_batch`) and replayed on frictional ground."""

    config, sets, dphi, phi10 = args
    p = load_params(config, sets)
    t = sim_times(p)
    dphi = np.asarray(dphi, float)
    ok = np.zeros(dphi.size, bool)
    binding = np.full(dphi.size, "plan failed", dtype="<U16")
    slip = np.full(dphi.size, np.nan)
    try:
        st = plan_batch(p, np.full(dphi.size, np.deg2rad(phi10)), dphi, t)
        good = np.arange(dphi.size)
        with BatchReplay(p, "contact") as br:
            try:
                out = br.run(st, feedforward=True)
            except SimulationError as exc:  # diverged points fail; the others keep their rollout
                if getattr(exc, "partial", None) is None:
                    raise
                good = np.setdiff1d(good, exc.diverged)
                out = {k: (v[good] if isinstance(v, np.ndarray) and v.ndim == 2 else v) for k, v in exc.partial.items()}
                binding[exc.diverged] = "diverged"
        r = judge(p, out, "contact")
        ok[good], binding[good], slip[good] = r["all_pass"], np.asarray(r["binding"]).astype("<U16"), 1e3 * r["toe_slip"]["value"]
    except LeglabError as exc:
        binding[:] = str(exc)[:16]
    return {"dphi10": dphi, "mujoco_contact_pass": ok, "binding": binding, "max_slip_mm": slip}
