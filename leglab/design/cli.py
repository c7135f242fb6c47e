"""python -m leglab design: the design search alone (analytic; the physics check is
python -m validate design). Shares its search options with the validate command."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

from leglab.cli import seed
from leglab.design import search
from leglab.design.report import (
    compute_maps,
    phi2_extrapolation,
    render_md,
    search_summary,
    write_maps,
    write_region_csv,
)
from leglab.design.space import AXES, parse_space
from leglab.errors import ConfigError
from leglab.model.defaults import DEFAULTS
from leglab.model.params import explicit_keys, load_params, refuse_ignored
from leglab.outputs import check_out_dir, staged_output, write_json
from leglab.paper.tables import TABLE3
from leglab.stance import margins as mg
from leglab.stance.planner import plan_stance


def add_design_args(parser: argparse.ArgumentParser) -> None:
    """--space, --objective, --seed and the budget options."""
    parser.add_argument("--space", action="append", default=[], metavar="SPEC",
                        help="axis section.key=LOW:HIGH (set or add) or section.key=VALUE (fix); axes: " + ", ".join(AXES))
    parser.add_argument("--objective", default="margin", choices=search.OBJECTIVES, help="what to optimise (default: margin)")
    parser.add_argument("--seed", type=seed, default=0, help="random seed 0 .. 2**32 - 1 (Sobol scramble, evolution); default 0")
    parser.add_argument("--sobol-log2", type=int, default=16, metavar="M", help="2^M Sobol points (default 16)")
    parser.add_argument("--de-popsize", type=int, default=64, metavar="N", help="evolution population per axis (default 64)")
    parser.add_argument("--de-maxiter", type=int, default=100, metavar="N", help="evolution generations (default 100)")
    parser.add_argument("--local-maxfev", type=int, default=100, metavar="N", help="Nelder-Mead evaluations (default 100)")


def ignored_by(command: str) -> dict[str, str]:
    """The settings a design command does not use (key -> why): refused when given, never dropped."""
    why = {"stride": f"{command} plans stances only (no stride)",
           "sim": "python -m leglab design checks the plan alone (no MuJoCo replay; python -m validate design has one)",
           "drake": "python -m leglab design checks the plan alone (no Drake replay; python -m validate design has one)"}
    sections = ("stride",) if command == "validate design" else ("stride", "sim", "drake")
    out = {f"{sec}.{key}": why[sec] for sec in sections for key in DEFAULTS[sec]}
    if command == "validate design":
        out["sim.ground"] = "python -m validate design replays every verified stance on both grounds (pinned, contact)"
    return out


def prepare(args: argparse.Namespace, command: str, out: str | Path):
    """A design command's inputs, all checked before any work: the base parameters, the search
    space, the budget, the output folder (checked, not created) and the progress printer."""
    base = load_params(args.config, args.sets)
    refuse_ignored(explicit_keys(args.config, args.sets), ignored_by(command))
    space = parse_space(base, args.space)
    budget = budget_of(args)
    dest = check_out_dir(out, command, args.overwrite)  # nothing is created yet
    say = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
    return base, space, budget, dest, say


def budget_of(args: argparse.Namespace):
    """The search budget from the command line, range-checked (ConfigError before any work)."""
    for name, lo, hi in (("sobol_log2", 4, 22), ("de_popsize", 5, 10_000), ("de_maxiter", 1, 100_000),
                         ("local_maxfev", 1, 100_000)):
        v = getattr(args, name)
        if not lo <= v <= hi:
            raise ConfigError(f"--{name.replace('_', '-')} = {v}: out of range; allowed: an integer in [{lo}, {hi}]")
    return search.Budget(sobol_log2=args.sobol_log2, de_popsize=args.de_popsize, de_maxiter=args.de_maxiter,
                  local_maxfev=args.local_maxfev)


def plan_best(doc: dict[str, Any], result, config, base_sets: list[str]) -> None:
    """design.json's best (plan only): the --set list and the plan's margins at plan.n_samples."""
    sets = list(base_sets) + result.space.sets(result.best_x)
    p = load_params(config, sets)
    m = mg.stance_metrics(p, plan_stance(p), p.plan.mu_s)
    plan = {n: float(m[f"margin_{n}"]) for n in mg.PREDICATES}
    plan.update({"minimum": float(m["margin"]), "binding": str(m["binding"]), "binding_t": float(m["binding_t"]),
                 "k_min": float(m["k_min"]), "k_max": float(m["k_max"]), "peak_torque": float(m["peak_torque"]),
                 "motor_work": float(m["motor_work"])})
    doc["best"] = {"label": "best1", "sets": sets, "values": dict(zip(result.space.keys, map(float, result.best_x))),
                   "feasible_plan": plan["minimum"] > 0, "feasible_physics": None, "margins": {"plan": plan}}


def run(args: argparse.Namespace) -> int:
    """``python -m leglab design``: search, maps and the best stance's plan margins into ``args.out``."""
    wall = time.perf_counter()
    base, space, budget, out, say = prepare(args, "leglab design", args.out)
    with staged_output(out, "leglab design", args.overwrite) as stage:
        result = search.search(space, args.objective, args.seed, budget, progress=say)
        maps = compute_maps(result, _in_process)
        doc = search_summary(result)
        doc.update({"config": args.config, "base_sets": list(args.sets)})
        plan_best(doc, result, args.config, list(args.sets))
        doc["phi2_extrapolation"] = phi2_extrapolation(doc["best"]["values"], base.plan.phi2_coeffs_deg)
        write_region_csv(stage / "region.csv", result)
        doc["maps"] = [p.name for p in write_maps(stage, result, maps, TABLE3)]
        doc["timings"] = {**result.timings, "wall_s": time.perf_counter() - wall}
        doc["design_points_per_s"] = result.n_search / max(result.timings["search_s"], 1e-9)
        write_json(stage / "design.json", doc)
        (stage / "design.md").write_text(render_md(doc))
    print(f"feasible fraction {doc['feasible_fraction']:.4f} of {doc['n_evaluated']} evaluated stances; best plan margin "
          f"{doc['best']['margins']['plan']['minimum']:+.4f} ({doc['best']['margins']['plan']['binding']}); wrote {out}/")
    if not doc["n_feasible"]:
        print(f"no feasible stance found; the binding predicates (stances each bound): {doc['binding_counts_infeasible']}",
              file=sys.stderr)
        return 1
    return 0


def _in_process(fn, jobs):
    return [fn(j) for j in jobs]
