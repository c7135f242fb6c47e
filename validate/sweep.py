"""``python -m validate sweep``: Table III re-judged in physics, over any grid of plan parameters.

For every grid point and formulation (consistent, printed): the plan's Eq. 10 verdict
(:mod:`leglab.batch`, one stacked planner call per chunk) and MuJoCo's verdict on the motion a
forward replay of that plan produces, toe pinned and in frictional contact (slip > 0.5 mm or
lift-off count as failures), with the binding constraint named (:mod:`validate.batch_replay`,
``mujoco.rollout``).

The sweep is cut into independent chunks (a chunk = one group's slice of ``--chunk`` points;
a group = one combination of the non-batched grid axes). Chunks run on a local process pool
(``concurrent.futures.ProcessPoolExecutor``, ``--workers``; 0 = in this process) or on a Dask
distributed cluster (``--scheduler ADDRESS``, the optional ``dask`` extra). Each finished chunk
is saved atomically to ``OUT/.chunks/*.npz`` (the file name carries a hash of everything the
chunk depends on), so an interrupted sweep keeps them and ``--resume`` skips them. Every other
output appears only when the whole sweep is complete (:func:`leglab.artifacts.staged_output`).

Writes ``sweep.csv``, ``table3.md``, ``heatmap_<formulation>.png`` and ``sweep.json``.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import os
import sys
import tempfile
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable

import numpy as np

from leglab.artifacts import prepare_out_dir, staged_output, write_json
from leglab.errors import ConfigError, PlanError, SimulationError
from leglab.params import Params, default_params, load_params

FORMULATIONS = ("consistent", "printed")
GROUNDS = ("pinned", "contact")
PREDICATES = ("forward_velocity", "height_return", "normal_force", "friction")
CONTACT_PREDICATES = PREDICATES + ("toe_slip", "toe_contact")
SOURCES = ("plan",) + GROUNDS  # plan = the plan's own Eq. 10; pinned/contact = MuJoCo's
SCHEMA = 1  # bump when a chunk's content changes meaning (old cached chunks are then ignored)
DEFAULT_CHUNK = 256
SERVO = "PD-only position servos (no feed-forward): ctrl = phi_ref + kv dphi_ref / kp"


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    """The ``python -m validate sweep`` parser (``add_config_args`` adds --config/--set/--out/--quiet)."""
    parser = argparse.ArgumentParser(prog="python -m validate sweep", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_args(parser)
    parser.add_argument("--grid", action="append", default=[], metavar="SPEC",
                        help="grid axis section.key=START:STOP:STEP (inclusive) or section.key=V1,V2,... "
                             "(repeatable; default: Table III's grid at Td 0.14 and 0.15)")
    parser.add_argument("--resume", action="store_true", help="reuse the finished chunks in OUT/.chunks")
    parser.add_argument("--threads", type=int, default=1, metavar="N", help="mujoco.rollout threads per worker (default 1)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="local worker processes (default: the CPU count; 0 = run in this process)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="run the chunks on this Dask distributed scheduler")
    parser.add_argument("--chunk", type=int, default=DEFAULT_CHUNK, metavar="N",
                        help=f"grid points per chunk (default {DEFAULT_CHUNK})")
    parser.add_argument("--feedforward", action=argparse.BooleanOptionalAction, default=True,
                        help="add MuJoCo's own inverse-replay torques (mj_inverse of each plan) to the servos; without "
                             "it a PD servo gives no torque at t = 0 and the first ~25 ms of GRF are off (default: on)")
    return parser


# --- chunks -----------------------------------------------------------------------------------
@dataclass
class Job:
    """One chunk: a slice of one group's points (everything a worker needs, picklable)."""

    key: str
    block: str
    group: int
    index: int
    params: dict[str, Any]
    phi10_deg: np.ndarray
    dphi10: np.ndarray
    threads: int = 1
    feedforward: bool = False

    @property
    def filename(self) -> str:
        return f"{self.block}-g{self.group:03d}-c{self.index:04d}-{self.key}.npz"


def chunk_key(params: dict[str, Any], phi10_deg: np.ndarray, dphi10: np.ndarray, feedforward: bool) -> str:
    """Hash of everything a chunk's result depends on (parameters, points, settings, versions)."""
    import mujoco

    blob = json.dumps({"schema": SCHEMA, "params": params, "phi10_deg": np.asarray(phi10_deg).tolist(),
                       "dphi10": np.asarray(dphi10).tolist(), "feedforward": feedforward,
                       "mujoco": mujoco.__version__}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:16]


_LOCAL = threading.local()  # per worker thread: compiled models and rollout pools, reused across chunks


def _replayer(p: Params, ground: str, threads: int):
    from validate.batch_replay import BatchReplay

    cache = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = {}
    key = (json.dumps(p.to_dict(), sort_keys=True, default=str), ground, threads)
    if key not in cache:
        if len(cache) >= 8:
            _, old = cache.popitem()
            old.close()
        cache[key] = BatchReplay(p, ground, threads)
    return cache[key]


def _plan(p: Params, phi10: np.ndarray, dphi10: np.ndarray, t: np.ndarray):
    """plan_batch with failing sub-batches split; returns (stance or None, ok mask, per-point stances)."""
    from leglab.batch import plan_batch

    try:
        stance = plan_batch(p, phi10, dphi10, t)
        ok = np.all(np.isfinite(stance.q), axis=(0, 2)) & np.all(np.isfinite(stance.k), axis=-1)
        return [(np.arange(phi10.size), stance, ok)]
    except PlanError:
        if phi10.size == 1:
            return []
        h = phi10.size // 2
        left = _plan(p, phi10[:h], dphi10[:h], t)
        right = [(idx + h, s, ok) for idx, s, ok in _plan(p, phi10[h:], dphi10[h:], t)]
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
    from leglab import constraints
    from leglab.batch import verdicts
    from validate.replay import sim_times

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
        for idx, stance, ok in parts:
            v = verdicts(p, stance)
            for name in PREDICATES:
                out[f"{f}/plan/{name}_value"][idx] = v[f"{name}_value"]
                out[f"{f}/plan/{name}_pass"][idx] = v[f"{name}_pass"]
            out[f"{f}/plan/all_pass"][idx] = v["all_pass"] & ok
            out[f"{f}/plan/binding"][idx] = np.where(ok, v["binding"], "plan failed")
            out[f"{f}/plan/k_min"][idx], out[f"{f}/plan/k_max"][idx] = v["k_min"], v["k_max"]
            res = constraints.evaluate_arrays(stance.t, stance.dx, stance.z, stance.Ff, stance.Fn, p.plan.mu_s)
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
    from validate.batch_replay import judge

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


def save_chunk(path: Path, result: dict[str, np.ndarray]) -> None:
    """Write a chunk's arrays atomically (temporary file in the same folder, then os.replace)."""
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".npz", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **{k.replace("/", "|"): v for k, v in result.items()})
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_chunk(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        return {k.replace("|", "/"): z[k] for k in z.files}


# --- running the chunks ---------------------------------------------------------------------
def _client(address: str, timeout: str = "30s"):
    """A Dask client for ``address``; an unreachable scheduler is a ConfigError, not a traceback."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise ConfigError("--scheduler needs the optional Dask extra: pip install 'leglab[dask]'") from None
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(f"--scheduler {address!r}: cannot connect ({exc}); allowed: the address of a running "
                          "Dask scheduler, e.g. tcp://127.0.0.1:8786") from None


def _execute(jobs: list[Job], args, on_done: Callable[[Job, dict], None], bar) -> dict[str, Any]:
    """Run jobs locally (in process or a process pool) or on Dask; calls on_done as each finishes."""
    info: dict[str, Any] = {}
    if not jobs:
        return info
    if args.scheduler:
        with _client(args.scheduler) as client:
            from dask.distributed import as_completed as dask_completed

            info["engine"] = "dask.distributed"
            info["dask_workers"] = len(client.scheduler_info().get("workers", {}))
            by_key = {}
            futures = []
            for job in jobs:
                fut = client.submit(run_chunk, job, key=f"leglab-chunk-{job.key}-{job.index}", pure=False)
                by_key[fut.key] = job
                futures.append(fut)
            for fut in dask_completed(futures):
                on_done(by_key[fut.key], fut.result())
                bar.update(by_key[fut.key].phi10_deg.size)
        return info
    workers = args.workers
    if workers == 0 or len(jobs) == 1:
        info["engine"] = "in-process"
        for job in jobs:
            on_done(job, run_chunk(job))
            bar.update(job.phi10_deg.size)
        return info
    import multiprocessing

    info["engine"] = "concurrent.futures.ProcessPoolExecutor"
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(run_chunk, job): job for job in jobs}
        try:
            for fut in as_completed(futures):
                job = futures[fut]
                on_done(job, fut.result())
                bar.update(job.phi10_deg.size)
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise
    return info


# --- the sweep --------------------------------------------------------------------------------
@dataclass
class GroupResult:
    block: str
    group: int
    params: Params
    phi10_deg: np.ndarray
    dphi10: np.ndarray
    axes: dict[str, float]  # non-batched axis values of this group
    data: dict[str, np.ndarray] = field(default_factory=dict)


def make_blocks(base: Params, specs: list[str]):
    from validate.grid import default_blocks, make_block

    return [make_block("grid", base, specs)] if specs else default_blocks(base)


def _check_args(args) -> None:
    if args.threads < 0:
        raise ConfigError(f"--threads {args.threads}: allowed: an integer >= 0")
    if args.workers is not None and args.workers < 0:
        raise ConfigError(f"--workers {args.workers}: allowed: an integer >= 0 (0 = in this process)")
    if args.chunk < 1:
        raise ConfigError(f"--chunk {args.chunk}: allowed: an integer >= 1")
    if args.scheduler:
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            raise ConfigError("--scheduler needs the optional Dask extra: pip install 'leglab[dask]'") from None


def main(args: argparse.Namespace) -> int:
    """Run the sweep described by ``args`` (see :func:`build_parser`); returns the exit status."""
    from tqdm import tqdm

    wall0 = time.perf_counter()
    _check_args(args)
    base = load_params(args.config, args.sets)
    blocks = make_blocks(base, args.grid)  # every spec checked here, before any work or file
    if args.workers is None:
        args.workers = os.cpu_count() or 1
    out = Path(args.out) if args.out else Path("artifacts") / f"sweep-{datetime.now(timezone.utc):%Y%m%dT%H%M%SZ}"
    groups: list[GroupResult] = []
    jobs: list[Job] = []
    for block in blocks:
        other = [a for a in block.axes if a.key not in ("plan.phi10_deg", "plan.dphi10")]
        for gi, (p, phi, dphi) in enumerate(block.groups()):
            axes = {a.key: float(getattr(p, a.key.split(".")[0])[a.key.split(".")[1]]) for a in other}
            groups.append(GroupResult(block.name, gi, p, phi, dphi, axes))
            pd = p.to_dict()
            for ci, start in enumerate(range(0, phi.size, args.chunk)):
                sl = slice(start, start + args.chunk)
                key = chunk_key(pd, phi[sl], dphi[sl], args.feedforward)
                jobs.append(Job(key, block.name, gi, ci, pd, phi[sl].copy(), dphi[sl].copy(), args.threads, args.feedforward))
    n_points = sum(g.phi10_deg.size for g in groups)
    if args.scheduler:  # reach the cluster before any folder exists
        _client(args.scheduler, timeout="10s").close()
    prepare_out_dir(out)
    cache = out / ".chunks"
    cache.mkdir(exist_ok=True)
    results: dict[tuple[str, int, int], dict[str, np.ndarray]] = {}
    todo = []
    for job in jobs:
        path = cache / job.filename
        if args.resume and path.is_file():
            try:
                results[(job.block, job.group, job.index)] = load_chunk(path)
                continue
            except (OSError, ValueError, KeyError):
                pass  # a damaged cache file is recomputed
        todo.append(job)
    resumed = len(jobs) - len(todo)
    quiet = getattr(args, "quiet", False)
    engine = f"Dask scheduler {args.scheduler}" if args.scheduler else (
        "this process" if args.workers == 0 else f"{args.workers} local worker process(es)")
    if not quiet:
        print(f"sweep: {n_points} grid points x formulations {', '.join(FORMULATIONS)}: the plan's Eq. 10 and "
              f"MuJoCo's (forward replay of each plan, toe {' and '.join(GROUNDS)}; {SERVO if not args.feedforward else 'PD + mj_inverse feed-forward'})")
        print(f"sweep: {len(jobs)} chunks of <= {args.chunk} points ({resumed} resumed from {cache}), on {engine}, "
              f"{args.threads} rollout thread(s) each")

    def on_done(job: Job, res: dict[str, np.ndarray]) -> None:
        save_chunk(cache / job.filename, res)
        results[(job.block, job.group, job.index)] = res

    bar = tqdm(total=n_points, initial=sum(results[k]["phi10_deg"].size for k in results), unit="pt",
               desc="sweep", disable=quiet, smoothing=0.1)
    try:
        info = _execute(todo, args, on_done, bar)
    finally:
        bar.close()
    for g in groups:
        parts = [results[(g.block, g.group, j.index)] for j in jobs if (j.block, j.group) == (g.block, g.group)]
        g.data = {k: np.concatenate([np.atleast_1d(pt[k]) for pt in parts]) for k in parts[0] if not k.startswith("timing/")}
    timings = _timings(results, time.perf_counter() - wall0, len(todo), resumed, n_points)
    settings = {"formulations": list(FORMULATIONS), "grounds": list(GROUNDS), "servo": SERVO if not args.feedforward else
                "PD + feed-forward from MuJoCo's mj_inverse of the plan", "feedforward": bool(args.feedforward),
                "threads": args.threads, "workers": args.workers if not args.scheduler else None,
                "scheduler": args.scheduler, "chunk": args.chunk, "chunks": len(jobs), "engine": info.get("engine", "cache"),
                **({"dask_workers": info["dask_workers"]} if "dask_workers" in info else {})}
    with staged_output(out) as stage:
        write_outputs(stage, blocks, groups, base, settings, timings)
    if not quiet:
        for line in summary_lines(groups):
            print(line)
        print(f"wrote {out}/ (sweep.csv, table3.md, heatmap_*.png, sweep.json) in {timings['wall_s']:.1f} s")
    return 0


def _timings(results, wall: float, computed: int, resumed: int, n_points: int) -> dict[str, Any]:
    tot: dict[str, float] = {}
    pids = set()
    for res in results.values():
        for k, v in res.items():
            if k.startswith("timing/") and k != "timing/pid":
                tot[k[len("timing/"):]] = tot.get(k[len("timing/"):], 0.0) + float(v)
        if "timing/pid" in res:
            pids.add(int(res["timing/pid"]))
    return {"wall_s": wall, "chunks_computed": computed, "chunks_resumed": resumed, "points": n_points,
            "points_per_s": n_points / wall if wall > 0 else None,
            "summed_over_chunks_s": tot, "mujoco_steps": int(tot.get("steps", 0)),
            "worker_processes_seen": len(pids),
            "note": "summed_over_chunks_s adds every chunk's own timers (all workers); wall_s is this command's time"}


# --- outputs ---------------------------------------------------------------------------------
def _csv_columns() -> list[str]:
    cols = ["block", "group", "phi10_deg", "dphi10", "formulation", "Td", "te", "s", "mu_s", "other_axes"]
    for src in SOURCES:
        for name in (PREDICATES if src != "contact" else CONTACT_PREDICATES):
            cols += [f"{src}_{name}_value", f"{src}_{name}_pass"]
        cols += [f"{src}_pass", f"{src}_binding", f"{src}_binding_t"]
    return cols + ["plan_k_min", "plan_k_max", "status"]


def write_csv(path: Path, groups: list[GroupResult]) -> None:
    """sweep.csv: one row per grid point and formulation; SI units (rad/s, m, N, N/m), angles in deg."""
    cols = _csv_columns()
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for g in groups:
            plan = g.params.plan
            other = ";".join(f"{k}={v!r}" for k, v in g.axes.items())
            for f in FORMULATIONS:
                d = g.data
                for i in range(g.phi10_deg.size):
                    row = [g.block, g.group, repr(float(g.phi10_deg[i])), repr(float(g.dphi10[i])), f,
                           plan.Td, plan.te, plan.s, plan.mu_s, other]
                    for src in SOURCES:
                        for name in (PREDICATES if src != "contact" else CONTACT_PREDICATES):
                            row += [repr(float(d[f"{f}/{src}/{name}_value"][i])), int(d[f"{f}/{src}/{name}_pass"][i])]
                        row += [int(d[f"{f}/{src}/all_pass"][i]), str(d[f"{f}/{src}/binding"][i]),
                                repr(float(d[f"{f}/{src}/binding_t"][i]))]
                    row += [repr(float(d[f"{f}/plan/k_min"][i])), repr(float(d[f"{f}/plan/k_max"][i])), str(d[f"{f}/status"][i])]
                    w.writerow(row)


def _paper_rows(p: Params) -> dict[float, tuple[float, float]]:
    """Table III's rows (phi10 -> paper's dphi10 range) for this group's (Td, te, s, mu_s), if any."""
    from leglab.tables import TABLE3

    plan = p.plan
    if not np.isclose(plan.mu_s, 0.6):
        return {}
    return {float(phi): rng for td, te, s, phi, rng in TABLE3
            if np.isclose(plan.Td, td) and np.isclose(plan.te, te) and np.isclose(plan.s, s)}


def _ranges(dgrid: np.ndarray, ok: np.ndarray) -> str:
    from leglab.tables import intervals

    iv = intervals(dgrid, ok)
    return ", ".join(f"{dgrid[a]:.2f}..{dgrid[b]:.2f}" for a, b in iv) if iv else "none"


def _rows_by_phi(g: GroupResult):
    """(phi10, index array sorted by dphi10) per phi10 value of the group."""
    for phi in np.unique(g.phi10_deg):
        idx = np.flatnonzero(np.isclose(g.phi10_deg, phi))
        yield float(phi), idx[np.argsort(g.dphi10[idx])]


def survival(g: GroupResult) -> list[dict[str, Any]]:
    """Per Table III row of this group: does each formulation's plan pass MuJoCo inside the paper's range?"""
    paper = _paper_rows(g.params)
    out = []
    for phi, idx in _rows_by_phi(g):
        if phi not in paper:
            continue
        lo, hi = paper[phi]
        d = g.dphi10[idx]
        inside = idx[(d >= lo - 1e-9) & (d <= hi + 1e-9)]
        row: dict[str, Any] = {"block": g.block, "group": g.group, "phi10_deg": phi, "paper": [lo, hi], "n_grid_points": int(inside.size)}
        for f in FORMULATIONS:
            entry = {}
            for src in SOURCES:
                ok = g.data[f"{f}/{src}/all_pass"][inside]
                binds = [b for b in g.data[f"{f}/{src}/binding"][inside] if b]
                common = max(set(binds), key=binds.count) if binds else ""
                bt = g.data[f"{f}/{src}/binding_t"][inside]
                fr = g.data[f"{f}/{src}/friction_value"][inside]
                entry[src] = {"pass_fraction": float(ok.mean()) if ok.size else None, "all_pass": bool(ok.size and ok.all()),
                              "main_binding": common,
                              "median_binding_t": float(np.nanmedian(bt)) if np.isfinite(bt).any() else None,
                              "median_max_friction_ratio": float(np.nanmedian(fr)) if np.isfinite(fr).any() else None}
            entry["survives"] = entry["contact"]["all_pass"]
            row[f] = entry
        out.append(row)
    return out


def _fmt_frac(e: dict[str, Any], when: bool = False) -> str:
    frac = e["pass_fraction"]
    if frac is None:
        return "-"
    s = f"{100 * frac:.0f}%"
    if frac < 1 and e["main_binding"]:
        t = e.get("median_binding_t")
        s += f" ({e['main_binding']}" + (f", t ~ {t:.3f} s" if when and t is not None else "") + ")"
    return s


def render_table3(groups: list[GroupResult], settings: dict[str, Any]) -> str:
    """table3.md: admissible dphi10 ranges per phi10 (paper, plans, MuJoCo) and which paper ranges survive."""
    lines = ["# Table III in physics", "",
             "Admissible initial thigh rates dphi10 [rad/s] per initial thigh angle phi10 [deg]: the ranges of grid points "
             "meeting Eq. 10 (mu_s from the parameters, 0.6 for Table III). **paper**: Table III as printed. **printed plan** / "
             "**consistent plan**: leglab's plan of each formulation judged by Eq. 10 on its own signals. **MuJoCo pinned / "
             "contact (f plan)**: a MuJoCo forward replay of formulation f's plan (servos track phi1, phi2; k(t) drives the "
             "spring; the ankle is passive), Eq. 10 judged on MuJoCo's motion and GRF (momentum balance); on contact ground "
             f"a toe slip over 0.5 mm or a lift-off also fails. Servos: {settings['servo']}.", ""]
    surv_all = []
    for g in groups:
        paper = _paper_rows(g.params)
        plan = g.params.plan
        title = f"## {g.block}" + (f", group {g.group} ({', '.join(f'{k} = {v:g}' for k, v in g.axes.items())})" if g.axes else "")
        lines += [title, "", f"Td = {plan.Td:g} s, te = {plan.te:g} s, s = {plan.s:g}, mu_s = {plan.mu_s:g}; dphi10 grid "
                  f"{g.dphi10.min():g}..{g.dphi10.max():g} rad/s.", ""]
        hdr = ["phi10 [deg]", "paper"] + [f"{f} plan" for f in ("printed", "consistent")] + \
              [f"MuJoCo {gr} ({f} plan)" for f in ("printed", "consistent") for gr in GROUNDS]
        lines += ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
        for phi, idx in _rows_by_phi(g):
            d = g.dphi10[idx]
            pr = paper.get(phi)
            cells = [f"{phi:g}", f"{pr[0]:g}..{pr[1]:g}" if pr else "-"]
            cells += [_ranges(d, g.data[f"{f}/plan/all_pass"][idx]) for f in ("printed", "consistent")]
            cells += [_ranges(d, g.data[f"{f}/{gr}/all_pass"][idx]) for f in ("printed", "consistent") for gr in GROUNDS]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        surv = survival(g)
        surv_all += surv
        if surv:
            lines += ["Inside each paper range: the share of grid points that pass (and, where they do not, the constraint most "
                      "often binding and the median time it is first violated), per formulation's plan and judge. A paper range "
                      "**survives in physics** for a formulation when every grid point inside it passes MuJoCo's contact-ground "
                      "judgement. Points whose MuJoCo replay diverged count as failures (binding 'diverged'; message in "
                      "sweep.csv's status).", ""]
            hdr = ["phi10", "paper", "points"] + [f"{f}: {src}" for f in FORMULATIONS for src in ("plan", "MuJoCo pinned", "MuJoCo contact")] + \
                  [f"survives ({f})" for f in FORMULATIONS]
            lines += ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
            for r in surv:
                cells = [f"{r['phi10_deg']:g}", f"{r['paper'][0]:g}..{r['paper'][1]:g}", str(r["n_grid_points"])]
                cells += [_fmt_frac(r[f][src], when=True) for f in FORMULATIONS for src in SOURCES]
                cells += ["**yes**" if r[f]["survives"] else "no" for f in FORMULATIONS]
                lines.append("| " + " | ".join(cells) + " |")
            lines.append("")
    lines += ["## Conclusion", ""] + conclusion(groups, surv_all) + [""]
    return "\n".join(lines)


def conclusion(groups: list[GroupResult], surv: list[dict[str, Any]]) -> list[str]:
    out = []
    if surv:
        for f in FORMULATIONS:
            ok = [r for r in surv if r[f]["survives"]]
            plan_ok = [r for r in surv if r[f]["plan"]["all_pass"]]
            pinned_ok = [r for r in surv if r[f]["pinned"]["all_pass"]]
            names = ", ".join(f"{r['block']} phi10 {r['phi10_deg']:g}" for r in ok) or "none"
            out.append(f"- **{f}** formulation: its plan meets Eq. 10 over the whole paper range in {len(plan_ok)} of "
                       f"{len(surv)} Table III rows; MuJoCo's replay of that plan passes the whole range with the toe pinned "
                       f"in {len(pinned_ok)}, and on frictional ground in {len(ok)} (surviving: {names}).")
    for f in FORMULATIONS:
        n = sum(g.phi10_deg.size for g in groups)
        npl = sum(int(g.data[f"{f}/plan/all_pass"].sum()) for g in groups)
        nc = sum(int(g.data[f"{f}/contact/all_pass"].sum()) for g in groups)
        npin = sum(int(g.data[f"{f}/pinned/all_pass"].sum()) for g in groups)
        both = sum(int((g.data[f"{f}/plan/all_pass"] & g.data[f"{f}/contact/all_pass"]).sum()) for g in groups)
        bad = sum(int(np.sum(g.data[f"{f}/status"] != "ok")) for g in groups)
        out.append(f"- Whole grid, {f} plans: {npl} of {n} points meet Eq. 10 in the plan, {npin} in MuJoCo pinned, "
                   f"{nc} in MuJoCo on contact ground ({both} in both plan and contact)" + (f"; {bad} points not replayed "
                   f"(plan failed or MuJoCo diverged, see sweep.csv status)" if bad else "") + ".")
    return out


def summary_lines(groups: list[GroupResult]) -> list[str]:
    lines = []
    for g in groups:
        for r in survival(g):
            lines.append(f"{g.block} phi10 {r['phi10_deg']:>4g}: paper {r['paper'][0]:g}..{r['paper'][1]:g}; " + "; ".join(
                f"{f}: plan {_fmt_frac(r[f]['plan'])}, MuJoCo contact {_fmt_frac(r[f]['contact'])}" for f in FORMULATIONS))
    for line in conclusion(groups, []):
        lines.append(line.lstrip("- "))
    return lines


_CATEGORIES = ("plan pass, MuJoCo pass", "plan pass, MuJoCo fail", "plan fail, MuJoCo pass", "plan fail, MuJoCo fail",
               "MuJoCo diverged (counted as fail) / plan failed")
_COLORS = ("#1a9850", "#fdae61", "#74add1", "#d9d9d9", "#000000")


def write_heatmaps(out: Path, groups: list[GroupResult]) -> list[Path]:
    """heatmap_<formulation>.png: phi10 x dphi10, plan verdict x MuJoCo verdict, pinned and contact."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    paths = []
    cmap = ListedColormap(_COLORS)
    for f in FORMULATIONS:
        fig, axes = plt.subplots(len(groups), len(GROUNDS), figsize=(6.5 * len(GROUNDS), 3.2 * len(groups) + 0.8),
                                 squeeze=False, constrained_layout=True)
        for r, g in enumerate(groups):
            phis = np.unique(g.phi10_deg)
            ds = np.unique(g.dphi10)
            pi = np.searchsorted(phis, g.phi10_deg)
            di = np.searchsorted(ds, g.dphi10)
            plan = g.data[f"{f}/plan/all_pass"]
            for c, ground in enumerate(GROUNDS):
                ax = axes[r][c]
                mj = g.data[f"{f}/{ground}/all_pass"]
                cat = np.where(plan, np.where(mj, 0, 1), np.where(mj, 2, 3))
                b = g.data[f"{f}/{ground}/binding"].astype(str)
                cat = np.where((b == "diverged") | (b == "plan failed"), 4, cat)
                img = np.full((phis.size, ds.size), 3)
                img[pi, di] = cat
                extent = (ds[0] - 0.5 * _step(ds), ds[-1] + 0.5 * _step(ds), phis[0] - 0.5 * _step(phis), phis[-1] + 0.5 * _step(phis))
                ax.imshow(img, cmap=cmap, vmin=-0.5, vmax=4.5, aspect="auto", origin="lower", extent=extent, interpolation="nearest")
                for phi, (lo, hi) in _paper_rows(g.params).items():
                    ax.plot([lo, hi], [phi, phi], color="k", lw=1.5)
                    ax.plot([lo, hi], [phi, phi], "|", color="k", ms=6)
                label = f"{g.block}" + (f" g{g.group}" if g.axes else "")
                ax.set_title(f"{f} plan, MuJoCo {ground} ({label})", fontsize=9)
                ax.set_xlabel("dphi10 [rad/s]")
                ax.set_ylabel("phi10 [deg]")
        handles = [Patch(color=c, label=lab) for c, lab in zip(_COLORS, _CATEGORIES)]
        handles.append(plt.Line2D([], [], color="k", lw=1.5, label="paper's Table III range"))
        fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8)
        fig.suptitle(f"Eq. 10: {f} formulation's plan vs MuJoCo's forward replay of it")
        path = out / f"heatmap_{f}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _step(v: np.ndarray) -> float:
    return float(np.min(np.diff(v))) if v.size > 1 else 1.0


def write_outputs(stage: Path, blocks, groups: list[GroupResult], base: Params, settings: dict, timings: dict) -> None:
    import mujoco

    from validate.tolerances import TOE_SLIP_LIMIT

    write_csv(stage / "sweep.csv", groups)
    (stage / "table3.md").write_text(render_table3(groups, settings))
    write_heatmaps(stage, groups)
    surv = [r for g in groups for r in survival(g)]
    grid = [{"name": b.name, "size": b.size, "parameters": b.base.to_dict(),
             "axes": [{"key": a.key, "values": a.values.tolist()} for a in b.axes]} for b in blocks]
    counts = {f: {src: int(sum(int(g.data[f"{f}/{src}/all_pass"].sum()) for g in groups)) for src in SOURCES} for f in FORMULATIONS}
    for f in FORMULATIONS:
        counts[f]["not_replayed"] = int(sum(int(np.sum(g.data[f"{f}/status"] != "ok")) for g in groups))
    doc = {"schema": 1, "command": "python -m validate sweep " + " ".join(sys.argv[2:] if sys.argv[1:2] == ["sweep"] else []),
           "grid": grid, "points": int(sum(g.phi10_deg.size for g in groups)), "parameters": base.to_dict(),
           "settings": {**settings, "mujoco_version": mujoco.__version__, "timestep": base.sim.timestep,
                        "integrator": base.sim.integrator, "toe_slip_limit_m": TOE_SLIP_LIMIT,
                        "grf": "momentum balance: sum of m_b * framelinacc_b over the moving bodies (MuJoCo sensors)",
                        "csv_units": "phi10 deg; dphi10 rad/s; forward_velocity m/s; height_return m; normal_force N; "
                                     "friction -; toe_slip m; toe_contact fraction of samples lifted; k N/m"},
           "timings": timings, "pass_counts": counts, "survival": surv,
           "files": ["sweep.csv", "table3.md"] + [f"heatmap_{f}.png" for f in FORMULATIONS] + ["sweep.json"]}
    write_json(stage / "sweep.json", doc)


__all__ = ["build_parser", "main", "run_chunk", "Job", "FORMULATIONS", "GROUNDS"]
