"""``gait_search_s``: the wall time of the default ``python -m validate gait`` (the screen of its
default budget in leglab's contact physics, the solve of the best, the outputs written to a
temporary folder), in this process."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Any

from leglab.model.params import default_params
from leglab.stride import search
from validate.bench.goals import goal
from validate.gait.cli import DEFAULT_BUDGET, DEFAULT_SWING_S
from validate.gait.run import run

TITLE = "the default gait search (validate gait)"


def measure() -> dict[str, Any]:
    """gait_search_s [s], with the screen's counts and whether a fixed point was found."""
    p = default_params()
    space = search.default_space(p, DEFAULT_SWING_S)
    workers = min(2, os.cpu_count() or 1)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        res = run(p, DEFAULT_SWING_S, space, DEFAULT_BUDGET, 0, None, workers, Path(tmp) / "gait", False,
                  "python -m validate gait")
        wall = time.perf_counter() - start
    return {"gait_search_s": wall, "budget": DEFAULT_BUDGET, "workers": workers, "periodic": res["periodic"],
            "counts": res["screen"]["counts"]}


def summary(res: dict[str, Any]) -> str:
    return f"gait_search_s = {res['gait_search_s']:.1f} ({goal('gait_search_s')})"
