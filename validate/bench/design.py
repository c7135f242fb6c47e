"""``design_points_per_s`` and ``design_default_wall_s``: the design search's evaluation rate and the default
design command's wall time.

- ``design_points_per_s``: candidate stances per second of the design search's evaluation (the many-stance
  planner plus the Eq. 10 margins, :class:`leglab.design.search.Evaluator`, chunks of 512) on 4,096 Sobol
  points of the default space, in this process;
- ``design_default_wall_s``: wall time of the default ``python -m validate design`` (>= 100,000 candidates,
  the best 20 and the boundary sample verified in MuJoCo, maps, Table III), default workers, in a subprocess.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import qmc

from leglab.design.search import Budget, Evaluator
from leglab.design.space import parse_space
from leglab.model.params import default_params
from validate.bench.goals import goal

TITLE = "design search (evaluation rate; the default python -m validate design)"


def measure() -> dict[str, Any]:
    """design_points_per_s (in process) and the default design command's wall time (subprocess)."""
    sp = parse_space(default_params(), [])
    lo, hi = np.array(sp.bounds).T
    x = qmc.scale(qmc.Sobol(d=len(lo), scramble=True, seed=1).random_base2(12), lo, hi)
    ev = Evaluator(sp, Budget())
    t0 = time.perf_counter()
    m = ev(x, "bench")
    eval_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "validate", "design", "--out", tmp, "--quiet"], capture_output=True,
                              text=True, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
        wall = time.perf_counter() - t0
        doc = json.loads((Path(tmp) / "design.json").read_text()) if (Path(tmp) / "design.json").is_file() else {}
    return {"points": int(x.shape[0]), "eval_s": eval_s, "points_per_s": x.shape[0] / eval_s,
            "feasible_fraction_sample": float(np.mean(m["margin"] > 0)), "default_wall_s": wall,
            "default_returncode": proc.returncode, "default_n_evaluated": doc.get("n_evaluated"),
            "default_timings": doc.get("timings"), "default_verified": (doc.get("verification") or {}).get("n_verified")}


def summary(res: dict[str, Any]) -> str:
    return (f"design_points_per_s = {res['points_per_s']:.0f}; design_default_wall_s = {res['default_wall_s']:.1f} "
            f"({goal('design_default_wall_s')}; {res['default_n_evaluated']} candidates)")
