"""``python -m validate design``: search the planner's free parameters for stances that meet Eq. 10
with margin (:mod:`leglab.design.search`), then verify the best 20 and a sample along the feasible
region's boundary in MuJoCo, toe pinned and on frictional ground (the best in Drake too), and
Table III row by row in consistent physics.

Every evaluation and verification runs on :mod:`validate.executors` (``--workers`` local
processes, or a Dask cluster with ``--scheduler``). Writes design.json, region.csv, map_*.png,
design.md and table3_consistent.md (staged: nothing appears unless the whole run completes).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from leglab.cli import plain
from leglab.design.cli import add_design_args, prepare
from leglab.design.report import (
    compute_maps,
    phi2_extrapolation,
    render_md,
    search_summary,
    write_maps,
    write_region_csv,
)
from leglab.design.search import search
from leglab.design.table3 import analyse, longest_run, render_table3
from leglab.errors import ConfigError
from leglab.outputs import staged_output, write_json
from leglab.paper.tables import TABLE3
from validate.design.verify import VerifyJob, row_job, verify_job
from validate.executors import Interrupted, cap_workers, run_jobs
from validate.out_dirs import default_out

N_BEST = 20
N_BOUNDARY = 20


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:

    parser = argparse.ArgumentParser(prog="python -m validate design", description=plain(__doc__.split("\n\n")[0]))
    add_config_args(parser)
    add_design_args(parser)
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="local worker processes (default: the CPU count; 0 = in this process)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="run the jobs on this Dask distributed scheduler")
    parser.add_argument("--no-table3", dest="table3", action="store_false", help="skip table3_consistent.md")
    return parser


def executor_runner(workers: int | None, scheduler: str | None, timings: dict[str, float]):
    """A ``runner(fn, jobs) -> results`` (in order) on validate.executors.run_jobs."""

    def runner(fn, jobs):
        t0 = time.perf_counter()
        results: dict[int, Any] = {}
        indexed = list(enumerate(jobs))
        try:
            info = run_jobs(_Indexed(fn), indexed, lambda job, res: results.__setitem__(job[0], res), workers=workers,
                            scheduler=scheduler, name=lambda job, i: f"leglab-design-{id(jobs)}-{i}")
        except Interrupted as exc:  # a design run keeps no partial results: the jobs that finished are dropped too
            raise Interrupted(exc.kept, exc.abandoned, exc.pending, message=(
                f"interrupted: nothing was written (a design run keeps no partial results; {exc.kept} of "
                f"{len(indexed)} job(s) of this stage had finished)")) from None
        timings.setdefault("engines", {})[info.engine] = timings.get("engines", {}).get(info.engine, 0) + 1
        timings["executor_s"] = timings.get("executor_s", 0.0) + time.perf_counter() - t0
        return [results[i] for i in range(len(indexed))]

    return runner


class _Indexed:
    """fn applied to (index, job) pairs (picklable: fn is a module-level function)."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, ij):
        return self.fn(ij[1])


def _verify(result, args, base_sets: list[str], runner) -> list[dict[str, Any]]:

    best = result.ranked(N_BEST)
    edge = [i for i in result.boundary(N_BOUNDARY, result.seed) if i not in best]
    jobs = [VerifyJob(f"best{r + 1}", args.config, base_sets + result.space.sets(result.x[i]), drake=(r == 0))
            for r, i in enumerate(best)]
    jobs += [VerifyJob(f"boundary{r + 1}", args.config, base_sets + result.space.sets(result.x[i])) for r, i in enumerate(edge)]
    out = runner(verify_job, jobs)
    for rec, i in zip(out, best + edge):
        rec["index"] = int(i)
        rec["search_margin"] = float(result.metrics["margin"][i])
    return out


def _table3_mujoco(rows, result, args, base_sets, runner) -> None:
    """Replay each open row's widest combination over its feasible dphi10 values on frictional ground."""

    jobs, owners = [], []
    for o in rows:
        if not o["open"]:
            continue
        lo, hi = o["range"]
        d = np.unique(np.round(np.concatenate([[lo, hi], np.arange(np.ceil(lo / 0.05) * 0.05, hi, 0.05)]), 6))
        d = d[(d >= lo - 1e-12) & (d <= hi + 1e-12)]
        sets = base_sets + [s for s in result.space.sets(o["_combo"]) if not s.startswith(("plan.phi10_deg=", "plan.dphi10="))]
        jobs.append((args.config, sets, d.tolist(), o["phi10_deg"]))
        owners.append(o)
    for o, r in zip(owners, runner(row_job, jobs)):
        ok = r["mujoco_contact_pass"]
        o["mujoco_checked"] = r["dphi10"].tolist()
        o["mujoco_pass"] = ok.tolist()
        o["mujoco_binding"] = [b for b, k in zip(r["binding"], ok) if not k]
        o["max_slip_mm"] = float(np.nanmax(r["max_slip_mm"])) if np.isfinite(r["max_slip_mm"]).any() else None
        a, b = longest_run(ok)
        o["mujoco_range"] = [float(r["dphi10"][a]), float(r["dphi10"][b - 1])] if b > a else None


def check_workers(workers: int | None) -> None:
    """--workers before any work: >= 0 (0 = this process); a count past the CPUs is capped, and said."""
    if workers is not None and workers < 0:
        raise ConfigError(f"--workers {workers}: allowed: an integer >= 0 (0 = in this process; default the CPU count)")
    _, note = cap_workers(workers, 10**9)
    if note:
        print(f"design: {note}: more processes than CPUs add memory, not speed", file=sys.stderr)


def main(args: argparse.Namespace) -> int:

    wall0 = time.perf_counter()
    check_workers(args.workers)
    base, space, budget, out, say = prepare(args, "validate design", args.out if args.out is not None else default_out("design"))
    timings: dict[str, Any] = {}
    runner = executor_runner(args.workers, args.scheduler, timings)
    with staged_output(out, "validate design", args.overwrite) as stage:
        result = search(space, args.objective, args.seed, budget, runner=runner, progress=say)
        timings.update(result.timings)
        t0 = time.perf_counter()
        say(f"verifying the best {N_BEST} and {N_BOUNDARY} boundary stances in MuJoCo (pinned, frictional ground)")
        verified = _verify(result, args, list(args.sets), runner)
        timings["verify_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        maps = compute_maps(result, runner)
        timings["maps_s"] = time.perf_counter() - t0
        rows: list[dict[str, Any]] = []
        if args.table3:
            t0 = time.perf_counter()
            say("Table III in consistent physics: rows of phi10")
            rows = analyse(result, runner)
            _table3_mujoco(rows, result, args, list(args.sets), runner)
            timings["table3_s"] = time.perf_counter() - t0
        doc = search_summary(result)
        doc["config"] = args.config
        doc["base_sets"] = list(args.sets)
        best_rec = _pick_best(verified)
        doc["best"] = _best_doc(result, best_rec, base)
        doc["verification"] = {"n_verified": len(verified),
                               "n_feasible_physics": int(sum(v.get("feasible_physics", False) for v in verified)),
                               "n_plan_feasible": int(sum(v.get("feasible_plan", False) for v in verified)),
                               "candidates": verified}
        doc["phi2_extrapolation"] = phi2_extrapolation({k: float(v) for k, v in zip(space.keys, result.best_x)},
                                                       base.plan.phi2_coeffs_deg)
        doc["table3_consistent"] = [{k: v for k, v in o.items() if not k.startswith("_")} for o in rows]
        write_region_csv(stage / "region.csv", result)
        maps_paths = write_maps(stage, result, maps, [r for r in TABLE3])
        doc["maps"] = [p.name for p in maps_paths]
        timings["wall_s"] = time.perf_counter() - wall0
        doc["timings"] = timings
        doc["design_points_per_s"] = result.n_search / max(result.timings["search_s"], 1e-9)
        write_json(stage / "design.json", doc)
        (stage / "design.md").write_text(render_md(doc))
        if args.table3:
            (stage / "table3_consistent.md").write_text(render_table3(doc["table3_consistent"], doc))
    print_summary(doc, out, args.table3)
    return 0 if doc["n_feasible"] else 1


def _pick_best(verified: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The best-ranked verified stance that is feasible in physics, else the best-ranked one."""
    best = [v for v in verified if v["label"].startswith("best")]
    ok = [v for v in best if v.get("feasible_physics")]
    return (ok or best or [None])[0]


def _best_doc(result, rec: dict[str, Any] | None, base) -> dict[str, Any]:
    if rec is None:
        return {"sets": None}
    i = rec["index"]
    keys = result.space.keys
    d = {"label": rec["label"], "sets": rec["sets"], "values": {k: float(v) for k, v in zip(keys, result.x[i])},
         "feasible_plan": rec.get("feasible_plan", False), "feasible_physics": rec.get("feasible_physics", False),
         "margins": {k: rec[k] for k in ("plan", "mujoco_pinned", "mujoco_contact", "drake_contact") if k in rec}}
    if "error" in rec:
        d["error"] = rec["error"]
    return d


def print_summary(doc: dict[str, Any], out: Path, table3: bool = True) -> None:
    best = doc["best"]
    print(f"feasible fraction {doc['feasible_fraction']:.4f} of {doc['n_evaluated']} evaluated stances "
          f"(Sobol map: {doc['feasible_fraction_sobol']:.4f}); verified {doc['verification']['n_verified']}, "
          f"{doc['verification']['n_feasible_physics']} feasible in physics")
    if best.get("sets") and best.get("feasible_physics"):
        m = best["margins"]
        print(f"best: plan margin {m['plan']['minimum']:.4f} ({m['plan']['binding']}), MuJoCo contact "
              f"{m['mujoco_contact']['minimum']:.4f} ({m['mujoco_contact']['binding']})")
        print("  --set " + " --set ".join(best["sets"]))
    elif doc["n_feasible"] == 0:
        print(f"no feasible stance found among {doc['n_evaluated']} evaluated; the binding predicates (stances "
              f"each bound): {doc['binding_counts_infeasible']}; region.csv has every point", file=sys.stderr)
    else:
        print("no verified stance meets Eq. 10 on frictional ground in MuJoCo (see design.md)")
    names = ["design.json", "region.csv", "design.md"] + (["table3_consistent.md"] if table3 else []) + ["map_*.png"]
    print(f"wrote {out}/ ({', '.join(names)})")
