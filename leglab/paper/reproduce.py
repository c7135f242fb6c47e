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

The computations are here; the text and tables written from them are :mod:`leglab.paper.reproduce_report`'s.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Iterable

import numpy as np
from tqdm import tqdm

from leglab.errors import PlanError
from leglab.model.defaults import FORMULATIONS
from leglab.model.params import Params, load_params
from leglab.outputs import check_out_dir, staged_output, write_json
from leglab.paper import figures, fit, overlays, reproduce_report, tables
from leglab.stance import eq10, planner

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
    return eq10.evaluate_stance(st, mu)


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
        overlays.table2_figure(stage / "table2.png", t2, mv)
        overlays.table3_figure(stage / "table3.png", t3)
        fig_files.update({"fig4": "fig4_phi10_dynamics.png", "fig5": "fig5_phi10_drive.png",
                          "fig6": "fig6_dphi10_dynamics.png", "fig7": "fig7_dphi10_drive.png",
                          "table2": "table2.png", "table3": "table3.png"})
        bar.update(1)
        report["figures"] = fig_files
        report["table2"] = reproduce_report.table2_json(t2)
        report["claims"] = claims
        report["runtime_s"] = time.time() - t_start
        reproduce_report.write_tables(stage, t2, t3, s32)
        write_json(stage / "reproduce.json", report)
        (stage / "reproduce.md").write_text(reproduce_report.markdown(report, t2, t3, s32, fits, defaults, s_col, s_root))
        bar.update(1)
    bar.close()
    n_ok = sum(c["verdict"].startswith(("reproduced", "agrees", "meets")) for c in claims)
    print(f"reproduce: {len(claims)} claims ({n_ok} reproduced/agree), {time.time() - t_start:.0f} s; "
          f"wrote {Path(out) / 'reproduce.md'}, reproduce.json, tables and {len(fig_files)} figures")
    return report
