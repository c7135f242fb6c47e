"""table3.md of a sweep: Table III's admissible dphi10 ranges per phi10 (paper, plans, MuJoCo), which
paper ranges survive in physics, and the conclusion lines (also printed at the end of a sweep)."""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.model.params import Params
from leglab.paper.tables import TABLE3, intervals
from validate.sweep.compute import FORMULATIONS, GROUNDS, SOURCES, GroupResult


def paper_rows(p: Params) -> dict[float, tuple[float, float]]:
    """Table III's rows (phi10 -> paper's dphi10 range) for this group's (Td, te, s, mu_s), if any."""

    plan = p.plan
    if not np.isclose(plan.mu_s, 0.6):
        return {}
    return {float(phi): rng for td, te, s, phi, rng in TABLE3
            if np.isclose(plan.Td, td) and np.isclose(plan.te, te) and np.isclose(plan.s, s)}


def _ranges(dgrid: np.ndarray, ok: np.ndarray) -> str:

    iv = intervals(dgrid, ok)
    return ", ".join(f"{dgrid[a]:.2f}..{dgrid[b]:.2f}" for a, b in iv) if iv else "none"


def _rows_by_phi(g: GroupResult):
    """(phi10, index array sorted by dphi10) per phi10 value of the group."""
    for phi in np.unique(g.phi10_deg):
        idx = np.flatnonzero(np.isclose(g.phi10_deg, phi))
        yield float(phi), idx[np.argsort(g.dphi10[idx])]


def survival(g: GroupResult) -> list[dict[str, Any]]:
    """Per Table III row of this group: does each formulation's plan pass MuJoCo inside the paper's range?"""
    paper = paper_rows(g.params)
    out = []
    for phi, idx in _rows_by_phi(g):
        if phi not in paper:
            continue
        lo, hi = paper[phi]
        d = g.dphi10[idx]
        inside = idx[(d >= lo - 1e-9) & (d <= hi + 1e-9)]
        row: dict[str, Any] = {"block": g.block, "group": g.group, "phi10_deg": phi, "paper": [lo, hi], "n_grid_points": int(inside.size)}
        for f in FORMULATIONS:
            entry = {}
            for src in SOURCES:
                ok = g.data[f"{f}/{src}/all_pass"][inside]
                binds = [b for b in g.data[f"{f}/{src}/binding"][inside] if b]
                common = max(set(binds), key=binds.count) if binds else ""
                bt = g.data[f"{f}/{src}/binding_t"][inside]
                fr = g.data[f"{f}/{src}/friction_value"][inside]
                entry[src] = {"pass_fraction": float(ok.mean()) if ok.size else None, "all_pass": bool(ok.size and ok.all()),
                              "main_binding": common,
                              "median_binding_t": float(np.nanmedian(bt)) if np.isfinite(bt).any() else None,
                              "median_max_friction_ratio": float(np.nanmedian(fr)) if np.isfinite(fr).any() else None}
            entry["survives"] = entry["contact"]["all_pass"]
            row[f] = entry
        out.append(row)
    return out


def _fmt_frac(e: dict[str, Any], when: bool = False) -> str:
    frac = e["pass_fraction"]
    if frac is None:
        return "-"
    s = f"{100 * frac:.0f}%"
    if frac < 1 and e["main_binding"]:
        t = e.get("median_binding_t")
        s += f" ({e['main_binding']}" + (f", t ~ {t:.3f} s" if when and t is not None else "") + ")"
    return s


def render_table3(groups: list[GroupResult], settings: dict[str, Any]) -> str:
    """table3.md: admissible dphi10 ranges per phi10 (paper, plans, MuJoCo) and which paper ranges survive."""
    lines = ["# Table III in physics", "",
             "Admissible initial thigh rates dphi10 [rad/s] per initial thigh angle phi10 [deg]: the ranges of grid points "
             "meeting Eq. 10 (mu_s from the parameters, 0.6 for Table III). **paper**: Table III as printed. **printed plan** / "
             "**consistent plan**: leglab's plan of each formulation judged by Eq. 10 on its own signals. **MuJoCo pinned / "
             "contact (f plan)**: a MuJoCo forward replay of formulation f's plan (servos track phi1, phi2; k(t) drives the "
             "spring; the ankle is passive), Eq. 10 judged on MuJoCo's motion and GRF (momentum balance); on contact ground "
             f"a toe slip over 0.5 mm or a lift-off also fails. Servos: {settings['servo']}.", ""]
    surv_all = []
    for g in groups:
        paper = paper_rows(g.params)
        plan = g.params.plan
        title = f"## {g.block}" + (f", group {g.group} ({', '.join(f'{k} = {v:g}' for k, v in g.axes.items())})" if g.axes else "")
        lines += [title, "", f"Td = {plan.Td:g} s, te = {plan.te:g} s, s = {plan.s:g}, mu_s = {plan.mu_s:g}; dphi10 grid "
                  f"{g.dphi10.min():g}..{g.dphi10.max():g} rad/s.", ""]
        hdr = ["phi10 [deg]", "paper"] + [f"{f} plan" for f in ("printed", "consistent")] + \
              [f"MuJoCo {gr} ({f} plan)" for f in ("printed", "consistent") for gr in GROUNDS]
        lines += ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
        for phi, idx in _rows_by_phi(g):
            d = g.dphi10[idx]
            pr = paper.get(phi)
            cells = [f"{phi:g}", f"{pr[0]:g}..{pr[1]:g}" if pr else "-"]
            cells += [_ranges(d, g.data[f"{f}/plan/all_pass"][idx]) for f in ("printed", "consistent")]
            cells += [_ranges(d, g.data[f"{f}/{gr}/all_pass"][idx]) for f in ("printed", "consistent") for gr in GROUNDS]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
        surv = survival(g)
        surv_all += surv
        if surv:
            lines += ["Inside each paper range: the share of grid points that pass (and, where they do not, the constraint most "
                      "often binding and the median time it is first violated), per formulation's plan and judge. A paper range "
                      "**survives in physics** for a formulation when every grid point inside it passes MuJoCo's contact-ground "
                      "judgement. Points whose MuJoCo replay diverged count as failures (binding 'diverged'; message in "
                      "sweep.csv's status).", ""]
            hdr = ["phi10", "paper", "points"] + [f"{f}: {src}" for f in FORMULATIONS for src in ("plan", "MuJoCo pinned", "MuJoCo contact")] + \
                  [f"survives ({f})" for f in FORMULATIONS]
            lines += ["| " + " | ".join(hdr) + " |", "|" + "---|" * len(hdr)]
            for r in surv:
                cells = [f"{r['phi10_deg']:g}", f"{r['paper'][0]:g}..{r['paper'][1]:g}", str(r["n_grid_points"])]
                cells += [_fmt_frac(r[f][src], when=True) for f in FORMULATIONS for src in SOURCES]
                cells += ["**yes**" if r[f]["survives"] else "no" for f in FORMULATIONS]
                lines.append("| " + " | ".join(cells) + " |")
            lines.append("")
    lines += ["## Conclusion", ""] + conclusion(groups, surv_all) + [""]
    return "\n".join(lines)


def conclusion(groups: list[GroupResult], surv: list[dict[str, Any]]) -> list[str]:
    out = []
    if surv:
        for f in FORMULATIONS:
            ok = [r for r in surv if r[f]["survives"]]
            plan_ok = [r for r in surv if r[f]["plan"]["all_pass"]]
            pinned_ok = [r for r in surv if r[f]["pinned"]["all_pass"]]
            names = ", ".join(f"{r['block']} phi10 {r['phi10_deg']:g}" for r in ok) or "none"
            out.append(f"- **{f}** formulation: its plan meets Eq. 10 over the whole paper range in {len(plan_ok)} of "
                       f"{len(surv)} Table III rows; MuJoCo's replay of that plan passes the whole range with the toe pinned "
                       f"in {len(pinned_ok)}, and on frictional ground in {len(ok)} (surviving: {names}).")
    for f in FORMULATIONS:
        n = sum(g.phi10_deg.size for g in groups)
        npl = sum(int(g.data[f"{f}/plan/all_pass"].sum()) for g in groups)
        nc = sum(int(g.data[f"{f}/contact/all_pass"].sum()) for g in groups)
        npin = sum(int(g.data[f"{f}/pinned/all_pass"].sum()) for g in groups)
        both = sum(int((g.data[f"{f}/plan/all_pass"] & g.data[f"{f}/contact/all_pass"]).sum()) for g in groups)
        bad = sum(int(np.sum(g.data[f"{f}/status"] != "ok")) for g in groups)
        out.append(f"- Whole grid, {f} plans: {npl} of {n} points meet Eq. 10 in the plan, {npin} in MuJoCo pinned, "
                   f"{nc} in MuJoCo on contact ground ({both} in both plan and contact)" + (f"; {bad} points not replayed "
                   f"(plan failed or MuJoCo diverged, see sweep.csv status)" if bad else "") + ".")
    return out


def summary_lines(groups: list[GroupResult]) -> list[str]:
    lines = []
    for g in groups:
        for r in survival(g):
            lines.append(f"{g.block} phi10 {r['phi10_deg']:>4g}: paper {r['paper'][0]:g}..{r['paper'][1]:g}; " + "; ".join(
                f"{f}: plan {_fmt_frac(r[f]['plan'])}, MuJoCo contact {_fmt_frac(r[f]['contact'])}" for f in FORMULATIONS))
    for line in conclusion(groups, []):
        lines.append(line.lstrip("- "))
    return lines
