"""Command line: ``python -m leglab plan|reproduce|design`` (see README.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from leglab.cli import add_config_args, guarded, plain, run_process
from leglab.design import cli as design_cli
from leglab.model.params import load_params
from leglab.outputs import staged_output
from leglab.stance import plan_io, planner


def _cmd_plan(args: argparse.Namespace) -> int:
    params = load_params(args.config, args.sets)
    with staged_output(args.out, "leglab plan", args.overwrite) as stage:
        stance = planner.plan_stance(params)
        summary = plan_io.write_plan(stage, params, stance)
    verdict = "meets" if summary["all_pass"] else "violates"
    failed = [n for n, r in summary["constraints"].items() if not r["pass"]]
    print(f"plan ({params.plan.formulation}): {verdict} Eq. 10{' (' + ', '.join(failed) + ')' if failed else ''}; "
          f"k in [{summary['k_range'][0]:.1f}, {summary['k_range'][1]:.1f}] N/m; wrote {Path(args.out) / 'plan.csv'}, plan.json")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    # Lazily: the reproduction draws its figures with matplotlib (seconds to import), which plan
    # and design should not pay for at startup.
    from leglab.paper.reproduce import reproduce

    reproduce(args.out, config=args.config, sets=args.sets, overwrite=args.overwrite)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m leglab`` with its subcommands."""
    parser = argparse.ArgumentParser(prog="python -m leglab", description=plain(__doc__))
    sub = parser.add_subparsers(dest="command", required=True)
    plan = sub.add_parser("plan", help="plan one stance and write plan.csv, plan.json")
    add_config_args(plan)
    plan.add_argument("--out", default="artifacts/plan", metavar="DIR", help="output folder (default: %(default)s)")
    plan.add_argument("--overwrite", action="store_true", help="replace the contents of a non-empty --out")
    plan.set_defaults(func=_cmd_plan)
    rep = sub.add_parser("reproduce", help="reproduce the paper's tables and figures")
    add_config_args(rep)
    rep.add_argument("--out", default="artifacts/reproduce", metavar="DIR", help="output folder (default: %(default)s)")
    rep.add_argument("--overwrite", action="store_true", help="replace the contents of a non-empty --out")
    rep.set_defaults(func=_cmd_reproduce)
    des = sub.add_parser("design", help="search stances meeting Eq. 10 with margin (analytic; no physics check)")
    add_config_args(des)
    design_cli.add_design_args(des)
    des.add_argument("--out", default="artifacts/design-plan", metavar="DIR", help="output folder (default: %(default)s)")
    des.add_argument("--overwrite", action="store_true", help="replace the contents of a non-empty --out")
    des.add_argument("--quiet", action="store_true", help="no progress lines")
    des.set_defaults(func=design_cli.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return guarded(args.func, args)


if __name__ == "__main__":
    run_process(main)
