"""Which printed terms account for a formulation's disagreement with MuJoCo.

MuJoCo integrates the physics of the chain, i.e. the consistent equations. Along the printed
plan's own states, printed minus consistent generalized forces is the sum of the per-term
differences of :func:`leglab.model.printed.term_comparison` (gravity, GRF, spring; M and C agree).
The observed error (MuJoCo minus plan) of tau1, tau2 and of the ankle row is compared with that
sum, so the report can say how much of the disagreement each printed term explains.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.model import printed
from leglab.model.params import Params
from leglab.stance.planner import Stance

ROWS = ("tau1", "tau2", "ankle")


def term_attribution(p: Params, stance: Stance) -> dict[str, Any]:
    """Per printed term and row: max |printed - consistent| over the plan [N m], and its share."""
    comp = printed.term_comparison(p, stance.q, stance.qd, stance.qdd, stance.k)
    total = sum(c["diff"] for c in comp.values())  # (3, N)
    out: dict[str, Any] = {"terms": {}, "total_max_abs": {}}
    for r, row in enumerate(ROWS):
        denom = float(np.sum(np.abs(total[r]))) or 1.0
        out["total_max_abs"][row] = float(np.max(np.abs(total[r])))
        for name, c in comp.items():
            d = c["diff"][r]
            entry = out["terms"].setdefault(name, {})
            entry[row] = {"max_abs_diff": float(np.max(np.abs(d))),
                          "share": float(np.sum(np.abs(d)) / denom)}
    out["total"] = total
    return out


def explained_fraction(observed: np.ndarray, predicted: np.ndarray) -> float:
    """1 - ||observed - predicted|| / ||observed||: how much of an error the terms explain."""
    norm = float(np.linalg.norm(observed))
    if norm == 0:
        return 1.0
    return float(1.0 - np.linalg.norm(observed - predicted) / norm)


def diagnose_torques(p: Params, stance: Stance, tau_mujoco: dict[str, np.ndarray]) -> dict[str, Any]:
    """Explain MuJoCo's inverse-dynamics torques vs a printed plan's by the printed terms.

    ``tau_mujoco`` has tau1, tau2 (and optionally ankle_residual) from MuJoCo's inverse replay of
    the same motion. The prediction is: MuJoCo - plan = -(printed - consistent).
    """
    attr = term_attribution(p, stance)
    total = attr.pop("total")
    plan_rows = {"tau1": stance.tau1, "tau2": stance.tau2, "ankle": stance.ankle_residual}
    sim_rows = {"tau1": tau_mujoco["tau1"], "tau2": tau_mujoco["tau2"], "ankle": tau_mujoco.get("ankle_residual")}
    attr["explained"] = {}
    for r, row in enumerate(ROWS):
        if sim_rows[row] is None:
            continue
        observed = np.asarray(sim_rows[row]) - np.asarray(plan_rows[row])
        attr["explained"][row] = explained_fraction(observed, -total[r])
    ranked = sorted(attr["terms"], key=lambda n: -max(v["max_abs_diff"] for v in attr["terms"][n].values()))
    attr["ranked_terms"] = [n for n in ranked if max(v["max_abs_diff"] for v in attr["terms"][n].values()) > 0]
    return attr
