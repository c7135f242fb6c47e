"""Reproductions of the paper's Table II, Table III and the Sec. 3.2 statements on mu_s.

Table II lists Kv = pi^2 Mv / (Td^2 s^2) for 15 excitation cycles Td and 7 differences
t1 = te - Td. The paper gives neither Mv nor the s of each cell, so both are recovered:

- t1 = 0: phi(te) = 0 with Eq. 9 (phi = phi_m (sin wt - s sin(wt/s)), w = pi/Td) reads
  s sin(pi/s) = 0, i.e. s = 1/2 (the only root with one free cycle at most, s >= te/(2 Td)).
  The t1 = 0 column then gives Mv = Kv Td^2 s^2 / pi^2 (mean over its 15 cells).
- t1 > 0: with that Mv each cell implies s = pi sqrt(Mv / Kv) / Td; the implied s is the same
  for every Td of a column (to 1e-5), so it is one number per column, rounded to 3 digits as
  the paper prints s (0.947). That is the reproduction rule; the stated rule phi(te) = 0 is
  tested beside it.

Table III and Sec. 3.2 are searches over initial states (phi10, dphi10) for plans meeting Eq. 10;
they run the planner of :mod:`leglab.stance.planner` batched over the grid (one vectorized RK45, per-point step control).
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from leglab.model import consistent, kinematics
from leglab.model.params import Params
from leglab.stance import deflection, eq10, planner

# --- the paper's numbers, typed in from the paper --------------------------------------------
TABLE2_TD = np.round(np.arange(0.14, 0.2801, 0.01), 3)  # s
TABLE2_T1 = np.round(np.arange(7) * 0.01, 3)  # s, te = Td + t1
TABLE2_KV = np.array([  # Table II, "K [N/m]" (it is Kv = pi^2 Mv / (Td^2 s^2), units N m/rad)
    [129.986, 100.725, 78.843, 62.861, 50.776, 41.868, 36.236],
    [113.232, 87.743, 68.681, 54.758, 44.231, 36.472, 31.565],
    [99.520, 77.118, 60.365, 48.128, 38.875, 32.055, 27.743],
    [88.156, 68.312, 53.472, 42.632, 34.436, 28.395, 24.575],
    [78.633, 60.933, 47.695, 38.027, 30.716, 25.328, 21.920],
    [70.574, 54.687, 42.807, 34.129, 27.568, 22.732, 19.674],
    [63.693, 49.355, 38.633, 30.802, 24.880, 20.515, 17.755],
    [57.771, 44.767, 35.042, 27.938, 22.567, 18.608, 16.105],
    [52.639, 40.790, 31.928, 25.456, 20.562, 16.955, 14.674],
    [48.161, 37.320, 29.212, 23.290, 18.813, 15.513, 13.426],
    [44.231, 34.275, 26.829, 21.390, 17.278, 14.247, 12.330],
    [40.764, 31.587, 24.725, 19.713, 15.923, 13.130, 11.363],
    [37.688, 29.204, 22.860, 18.226, 14.722, 12.139, 10.506],
    [34.948, 27.081, 21.198, 16.901, 13.652, 11.257, 9.742],
    [32.496, 25.181, 19.711, 15.715, 12.694, 10.467, 9.059],
])
# Table III: (Td, te, s, phi10 [deg]) -> paper's dphi10 range [rad/s], mu_s = 0.6.
TABLE3 = [
    (0.14, 0.2, 0.947, 37, (-0.39, 0.06)), (0.14, 0.2, 0.947, 38, (-0.46, 0.22)),
    (0.14, 0.2, 0.947, 39, (-0.54, 0.30)), (0.14, 0.2, 0.947, 40, (-0.62, 0.36)),
    (0.14, 0.2, 0.947, 41, (-0.70, 0.39)), (0.14, 0.2, 0.947, 42, (-0.78, 0.41)),
    (0.14, 0.2, 0.947, 43, (-0.86, 0.42)), (0.14, 0.2, 0.947, 44, (-0.76, 0.39)),
    (0.14, 0.2, 0.947, 45, (-0.58, 0.12)), (0.14, 0.2, 0.947, 46, (-0.48, 0.15)),
    (0.14, 0.2, 0.947, 47, (-0.42, 0.40)),
    (0.15, 0.21, 0.924, 37, (0.14, 0.23)), (0.15, 0.21, 0.924, 38, (0.06, 0.23)),
]
MU_STATEMENTS = {  # Sec. 3.2: mu_s -> the Td (of Table II's grid) that admit a satisfying motion
    0.5: "only Td = 0.14 s", 0.6: "Td < 0.16 s", 0.7: "Td < 0.17 s", 0.8: "Td < 0.19 s",
}
MU_TD_MAX = {0.5: 0.14, 0.6: 0.15, 0.7: 0.16, 0.8: 0.18}  # largest admitted Td on the 0.01 s grid

# Verdict thresholds (one place): relative error of a Table II cell.
TABLE2_TOL = {"reproduced": 0.005, "close": 0.05}
TABLE3_EDGE_TOL = 0.05  # rad/s: both edges within this -> reproduced


def cell_verdict(rel_err: float) -> str:
    """'reproduced' (< 0.5 %), 'close' (< 5 %) or 'not reproduced'."""
    a = abs(rel_err)
    if a < TABLE2_TOL["reproduced"]:
        return "reproduced"
    return "close" if a < TABLE2_TOL["close"] else "not reproduced"


# --- Table II -----------------------------------------------------------------------------
def s_zero_return(Td: float, te: float) -> float:
    """The s of the stated rule phi(te) = 0: the smallest root with s >= te / (2 Td).

    s >= te/(2 Td) means w0 te <= 2 pi: the free motion does not exceed one cycle in the
    stance, as Sec. 3.2 asks. At t1 = 0 this is exactly s = 1/2 (sin(pi/s) = 0).
    """
    s_min = te / (2 * Td)
    roots = deflection.s_for_zero_return(Td, te, s_lo=max(s_min - 0.0123, 0.05), s_hi=0.9999)
    roots = [r for r in roots if r >= s_min - 1e-9]
    return roots[0] if roots else float("nan")


def phi_at_te_deg(Td: float, te: float, s: float, phi_m_deg: float) -> float:
    """phi(te) of Eq. 9 [deg]: what a given s leaves at lift-off (0 under the stated rule)."""
    return float(np.rad2deg(deflection.deflection(te, np.deg2rad(phi_m_deg), Td, s)))


def table2_fit() -> dict[str, Any]:
    """Mv from the t1 = 0 column (s = 1/2) and one s per t1 column (see module docstring)."""
    td = TABLE2_TD[:, None]
    mv_cells = TABLE2_KV[:, 0] * TABLE2_TD**2 * 0.25 / np.pi**2
    mv = float(mv_cells.mean())
    s_cells = np.pi * np.sqrt(mv / TABLE2_KV) / td
    s_col = np.round(s_cells.mean(axis=0), 3)
    return {"Mv": mv, "Mv_spread_rel": float(mv_cells.std() / mv), "s_implied_cells": s_cells,
            "s_column": s_col, "s_column_spread": s_cells.std(axis=0)}


def table2(mv_values: dict[str, float], phi_m_deg: float) -> dict[str, Any]:
    """All 105 cells under each rule. ``mv_values``: label -> Mv [kg m^2] for rules b, c.

    Rules: (a) the table-implied s per column and the fitted Mv (the reproduction rule);
    (b), (c) the same s with the printed / consistent formulation's Mv; (d) the stated rule
    phi(te) = 0 for s, with the fitted Mv.
    """
    fit = table2_fit()
    td = TABLE2_TD[:, None]
    te = td + TABLE2_T1[None, :]
    s_tab = np.broadcast_to(fit["s_column"], TABLE2_KV.shape)
    s_zero = np.array([[s_zero_return(a, b) for b in row] for a, row in zip(TABLE2_TD, te)])
    phi_te = np.array([[phi_at_te_deg(a, b, c, phi_m_deg) for b, c in zip(rt, rs)]
                       for a, rt, rs in zip(TABLE2_TD, te, s_tab)])
    kv = lambda mv, s: np.pi**2 * mv / (td**2 * s**2)  # noqa: E731
    rules = {
        "a_table_s_fitted_Mv": ("table-implied s per t1 column, Mv fitted to the t1 = 0 column", kv(fit["Mv"], s_tab), fit["Mv"]),
        "b_table_s_printed_Mv": ("table-implied s, Mv of the printed formulation", kv(mv_values["printed"], s_tab), mv_values["printed"]),
        "c_table_s_consistent_Mv": ("table-implied s, Mv of the consistent formulation", kv(mv_values["consistent"], s_tab), mv_values["consistent"]),
        "d_zero_return_s_fitted_Mv": ("stated rule phi(te) = 0 for s, fitted Mv", kv(fit["Mv"], s_zero), fit["Mv"]),
    }
    out_rules = {}
    for name, (desc, ours, mv) in rules.items():
        rel = ours / TABLE2_KV - 1
        out_rules[name] = {"description": desc, "Mv": mv, "Kv": ours, "rel_err": rel,
                           "max_abs_rel_err": float(np.nanmax(np.abs(rel))),
                           "mean_abs_rel_err": float(np.nanmean(np.abs(rel))),
                           "verdicts": np.vectorize(cell_verdict)(rel)}
    return {"fit": fit, "s_table": s_tab, "s_zero_return": s_zero, "phi_te_deg_table_s": phi_te,
            "te": te, "rules": out_rules}


# --- batched planning on grids of initial states ----------------------------------------------
def eq10_fields(p: Params, t, p1, p1d) -> dict[str, np.ndarray]:
    """Hip velocity/height and GRF of the plans phi1(t) (..., N): the inputs of Eq. 10.

    The state of :func:`leglab.stance.planner.stance_state` without k and the torques (which Eq. 10
    does not need), so grids stay cheap; checked against the planner in reproduce.
    """
    with np.errstate(all="ignore"):
        state = planner.stance_state(p, t, p1, p1d, with_k=False)
        pos, vel, _ = kinematics.point(kinematics.coefficients(p)["hip"], state.q, state.qd)
        ff, fn = consistent.grf(p, state.q, state.qd, state.qdd)
    return {"dx": vel[0], "z": pos[1], "Ff": ff, "Fn": fn}


def feasibility(p: Params, phi10, dphi10, n_t: int, mu_list) -> dict[str, Any]:
    """Eq. 10 on every (phi10, dphi10) pair (flat arrays), for each mu_s in ``mu_list``.

    Returns per mu_s the pass mask, the binding predicate, and the per-predicate values
    (friction ratio both as |Ff|/Fn, the design's reading, and signed Ff/Fn, Eq. 10 literally).
    """
    t = np.linspace(0.0, p.plan.te, n_t)
    phi10, dphi10 = np.broadcast_arrays(np.asarray(phi10, float).ravel(), np.asarray(dphi10, float).ravel())
    # Each point takes its own RK45 steps, so a failing point leaves the others as they are alone.
    p1, p1d, sol = planner.integrate_phi1(p, phi10, dphi10, t, raise_on_failure=False)
    p1[sol.failed != ""] = p1d[sol.failed != ""] = np.nan  # a failed plan is no plan at any sample
    f = eq10_fields(p, t, p1, p1d)
    finite = np.all(np.isfinite(p1), axis=-1)
    out = {"t": t, "finite": finite, "by_mu": {}}
    for mu in mu_list:
        with np.errstate(all="ignore"):
            r = eq10.evaluate_arrays(t, f["dx"], f["z"], f["Ff"], f["Fn"], mu)
            ok = eq10.all_pass(r) & finite
            signed = np.where(f["Fn"] > 0, f["Ff"] / np.where(f["Fn"] > 0, f["Fn"], 1.0), np.inf).max(axis=-1)
            others = r["forward_velocity"]["pass"] & r["height_return"]["pass"] & r["normal_force"]["pass"]
            ok_signed = others & (signed < mu) & finite
        out["by_mu"][mu] = {"pass": ok, "pass_signed": ok_signed, "binding": eq10.binding(r),
                            "values": {k: v["value"] for k, v in r.items()}, "signed_ratio": signed}
    return out


def intervals(grid: np.ndarray, ok: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [i, j] of consecutive True values of ``ok`` along ``grid``."""
    out, start = [], None
    for i, v in enumerate(ok):
        if v and start is None:
            start = i
        if not v and start is not None:
            out.append((start, i - 1))
            start = None
    if start is not None:
        out.append((start, len(ok) - 1))
    return out


def refine_edges(pass_fn: Callable[[np.ndarray], np.ndarray], inside: np.ndarray, outside: np.ndarray, iters: int) -> np.ndarray:
    """Bisect many edges at once: ``pass_fn(x)`` -> bool array; returns the last passing x."""
    a, b = np.asarray(inside, float).copy(), np.asarray(outside, float).copy()
    for _ in range(iters):
        mid = 0.5 * (a + b)
        ok = pass_fn(mid)
        a = np.where(ok, mid, a)
        b = np.where(ok, b, mid)
    return a


def table3(base: Params, formulation: str, dgrid: np.ndarray, n_t: int, bisect_iters: int, progress=None) -> list[dict[str, Any]]:
    """Table III rows for one formulation: dphi10 ranges meeting Eq. 10 (mu_s = 0.6)."""
    rows = []
    groups: dict[tuple, list] = {}
    for td, te, s, phi10, paper in TABLE3:
        groups.setdefault((td, te, s), []).append((phi10, paper))
    for (td, te, s), items in groups.items():
        p = base.replace(plan={"formulation": formulation, "Td": td, "te": te, "s": s, "mu_s": 0.6})
        phis = np.array([it[0] for it in items], float)
        P, D = np.meshgrid(np.deg2rad(phis), dgrid, indexing="ij")
        res = feasibility(p, P.ravel(), D.ravel(), n_t, [0.6])["by_mu"][0.6]
        ok = res["pass"].reshape(P.shape)
        ok_signed = res["pass_signed"].reshape(P.shape)
        binding = res["binding"].reshape(P.shape)
        # Edges to refine: (row, inside value, outside value, side)
        edges = []
        for i in range(len(items)):
            iv = intervals(dgrid, ok[i])
            for a, b in iv:
                if a > 0:
                    edges.append((i, dgrid[a], dgrid[a - 1], "lo"))
                if b < len(dgrid) - 1:
                    edges.append((i, dgrid[b], dgrid[b + 1], "hi"))
        refined = {}
        if edges and bisect_iters > 0:
            rows_idx = np.array([e[0] for e in edges])

            def pass_fn(x):
                r = feasibility(p, np.deg2rad(phis[rows_idx]), x, n_t, [0.6])["by_mu"][0.6]
                return r["pass"]

            vals = refine_edges(pass_fn, np.array([e[1] for e in edges]), np.array([e[2] for e in edges]), bisect_iters)
            for (i, ins, _, side), v in zip(edges, vals):
                refined[(i, float(ins), side)] = float(v)
        for i, (phi10, paper) in enumerate(items):
            iv = intervals(dgrid, ok[i])
            ranges = [(refined.get((i, float(dgrid[a]), "lo"), float(dgrid[a])),
                       refined.get((i, float(dgrid[b]), "hi"), float(dgrid[b]))) for a, b in iv]
            ivs = intervals(dgrid, ok_signed[i])
            ranges_signed = [(float(dgrid[a]), float(dgrid[b])) for a, b in ivs]
            lo_bind = hi_bind = ""
            if iv:
                a, b = iv[0][0], iv[-1][1]
                lo_bind = str(binding[i, a - 1]) if a > 0 else "grid edge"
                hi_bind = str(binding[i, b + 1]) if b < len(dgrid) - 1 else "grid edge"
            rows.append(_table3_row(formulation, td, te, s, phi10, paper, ranges, ranges_signed, lo_bind, hi_bind,
                                    at_grid_edge=bool(ok[i][0] or ok[i][-1])))
        if progress is not None:
            progress.update(1)
    return rows


def _table3_row(formulation, td, te, s, phi10, paper, ranges, ranges_signed, lo_bind, hi_bind, at_grid_edge):
    lo_p, hi_p = paper
    row: dict[str, Any] = {"formulation": formulation, "Td": td, "te": te, "s": s, "phi10_deg": phi10,
                           "paper": [lo_p, hi_p], "ours": [list(r) for r in ranges],
                           "ours_signed_friction": [list(r) for r in ranges_signed],
                           "binding_below": lo_bind, "binding_above": hi_bind, "touches_grid_edge": at_grid_edge}
    if not ranges:
        row.update(verdict="not reproduced (no dphi10 meets Eq. 10)", overlap=0.0, edge_err=None)
        return row
    lo, hi = ranges[0][0], ranges[-1][1]
    overlap = max(0.0, min(hi, hi_p) - max(lo, lo_p))
    row["overlap"] = overlap
    row["overlap_frac_of_paper"] = overlap / (hi_p - lo_p) if hi_p > lo_p else None
    row["edge_err"] = [lo - lo_p, hi - hi_p]
    if len(ranges) == 1 and abs(lo - lo_p) <= TABLE3_EDGE_TOL and abs(hi - hi_p) <= TABLE3_EDGE_TOL:
        row["verdict"] = "reproduced"
    elif overlap > 0:
        row["verdict"] = "partly (ranges overlap, edges differ)"
    else:
        row["verdict"] = "not reproduced (ranges disjoint)"
    return row


def sec32(base: Params, formulation: str, combos, phi_grid_deg: np.ndarray, dgrid: np.ndarray,
          n_t: int, progress=None) -> dict[str, Any]:
    """For each (Td, te, s) in ``combos`` and each mu_s of Sec. 3.2: does any grid state meet Eq. 10?"""
    mus = sorted(MU_STATEMENTS)
    P, D = np.meshgrid(np.deg2rad(phi_grid_deg), dgrid, indexing="ij")
    per_td = []
    for td, te, s in combos:
        p = base.replace(plan={"formulation": formulation, "Td": float(td), "te": float(te), "s": float(s)})
        res = feasibility(p, P.ravel(), D.ravel(), n_t, mus)
        entry = {"Td": float(td), "te": float(te), "s": float(s), "n_finite": int(res["finite"].sum())}
        for mu in mus:
            r = res["by_mu"][mu]
            ok = r["pass"]
            entry[f"mu_{mu}"] = {"any": bool(ok.any()), "n_pass": int(ok.sum()),
                                 "any_signed_friction": bool(r["pass_signed"].any()),
                                 "min_friction_ratio": float(np.nanmin(r["values"]["friction"]))}
            if ok.any():
                j = int(np.flatnonzero(ok)[np.argmin(r["values"]["friction"][ok])])
                entry[f"mu_{mu}"]["example"] = {"phi10_deg": float(np.rad2deg(P.ravel()[j])), "dphi10": float(D.ravel()[j])}
        per_td.append(entry)
        if progress is not None:
            progress.update(1)
    verdicts = {}
    tds = [float(c[0]) for c in combos]
    for mu in mus:
        ours = [e["Td"] for e in per_td if e[f"mu_{mu}"]["any"]]
        paper = [td for td in tds if td <= MU_TD_MAX[mu] + 1e-9]
        ours_signed = [e["Td"] for e in per_td if e[f"mu_{mu}"]["any_signed_friction"]]
        verdicts[mu] = {"statement": f"mu_s = {mu}: {MU_STATEMENTS[mu]}", "paper_Td": paper, "ours_Td": ours,
                        "ours_Td_signed_friction": ours_signed,
                        "verdict": "agrees" if len(ours) == len(paper) and np.allclose(sorted(ours), paper) else "disagrees"}
    return {"formulation": formulation, "combos": [list(map(float, c)) for c in combos], "per_Td": per_td, "statements": verdicts,
            "grid": {"phi10_deg": [float(phi_grid_deg[0]), float(phi_grid_deg[-1]), len(phi_grid_deg)],
                     "dphi10": [float(dgrid[0]), float(dgrid[-1]), len(dgrid)], "n_t": n_t}}


def zero_return_td(fit: dict[str, Any] | None = None) -> dict[str, Any]:
    """Is each Table II s a phi(te) = 0 root at some Td? Per t1 column, the Td whose root
    s_zero_return(Td, Td + t1) equals the column's s, and the single Td whose roots fit every
    column best (max |Kv error| over the 105 cells, fitted Mv).

    Returns ``td_per_column`` [s] (NaN at t1 = 0, where s = 1/2 for every Td), ``best_td`` [s] and
    ``best_max_rel_err`` [-].
    """
    fit = fit or table2_fit()
    tds = []
    for t1, s in zip(TABLE2_T1, fit["s_column"]):
        if t1 == 0:
            tds.append(float("nan"))
            continue
        tds.append(float(brentq(lambda td: s_zero_return(td, td + t1) - s, 0.14, 0.30, xtol=1e-7)))

    def max_err(td_star: float) -> float:
        s = np.array([s_zero_return(td_star, td_star + t1) for t1 in TABLE2_T1])
        kv = np.pi**2 * fit["Mv"] / (TABLE2_TD[:, None] ** 2 * s[None, :] ** 2)
        return float(np.max(np.abs(kv / TABLE2_KV - 1)))

    best = minimize_scalar(max_err, bounds=(0.14, 0.17), method="bounded", options={"xatol": 1e-6})
    return {"td_per_column": tds, "best_td": float(best.x), "best_max_rel_err": float(best.fun)}
