"""One sweep chunk: plan a slice of grid points with both formulations (:mod:`leglab.stance.grid`) and
replay every plan in MuJoCo, toe pinned and on frictional ground (:mod:`validate.mujoco.batch_replay`).

:func:`run_chunk` is what a worker process runs; it returns every Eq. 10 value and verdict per point,
formulation and source (the plan's own, MuJoCo pinned, MuJoCo contact).
"""

from __future__ import annotations

import json
import os
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from leglab.errors import PlanError, SimulationError
from leglab.model.params import Params, default_params
from leglab.stance import eq10, feasibility
from leglab.stance.grid import plan_batch, verdicts
from validate.mujoco.batch_replay import BatchReplay, judge
from validate.mujoco.replay import sim_times
from validate.sweep.store import Job

FORMULATIONS = ("consistent", "printed")
GROUNDS = ("pinned", "contact")
PREDICATES = ("forward_velocity", "height_return", "normal_force", "friction")
CONTACT_PREDICATES = PREDICATES + ("toe_slip", "toe_contact")
SOURCES = ("plan",) + GROUNDS  # plan = the plan's own Eq. 10; pinned/contact = MuJoCo's


@dataclass
class GroupResult:
    """One group of a sweep (a combination of the non-batched axes): its points and, once run, its data."""

    block: str
    group: int
    params: Params
    phi10_deg: np.ndarray
    dphi10: np.ndarray
    axes: dict[str, float]  # non-batched axis values of this group
    data: dict[str, np.ndarray] = field(default_factory=dict)



_LOCAL = threading.local()  # per worker thread: compiled models and rollout pools, reused across chunks


def _replayer(p: Params, ground: str, threads: int):

    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = {}
    key = (json.dumps(p.to_dict(), sort_keys=True, default=str), ground, threads)
    if key not in cache:
        if len(cache) >= 8:
            cache.pop(next(iter(cache))).close()  # the oldest (dicts keep insertion order)
        cache[key] = BatchReplay(p, ground, threads)
    return cache[key]


def _plan(p: Params, phi10: np.ndarray, dphi10: np.ndarray, t: np.ndarray):
    """plan_batch with failing sub-batches split: [(indices, stance, per-point problem or "")]."""

    try:
        stance = plan_batch(p, phi10, dphi10, t)
        return [(np.arange(phi10.size), stance, feasibility.problems(p, stance))]
    except PlanError:
        if phi10.size == 1:
            return []
        h = phi10.size // 2
        left = _plan(p, phi10[:h], dphi10[:h], t)
        right = [(idx + h, s, why) for idx, s, why in _plan(p, phi10[h:], dphi10[h:], t)]
        return left + right


def _binding_time(res: dict, binding: np.ndarray) -> np.ndarray:
    """First violation time [s] of each point's binding predicate (NaN where all pass)."""
    out = np.full(np.shape(binding), np.nan)
    for name, r in res.items():
        if isinstance(r, dict) and "first_violation_t" in r:
            out = np.where(binding == name, r["first_violation_t"], out)
    return out


def _take(stance, sel: np.ndarray):
    from types import SimpleNamespace

    return SimpleNamespace(t=stance.t, q=stance.q[:, sel], qd=stance.qd[:, sel], qdd=stance.qdd[:, sel], k=stance.k[sel],
                           ff=None if getattr(stance, "ff", None) is None else stance.ff[:, sel])


def run_chunk(job: Job) -> dict[str, np.ndarray]:
    """Plan and replay one chunk: every Eq. 10 value and verdict per point, formulation and source."""

    t_start = time.perf_counter()
    base = default_params().replace(**job.params)
    n = job.phi10_deg.size
    out: dict[str, np.ndarray] = {"phi10_deg": np.asarray(job.phi10_deg, float), "dphi10": np.asarray(job.dphi10, float)}
    timing = {"plan_s": 0.0, "initial_states_s": 0.0, "rollout_s": 0.0, "feedforward_s": 0.0, "steps": 0.0}
    for f in FORMULATIONS:
        p = base.replace(plan={"formulation": f})
        t = sim_times(p)
        t0 = time.perf_counter()
        parts = _plan(p, np.deg2rad(job.phi10_deg), np.asarray(job.dphi10, float), t)
        status = np.full(n, "plan failed", dtype="<U200")
        for src in SOURCES:
            preds = PREDICATES if src != "contact" else CONTACT_PREDICATES
            for name in preds:
                out[f"{f}/{src}/{name}_value"] = np.full(n, np.nan)
                out[f"{f}/{src}/{name}_pass"] = np.zeros(n, bool)
            out[f"{f}/{src}/all_pass"] = np.zeros(n, bool)
            out[f"{f}/{src}/binding"] = np.full(n, "plan failed", dtype="<U32")
            out[f"{f}/{src}/binding_t"] = np.full(n, np.nan)
        out[f"{f}/plan/k_min"] = np.full(n, np.nan)
        out[f"{f}/plan/k_max"] = np.full(n, np.nan)
        stances = []
        for idx, stance, why in parts:
            ok = why == ""
            status[idx[~ok]] = np.char.add("plan failed: ", why[~ok].astype("<U180"))
            v = verdicts(p, stance)
            for name in PREDICATES:
                out[f"{f}/plan/{name}_value"][idx] = v[f"{name}_value"]
                out[f"{f}/plan/{name}_pass"][idx] = v[f"{name}_pass"]
            out[f"{f}/plan/all_pass"][idx] = v["all_pass"] & ok
            out[f"{f}/plan/binding"][idx] = np.where(ok, v["binding"], "plan failed")
            out[f"{f}/plan/k_min"][idx], out[f"{f}/plan/k_max"][idx] = v["k_min"], v["k_max"]
            res = eq10.evaluate_arrays(stance.t, stance.dx, stance.z, stance.Ff, stance.Fn, p.plan.mu_s)
            out[f"{f}/plan/binding_t"][idx] = _binding_time(res, v["binding"])
            stances.append((idx[ok], _take(stance, ok)))
            status[idx[ok]] = "ok"
        timing["plan_s"] += time.perf_counter() - t0
        if job.feedforward:  # one mj_inverse pass per plan, shared by both grounds
            br = _replayer(p, GROUNDS[0], job.threads)
            t0 = time.perf_counter()
            for _, st in stances:
                st.ff = br.feedforward(st.q, st.qd, st.qdd, st.k) if st.q.shape[1] else None
            timing["feedforward_s"] += time.perf_counter() - t0
        for ground in GROUNDS:
            br = _replayer(p, ground, job.threads)
            before = dict(br.timing)
            for idx, st in stances:
                if idx.size == 0:
                    continue
                for sel, res, msg in _replay(br, p, st, ground, job.feedforward):
                    gi = idx[sel]
                    if msg:
                        status[gi] = np.where(status[gi] == "ok", "", np.char.add(status[gi], "; "))
                        status[gi] = np.char.add(status[gi], f"MuJoCo {ground} diverged: {msg}")
                        out[f"{f}/{ground}/binding"][gi] = "diverged"
                        continue
                    for name in (PREDICATES if ground == "pinned" else CONTACT_PREDICATES):
                        out[f"{f}/{ground}/{name}_value"][gi] = res[name]["value"]
                        out[f"{f}/{ground}/{name}_pass"][gi] = res[name]["pass"]
                    out[f"{f}/{ground}/all_pass"][gi] = res["all_pass"]
                    out[f"{f}/{ground}/binding"][gi] = res["binding"]
                    out[f"{f}/{ground}/binding_t"][gi] = _binding_time(res, res["binding"])
            for k in ("initial_states_s", "rollout_s", "feedforward_s", "steps"):
                timing[k] += br.timing[k] - before[k]
        out[f"{f}/status"] = status
    timing["chunk_s"] = time.perf_counter() - t_start
    for k, v in timing.items():
        out[f"timing/{k}"] = np.array(v)
    out["timing/pid"] = np.array(os.getpid())
    return out


def _replay(br, p: Params, st, ground: str, feedforward: bool):
    """Replay a sub-batch: [(indices, verdicts or None, message)]. Points whose rollout diverged
    (SimulationError) are reported with its message and count as MuJoCo failures ("diverged");
    the other points keep their results from the same rollout batch."""

    try:
        out = br.run(st, feedforward=feedforward, ff=getattr(st, "ff", None))
        return [(np.arange(st.q.shape[1]), judge(p, out, ground), "")]
    except SimulationError as exc:
        bad = getattr(exc, "diverged", None)
        if bad is None or exc.partial is None:
            raise
        good = np.setdiff1d(np.arange(st.q.shape[1]), bad)
        res = [(np.array([j]), None, msg) for j, msg in zip(bad, exc.messages)]
        if good.size:
            part = {k: (v[good] if isinstance(v, np.ndarray) and v.ndim == 2 else v) for k, v in exc.partial.items()}
            res.append((good, judge(p, part, ground), ""))
        return res
