"""The planner over a grid of initial states in one vectorized call.

All (phi10, dphi10) points are integrated in one vectorized RK45 (:mod:`leglab.stance.ode`), each point
with its own step sizes (so a point's plan does not depend on its neighbours), and everything
after it is numpy over (grid, time). Chunks bound the memory.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.model.params import Params
from leglab.stance import eq10, feasibility
from leglab.stance.planner import ASSEMBLE_SLICE, Stance, assemble, concat, integrate_phi1


def plan_batch(p: Params, phi10, dphi10, t_eval: np.ndarray) -> Stance:
    """Stances for every (phi10 [rad], dphi10 [rad/s]) pair; arrays shaped (G, N) (q: (3, G, N))."""
    p1, p1d, sol = integrate_phi1(p, phi10, dphi10, t_eval, raise_on_failure=False)
    t = np.asarray(t_eval, float)
    parts = [assemble(p, t, p1[i:i + ASSEMBLE_SLICE], p1d[i:i + ASSEMBLE_SLICE], diagnostics=False)
             for i in range(0, p1.shape[0], ASSEMBLE_SLICE)]
    stance = concat(parts)
    stance.meta["solver"] = {"method": "RK45", "rtol": p.plan.rtol, "atol": p.plan.atol, "nfev": int(sol.nfev.sum()), "failed": sol.failed,
                             "stacked_points": int(np.size(phi10))}
    return stance


def verdicts(p: Params, stance: Stance) -> dict[str, Any]:
    """Eq. 10 per grid point: each predicate's value and pass, all_pass, binding, k range."""
    res = eq10.evaluate_arrays(stance.t, stance.dx, stance.z, stance.Ff, stance.Fn, p.plan.mu_s)
    out: dict[str, Any] = {f"{name}_value": r["value"] for name, r in res.items()}
    out.update({f"{name}_pass": np.asarray(r["pass"]) for name, r in res.items()})
    # A plan whose stiffness is not positive and finite is not realizable by any spring.
    out["k_positive"] = np.all(np.isfinite(stance.k) & (stance.k > 0), axis=-1)
    # A plan with non-finite outputs or a joint below the ground is no stance (leglab.stance.feasibility).
    out["problem"] = feasibility.problems(p, stance)
    out["all_pass"] = eq10.all_pass(res) & out["k_positive"] & (out["problem"] == "")
    out["binding"] = eq10.binding(res)
    out["k_min"] = stance.k.min(axis=-1)
    out["k_max"] = stance.k.max(axis=-1)
    return out


def plan_verdicts(p: Params, phi10, dphi10, t_eval: np.ndarray, chunk: int = 512) -> dict[str, np.ndarray]:
    """:func:`verdicts` over a grid, ``chunk`` points per vectorized solve (memory ~ chunk x N)."""
    phi10, dphi10 = np.broadcast_arrays(np.atleast_1d(phi10), np.atleast_1d(dphi10))
    parts = []
    for i in range(0, phi10.size, chunk):
        stance = plan_batch(p, phi10[i:i + chunk], dphi10[i:i + chunk], t_eval)
        parts.append(verdicts(p, stance))
    return {k: np.concatenate([part[k] for part in parts]) for k in parts[0]}
