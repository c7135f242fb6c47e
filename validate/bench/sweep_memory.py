"""``sweep_points_per_s`` and ``peak_memory_mb``: a whole ``python -m validate sweep`` of 10,000 points (both
formulations, plan + MuJoCo pinned + contact per point, default workers) in a subprocess.

Peak memory: the resident memory of the sweep's process tree, sampled from /proc every 0.25 s, beside the
ru_maxrss bound (the parent's plus the workers' times the largest worker's).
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

from validate.bench.goals import goal

TITLE = "a 10,000-point sweep in a subprocess (time, peak memory)"
MEMORY_GRID = ("plan.phi10_deg=37.5:46.5:1", "plan.dphi10=-1.5:1.497:0.003")  # 10 x 1000 = 10,000 points
REPO = Path(__file__).resolve().parents[2]

_MEMORY_SCRIPT = """
import json, resource, sys
from validate.__main__ import main
rc = main(sys.argv[1:])
print("BENCH " + json.dumps({"rc": rc, "self_maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                             "children_maxrss_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))
"""


def tree_rss_kb(root: int) -> int:
    """Resident memory [kB] of a process and all its descendants (from /proc)."""
    parent: dict[int, int] = {}
    rss: dict[int, int] = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = Path(f"/proc/{d}/stat").read_text()
            status = Path(f"/proc/{d}/status").read_text()
        except OSError:
            continue
        parent[int(d)] = int(stat.rsplit(")", 1)[1].split()[1])
        for line in status.splitlines():
            if line.startswith("VmRSS:"):
                rss[int(d)] = int(line.split()[1])
    total, todo = 0, [root]
    seen = set()
    while todo:
        pid = todo.pop()
        if pid in seen:
            continue
        seen.add(pid)
        total += rss.get(pid, 0)
        todo += [c for c, pp in parent.items() if pp == pid]
    return total


def measure(grid=MEMORY_GRID, workers: int | None = None) -> dict[str, Any]:
    """A whole sweep in a subprocess: points/s and peak memory (process tree sampled, ru_maxrss)."""
    with tempfile.TemporaryDirectory(prefix="leglab-bench-") as tmp:
        out = Path(tmp) / "sweep"
        cmd = [sys.executable, "-c", _MEMORY_SCRIPT, "sweep", *sum([["--grid", g] for g in grid], []), "--out", str(out), "--quiet"]
        if workers is not None:
            cmd += ["--workers", str(workers)]
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
        peak = 0
        while proc.poll() is None:
            peak = max(peak, tree_rss_kb(proc.pid))
            time.sleep(0.25)
        wall = time.perf_counter() - t0
        stdout, stderr = proc.communicate()
        if proc.returncode != 0:
            raise RuntimeError(f"bench sweep failed ({proc.returncode}): {stderr[-2000:]}")
        info = json.loads(next(line for line in stdout.splitlines() if line.startswith("BENCH "))[6:])
        doc = json.loads((out / "sweep.json").read_text())
    n = doc["points"]
    workers_used = doc["settings"]["workers"]
    return {"points": n, "grid": list(grid), "workers": workers_used, "threads": doc["settings"]["threads"],
            "wall_s_command": wall, "wall_s_sweep": doc["timings"]["wall_s"], "points_per_s": n / doc["timings"]["wall_s"],
            "peak_tree_rss_mb": peak / 1024, "self_maxrss_mb": info["self_maxrss_kb"] / 1024,
            "largest_worker_maxrss_mb": info["children_maxrss_kb"] / 1024,
            "maxrss_bound_mb": (info["self_maxrss_kb"] + max(1, workers_used or 1) * info["children_maxrss_kb"]) / 1024,
            "timings": doc["timings"]}


def summary(res: dict[str, Any]) -> str:
    return (f"sweep_points_per_s = {res['points_per_s']:.1f}; peak memory {res['peak_tree_rss_mb']:.0f} MB "
            f"({goal('peak_memory_mb')})")
