"""``python -m validate.bench [--only NAME]... [--json FILE]``: the speed figures, measured in one run.

Printed, then written as JSON (default ``artifacts/bench.json``): the headline figures with their goals
(validate/bench/goals.py, the one table of both), the machine, and every benchmark's details. One module per
benchmark, whose docstring says what it measures: planner.py (``planner_batch_vs_loop``), replay.py
(``replay_vs_raw_step``), feedforward.py (``pd_vs_feedforward``), sweep_memory.py (``sweep_points_per_s``,
``peak_memory_mb``), design.py (``design_points_per_s``, ``design_default_wall_s``), stride.py
(``stride_s``, 30 strides of the default gait), gait_search.py (``gait_search_s``) and control.py
(``control_s``, the default control run). The figures are
printed before bench.json is written: minutes of measuring are never lost to a file that cannot be written.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from validate.bench.goals import GOALS, headline

# key under bench.json "details" -> the benchmark's module (validate/bench/<module>.py), in the order they run
BENCHMARKS = {"planner": "planner", "replay": "replay", "pd_vs_feedforward": "feedforward", "sweep_10000": "sweep_memory",
              "design": "design", "stride": "stride", "gait_search": "gait_search",
              "control": "control"}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate.bench",
                                     description=__doc__.split("\n\n")[0].replace("``", ""))
    parser.add_argument("--json", metavar="FILE", default="artifacts/bench.json", help="where to write the figures")
    parser.add_argument("--only", action="append", choices=list(BENCHMARKS), default=None, metavar="NAME",
                        help=f"run only this benchmark (repeatable; one of {', '.join(BENCHMARKS)}; default: all)")
    parser.add_argument("--memory-points", choices=("10000",), default="10000", help=argparse.SUPPRESS)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # deferred, as every import of leglab, MuJoCo or Drake here: --help answers at once
    from leglab.cli import guarded

    return guarded(_run, args)


def check_json(text: str) -> Path:
    """--json FILE checked before any measuring: a path the file system holds, not a folder, whose nearest
    existing folder takes a new file (tried: a test file is created there and removed). Nothing is created."""
    import tempfile

    from leglab.errors import ConfigError
    from leglab.model.inputs import check_path_length, shown

    if str(text) == "":
        raise ConfigError("--json '': an empty path; allowed: a file path")
    check_path_length(text, "--json")
    path = Path(text)
    if path.is_dir():
        raise ConfigError(f"--json {shown(text)}: is a folder; allowed: a file path")
    if path.exists() and not path.is_file():
        raise ConfigError(f"--json {shown(text)}: not a regular file (a device or pipe); allowed: a file path")
    base = path.absolute().parent
    while not base.exists():
        base = base.parent
    if not base.is_dir():
        raise ConfigError(f"--json {shown(text)}: '{base}' is a file, not a folder; allowed: a file path in a writable folder")
    try:
        tempfile.NamedTemporaryFile(dir=path.parent if path.parent.exists() else base, prefix=".bench-check-").close()
    except OSError as exc:
        raise ConfigError(f"--json {shown(text)}: cannot write in '{base}' ({exc.strerror}); allowed: a file path in a "
                          "writable folder") from None
    return path


def _run(args: argparse.Namespace) -> int:
    import mujoco

    from leglab.errors import OutputError
    from leglab.outputs import write_json

    path = check_json(args.json)  # before minutes of measuring
    t_all = time.perf_counter()
    details = {}
    for key, name in BENCHMARKS.items():
        if args.only and key not in args.only:
            continue
        bench = importlib.import_module(f"validate.bench.{name}")
        print(f"bench: {bench.TITLE} ...", flush=True)
        details[key] = bench.measure()
        print(f"  {bench.summary(details[key])}", flush=True)
    figures = headline(details)
    doc = {**figures, "goals": GOALS,
           "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0], "mujoco": mujoco.__version__,
                       "numpy": np.__version__},
           "details": details, "bench_wall_s": time.perf_counter() - t_all}
    # The figures first: minutes of measuring are never lost to a file that cannot be written.
    print(json.dumps(figures, indent=2), flush=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)  # only now: an interrupted bench leaves no new folder
        write_json(tmp, doc)
        os.replace(tmp, path)
    except OSError as exc:
        why = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else (exc.strerror or str(exc))
        raise OutputError(f"cannot write '{path}': {why}; the figures are printed above") from None
    finally:
        tmp.unlink(missing_ok=True)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
