"""``python -m validate sweep``: Table III re-judged in physics, over any grid of plan parameters.

For every grid point and formulation (consistent, printed): the plan's Eq. 10 verdict
(:mod:`leglab.stance.grid`, one stacked planner call per chunk) and MuJoCo's verdict on the motion a
forward replay of that plan produces, toe pinned and in frictional contact (slip > 0.5 mm or
lift-off count as failures), with the binding constraint named (:mod:`validate.mujoco.batch_replay`,
``mujoco.rollout``).

The sweep is cut into independent chunks (a chunk = one group's slice of ``--chunk`` points;
a group = one combination of the non-batched grid axes). Chunks run on a local process pool
(``concurrent.futures.ProcessPoolExecutor``, ``--workers``; 0 = in this process) or on a Dask
distributed cluster (``--scheduler ADDRESS``, the optional ``dask`` extra). Each finished chunk
is saved atomically to ``OUT/.chunks/*.npz`` (the file name carries a hash of everything the
chunk depends on), so an interrupted sweep keeps them and ``--resume`` skips them. Every other
output appears only when the whole sweep is complete (:func:`leglab.outputs.staged_output`).

Writes ``sweep.csv``, ``table3.md``, ``heatmap_<formulation>.png`` and ``sweep.json``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from leglab.cli import plain
from leglab.errors import ConfigError
from leglab.model.params import Params, explicit_keys, load_params, refuse_ignored
from leglab.outputs import check_out_dir, prepare_out_dir, staged_output
from validate.executors import Interrupted, cap_workers, dask_client, run_jobs
from validate.out_dirs import default_out
from validate.sweep.compute import (  # noqa: F401
    CONTACT_PREDICATES,
    FORMULATIONS,
    GROUNDS,
    PREDICATES,
    SOURCES,
    GroupResult,
    run_chunk,
)
from validate.sweep.grid import DEFAULT_GRID_FIXES, MAX_POINTS, default_blocks, make_block, parse_axis
from validate.sweep.outputs import write_outputs
from validate.sweep.store import ChunkRejected, Job, chunk_key, load_chunk, lock_store, prepare_store, save_chunk
from validate.sweep.table3 import summary_lines

DEFAULT_CHUNK = 256
SERVO = "PD-only position servos (no feed-forward): ctrl = phi_ref + kv dphi_ref / kp"


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    """The ``python -m validate sweep`` parser (``add_config_args`` adds --config/--set/--out/--quiet)."""
    parser = argparse.ArgumentParser(prog="python -m validate sweep", description=plain(__doc__.split("\n\n")[0]),
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_config_args(parser)
    parser.add_argument("--grid", action="append", default=[], metavar="SPEC",
                        help="grid axis section.key=START:STOP:STEP (inclusive) or section.key=V1,V2,... "
                             "(repeatable; default: Table III's grid at Td 0.14 and 0.15)")
    parser.add_argument("--resume", action="store_true", help="reuse the finished chunks in OUT/.chunks (and replace "
                        "OUT's other files)")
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



# --- the sweep --------------------------------------------------------------------------------
def make_blocks(base: Params, specs: list[str]):

    return [make_block("grid", base, specs)] if specs else default_blocks(base)


MAX_THREADS = 256  # rollout threads per worker, one MjData each: past the CPUs they add memory, not speed


def _check_args(args) -> None:
    if not 0 <= args.threads <= MAX_THREADS:
        raise ConfigError(f"--threads {args.threads}: allowed: an integer 0 .. {MAX_THREADS} (one MjData a thread)")
    if args.workers is not None and args.workers < 0:
        raise ConfigError(f"--workers {args.workers}: allowed: an integer >= 0 (0 = in this process)")
    if not 1 <= args.chunk <= MAX_POINTS:
        raise ConfigError(f"--chunk {args.chunk}: allowed: an integer 1 .. {MAX_POINTS} (a grid's most points)")
    if args.scheduler:
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            raise ConfigError("--scheduler needs the optional Dask extra: pip install 'leglab[dask]'") from None


def _jobs(blocks, args) -> tuple[list[GroupResult], list[Job]]:
    """Groups and their chunks (a chunk never spans two groups)."""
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
    return groups, jobs


def _resume(jobs: list[Job], cache: Path, results: dict, say: Callable[[str], None]) -> list[Job]:
    """Load every usable cached chunk into ``results``; the jobs left to compute (each rejection said)."""
    todo = []
    for job in jobs:
        path = cache / job.filename
        if path.exists():
            try:
                results[(job.block, job.group, job.index)] = load_chunk(path, job)
                continue
            except ChunkRejected as exc:
                say(f"sweep: recomputing chunk {path.name}: {exc}")
        todo.append(job)
    return todo


def _refuse_ignored_settings(args) -> None:
    """An explicit setting the sweep would drop is refused, saying why (never silently ignored)."""

    given = explicit_keys(args.config, args.sets)
    ignored = {"plan.formulation": "the sweep plans with both formulations (consistent and printed)",
               "sim.ground": "the sweep replays on both grounds (pinned and contact)"}
    for spec in args.grid:
        key = parse_axis(spec).key
        ignored[key] = f"--grid {spec!r} sets it at every grid point"
    if not args.grid:
        for key in DEFAULT_GRID_FIXES:
            ignored[key] = ("the default grid (Table III's: Td, te, s = 0.14, 0.2, 0.947 and 0.15, 0.21, 0.924 over "
                            "phi10_deg 37..47, dphi10 -1.5..1.5) fixes it; give --grid axes to sweep at your setting")
    refuse_ignored(given, ignored)


def main(args: argparse.Namespace) -> int:
    """Run the sweep described by ``args`` (see :func:`build_parser`); returns the exit status."""

    wall0 = time.perf_counter()
    _check_args(args)
    base = load_params(args.config, args.sets)
    _refuse_ignored_settings(args)
    blocks = make_blocks(base, args.grid)  # every spec checked here, before any work or file
    out = args.out if args.out is not None else default_out("sweep")
    check_out_dir(out, "validate sweep", args.overwrite, keep=(".chunks",))  # "" refused here, not read as "."
    out = Path(out)
    groups, jobs = _jobs(blocks, args)
    if args.scheduler:  # reach the cluster before any folder exists
        dask_client(args.scheduler, timeout="10s").close()
    created = [d for d in (out, *out.parents) if not d.exists()]
    prepare_out_dir(out)
    cache = prepare_store(out)
    lock = lock_store(cache)
    try:
        return _run(args, out, cache, blocks, groups, jobs, base, wall0)
    except BaseException:
        if not any(cache.glob("*.npz")):  # nothing worth keeping: leave no folder this run made
            shutil.rmtree(cache, ignore_errors=True)
            for d in created:
                try:
                    d.rmdir()
                except OSError:
                    break
        raise
    finally:
        os.close(lock)


def _run(args, out: Path, cache: Path, blocks, groups: list[GroupResult], jobs: list[Job], base: Params,
         wall0: float) -> int:
    """The sweep once its folder and chunk store are held: resume, compute, write."""
    from tqdm import tqdm

    n_points = sum(g.phi10_deg.size for g in groups)
    quiet = getattr(args, "quiet", False)
    say = (lambda msg: None) if quiet else (lambda msg: print(msg, flush=True))
    results: dict[tuple[str, int, int], dict[str, np.ndarray]] = {}
    todo = _resume(jobs, cache, results, lambda msg: print(msg, file=sys.stderr)) if args.resume else list(jobs)
    resumed = len(jobs) - len(todo)

    workers, cap_note = (None, "") if args.scheduler else cap_workers(args.workers, max(1, len(todo)))
    engine = f"Dask scheduler {args.scheduler}" if args.scheduler else (
        "this process" if workers == 0 else f"{workers} local worker process(es)")
    say(f"sweep: {n_points} grid points x formulations {', '.join(FORMULATIONS)}: the plan's Eq. 10 and "
        f"MuJoCo's (forward replay of each plan, toe {' and '.join(GROUNDS)}; "
        f"{SERVO if not args.feedforward else 'PD + mj_inverse feed-forward'})")
    if cap_note:
        print(f"sweep: {cap_note}: more processes than chunks or CPUs add memory, not speed", file=sys.stderr)
    say(f"sweep: {len(jobs)} chunks of <= {args.chunk} points ({resumed} resumed from {cache}), on {engine}, "
        f"{args.threads} rollout thread(s) each")

    def on_done(job: Job, res: dict[str, np.ndarray]) -> None:
        save_chunk(cache / job.filename, res, job)
        results[(job.block, job.group, job.index)] = res

    bar = tqdm(total=n_points, initial=sum(results[k]["phi10_deg"].size for k in results), unit="pt",
               desc="sweep", disable=quiet, smoothing=0.1)
    try:
        info = run_jobs(sys.modules[__name__].run_chunk, todo, on_done, workers=workers, scheduler=args.scheduler,
                        progress=bar.update, weight=lambda job: job.phi10_deg.size,
                        name=lambda job, i: f"leglab-chunk-{job.key}-{job.index}")
    except Interrupted as exc:
        raise Interrupted(exc.kept, exc.abandoned, exc.pending, message=(
            f"interrupted: {exc.kept + resumed} of {len(jobs)} chunks are kept in {cache} ({exc.kept} finished in this "
            f"run{', including those that finished while stopping' if exc.kept else ''}); nothing else was written; "
            "rerun with --resume")) from None
    finally:
        bar.close()
    for g in groups:
        parts = [results[(g.block, g.group, j.index)] for j in jobs if (j.block, j.group) == (g.block, g.group)]
        g.data = {k: np.concatenate([np.atleast_1d(pt[k]) for pt in parts]) for k in parts[0] if not k.startswith("timing/")}
    timings = _timings(results, time.perf_counter() - wall0, len(todo), resumed, n_points)
    settings = {"formulations": list(FORMULATIONS), "grounds": list(GROUNDS), "servo": SERVO if not args.feedforward else
                "PD + feed-forward from MuJoCo's mj_inverse of the plan", "feedforward": bool(args.feedforward),
                "threads": args.threads, "workers": (info.workers if info.workers is not None else workers)
                if not args.scheduler else None, "workers_requested": args.workers,
                "scheduler": args.scheduler, "chunk": args.chunk, "chunks": len(jobs),
                "engine": info.engine if info.engine != "none" else "cache", **info.extra}
    with staged_output(out, "validate sweep", args.overwrite, keep=(".chunks",)) as stage:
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
