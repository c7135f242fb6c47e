"""``python -m validate [--config FILE] [--set KEY=VALUE]... [--out DIR] [--check]``
``python -m validate sweep ...``, ``python -m validate stride ...`` and ``python -m validate design ...`` (see README.md)."""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from leglab.cli import EXIT_DIVERGED, add_config_args, guarded, plain, run_process
from leglab.outputs import check_out_dir
from validate.out_dirs import default_out


def _add_config_args(parser: argparse.ArgumentParser) -> None:
    add_config_args(parser)
    parser.add_argument("--out", metavar="DIR", help="output folder (default: a new folder under artifacts/)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--overwrite", action="store_true", help="replace the contents of a non-empty --out")


def _cmd_run(args: argparse.Namespace) -> int:
    from leglab.model.params import explicit_keys, load_params, refuse_ignored
    from validate.judge.tolerances import EXPECTED_TO_AGREE
    from validate.run import IGNORED_BY_RUN, check_failures, diverged_cases, run

    params = load_params(args.config, args.sets)
    refuse_ignored(explicit_keys(args.config, args.sets), IGNORED_BY_RUN)
    out = args.out if args.out is not None else default_out("validate")
    check_out_dir(out, "validate", args.overwrite)  # before the imports and the work, not after
    import validate.output.figures  # noqa: F401  (matplotlib)
    import validate.output.record  # noqa: F401  (rerun)
    from validate.engines import ENGINES, replays

    # Import every engine and writer before any output exists: an interrupt (SIGTERM) that lands
    # inside a C extension's import surfaces as SystemError, not as KeyboardInterrupt.
    for engine in ENGINES:
        replays(engine)
    cases, _ = run(params, Path(out), progress=not args.quiet, overwrite=args.overwrite)
    from validate.judge.verdict import EXPECTATION_TEXT, short
    from validate.output.headline import worst

    print(f"\n{'case':<28} {'expected':<9} {'verdict':<22} worst signal (max error / allowed; <= 1 passes)")
    for c in cases:
        if c.diverged:
            print(f"{c.id:<28} {c.expectation:<9} {'FAIL (diverged)':<22} {c.diverged['message']}")
            continue
        print(f"{c.id:<28} {c.expectation:<9} {short(c):<22} {worst(c.signals, c)}")
    for key in sorted({c.expectation for c in cases}):
        print(f"expected '{key}': {EXPECTATION_TEXT.get(key, key)}")
    print(f"\nwrote {out}/ (metrics.json, report.md, figures/, validation.rrd, config.toml, model_*.xml)")
    failed = check_failures(cases)
    diverged = diverged_cases(cases)
    if diverged:
        print(f"diverged: {', '.join(diverged)} (recorded in metrics.json and report.md as failures)", file=sys.stderr)
        return EXIT_DIVERGED
    # A plan expected to agree that the planner refuses is an impossible input, as a divergence is (exit 3,
    # the whole run recorded); the printed formulation's is a finding about that formulation (exit 0).
    refused = [c.id for c in cases if c.impossible and c.formulation in EXPECTED_TO_AGREE]
    if refused:
        print(f"impossible plan: {', '.join(refused)} (recorded in metrics.json and report.md as failures)",
              file=sys.stderr)
        return EXIT_DIVERGED
    if args.check and failed:
        print(f"check failed: cases expected to agree fall outside tolerance: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


# The subcommands: name -> the module with build_parser(add_config_args) and main(args). Imported on use:
# each loads MuJoCo (and its command's own modules), which `python -m validate --help` need not wait for.
SUBCOMMANDS = {"sweep": "validate.sweep.cli", "stride": "validate.stride.cli", "design": "validate.design.cli"}
SUBCOMMANDS["gait"] = "validate.gait.cli"  # the gait search
SUBCOMMANDS["family"] = "validate.family.cli"  # gaits at stated speeds
SUBCOMMANDS["claims"] = "validate.claims.cli"  # the README's numbers against their commands
SUBCOMMANDS["control"] = "validate.control.cli"  # stride-to-stride control under disturbances
SUBCOMMANDS["spring"] = "validate.spring.cli"  # the variable stiffness against fixed springs


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of ``python -m validate`` (command None) or of one of its SUBCOMMANDS."""
    if command is not None:
        return importlib.import_module(SUBCOMMANDS[command]).build_parser(_add_config_args)
    parser = argparse.ArgumentParser(prog="python -m validate", description=plain(__doc__),
                                     epilog=f"subcommands: {', '.join(SUBCOMMANDS)} (python -m validate NAME --help)")
    _add_config_args(parser)
    parser.add_argument("--check", action="store_true",
                        help="exit non-zero when a case expected to agree (consistent) is outside tolerance")
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in SUBCOMMANDS:
        args = build_parser(argv[0]).parse_args(argv[1:])
        interrupted = "interrupted: nothing was written"
        if argv[0] == "sweep":
            where = f"{args.out}/.chunks" if args.out else "the output folder's .chunks"
            interrupted = f"interrupted: finished chunks are kept in {where}; rerun with --resume"
        return guarded(importlib.import_module(SUBCOMMANDS[argv[0]]).main, args, interrupted)
    return guarded(_cmd_run, build_parser().parse_args(argv))


if __name__ == "__main__":
    run_process(main)
