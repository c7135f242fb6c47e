"""Fingerprints of the main commands' outputs, timings aside: a refactor that keeps behaviour keeps them.

Runs (each into a fresh folder under ``--work``) and hashes:

- ``python -m validate``: metrics.json
- ``python -m validate stride --gait periodic --strides 2``: stride.json
- ``python -m leglab design --seed 0``: design.json
- a small sweep (``--grid plan.phi10_deg=37,40 --grid plan.dphi10=-0.5,0 --workers 0``): sweep.csv

A JSON file is hashed after dropping every key that holds a wall-clock figure (``elapsed_s``,
``timings``, ``*_per_s``, ``wall_s``) and the paths of the run's own folder; sweep.csv is hashed as it is.
The commands are taken from the current working folder's ``python``; run it from two checkouts to compare.

Usage: ``python tools/fingerprint.py [--work DIR] [--only NAME]...``; prints one ``name sha256`` line each.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

RUNS: dict[str, tuple[list[str], str]] = {
    "metrics": (["-m", "validate"], "metrics.json"),
    "stride": (["-m", "validate", "stride", "--gait", "periodic", "--strides", "2"], "stride.json"),
    "design": (["-m", "leglab", "design", "--seed", "0"], "design.json"),
    "sweep": (["-m", "validate", "sweep", "--grid", "plan.phi10_deg=37,40", "--grid", "plan.dphi10=-0.5,0",
               "--grid", "plan.Td=0.14", "--workers", "0"], "sweep.csv"),
}
TIMING_KEYS = {"elapsed_s", "timings", "wall_s", "engine_elapsed_s", "design_points_per_s", "out", "out_dir"}


def _strip(doc: Any) -> Any:
    """The document without its wall-clock figures (recursively)."""
    if isinstance(doc, dict):
        return {k: _strip(v) for k, v in doc.items() if k not in TIMING_KEYS and not k.endswith("_per_s")}
    if isinstance(doc, list):
        return [_strip(v) for v in doc]
    return doc


def digest(path: Path) -> str:
    """sha256 of an output file; JSON canonicalised (sorted keys) without its timings."""
    if path.suffix == ".json":
        text = json.dumps(_strip(json.loads(path.read_text())), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()
    return hashlib.sha256(path.read_bytes()).hexdigest()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--work", type=Path, default=None, help="folder for the runs' outputs (default: a temporary one)")
    ap.add_argument("--only", action="append", choices=sorted(RUNS), help="run only these (repeatable)")
    args = ap.parse_args()
    work = args.work or Path(tempfile.mkdtemp(prefix="leglab-fingerprint-"))
    work.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    for name in args.only or list(RUNS):
        argv, output = RUNS[name]
        out = work / name
        proc = subprocess.run([sys.executable, *argv, "--out", str(out)], env=env, capture_output=True, text=True)
        if proc.returncode not in (0, 1) or not (out / output).exists():
            print(f"{name} FAILED (exit {proc.returncode}): {proc.stderr[-2000:]}", file=sys.stderr)
            return 1
        print(f"{name} {digest(out / output)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
