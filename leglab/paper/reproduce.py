"""``python -m leglab reproduce``: the paper's Table II, Table III, Sec. 3.2, Sec. 4.1/4.3 claims
and Figs. 2, 4-7, for both formulations, with a verdict per claim.

Writes into ``out`` (staged: files appear only when the whole run succeeded):

- ``reproduce.json``: every claim (paper value, ours, formulation, verdict) and the full tables;
- ``reproduce.md``: the same for a reader without the code;
- ``table2.csv``, ``table3.csv``, ``sec32.csv``;
- ``fig2_deflection.png``, ``fig4_phi10_dynamics.png``, ``fig5_phi10_drive.png``,
  ``fig6_dphi10_dynamics.png``, ``fig7_dphi10_drive.png`` (the paper's stated numbers drawn in:
  Sec. 4.3 k ranges, the 3.3 deg amplitude, the cases the text calls normal);
- ``table2.png``, ``table3.png``: the paper's Table II cells and Table III ranges beside ours.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Iterable

import numpy as np
from tqdm import tqdm

from leglab.stance import eq10 as constraints

from leglab.paper import figures

from leglab.paper import fit

from leglab.paper import overlays as paper_figures

from leglab.stance import planner

from leglab.paper import tables
from leglab.outputs import check_out_dir, staged_output, write_csv, write_json
from leglab.model.defaults import FORMULATIONS
from leglab.errors import PlanError
from leglab.model.params import Params, load_params

# Search grids (one place). "quick" is for tests: same code paths, tiny grids.
GRIDS: dict[str, dict[str, Any]] = {
    "full": {
        "t3_dphi10": np.round(np.arange(-3.0, 2.0 + 1e-9, 0.01), 3), "t3_nt": 201, "t3_bisect": 6,
        "s32_phi10_deg": np.arange(20.0, 60.0 + 1e-9, 2.0), "s32_dphi10": np.round(np.arange(-3.0, 2.0 + 1e-9, 0.05), 3),
        "s32_nt": 101, "fig_samples": 301,
    },
    "quick": {
        "t3_dphi10": np.round(np.arange(-1.0, 0.5 + 1e-9, 0.1), 3), "t3_nt": 51, "t3_bisect": 0,
        "s32_phi10_deg": np.array([30.0, 40.0]), "s32_dphi10": np.array([-0.5, 0.0, 0.5]), "s32_nt": 41,
        "fig_samples": 81,
    },
}
GRID_SOLVER = {"rtol": 1e-8, "atol": 1e-10}  # grid searches (ranges identical to 1e-10 at 0.01 rad/s)
FIG4_PHI10 = (18.0, 28.0, 38.0, 40.0, 48.0, 58.0, 68.0)  # deg, at dphi10 = 0.2 rad/s
FIG6_DPHI10 = (-1.2, -0.6, 0.0, 0.6, 1.2, 1.8, 2.6)  # rad/s, at phi10 = 37 deg
PAPER_AMPLITUDE_DEG = 3.3
SEC41 = {"Td": 0.14, "te": 0.2, "s": 0.947, "mu_s": 0.6}  # the unified parameters


def _claim(cid: str, claim: str, paper: Any, ours: Any, formulation: str, verdict: str, note: str = "") -> dict[str, Any]:
    return {"id": cid, "claim": claim, "paper": paper, "ours": ours, "formulation": formulation, "verdict": verdict, "note": note}


def _safe_plan(p: Params):
    try:
        return planner.plan_stance(p)
    except PlanError:
        return None


def _eq10(st, mu) -> dict[str, Any]:
    return constraints.evaluate_stance(st, mu)


def reproduce(out: str | Path, config: str | Path | None = None, sets: Iterable[str] = (), quick: bool = False,
              overwrite: bool = False) -> dict[str, Any]:
    """Run every reproduction and write the files listed in the module docstring into ``out``.

    Args:
        out: output folder.
        config, sets: parameter file and ``section.key=value`` overrides (the base of every run;
            the plan keys varied by a reproduction are overridden per run).
        quick: tiny search grids (for tests); the numbers of Table III and Sec. 3.2 are then
            not meaningful.
    Returns:
        The reproduce.json content.
    """
    t_start = time.time()
    base = load_params(config, sets).replace(plan=SEC41)
    check_out_dir(out, "leglab reproduce", overwrite)  # a bad --out fails now, not after the computations
    grid = GRIDS["quick" if quick else "full"]
    forms = {f: base.replace(plan={"formulation": f}) for f in FORMULATIONS}
    bar = tqdm(total=2 + 2 + 2 + 4 + 2 * (15 + 7) + 3, desc="reproduce", unit="step", leave=True)
    claims: list[dict[str, Any]] = []
    report: dict[str, Any] = {"schema": 1, "quick": quick, "base_parameters": base.to_dict()}

    # --- Mv, Table II ------------------------------------------------------------------------
    mv = {f: planner.generalized_mass(p) for f, p in forms.items()}
    t2 = tables.table2(mv, base.plan.phi_m_deg)
    fit2 = t2["fit"]
    leg = base.leg
    j3_match = fit2["Mv"] - (mv["printed"] - leg.J3)
    report["table2_zero_return_td"] = tables.zero_return_td(fit2)
    report["Mv"] = {"table_fit": fit2["Mv"], "table_fit_spread_rel": fit2["Mv_spread_rel"], **mv,
                    "J3_default": leg.J3, "J3_that_matches_table_with_printed": j3_match,
                    "printed_minus_consistent": mv["printed"] - mv["consistent"],
                    "printed_extra_term": "l3 ((m+m1+m2) l3 + m3 (l3-ls3)), from F_q fed by the centroid-theorem GRF"}
    claims.append(_claim("Mv", "generalized mass Mv behind Table II", round(fit2["Mv"], 7),
                         {f: mv[f] for f in FORMULATIONS}, "both",
                         f"printed within {100 * (mv['printed'] / fit2['Mv'] - 1):+.2f} %, consistent {100 * (mv['consistent'] / fit2['Mv'] - 1):+.1f} %",
                         f"Mv fitted to the t1 = 0 column with s = 1/2; the printed value matches exactly with J3 = {j3_match:.3e} kg m^2"))
    for name, rule in t2["rules"].items():
        form = {"b": "printed", "c": "consistent"}.get(name[0], "n/a (Mv fitted)")
        n_rep = int(np.sum(rule["verdicts"] == "reproduced"))
        claims.append(_claim(f"table2_{name}", f"Table II, 105 cells: {rule['description']}", "Table II",
                             {"max_abs_rel_err": rule["max_abs_rel_err"], "mean_abs_rel_err": rule["mean_abs_rel_err"],
                              "cells_reproduced": n_rep},
                             form, f"{n_rep}/105 cells within 0.5 %"))
    bar.update(2)

    # --- default plans, amplitude --------------------------------------------------------------
    defaults = {}
    for f, p in forms.items():
        st = planner.plan_stance(p)
        eq = _eq10(st, p.plan.mu_s)
        # The grid searches use tables.eq10_fields; check it against the planner once.
        fl = tables.eq10_fields(p, st.t, st.q[0], st.qd[0])
        dev = max(float(np.max(np.abs(fl[k] - getattr(st, k)))) for k in ("dx", "z", "Ff", "Fn"))
        amp = float(np.rad2deg(np.max(np.abs(st.phi))))
        defaults[f] = {"constraints": eq, "all_pass": all(r["pass"] for r in eq.values()), "phi_amplitude_deg": amp,
                       "Mv": st.meta["Mv"], "Kv": st.meta["Kv"], "k_range_at_base_l30": [float(st.k.min()), float(st.k.max())],
                       "eq10_fields_max_dev": dev, "ankle_residual_max_abs": float(np.max(np.abs(st.ankle_residual)))}
        if dev > 1e-9 * max(1.0, float(np.max(np.abs(st.Fn)))):
            raise PlanError(f"tables.eq10_fields disagrees with the planner by {dev:g} ({f})")
        claims.append(_claim(f"default_plan_{f}", "default plan (phi10 37 deg, dphi10 0, Sec. 4.1 parameters) meets Eq. 10",
                             "inside Table III (meets Eq. 10)", {k: r["value"] for k, r in eq.items()}, f,
                             "meets Eq. 10" if defaults[f]["all_pass"] else
                             "violates Eq. 10: " + ", ".join(k for k, r in eq.items() if not r["pass"])))
    amp = defaults["printed"]["phi_amplitude_deg"]
    claims.append(_claim("amplitude", "amplitude of the ankle deflection phi (Sec. 4.1)", PAPER_AMPLITUDE_DEG, amp, "both (Eq. 9 only)",
                         "reproduced" if round(amp, 1) == PAPER_AMPLITUDE_DEG else "not reproduced",
                         "max |phi_m (sin wt - s sin(wt/s))| over [0, te], Td 0.14, te 0.2, s 0.947, phi_m 20 deg"))
    report["default_plans"] = defaults
    bar.update(2)

    # --- l30 fits, Sec. 4.3 ranges ----------------------------------------------------------------
    fits = {}
    for f, p in forms.items():
        fits[f] = fit.fit_l30(p)
        for r in fits[f]["ranges"]:
            claims.append(_claim(f"sec43_{f}_{r['case'][:12].replace(' ', '_')}", f"Sec. 4.3 stiffness range, {r['case']}",
                                 r["paper"], r["ours"], f, r["verdict"], f"at the fitted l30 = {fits[f]['l30']:.5f} m"))
        claims.append(_claim(f"l30_{f}", "l30 fitted to the four Sec. 4.3 range endpoints", "not given", fits[f]["l30"], f,
                             f"rms endpoint error {100 * fits[f]['rms_rel_residual']:.2f} %"))
        bar.update(1)
    report["l30_fit"] = fits

    # --- Table III ------------------------------------------------------------------------------
    t3 = {}
    for f, p in forms.items():
        pg = p.replace(plan=GRID_SOLVER)
        t3[f] = tables.table3(pg, f, grid["t3_dphi10"], grid["t3_nt"], grid["t3_bisect"], progress=bar)
        for row in t3[f]:
            claims.append(_claim(f"table3_{f}_Td{row['Td']}_phi{row['phi10_deg']}", f"Table III, Td {row['Td']}, te {row['te']}, s {row['s']}, phi10 {row['phi10_deg']} deg: dphi10 range",
                                 row["paper"], row["ours"], f, row["verdict"]))
    report["table3"] = {"rows": t3, "grid": {"dphi10": [float(grid["t3_dphi10"][0]), float(grid["t3_dphi10"][-1]),
                                                        float(np.diff(grid["t3_dphi10"][:2])[0])],
                                             "n_t": grid["t3_nt"], "bisection_steps": grid["t3_bisect"], "solver": GRID_SOLVER,
                                             "mu_s": 0.6}}

    # --- Sec. 3.2 -------------------------------------------------------------------------------
    # Two readings of "Td admits a satisfying motion": (A) te = Td + 0.06 s (Table III's rows) with
    # Table II's s for t1 = 0.06 (the same for every Td); (B) the stance duration fixed at
    # te = 0.2 s (Sec. 4.1), Td = 0.14..0.20 s, s from Table II's column t1 = 0.2 - Td.
    s_col = float(t2["fit"]["s_column"][-1])
    readings = {
        "A_te_Td_plus_0.06": ("te = Td + 0.06 s, s = %.3f (Table II, t1 = 0.06)" % s_col,
                              [(float(td), float(td) + 0.06, s_col) for td in tables.TABLE2_TD]),
        "B_te_0.2": ("te = 0.2 s, Td = 0.14..0.20 s, s = Table II's s for t1 = 0.2 - Td",
                     [(float(td), 0.2, float(t2["fit"]["s_column"][int(round((0.2 - td) * 100))])) for td in tables.TABLE2_TD if td <= 0.2 + 1e-9]),
    }
    s32 = {}
    for rk, (desc, combos) in readings.items():
        s32[rk] = {"description": desc}
        for f, p in forms.items():
            pg = p.replace(plan=GRID_SOLVER)
            s32[rk][f] = tables.sec32(pg, f, combos, grid["s32_phi10_deg"], grid["s32_dphi10"], grid["s32_nt"], progress=bar)
            for mu, v in s32[rk][f]["statements"].items():
                claims.append(_claim(f"sec32_{rk}_{f}_mu{mu}", f"Sec. 3.2: {v['statement']} ({desc})",
                                     v["paper_Td"], v["ours_Td"], f, v["verdict"]))
    report["sec32"] = s32

    # --- Figures ----------------------------------------------------------------------------------
    fig_files = {}
    with_fit = {f: p.replace(spring={"l30": fits[f]["l30"]}, plan={"n_samples": grid["fig_samples"]}) for f, p in forms.items()}
    # Fig. 2
    s_root = tables.s_zero_return(0.15, 0.21)
    s_vals = sorted({0.6, 0.7, 0.8, 0.9, 0.924, round(s_root, 3), 0.98})
    name = "fig2_deflection.png"
    fig_files["fig2"] = name
    cases4 = {f: [_safe_plan(p.replace(plan={"phi10_deg": v, "dphi10": 0.2})) for v in FIG4_PHI10] for f, p in with_fit.items()}
    cases6 = {f: [_safe_plan(p.replace(plan={"phi10_deg": 37.0, "dphi10": v})) for v in FIG6_DPHI10] for f, p in with_fit.items()}
    bar.update(1)
    fig_pass = {}
    for key, cases, vals, var, paper_ok in (("fig4_5", cases4, FIG4_PHI10, "phi10 [deg]", [38.0, 40.0]),
                                            ("fig6_7", cases6, FIG6_DPHI10, "dphi10 [rad/s]", [0.0])):
        fig_pass[key] = {}
        for f in FORMULATIONS:
            ok = [v for v, st in zip(vals, cases[f]) if st is not None and all(r["pass"] for r in _eq10(st, 0.6).values())]
            failed = [v for v, st in zip(vals, cases[f]) if st is None]
            fig_pass[key][f] = {"meets_eq10": ok, "plan_failed": failed}
            claims.append(_claim(f"{key}_{f}_normal", f"{'Figs. 4-5' if key == 'fig4_5' else 'Figs. 6-7'}: which of {var.split()[0]} = {list(vals)} "
                                 "give a normal motion (inside Table III)", paper_ok, ok, f,
                                 "agrees" if len(ok) == len(paper_ok) and np.allclose(ok, paper_ok) else "disagrees",
                                 "paper: the values inside Table III's ranges"))
    report["figure_cases"] = fig_pass

    stage_ctx = staged_output(out, "leglab reproduce", overwrite)
    with stage_ctx as stage:
        figures.fig2(stage / name, 0.15, 0.21, base.plan.phi_m_deg, s_vals,
                     {"Table III": 0.924, "phi(te)=0": round(s_root, 3)})
        figures.fig_cases(stage / "fig4_phi10_dynamics.png", stage / "fig5_phi10_drive.png", cases4,
                          [f"{v:g} deg" for v in FIG4_PHI10], "phi10",
                          "Fig. 4: dynamics with phi10 varying (dphi10 = 0.2 rad/s; Td 0.14, te 0.2, s 0.947)",
                          "Fig. 5: driven output and variable stiffness with phi10 varying (dphi10 = 0.2 rad/s)", 0.6,
                          paper_k_range=fit.SEC43[0][2], paper_amplitude_deg=PAPER_AMPLITUDE_DEG,
                          paper_normal=["38 deg", "40 deg"])
        figures.fig_cases(stage / "fig6_dphi10_dynamics.png", stage / "fig7_dphi10_drive.png", cases6,
                          [f"{v:g} rad/s" for v in FIG6_DPHI10], "dphi10",
                          "Fig. 6: dynamics with dphi10 varying (phi10 = 37 deg; Td 0.14, te 0.2, s 0.947)",
                          "Fig. 7: driven output and variable stiffness with dphi10 varying (phi10 = 37 deg)", 0.6,
                          paper_k_range=fit.SEC43[1][2], paper_amplitude_deg=PAPER_AMPLITUDE_DEG, paper_normal=["0 rad/s"])
        paper_figures.table2_figure(stage / "table2.png", t2, mv)
        paper_figures.table3_figure(stage / "table3.png", t3)
        fig_files.update({"fig4": "fig4_phi10_dynamics.png", "fig5": "fig5_phi10_drive.png",
                          "fig6": "fig6_dphi10_dynamics.png", "fig7": "fig7_dphi10_drive.png",
                          "table2": "table2.png", "table3": "table3.png"})
        bar.update(1)
        report["figures"] = fig_files
        report["table2"] = _table2_json(t2)
        report["claims"] = claims
        report["runtime_s"] = time.time() - t_start
        _write_tables(stage, t2, t3, s32)
        write_json(stage / "reproduce.json", report)
        (stage / "reproduce.md").write_text(_markdown(report, t2, t3, s32, fits, defaults, grid, s_col, s_root))
        bar.update(1)
    bar.close()
    n_ok = sum(c["verdict"].startswith(("reproduced", "agrees", "meets")) for c in claims)
    print(f"reproduce: {len(claims)} claims ({n_ok} reproduced/agree), {time.time() - t_start:.0f} s; "
          f"wrote {Path(out) / 'reproduce.md'}, reproduce.json, tables and {len(fig_files)} figures")
    return report


# --- output helpers ---------------------------------------------------------------------------
def _table2_json(t2) -> dict[str, Any]:
    cells = []
    for i, td in enumerate(tables.TABLE2_TD):
        for j, t1 in enumerate(tables.TABLE2_T1):
            cell = {"Td": float(td), "t1": float(t1), "te": float(td + t1), "paper": float(tables.TABLE2_KV[i, j]),
                    "s_table": float(t2["s_table"][i, j]), "s_implied": float(t2["fit"]["s_implied_cells"][i, j]),
                    "s_zero_return": float(t2["s_zero_return"][i, j]), "phi_te_deg_with_table_s": float(t2["phi_te_deg_table_s"][i, j])}
            for name, r in t2["rules"].items():
                cell[name] = {"ours": float(r["Kv"][i, j]), "rel_err": float(r["rel_err"][i, j]), "verdict": str(r["verdicts"][i, j])}
            cells.append(cell)
    return {"units": "Kv [N m/rad] (the paper's header says N/m)", "s_column": t2["fit"]["s_column"].tolist(),
            "rules": {k: {kk: v[kk] for kk in ("description", "Mv", "max_abs_rel_err", "mean_abs_rel_err")} for k, v in t2["rules"].items()},
            "reproduction_rule": "a_table_s_fitted_Mv", "cells": cells}


def _write_tables(stage: Path, t2, t3, s32) -> None:
    td = np.repeat(tables.TABLE2_TD, 7)
    t1 = np.tile(tables.TABLE2_T1, 15)
    cols = {"Td": td, "t1": t1, "paper_Kv": tables.TABLE2_KV.ravel(), "s_table": t2["s_table"].ravel(),
            "s_zero_return": t2["s_zero_return"].ravel(), "phi_te_deg_table_s": t2["phi_te_deg_table_s"].ravel()}
    for name, r in t2["rules"].items():
        cols[f"{name}_Kv"] = r["Kv"].ravel()
        cols[f"{name}_rel_err"] = r["rel_err"].ravel()
    write_csv(stage / "table2.csv", cols)
    lines = ["formulation,Td,te,s,phi10_deg,paper_lo,paper_hi,ours_lo,ours_hi,n_intervals,verdict"]
    for f, rows in t3.items():
        for r in rows:
            lo = r["ours"][0][0] if r["ours"] else ""
            hi = r["ours"][-1][1] if r["ours"] else ""
            lines.append(f"{f},{r['Td']},{r['te']},{r['s']},{r['phi10_deg']},{r['paper'][0]},{r['paper'][1]},{lo},{hi},{len(r['ours'])},\"{r['verdict']}\"")
    (stage / "table3.csv").write_text("\n".join(lines) + "\n")
    lines = ["reading,formulation,Td,te,s,mu_s,any_state_meets_eq10,n_pass,min_friction_ratio"]
    for rk, reading in s32.items():
        for f in FORMULATIONS:
            for e in reading[f]["per_Td"]:
                for mu in sorted(tables.MU_STATEMENTS):
                    v = e[f"mu_{mu}"]
                    lines.append(f"{rk},{f},{e['Td']},{e['te']:.3f},{e['s']},{mu},{v['any']},{v['n_pass']},{v['min_friction_ratio']:.4f}")
    (stage / "sec32.csv").write_text("\n".join(lines) + "\n")


def _tds(tds) -> str:
    return "{" + ", ".join(f"{t:.2f}" for t in tds) + "}" if tds else "none"


def _fmt_ranges(rs) -> str:
    if not rs:
        return "none"
    return " and ".join(f"{a:+.3f}~{b:+.3f}" for a, b in rs)


def _markdown(report, t2, t3, s32, fits, defaults, grid, s_col, s_root) -> str:
    mv = report["Mv"]
    L: list[str] = []
    a = L.append
    a("# Reproduction of the paper's tables and figures\n")
    a("Paper: *Dynamics analysis and planning for a specific leg model with a variable stiffness element*. "
      "Generated by `python -m leglab reproduce`" + (" **in quick mode (tiny grids: Table III and Sec. 3.2 numbers are not meaningful)**" if report["quick"] else "")
      + f" in {report['runtime_s']:.0f} s. Every number below is also in `reproduce.json` (claims: paper value, ours, formulation, verdict).\n")
    a("Two formulations are compared throughout: **printed** (Eq. 1-6 exactly as printed, GRF from the centroid theorem fed into F_q) "
      "and **consistent** (equations of motion of the toe-rooted chain derived from first principles). "
      "Leg parameters: Table I; J_i = m_i l_i^2/12 (slender rods, not given by the paper).\n")

    a("## Summary of verdicts\n")
    a("| claim | paper | printed | consistent |\n|---|---|---|---|")
    rule = t2["rules"]
    a(f"| Table II (105 cells), Kv = pi^2 Mv/(Td^2 s^2) with the table-implied s | Table II | max error {100 * rule['b_table_s_printed_Mv']['max_abs_rel_err']:.2f} % (Mv {mv['printed']:.6f}) | "
      f"max error {100 * rule['c_table_s_consistent_Mv']['max_abs_rel_err']:.1f} % (Mv {mv['consistent']:.6f}) |")
    a(f"| Table II with the stated rule phi(te) = 0 for s | Table II | max error {100 * rule['d_zero_return_s_fitted_Mv']['max_abs_rel_err']:.1f} % (fitted Mv) | same |")
    t3v = {f: sum(r["verdict"] == "reproduced" for r in t3[f]) for f in FORMULATIONS}
    t3o = {f: sum(r["verdict"].startswith("partly") for r in t3[f]) for f in FORMULATIONS}
    a(f"| Table III (13 rows, dphi10 ranges meeting Eq. 10) | 13 ranges | {t3v['printed']} reproduced, {t3o['printed']} overlap only | "
      f"{t3v['consistent']} reproduced, {t3o['consistent']} overlap only |")
    for rk, reading in s32.items():
        for mu in sorted(tables.MU_STATEMENTS):
            vp, vc = reading["printed"]["statements"][mu], reading["consistent"]["statements"][mu]
            a(f"| Sec. 3.2 mu_s = {mu}: {tables.MU_STATEMENTS[mu]}, reading {rk[0]} | Td in {_tds(vp['paper_Td'])} | {vp['verdict']}: {_tds(vp['ours_Td'])} | {vc['verdict']}: {_tds(vc['ours_Td'])} |")
    a(f"| deflection amplitude (Sec. 4.1) | 3.3 deg | {defaults['printed']['phi_amplitude_deg']:.3f} deg | {defaults['consistent']['phi_amplitude_deg']:.3f} deg |")
    for i, (label, _, paper) in enumerate(fit.SEC43):
        rp, rc = fits["printed"]["ranges"][i], fits["consistent"]["ranges"][i]
        a(f"| Sec. 4.3 k range, {label} | {paper[0] / 1e3:.2f}-{paper[1] / 1e3:.2f} kN/m | {rp['ours'][0] / 1e3:.2f}-{rp['ours'][1] / 1e3:.2f} ({rp['verdict']}) | "
          f"{rc['ours'][0] / 1e3:.2f}-{rc['ours'][1] / 1e3:.2f} ({rc['verdict']}) |")
    a(f"| fitted l30 | not given | {fits['printed']['l30']:.5f} m | {fits['consistent']['l30']:.5f} m |")
    dp, dc = defaults["printed"], defaults["consistent"]
    fmt_eq = lambda d: ("meets" if d["all_pass"] else "violates") + " (max abs(Ff)/Fn {:.3f}, abs(z(te) - z(0)) {:.4f} m)".format(  # noqa: E731
        d["constraints"]["friction"]["value"], d["constraints"]["height_return"]["value"])
    a(f"| default plan (phi10 37 deg, dphi10 0) meets Eq. 10 | inside Table III | {fmt_eq(dp)} | {fmt_eq(dc)} |")
    for key, lab in (("fig4_5", "Figs. 4-5: phi10 values giving normal motion"), ("fig6_7", "Figs. 6-7: dphi10 values giving normal motion")):
        paper = [38.0, 40.0] if key == "fig4_5" else [0.0]
        fp = report["figure_cases"][key]
        a(f"| {lab} | {paper} (inside Table III) | {fp['printed']['meets_eq10']} | {fp['consistent']['meets_eq10']} |")
    a("")

    a("## Table II: how Mv and s were obtained\n")
    fit2 = t2["fit"]
    a("Table II prints Kv = pi^2 Mv / (Td^2 s^2) but neither Mv nor s. The stated rule (Sec. 3.1-3.2) is that the deflection "
      "returns to zero at lift-off, phi(te) = 0, with Eq. 9 from rest: phi(t) = phi_m (sin wt - s sin(wt/s)), w = pi/Td.\n")
    a(f"1. **t1 = 0** (te = Td): phi(te) = -phi_m s sin(pi/s) = 0 gives s = 1/2 (the root with at most one free cycle, s >= te/(2 Td)). "
      f"With s = 1/2 the t1 = 0 column gives **Mv = {fit2['Mv']:.7f} kg m^2** (spread over its 15 cells {100 * fit2['Mv_spread_rel']:.4f} %).")
    a("2. **t1 > 0**: with that Mv every cell implies s = pi sqrt(Mv/Kv)/Td. The implied s is the same for every Td of a column "
      f"(std over Td at most {fit2['s_column_spread'].max():.1e}), so Table II uses **one s per t1 column**, independent of Td: "
      + ", ".join(f"t1 = {t:.2f}: s = {s:.3f}" for t, s in zip(tables.TABLE2_T1, fit2["s_column"])) + ".")
    ztd = report["table2_zero_return_td"]
    a(f"3. **The stated rule phi(te) = 0 does not give these s** except at t1 = 0: its root depends on Td (table below, rule d). "
      "One s per column, reused for every Td, holds; \"computed at one Td\" does not: the Td at which each column's s is the phi(te) = 0 root drifts, "
      + ", ".join(f"t1 = {t:.2f}: {td:.4f} s" for t, td in zip(tables.TABLE2_T1[1:], ztd["td_per_column"][1:]))
      + f", and the best single Td ({ztd['best_td']:.4f} s, roots reused for every Td) still leaves {100 * ztd['best_max_rel_err']:.1f} % max error over the 105 cells "
      "(fitted Mv). How the paper chose each column's s is not recoverable from the table. With the table's s, phi(te) is not zero: "
      f"e.g. {t2['phi_te_deg_table_s'][0, 6]:+.3f} deg at Td 0.14, te 0.2, s 0.947 and {t2['phi_te_deg_table_s'][14, 6]:+.3f} deg at Td 0.28, te 0.34.")
    a(f"4. Table III uses s = 0.924 for Td 0.15, te 0.21, but Table II's column t1 = 0.06 has s = {s_col:.3f} and phi(te) = 0 gives s = {s_root:.4f} there: the tables disagree with each other.")
    a(f"5. **Mv and the formulations.** Consistent Mv = M33 = J3 + (m+m1+m2) l3^2 + m3 (l3-ls3)^2 = {mv['consistent']:.6f} kg m^2. "
      f"Printed Mv = {mv['printed']:.6f} kg m^2: the GRF term F_q (Eq. 5), fed by the centroid-theorem GRF, adds {mv['printed_minus_consistent']:.6f} = l3 ((m+m1+m2) l3 + m3 (l3-ls3)). "
      f"The printed Mv is within {100 * (mv['printed'] / fit2['Mv'] - 1):+.2f} % of the table's and matches it exactly with J3 = {mv['J3_that_matches_table_with_printed']:.3e} kg m^2 "
      f"(instead of m3 l3^2/12 = {mv['J3_default']:.3e}). **Table II was computed with the printed formulation's Mv.**\n")
    a("Relative error (ours / paper - 1) over the 105 cells:\n")
    a("| rule | Mv [kg m^2] | max abs error | mean abs error | cells within 0.5 % |\n|---|---|---|---|---|")
    for name, r in rule.items():
        a(f"| ({name[0]}) {r['description']} | {r['Mv']:.7f} | {100 * r['max_abs_rel_err']:.4f} % | {100 * r['mean_abs_rel_err']:.4f} % | {int(np.sum(r['verdicts'] == 'reproduced'))}/105 |")
    a("\nRule (a) has 7 fitted numbers (Mv, 6 s) for 105 cells; its residual is the 3-digit rounding of the printed s and Kv. "
      "Rule (b) has none fitted beyond s. Verdict per cell: reproduced < 0.5 %, close < 5 %.\n")
    a("Per cell, rule (b) (printed Mv, table s): ours [N m/rad] and relative error; then the s the stated rule phi(te) = 0 gives and rule (d)'s error.\n")
    a("| Td \\ t1 | " + " | ".join(f"{t:.2f}" for t in tables.TABLE2_T1) + " |")
    a("|---|" + "---|" * 7)
    rb, rd = rule["b_table_s_printed_Mv"], rule["d_zero_return_s_fitted_Mv"]
    for i, td in enumerate(tables.TABLE2_TD):
        a(f"| {td:.2f} | " + " | ".join(f"{tables.TABLE2_KV[i, j]:.3f} / {rb['Kv'][i, j]:.3f} ({100 * rb['rel_err'][i, j]:+.2f} %)" for j in range(7)) + " |")
    a("\nStated rule phi(te) = 0: s per cell (error of Kv with the fitted Mv):\n")
    a("| Td \\ t1 | " + " | ".join(f"{t:.2f}" for t in tables.TABLE2_T1) + " |")
    a("|---|" + "---|" * 7)
    for i, td in enumerate(tables.TABLE2_TD):
        a(f"| {td:.2f} | " + " | ".join(f"{t2['s_zero_return'][i, j]:.4f} ({100 * rd['rel_err'][i, j]:+.1f} %)" for j in range(7)) + " |")
    a("\nphi(te) [deg] left by the table's s (phi_m = 20 deg):\n")
    a("| Td \\ t1 | " + " | ".join(f"{t:.2f}" for t in tables.TABLE2_T1) + " |")
    a("|---|" + "---|" * 7)
    for i, td in enumerate(tables.TABLE2_TD):
        a(f"| {td:.2f} | " + " | ".join(f"{t2['phi_te_deg_table_s'][i, j]:+.3f}" for j in range(7)) + " |")
    a("")

    g3 = report["table3"]["grid"]
    a("## Table III: dphi10 ranges meeting Eq. 10 (mu_s = 0.6)\n")
    a(f"Search grid: dphi10 from {g3['dphi10'][0]} to {g3['dphi10'][1]} rad/s in steps of {g3['dphi10'][2]:.2f}, each edge then refined by "
      f"{g3['bisection_steps']} bisection steps (to {g3['dphi10'][2] / 2 ** g3['bisection_steps']:.4f} rad/s); Eq. 10 judged on {g3['n_t']} samples over [0, te]; "
      f"RK45 rtol {GRID_SOLVER['rtol']}, atol {GRID_SOLVER['atol']}. Friction as max |Ff|/Fn < mu_s (the Eq. 10 literal, signed max Ff/Fn, is given in reproduce.json). "
      "Body point: the hip (rack mass m). Verdict: reproduced if both edges are within "
      f"{tables.TABLE3_EDGE_TOL} rad/s; 'partly' if the ranges overlap. 'binding' names the Eq. 10 predicate violated first just outside our range.\n")
    a("| Td | te | s | phi10 [deg] | paper | printed | edge errors lo, hi | overlap (of paper's width) | binding below/above | verdict | consistent | verdict | consistent, signed Ff/Fn |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for rp, rc in zip(t3["printed"], t3["consistent"]):
        ee = f"{rp['edge_err'][0]:+.3f}, {rp['edge_err'][1]:+.3f}" if rp.get("edge_err") else "-"
        ov = f"{rp['overlap']:.3f} ({100 * rp['overlap_frac_of_paper']:.0f} %)" if rp.get("overlap_frac_of_paper") is not None else "0"
        a(f"| {rp['Td']} | {rp['te']} | {rp['s']} | {rp['phi10_deg']} | {rp['paper'][0]:+.2f}~{rp['paper'][1]:+.2f} | {_fmt_ranges(rp['ours'])} | {ee} | {ov} | "
          f"{rp['binding_below'] or '-'} / {rp['binding_above'] or '-'} | {rp['verdict']} | {_fmt_ranges(rc['ours'])} | {rc['verdict']} | {_fmt_ranges(rc['ours_signed_friction'])} |")
    rows = [r for r in t3["printed"] if r["Td"] == 0.14]
    widths = [(r["phi10_deg"], (r["ours"][-1][1] - r["ours"][0][0]) if r["ours"] else 0.0, r["ours"][-1][1] if r["ours"] else None) for r in rows]
    a("\nShape at Td 0.14 (printed): range width by phi10 " + ", ".join(f"{p}: {w:.2f}" for p, w, _ in widths)
      + " rad/s (paper: " + ", ".join(f"{r['phi10_deg']}: {r['paper'][1] - r['paper'][0]:.2f}" for r in rows) + "); upper edges "
      + ", ".join(f"{p}: {h:+.3f}" if h is not None else f"{p}: -" for p, _, h in widths) + " (paper: " + ", ".join(f"{r['paper'][1]:+.2f}" for r in rows) + ").")
    cf = defaults["consistent"]["constraints"]["friction"]
    a(f"\nThe consistent formulation violates the friction condition on the whole grid: at t = 0 (phi = phi' = phi'' = 0) the GRF follows from the state alone, "
      f"and its |Ff|/Fn exceeds 0.6 (e.g. {cf['value']:.3f} at the default plan, first violated at t = {cf['first_violation_t']}).\n")

    a("## Sec. 3.2: which mu_s admits which Td\n")
    gs = s32["A_te_Td_plus_0.06"]["printed"]["grid"]
    a("The paper does not say which te and s go with each Td in this statement, so two readings are tested: "
      "**A**: te = Td + 0.06 s (as in Table III's rows) with Table II's s for t1 = 0.06 (the same for every Td, as Table II has it; Table III's 0.924 at Td 0.15 is not used), Td = 0.14..0.28 s; "
      "**B**: the stance duration fixed at te = 0.2 s (Sec. 4.1), Td = 0.14..0.20 s, s = Table II's s for t1 = 0.2 - Td. "
      f"A Td is admitted if any (phi10, dphi10) on the grid phi10 = {gs['phi10_deg'][0]:g}..{gs['phi10_deg'][1]:g} deg ({gs['phi10_deg'][2]} values), "
      f"dphi10 = {gs['dphi10'][0]:g}..{gs['dphi10'][1]:g} rad/s ({gs['dphi10'][2]} values) meets Eq. 10 ({gs['n_t']} time samples, friction as max |Ff|/Fn; "
      "'signed' = the Eq. 10 literal max Ff/Fn).\n")
    for rk, reading in s32.items():
        a(f"**Reading {rk[0]}** ({reading['description']}):\n")
        a("| mu_s | statement | paper Td | printed Td | verdict | consistent Td | verdict | consistent Td, signed friction |\n|---|---|---|---|---|---|---|---|")
        for mu in sorted(tables.MU_STATEMENTS):
            vp, vc = reading["printed"]["statements"][mu], reading["consistent"]["statements"][mu]
            a(f"| {mu} | {tables.MU_STATEMENTS[mu]} | {_tds(vp['paper_Td'])} | {_tds(vp['ours_Td'])} | {vp['verdict']} | {_tds(vc['ours_Td'])} | {vc['verdict']} | {_tds(vc['ours_Td_signed_friction'])} |")
        a("\nSmallest max |Ff|/Fn over the grid per Td (printed / consistent), whatever the other predicates:\n")
        a("| Td | " + " | ".join(f"{e['Td']:.2f}" for e in reading["printed"]["per_Td"]) + " |")
        a("|---|" + "---|" * len(reading["printed"]["per_Td"]))
        a("| printed | " + " | ".join(f"{e['mu_0.6']['min_friction_ratio']:.3f}" for e in reading["printed"]["per_Td"]) + " |")
        a("| consistent | " + " | ".join(f"{e['mu_0.6']['min_friction_ratio']:.3f}" for e in reading["consistent"]["per_Td"]) + " |")
        a("")

    a("## Deflection amplitude and the default plan\n")
    a(f"With Td 0.14, te 0.2, s 0.947, phi_m 20 deg, max |phi| = **{defaults['printed']['phi_amplitude_deg']:.3f} deg** (paper: 3.3 deg). "
      "It depends on Eq. 9 only, so it is the same for both formulations.\n")
    a("| formulation | Mv | Kv | min dx [m/s] | abs(z(te) - z(0)) [m] | min Fn [N] | max abs(Ff)/Fn | Eq. 10 |\n|---|---|---|---|---|---|---|---|")
    for f in FORMULATIONS:
        d = defaults[f]
        c = d["constraints"]
        a(f"| {f} | {d['Mv']:.6f} | {d['Kv']:.3f} | {c['forward_velocity']['value']:.4f} | {c['height_return']['value']:.5f} | {c['normal_force']['value']:.2f} | "
          f"{c['friction']['value']:.3f} | {'meets' if d['all_pass'] else 'violates'} |")
    a("")

    a("## l30 fit and the Sec. 4.3 stiffness ranges\n")
    a("l30 is not given by the paper. With the torsional law only k l30^2 enters the equations, so the planned k(t) scales exactly as 1/l30^2 "
      f"(checked: exponent {fits['consistent']['k_scaling_exponent']:.6f}). l30 is fitted by least squares in log k over the four range endpoints "
      "(27.24, 30.24, 27.47, 30.65 kN/m); the first range is the union of the k(t) ranges of phi10 = 38 and 42 deg at dphi10 = 0.2 rad/s, "
      "the second that of phi10 = 37 deg at dphi10 = 0. The range *ratio* max/min does not depend on l30, so the residual measures the shape.\n")
    a("| formulation | spring term | fitted l30 [m] | range 1 (paper 27.24-30.24 kN/m) | range 2 (paper 27.47-30.65 kN/m) | rms endpoint error |\n|---|---|---|---|---|---|")
    for f in FORMULATIONS:
        r1, r2 = fits[f]["ranges"]
        a(f"| {f} | {fits[f]['law']} | {fits[f]['l30']:.5f} | {r1['ours'][0] / 1e3:.2f}-{r1['ours'][1] / 1e3:.2f} ({100 * r1['rel_err'][0]:+.2f} %, {100 * r1['rel_err'][1]:+.2f} %) | "
          f"{r2['ours'][0] / 1e3:.2f}-{r2['ours'][1] / 1e3:.2f} ({100 * r2['rel_err'][0]:+.2f} %, {100 * r2['rel_err'][1]:+.2f} %) | {100 * fits[f]['rms_rel_residual']:.2f} % |")
    l30_default = float(f"{fits['consistent']['l30']:.4g}")
    a(f"\n**Default:** the consistent formulation's fit, rounded to 4 significant digits ({l30_default} m), is the documented default "
      "`spring.l30` in `leglab/model/defaults.py`. The figures use each formulation's own fit for k(t).\n")

    a("## Figures\n")
    a("Solid lines: printed formulation; dashed: consistent. Colours: the varied initial state (legend at the bottom). "
      "The paper's own numbers are drawn in the same axes: the Sec. 4.3 stiffness range (grey band, Figs. 5 and 7, k panel), "
      "the Sec. 4.1 amplitude 3.3 deg (dotted, phi panel), the cases the text calls normal (legend), Table II's cells and Table III's ranges.\n")
    for key, cap in (("fig2", "Fig. 2: deflection phi(t) for several s at Td 0.15 s, te 0.21 s (the phi(te) = 0 root and Table III's s marked)"),
                     ("fig4", "Fig. 4: phi10 in 18..68 deg at dphi10 = 0.2 rad/s: joint angles, body trajectory and velocity, GRFs"),
                     ("fig5", "Fig. 5: same cases: motor torques, power tau dphi, k(t)"),
                     ("fig6", "Fig. 6: dphi10 in -1.2..2.6 rad/s at phi10 = 37 deg: joint angles, body trajectory and velocity, GRFs"),
                     ("fig7", "Fig. 7: same cases: motor torques, power, k(t)"),
                     ("table2", "Table II: the paper's 105 Kv cells (dots) beside pi^2 Mv/(Td^2 s^2) with the printed Mv, and the error per cell"),
                     ("table3", "Table III: the paper's dphi10 ranges (black) beside ours per formulation")):
        a(f"- [{cap}]({report['figures'][key]})\n\n  ![{key}]({report['figures'][key]})\n")
    for key, lab in (("fig4_5", "phi10"), ("fig6_7", "dphi10")):
        fc = report["figure_cases"][key]
        a(f"- {key}: {lab} values meeting Eq. 10: printed {fc['printed']['meets_eq10']}, consistent {fc['consistent']['meets_eq10']}"
          + (f"; plans that failed: printed {fc['printed']['plan_failed']}, consistent {fc['consistent']['plan_failed']}" if fc['printed']['plan_failed'] or fc['consistent']['plan_failed'] else ""))
    a("")
    a("## Verdict\n")
    a(f"- **Table II** is reproduced by the **printed** formulation's Mv with one s per t1 column (max cell error {100 * rule['b_table_s_printed_Mv']['max_abs_rel_err']:.2f} %, "
      f"{100 * rule['a_table_s_fitted_Mv']['max_abs_rel_err']:.4f} % with the fitted Mv); the consistent Mv is half as large (errors about -50 %). "
      f"The stated rule phi(te) = 0 does not reproduce the table (max error {100 * rule['d_zero_return_s_fitted_Mv']['max_abs_rel_err']:.0f} %).")
    a(f"- **Table III**: printed: {t3v['printed']}/13 rows reproduced, {t3o['printed']} overlap only; consistent: {t3v['consistent']}/13 and {t3o['consistent']} "
      "(it admits no initial state at mu_s = 0.6: |Ff|/Fn > 0.6 at t = 0). The printed formulation reproduces the table's shape "
      "(a range for phi10 = 37..46 deg, widest near 43-44 deg, upper edges rising to about 41 deg and falling after 43 deg) but not its numbers: "
      "our lower edges are 0.2-1.3 rad/s lower and our upper edges 0.05-0.25 rad/s lower; phi10 = 47 deg has no range; the Td 0.15 rows are much wider than the paper's.")
    rb = s32["B_te_0.2"]["printed"]["statements"]
    a("- **Sec. 3.2** (larger mu_s admits larger Td): reading A (te = Td + 0.06) disagrees for both formulations (printed admits every Td even at mu_s 0.5). "
      "Reading B (te = 0.2 s) shows the paper's trend with the printed formulation: "
      + "; ".join(f"mu_s {mu}: {_tds(v['ours_Td'])} (paper {_tds(v['paper_Td'])})" for mu, v in rb.items()) + ".")
    a(f"- **Sec. 4.1** amplitude 3.3 deg: reproduced ({defaults['printed']['phi_amplitude_deg']:.3f} deg). Default plan: printed meets Eq. 10, consistent violates it.")
    a(f"- **Sec. 4.3** ranges: with l30 fitted per formulation, printed {fits['printed']['l30']:.5f} m (rms endpoint error {100 * fits['printed']['rms_rel_residual']:.2f} %), "
      f"consistent {fits['consistent']['l30']:.5f} m ({100 * fits['consistent']['rms_rel_residual']:.2f} %); the printed formulation's k(t) has the paper's max/min ratio, "
      "the consistent one's is flatter.")
    a("\nWhat is still short: Table III is reproduced only qualitatively (the paper's search grid, time sampling and exact Eq. 10 reading are unknown; the literal signed "
      "max Ff/Fn is reported beside |Ff|/Fn); the Sec. 3.2 statements depend on an unstated te/s per Td; Figs. 4-7 are redrawn, not digitized and compared point by point.")
    return "\n".join(L) + "\n"
