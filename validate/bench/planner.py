"""``planner_batch_vs_loop``: grid throughput (points/s) of :func:`leglab.stance.grid.plan_batch` over a loop of
:func:`leglab.stance.planner.plan_stance`, on the same points and the same time grid.

The batch runs as the sweep runs it: one vectorized RK45 (per-point step control) per chunk of 256 points.
The loop is timed on an evenly spaced subsample of the grid and scaled. Headline: the sweep's time grid
(the MuJoCo step times); also on the planner's default samples.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from leglab.model.params import default_params
from leglab.stance.grid import plan_batch
from leglab.stance.planner import assemble, integrate_phi1, plan_stance
from validate.bench.common import grid
from validate.bench.goals import goal
from validate.mujoco.replay import sim_times

TITLE = "planner (batched vs one at a time)"


def measure(n_loop: int = 24, chunk: int = 256) -> dict[str, Any]:
    """Per time grid and formulation: batch and loop times and rates, their ratio, and where one chunk's time goes."""
    out: dict = {}
    for f in ("consistent", "printed"):
        p = default_params().replace(plan={"formulation": f})
        for grid_name, t in (("sweep", sim_times(p)), ("planner_default", np.linspace(0.0, p.plan.te, p.plan.n_samples))):
            P, D = grid()
            t0 = time.perf_counter()
            for i in range(0, P.size, chunk):
                plan_batch(p, np.deg2rad(P[i:i + chunk]), D[i:i + chunk], t)
            batch_s = time.perf_counter() - t0
            t0 = time.perf_counter()  # where the batch's time goes, on one chunk
            p1, p1d, _ = integrate_phi1(p, np.deg2rad(P[:chunk]), D[:chunk], t)
            t1 = time.perf_counter()
            assemble(p, t, p1, p1d)
            t2 = time.perf_counter()
            sub = np.linspace(0, P.size - 1, n_loop).astype(int)
            t0l = time.perf_counter()
            for j in sub:
                plan_stance(p.replace(plan={"phi10_deg": float(P[j]), "dphi10": float(D[j])}), t_eval=t)
            loop_s = time.perf_counter() - t0l
            batch_pps, loop_pps = P.size / batch_s, sub.size / loop_s
            out.setdefault(grid_name, {})[f] = {
                "grid_points": int(P.size), "time_samples": int(t.size), "chunk": chunk, "batch_s": batch_s,
                "batch_points_per_s": batch_pps, "loop_points_timed": int(sub.size), "loop_s": loop_s,
                "loop_points_per_s": loop_pps, "loop_s_scaled_to_grid": loop_s * P.size / sub.size, "ratio": batch_pps / loop_pps,
                "one_chunk_integrate_s": t1 - t0, "one_chunk_assemble_s": t2 - t1}
        for grid_name in out:
            out[grid_name]["ratio"] = float(np.mean([out[grid_name][g]["ratio"] for g in ("consistent", "printed") if g in out[grid_name]]))
    out["ratio"] = out["sweep"]["ratio"]
    out["note"] = ("plan_batch over an 11 x 61 grid in chunks of 256 (as the sweep) vs plan_stance per point on the same time "
                   "grid; the loop is timed on 24 evenly spaced points and scaled; ratio = mean over the two formulations. "
                   "Headline: the sweep's time grid (the 801 MuJoCo step times); also on the planner's default 401 samples. "
                   "The loop is dominated by the scalar solve_ivp (~85 ms/point, independent of the samples), the batch by "
                   "assemble() (numpy over points x samples, ~3 us per point and sample), so the ratio falls as the samples grow.")
    return out


def summary(res: dict[str, Any]) -> str:
    return f"planner_batch_vs_loop = {res['ratio']:.1f} ({goal('planner_batch_vs_loop')})"
