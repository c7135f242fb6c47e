"""``stride_s``: the wall time of ``python -m validate stride --gait periodic --strides 30`` (the default
gait's solve, 30 strides in leglab, MuJoCo and Drake, the outputs written to a temporary folder), in
this process."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from validate.bench.goals import goal
from validate.stride.run import run

TITLE = "the default gait's 30-stride run (validate stride --gait periodic --strides 30)"


def measure(n: int = 30) -> dict[str, Any]:
    """stride_s [s], with the gait's periodicity, the strides per route and the engines' own times."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        base, swing, _ = GAITS["periodic"]
        res = run(load_params(None, [], base=base), n, Path(tmp) / "stride", swing_guess=swing)
        wall = time.perf_counter() - start
    return {"stride_s": wall, "strides": n, "periodic": res["periodic"],
            "routes_strides": {k: len(v) for k, v in res["strides"].items()}, "engine_elapsed_s": res["engine_elapsed_s"]}


def summary(res: dict[str, Any]) -> str:
    return f"stride_s = {res['stride_s']:.1f} ({goal('stride_s')})"
