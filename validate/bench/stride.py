"""``stride_s``: the wall time of the default ``python -m validate stride`` (the gait search, n strides in leglab,
MuJoCo and Drake, the outputs written to a temporary folder), in this process."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from leglab.model.params import default_params
from validate.bench.goals import goal
from validate.stride.run import run

TITLE = "the default 10-stride run (validate stride)"


def measure(n: int = 10) -> dict[str, Any]:
    """stride_s [s], with the gait's periodicity, the strides per route and the engines' own times."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        res = run(default_params(), n, Path(tmp) / "stride")
        wall = time.perf_counter() - start
    return {"stride_s": wall, "strides": n, "periodic": res["periodic"],
            "routes_strides": {k: len(v) for k, v in res["strides"].items()}, "engine_elapsed_s": res["engine_elapsed_s"]}


def summary(res: dict[str, Any]) -> str:
    return f"stride_s = {res['stride_s']:.1f} ({goal('stride_s')})"
