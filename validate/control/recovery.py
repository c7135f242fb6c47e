"""How a route's controlled strides came through a disturbance: per-stride deviations from the gait,
the stride from which it stays recovered, the worst deviation, and the fall.

Deviations are relative to the gait's own apex height and forward speed (leglab's fixed point,
the quantity itself, no floor): 100 (route - gait) / |gait| [%].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from validate.judge.tolerances import RECOVERED_PCT

KEYS = ("apex_z_m", "apex_dx_mps")


def deviations(rows: list[dict[str, Any]], gait: dict[str, float]) -> list[dict[str, float]]:
    """Per stride: each key's deviation from the gait [%]."""
    return [{k: 100.0 * (r[k] - gait[k]) / abs(gait[k]) for k in KEYS} for r in rows]


def summary(rows: list[dict[str, Any]], fall: dict[str, Any] | None, gait: dict[str, float], from_stride: int,
            n: int) -> dict[str, Any]:
    """``recovered_at``: the first stride >= from_stride after which every stride to the n-th is
    within RECOVERED_PCT in both keys (None: not within the run, or it fell); ``strides_to_recover``:
    that stride minus from_stride; ``worst_pct``: each key's largest |deviation| from from_stride on;
    ``fall``: the route's, or None."""
    dev = deviations(rows, gait)
    ok = [all(abs(d[k]) <= RECOVERED_PCT for k in KEYS) and np.isfinite(list(d.values())).all() for d in dev]
    recovered = None
    if fall is None and len(rows) == n:
        for i in range(len(ok) - 1, -1, -1):
            if not ok[i] or i + 1 < from_stride:
                break
            recovered = i + 1
    after = [d for r, d in zip(rows, dev) if r["stride"] >= from_stride]
    worst = {k: float(np.nanmax([abs(d[k]) for d in after])) if after else float("nan") for k in KEYS}
    return {"recovered_at": recovered, "strides_to_recover": None if recovered is None else recovered - from_stride,
            "worst_pct": worst, "fall": fall, "strides_run": len(rows), "threshold_pct": RECOVERED_PCT}


def totals(cases: dict[str, Any]) -> dict[str, dict[str, dict[str, Any]]]:
    """Per controller and route, over the cases of control.json: how many runs, how many fell, how many
    recovered, and the names of each."""
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for name, entry in cases.items():
        for mode, per_route in entry["runs"].items():
            for route, run in per_route.items():
                t = out.setdefault(mode, {}).setdefault(route, {"runs": 0, "falls": 0, "recovered": 0, "fell_in": [],
                                                                "recovered_in": []})
                t["runs"] += 1
                if run["summary"]["fall"] is not None:
                    t["falls"] += 1
                    t["fell_in"].append(name)
                if run["summary"]["recovered_at"] is not None:
                    t["recovered"] += 1
                    t["recovered_in"].append(name)
    return out
