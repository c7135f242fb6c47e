"""``python -m validate [--config FILE] [--set KEY=VALUE]... [--out DIR] [--check]``
``python -m validate sweep ...``, ``python -m validate stride ...`` and ``python -m validate design ...`` (see README.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from leglab.cli import EXIT_DIVERGED, add_config_args, guarded
from validate.out_dirs import default_out


def _add_config_args(parser: argparse.ArgumentParser) -> None:
    add_config_args(parser)
    parser.add_argument("--out", metavar="DIR", help="output folder (default: a new folder under artifacts/)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--overwrite", action="store_true", help="replace the contents of a non-empty --out")


def _cmd_run(args: argparse.Namespace) -> int:
    from leglab.model.params import explicit_keys, load_params, refuse_ignored
    from validate.run import IGNORED_BY_RUN, check_failures, diverged_cases, run

    params = load_params(args.config, args.sets)
    refuse_ignored(explicit_keys(args.config, args.sets), IGNORED_BY_RUN)
    import validate.output.figures  # noqa: F401  (matplotlib)
    import validate.output.record  # noqa: F401  (rerun)
    from validate.engines import ENGINES, replays

    # Import every engine and writer before any output exists: an interrupt (SIGTERM) that lands
    # inside a C extension's import surfaces as SystemError, not as KeyboardInterrupt.
    for engine in ENGINES:
        replays(engine)
    out = Path(args.out) if args.out is not None else default_out("validate")
    cases, _ = run(params, out, progress=not args.quiet, overwrite=args.overwrite)
    from validate.judge.verdict import EXPECTATION_TEXT, short

    print(f"\n{'case':<28} {'expected':<9} {'verdict':<22} worst signal (max err / scale)")
    for c in cases:
        if c.diverged:
            print(f"{c.id:<28} {c.expectation:<9} {'FAIL (diverged)':<22} {c.diverged['message']}")
            continue
        name, s = max(c.signals.items(), key=lambda kv: kv[1]["max_rel_err"])
        print(f"{c.id:<28} {c.expectation:<9} {short(c):<22} {name} {100 * s['max_rel_err']:.3g}%")
    for key in sorted({c.expectation for c in cases}):
        print(f"expected '{key}': {EXPECTATION_TEXT.get(key, key)}")
    print(f"\nwrote {out}/ (metrics.json, report.md, figures/, validation.rrd, config.toml, model_*.xml)")
    failed = check_failures(cases)
    diverged = diverged_cases(cases)
    if diverged:
        print(f"diverged: {', '.join(diverged)} (recorded in metrics.json and report.md as failures)", file=sys.stderr)
        return EXIT_DIVERGED
    if args.check and failed:
        print(f"check failed: cases expected to agree fall outside tolerance: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from validate.sweep.cli import main as sweep_main

    return sweep_main(args)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "design":
        from validate.design.cli import build_parser as design_parser
        from validate.design.cli import main as design_main

        return guarded(design_main, design_parser(_add_config_args).parse_args(argv[1:]))
    if argv and argv[0] == "sweep":
        from validate.sweep.cli import build_parser

        args = build_parser(_add_config_args).parse_args(argv[1:])
        where = f"{args.out}/.chunks" if args.out else "the output folder's .chunks"
        return guarded(_cmd_sweep, args, f"interrupted: finished chunks are kept in {where}; rerun with --resume")
    if argv and argv[0] == "stride":
        from validate.stride.cli import build_parser as stride_parser
        from validate.stride.cli import main as stride_main

        return guarded(stride_main, stride_parser(_add_config_args).parse_args(argv[1:]))
    parser = argparse.ArgumentParser(prog="python -m validate", description=__doc__)
    _add_config_args(parser)
    parser.add_argument("--check", action="store_true",
                        help="exit non-zero when a case expected to agree (consistent) is outside tolerance")
    return guarded(_cmd_run, parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
