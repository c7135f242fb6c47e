"""``control_s``: the wall time of ``python -m validate control`` at its defaults (every disturbance, the
three controllers, leglab's map, MuJoCo and Drake, 50 strides a run, 2 workers, the outputs written to a
temporary folder), in this process, with each route's summed run time."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stride.disturbances import CASES
from validate.bench.goals import goal
from validate.control.cli import DEFAULT_STRIDES
from validate.control.routes import ROUTES
from validate.control.run import run

TITLE = "the default control run (validate control: every disturbance, both engines, 50 strides)"


def measure(n: int = DEFAULT_STRIDES, workers: int = 2) -> dict[str, Any]:
    """control_s [s], with the runs per route and their summed times."""
    base, swing, _ = GAITS["periodic"]
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        res = run(load_params(None, [], base=base), swing, list(CASES.values()), n, ROUTES, Path(tmp) / "control", workers,
                  False, "python -m validate control", progress=False)
        wall = time.perf_counter() - start
    return {"control_s": wall, "strides": n, "workers": workers, "route_run_s": res["route_run_s"]}


def summary(res: dict[str, Any]) -> str:
    return f"control_s = {res['control_s']:.1f} ({goal('control_s')})"
