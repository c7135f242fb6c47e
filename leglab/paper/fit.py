"""Fit of the spring lever l30 to the stiffness ranges of Sec. 4.3.

The paper does not give l30. With the torsional law both formulations put the spring torque
k l30^2 phi into row 3, so the planned k(t) is exactly proportional to 1/l30^2 (the joint motion
does not depend on l30: only the product k l30^2 enters). The fit is least squares in log k over
the four range endpoints of Sec. 4.3:

    min_l30  sum_i (log k_i(l30) - log k_i^paper)^2,
    log k_i(l30) = log k_i(l_ref) - 2 log(l30 / l_ref)
    =>  l30 = l_ref exp(mean_i(log k_i(l_ref) - log k_i^paper) / 2).

The plans are then re-run at the fitted l30 (which also covers the linear law, where the
scaling is only approximate: the fixed point is iterated until it is stable).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.model.params import Params
from leglab.stance.planner import plan_stance

# Sec. 4.3: (label, cases [(phi10 deg, dphi10 rad/s)], paper range [N/m])
SEC43 = [
    ("phi10 in {38, 42} deg, dphi10 = 0.2 rad/s", [(38.0, 0.2), (42.0, 0.2)], (27240.0, 30240.0)),
    ("phi10 = 37 deg, dphi10 = 0 rad/s", [(37.0, 0.0)], (27470.0, 30650.0)),
]
RANGE_TOL = 0.01  # relative error of an endpoint below which a range counts as reproduced


def k_ranges(p: Params) -> list[dict[str, Any]]:
    """The planned k range of each Sec. 4.3 case (union over its initial states) [N/m]."""
    out = []
    for label, cases, paper in SEC43:
        lo, hi, per_case = np.inf, -np.inf, []
        for phi10, dphi10 in cases:
            st = plan_stance(p.replace(plan={"phi10_deg": phi10, "dphi10": dphi10}))
            per_case.append({"phi10_deg": phi10, "dphi10": dphi10, "k_min": float(st.k.min()), "k_max": float(st.k.max())})
            lo, hi = min(lo, float(st.k.min())), max(hi, float(st.k.max()))
        out.append({"case": label, "paper": list(paper), "ours": [lo, hi], "per_initial_state": per_case})
    return out


def _endpoints(ranges) -> tuple[np.ndarray, np.ndarray]:
    ours = np.array([v for r in ranges for v in r["ours"]])
    paper = np.array([v for r in ranges for v in r["paper"]])
    return ours, paper


def spring_term(p: Params) -> str:
    """The spring term the formulation's planner actually uses (what the fit's k means).

    The printed planner does not use ``spring.law``: it has its own term, Eq. 6's M_sq k l30^2
    (phi1 - phi3) with the arm sin(phi1 + phi2) (leglab/model/printed.py).
    """
    if p.plan.formulation == "printed":
        return "printed M_sq (Eq. 6): k l30^2 (phi1 - phi3) x sin(phi1 + phi2) arm; spring.law not used"
    return p.spring.law


def fit_l30(p: Params, max_iter: int = 20) -> dict[str, Any]:
    """Fit l30 for ``p.plan.formulation`` and ``p.spring.law``; return the fit and the ranges."""
    l_ref = float(p.spring.l30)
    ref = k_ranges(p)
    ours, paper = _endpoints(ref)
    l30 = l_ref * float(np.exp(np.mean(np.log(ours) - np.log(paper)) / 2))
    history = [l_ref, l30]
    for _ in range(max_iter):
        ranges = k_ranges(p.replace(spring={"l30": l30}))
        ours, paper = _endpoints(ranges)
        step = float(np.exp(np.mean(np.log(ours) - np.log(paper)) / 2))
        if abs(step - 1) < 1e-9:
            break
        l30 *= step
        history.append(l30)
    resid = np.log(ours) - np.log(paper)
    # Check the 1/l30^2 scaling the closed form rests on (exponent 2 for the torsional law).
    phi10, dphi10 = SEC43[0][1][0]
    k_a = plan_stance(p.replace(plan={"phi10_deg": phi10, "dphi10": dphi10})).k
    k_b = plan_stance(p.replace(spring={"l30": 1.5 * l_ref}, plan={"phi10_deg": phi10, "dphi10": dphi10})).k
    scale_exp = float(np.max(np.abs(np.log(k_a / k_b) / np.log(1.5))))
    for r in ranges:
        rel = np.array(r["ours"]) / np.array(r["paper"]) - 1
        r["rel_err"] = rel.tolist()
        r["verdict"] = "reproduced" if np.all(np.abs(rel) < RANGE_TOL) else ("close" if np.all(np.abs(rel) < 0.05) else "not reproduced")
    return {"formulation": p.plan.formulation, "law": spring_term(p), "l30": l30, "l30_ref": l_ref,
            "ranges_at_ref": ref, "ranges": ranges, "log_residuals": resid.tolist(),
            "rms_rel_residual": float(np.sqrt(np.mean(np.expm1(resid) ** 2))),
            "k_scaling_exponent": scale_exp, "iterations": history,
            "method": "least squares in log k over the 4 endpoints; closed form under k ~ 1/l30^2, "
                      "then re-planned at the fit (fixed point)"}
