"""What a design search writes: region.csv, the margin maps (PNG), design.json and design.md."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, Callable

import numpy as np

from leglab.design.search import METRICS, Evaluator, SearchResult, objective_values, slice_points
from leglab.stance import margins as mg
from leglab.stance.planner import phi2_trajectory

# The paper's stances, in the default space's keys: Sec. 4.1's unified parameters (the default
# plan) and the Table III rows (Td, te, s, phi10, dphi10 range) from leglab.paper.tables.
PAPER_DEFAULT = {"plan.phi10_deg": 37.0, "plan.dphi10": 0.0, "plan.Td": 0.14, "plan.te": 0.2, "plan.s": 0.947,
                 "plan.phi_m_deg": 20.0}
MAP_PAIRS = (("plan.phi10_deg", "plan.dphi10"), ("plan.Td", "plan.te"), ("plan.s", "plan.phi_m_deg"),
             ("plan.phi10_deg", "plan.te"))
BINDING_COLORS = {"friction": "#d73027", "height_return": "#4575b4", "normal_force": "#fdae61",
                  "forward_velocity": "#984ea3", "k_positive": "#000000", "plan failed": "#bdbdbd", "none": "#1a9850"}
PHI2_FIT_END = 0.2  # s: the paper's stance, over which Eq. 11's cubic was fitted


def write_region_csv(path: Path, result: SearchResult) -> None:
    """Every evaluated point: axes, stage, margins, binding predicate (and when), objectives."""
    keys = result.space.keys
    cols = ["stage"] + keys + [k for k in METRICS] + ["feasible_plan"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        m = result.metrics
        for i in range(result.x.shape[0]):
            row = [result.stage[i]] + [f"{v:.10g}" for v in result.x[i]]
            for k in METRICS:
                v = m[k][i]
                row.append(v if isinstance(v, str) or k == "binding" else f"{float(v):.8g}")
            row.append(int(m["margin"][i] > 0))
            w.writerow(row)


def map_pairs(result: SearchResult) -> list[tuple[int, int]]:
    keys = result.space.keys
    pairs = [(keys.index(a), keys.index(b)) for a, b in MAP_PAIRS if a in keys and b in keys]
    if not pairs and len(keys) >= 2:
        pairs = [(0, 1)]
    return pairs


def compute_maps(result: SearchResult, runner: Callable, n: int = 41) -> list[dict[str, Any]]:
    """Margin and binding on n x n slices through the best stance (evaluated points join the region)."""
    ev = Evaluator(result.space, result.budget, runner)
    pairs = map_pairs(result)
    xs = [slice_points(result, ax, n) for ax in pairs]
    maps = []
    if xs:
        m = ev(np.concatenate(xs), "map")  # one batch for every slice (one executor call)
        for k, (ax, x) in enumerate(zip(pairs, xs)):
            sl = slice(k * n * n, (k + 1) * n * n)
            maps.append({"axes": ax, "x": x, "margin": m["margin"][sl].reshape(n, n), "binding": m["binding"][sl].reshape(n, n)})
    if ev.x:
        x, stage, metrics = ev.table()
        result.x = np.concatenate([result.x, x])
        result.stage = np.concatenate([result.stage, stage])
        result.metrics = {k: np.concatenate([result.metrics[k], metrics[k]]) for k in METRICS}
    return maps


def write_maps(out: Path, result: SearchResult, maps: list[dict[str, Any]], table3_rows) -> list[Path]:
    """One PNG per slice: the margin (0 contour) and the binding predicate, paper stances marked."""
    import matplotlib  # lazily: a heavy import only the map-writing needs

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap, TwoSlopeNorm

    keys = result.space.keys
    paths = []
    for mp in maps:
        i, j = mp["axes"]
        n = mp["margin"].shape[0]
        gx, gy = mp["x"][:, i].reshape(n, n), mp["x"][:, j].reshape(n, n)
        fig, axs = plt.subplots(1, 2, figsize=(12, 5), constrained_layout=True)
        marg = np.clip(mp["margin"], -1.0, 1.0)
        norm = TwoSlopeNorm(vmin=min(-1e-3, marg.min()), vcenter=0.0, vmax=max(1e-3, marg.max()))
        pc = axs[0].pcolormesh(gx, gy, marg, cmap="RdYlGn", norm=norm, shading="nearest")
        axs[0].contour(gx, gy, mp["margin"], levels=[0.0], colors="k", linewidths=1.2)
        fig.colorbar(pc, ax=axs[0], label="Eq. 10 margin (min over predicates, clipped to [-1, 1])")
        names = list(BINDING_COLORS)
        b = np.where(mp["margin"] > 0, "none", mp["binding"])
        codes = np.vectorize(lambda s: names.index(s) if s in names else names.index("plan failed"))(b)
        axs[1].pcolormesh(gx, gy, codes, cmap=ListedColormap(list(BINDING_COLORS.values())), vmin=-0.5,
                          vmax=len(names) - 0.5, shading="nearest")
        axs[1].contour(gx, gy, mp["margin"], levels=[0.0], colors="k", linewidths=1.2)
        handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in BINDING_COLORS.values()]
        axs[1].legend(handles, [("feasible" if k == "none" else k) for k in names], loc="upper right", fontsize=7,
                      title="binding predicate")
        for ax in axs:
            ax.set_xlabel(keys[i])
            ax.set_ylabel(keys[j])
            ax.plot(result.best_x[i], result.best_x[j], marker="*", ms=16, color="w", mec="k", ls="", label="best")
            pd = (PAPER_DEFAULT.get(keys[i]), PAPER_DEFAULT.get(keys[j]))
            if None not in pd:
                ax.plot(*pd, marker="o", ms=9, color="k", mfc="none", mew=2, ls="", label="paper default")
            _mark_table3(ax, keys[i], keys[j], table3_rows)
        axs[0].legend(loc="lower left", fontsize=7)
        others = ", ".join(f"{k.split('.', 1)[1]} {v:.4g}" for k, v in zip(keys, result.best_x) if k not in (keys[i], keys[j]))
        fig.suptitle(f"slice through the best stance ({others}); black: margin = 0", fontsize=9)
        path = out / f"map_{keys[i].split('.', 1)[1]}_{keys[j].split('.', 1)[1]}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


def _mark_table3(ax, kx: str, ky: str, rows) -> None:
    """Table III: dphi10 ranges as segments in (phi10, dphi10); its (Td, te), (s, phi_m) as crosses."""
    for td, te, s, phi10, (lo, hi) in rows:
        pt = {"plan.phi10_deg": phi10, "plan.Td": td, "plan.te": te, "plan.s": s, "plan.phi_m_deg": 20.0}
        if (kx, ky) == ("plan.phi10_deg", "plan.dphi10"):
            ax.plot([phi10, phi10], [lo, hi], color="k", lw=2, alpha=0.8)
        elif kx in pt and ky in pt:
            ax.plot(pt[kx], pt[ky], marker="x", ms=8, color="k", ls="")


def phi2_peak_s(coeffs_deg, te: float) -> float | None:
    """Time [s] of Eq. 11's phi2 maximum inside (0, te), or None when phi2 has none there.

    For a cubic c0 t^3 + c1 t^2 + c2 t + c3 the maximum is the root of phi2' = 3 c0 t^2 + 2 c1 t + c2
    where phi2'' = 6 c0 t + 2 c1 < 0 (closed form); other degrees use the roots of phi2'.
    """
    c = [float(x) for x in coeffs_deg]
    d = np.polyder(np.asarray(c))
    if len(c) == 4 and c[0] != 0.0:
        a, b, cc = 3.0 * c[0], 2.0 * c[1], c[2]
        disc = b * b - 4.0 * a * cc
        roots = [] if disc < 0 else [(-b - np.sqrt(disc)) / (2 * a), (-b + np.sqrt(disc)) / (2 * a)]
    else:
        roots = [r.real for r in np.roots(d) if abs(r.imag) < 1e-12] if len(d) > 1 else []
    dd = np.polyder(d)
    peaks = sorted(float(r) for r in roots if 0.0 < r < te and np.polyval(dd, r) < 0)
    return peaks[0] if peaks else None


def phi2_extrapolation(best_values: dict[str, float], coeffs) -> dict[str, Any]:
    """How far the stance runs Eq. 11's cubic past the paper's 0.2 s, and what phi2 does there.

    The coefficients are the stance's own when the search varied them (``plan.phi2_coeffs_deg[i]`` in
    ``best_values``), else ``coeffs``; ``peak_s`` is where that cubic peaks inside the stance [s] (None: no peak).
    """
    coeffs = [best_values.get(f"plan.phi2_coeffs_deg[{i}]", c) for i, c in enumerate(coeffs)]
    te = best_values.get("plan.te", 0.2)
    t = np.linspace(0.0, te, 401)
    p2 = np.rad2deg(phi2_trajectory(coeffs, t)[0])
    return {"te": te, "beyond_fit_s": max(0.0, te - PHI2_FIT_END), "phi2_at_te_deg": float(p2[-1]),
            "phi2_at_fit_end_deg": float(np.rad2deg(phi2_trajectory(coeffs, min(te, PHI2_FIT_END))[0])),
            "phi2_range_deg": [float(p2.min()), float(p2.max())], "peak_s": phi2_peak_s(coeffs, te)}


def phi2_extrapolation_text(ex: dict[str, Any]) -> str:
    """design.md's sentence on a stance that runs Eq. 11's cubic past its fit (from the cubic actually used)."""
    trend = "falls" if ex["phi2_at_te_deg"] < ex["phi2_at_fit_end_deg"] else "rises"
    peak = ex.get("peak_s")
    where = f"the cubic peaks at {peak:.3f} s" if peak is not None else "the cubic has no peak inside the stance"
    return (f"Eq. 11's phi2 cubic was fitted over the paper's 0.2 s; the best stance's te = {ex['te']:.3f} s runs it "
            f"{1e3 * ex['beyond_fit_s']:.0f} ms past that, where phi2 {trend} from {ex['phi2_at_fit_end_deg']:.1f} deg "
            f"to {ex['phi2_at_te_deg']:.1f} deg ({where}): the knee moves on an extrapolated curve. "
            "Fix te with `--space plan.te=0.12:0.2` to stay inside the fit.")


def search_summary(result: SearchResult) -> dict[str, Any]:
    """design.json's search part (everything but the verification)."""
    searched = result.searched()
    feas = result.feasible
    sob = result.stage == "sobol"
    f = objective_values(result.metrics, result.objective)
    return {
        "space": result.space.to_dict(),
        "bounds": {a.key: [a.low, a.high] for a in result.space.axes},
        "objective": result.objective,
        "seed": result.seed,
        "budget": result.budget.to_dict(),
        "n_evaluated": int(searched.sum()),
        "n_evaluated_with_maps": int(result.x.shape[0]),
        "feasible_fraction": float(feas[searched].mean()) if searched.any() else 0.0,
        "feasible_fraction_sobol": float(feas[sob].mean()) if sob.any() else 0.0,
        "n_feasible": int((feas & searched).sum()),
        "region_bounds": result.region_bounds(),
        "binding_counts_infeasible": result.binding_counts(),
        "best_search_margin": float(result.metrics["margin"][result.best_index]),
        "best_objective_value": float(f[result.best_index]),
        "optimizer": result.de_message,
        "margin_definitions": {
            "friction": "mu_s - max |Ff|/Fn", "height_return": "(10 mm - |z(te) - z(0)|) / 10 mm",
            "normal_force": "min Fn / body weight (M_tot g)", "forward_velocity": f"min dx / {mg.DX_SCALE} m/s",
            "k_positive": "min k / max |k| caps the margin when k(t) <= 0 somewhere (no spring realizes it)",
            "toe_slip": "(0.5 mm - max toe displacement) / 0.5 mm (engines, frictional ground)",
            "toe_contact": "+1 when the toe presses on the floor throughout, else minus the fraction off it",
            "floor": mg.MARGIN_FLOOR, "vsa_range_N_per_m": list(mg.VSA_RANGE)},
    }


def _fmt_margins(m: dict[str, Any]) -> str:
    if "error" in m:
        return f"error: {m['error']}"
    keys = [k for k in ("friction", "height_return", "normal_force", "forward_velocity", "toe_slip", "toe_contact") if k in m]
    return ", ".join(f"{k} {m[k]:+.3f}" for k in keys) + f"; **minimum {m['minimum']:+.3f}** ({m['binding']} at t = {m['binding_t']:.3f} s)"


def render_md(doc: dict[str, Any]) -> str:
    """design.md: the answer in words and numbers (search, and the physics check when present)."""
    lines = ["# Stances that meet Eq. 10: design search", ""]
    bounds = ", ".join(f"{k.split('.', 1)[1]} {lo:g}..{hi:g}" for k, (lo, hi) in doc["bounds"].items())
    fixed = doc["space"]["fixed"]
    lines += [f"Space: {bounds}" + (f"; fixed: {fixed}" if fixed else "") + f". Objective `{doc['objective']}`, "
              f"seed {doc['seed']}, base `--set` {doc.get('base_sets') or 'none'}. Formulation: consistent unless set.", ""]
    ver = doc.get("verification")
    best = doc.get("best", {})
    lines.append("## Answer")
    lines.append("")
    if doc["n_feasible"] == 0:
        lines.append(f"**No stance in this space meets Eq. 10 in the plan**: 0 of {doc['n_evaluated']} evaluated stances. "
                     f"What binds (number of stances whose smallest margin is that predicate): {doc['binding_counts_infeasible']}. "
                     f"The best margin reached is {doc['best_search_margin']:+.4f}.")
    else:
        lines.append(f"{doc['n_feasible']} of {doc['n_evaluated']} evaluated stances meet Eq. 10 in the plan "
                     f"(feasible fraction {doc['feasible_fraction']:.4f}; of the unbiased Sobol map alone "
                     f"{doc['feasible_fraction_sobol']:.4f}, i.e. that share of the space's volume).")
        if ver:
            lines.append(f"Of {ver['n_verified']} stances replayed in MuJoCo (the best {sum(c['label'].startswith('best') for c in ver['candidates'])} "
                         f"and a boundary sample), {ver['n_feasible_physics']} meet Eq. 10 in MuJoCo's own output on "
                         f"frictional ground too (no slip over 0.5 mm, no lift-off before te); {ver['n_plan_feasible']} do in the plan.")
        lines.append("")
        lines.append("Feasible region (the [low, high] of each axis over which feasible stances were found):")
        lines.append("")
        for k, v in doc["region_bounds"].items():
            lines.append(f"- `{k}`: " + (f"{v[0]:.4g} .. {v[1]:.4g}" if v else "none"))
    lines.append("")
    if best.get("sets"):
        lines += ["## Best stance", "", f"Label {best['label']}; feasible in the plan: {best['feasible_plan']}, "
                  f"in physics (MuJoCo, frictional ground): {best['feasible_physics']}.", "",
                  "Reproduce: `python -m leglab plan --set " + " --set ".join(best["sets"]) + "` and the same "
                  "`--set` list with `python -m validate`.", ""]
        for k, v in best["values"].items():
            lines.append(f"- `{k}` = {v:.6g}")
        lines.append("")
        for src, m in best["margins"].items():
            lines.append(f"- margins, {src}: {_fmt_margins(m)}")
        pm = best["margins"].get("plan", {})
        if "k_min" in pm:
            lines.append(f"- stiffness k {pm['k_min']:.0f} .. {pm['k_max']:.0f} N/m; peak torque {pm['peak_torque']:.3f} N m; "
                         f"motor work {pm['motor_work']:.3f} J")
        mc = best["margins"].get("mujoco_contact", {})
        if "Ff_max_err_bw" in mc:
            lines.append(f"- MuJoCo on frictional ground vs the plan (after 10 ms): |dFf| <= {100 * mc['Ff_max_err_bw']:.2f} %, "
                         f"|dFn| <= {100 * mc['Fn_max_err_bw']:.2f} % of body weight; max toe slip {mc['max_slip_mm']:.3f} mm")
        lines.append("")
    ex = doc.get("phi2_extrapolation")
    if ex and ex["beyond_fit_s"] > 0:
        lines.append(phi2_extrapolation_text(ex))
        lines.append("")
    if ver:
        lines += ["## Verified stances", "", "| label | plan margin (binding) | MuJoCo pinned | MuJoCo contact (binding) | max slip [mm] | physics |",
                  "|---|---|---|---|---|---|"]
        for c in ver["candidates"]:
            if "plan" not in c:
                lines.append(f"| {c['label']} | {c.get('error', '')} | | | | no |")
                continue
            mc, mp = c["mujoco_contact"], c["mujoco_pinned"]
            lines.append(f"| {c['label']} | {c['plan']['minimum']:+.3f} ({c['plan']['binding']}) | {mp['minimum']:+.3f} | "
                         f"{mc['minimum']:+.3f} ({mc['binding']}) | {mc.get('max_slip_mm', float('nan')):.3f} | "
                         f"{'yes' if c['feasible_physics'] else 'no'} |")
        lines.append("")
    if doc.get("maps"):
        lines += ["## Maps", ""] + [f"![{m}]({m})" for m in doc["maps"]] + [""]
    t = doc.get("timings", {})
    lines += ["## Timings", "", ", ".join(f"{k} {v:.1f} s" for k, v in t.items() if isinstance(v, float)),
              f"; {doc.get('design_points_per_s', 0):.0f} stances/s in the search.", ""]
    return "\n".join(lines)
