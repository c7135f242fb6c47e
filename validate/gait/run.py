"""The computation and outputs of ``python -m validate gait``: the search
(:func:`leglab.stride.search.search`), the found gait's limits' margins, and gait.json, screen.csv,
gait.md, gait.png written together (staged: all or nothing).

gait.json: ``command`` (the command line that gives it), ``seed``, ``budget``, ``space`` (each
axis's [lo, hi]), ``design`` (the found gait's parameter overrides by section and its swing_s),
``fixed_point`` (the map's state in SI, with the stride's apex height and forward speed),
``residual``, ``periodic``, ``eigenvalues`` ([re, im] of dF/dx), ``stable``, ``limits`` (each
limit's {bound, value, margin, binding}), ``screen`` (counts: drawn, refused by the pre-screen's
reasons (prescreen_*), designs judged, each rejection reason, ranked; candidates: each solved design's
screen index, residual, periodic, stable), ``binding`` (what binds: the rejections' reasons when no design passes, the gait's own).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from leglab.contact import limits
from leglab.model import consistent
from leglab.model.params import Params
from leglab.outputs import staged_output, write_csv, write_json
from leglab.stride import gait, prescreen, search
from leglab.stride.stride import Reference


def gait_limits(p: Params, swing_s: float) -> dict[str, Any]:
    """The gait's margins: the reference's k over a period, the planned stance's consistent torques
    (ideal servos) and the reference's motor speeds."""
    ref = Reference(p, swing_s)
    st = ref.stance
    r = ref.arrays(np.linspace(0.0, ref.period, 800))
    tau = consistent.generalized_forces(p, st.q, st.qd, st.qdd, st.k)[:2]
    return limits.margins(p, r["k"], tau, r["qd12"])


def run(p: Params, swing_s: float, space: dict[str, tuple[float, float]], budget: int, seed: int, target,
        workers: int, out: Path, overwrite: bool, command: str) -> dict[str, Any]:
    """The search and its outputs in ``out``; returns gait.json's document."""
    start = time.perf_counter()
    res = search.search(p, swing_s, space, budget, seed, target, workers)
    doc: dict[str, Any] = {"schema": 1, "command": command, "seed": seed, "budget": budget, "target": target,
                           "space": {k: list(v) for k, v in space.items()}, "screen": {"counts": res["counts"], "candidates": res.get("candidates", [])},
                           "design": None, "fixed_point": None, "residual": None, "periodic": False,
                           "eigenvalues": [], "stable": None, "limits": {}, "binding": res["binding"],
                           "units": "SI: m, m/s, s, N, N m, rad; angles _deg in degrees; margins relative to the bound"}
    g, pd = res["gait"], res["params"]
    if g is not None:
        summary = gait.gait_summary(g)
        lim = gait_limits(pd, g.theta["swing_s"])
        doc.update(design={"plan": {k: pd.plan[k] for k in ("phi10_deg", "dphi10", "Td", "te", "s", "phi_m_deg",
                                                             "phi2_coeffs_deg", "phi0_deg", "dphi0")},
                           "spring": {"damping": pd.spring.damping}, "stride": {"retract_deg": pd.stride.retract_deg},
                           "swing_s": g.theta["swing_s"],
                           "screen_index": res["design_index"]},
                   fixed_point=summary["fixed_point"], residual=summary["residual"], periodic=summary["periodic"],
                   eigenvalues=summary["eigenvalues"], stable=summary["stable"], limits=lim,
                   binding=summary["binding"] + limits.binding(lim))
    timing = {"elapsed_s": time.perf_counter() - start}
    with staged_output(out, "validate gait", overwrite) as stage:
        write_json(stage / "gait.json", doc)
        write_json(stage / "timing.json", timing)
        cols = {k: res["x"][:, i] for i, k in enumerate(search.AXES)}
        for key in ("residual", "apex_z_m", "apex_dx_mps", "k_lo", "k_hi", "torque_Nm", "landing_impulse_Nms"):
            cols[key] = np.array([r[key] for r in res["rows"]], float)
        cols["rejected"] = np.array([search.REASONS.index(r["rejected"]) + 1 if r["rejected"] else 0 for r in res["rows"]])
        write_csv(stage / "screen.csv", cols)
        (stage / "gait.md").write_text(_report(doc))
        _figure(stage / "gait.png", res)
    return {**doc, **timing}


def _report(doc: dict[str, Any]) -> str:
    c = doc["screen"]["counts"]
    lines = ["# The gait search", "", f"Command: `{doc['command']}`", "",
             f"Pre-screen (the leg's limits on the planned stances, leglab.stride.prescreen): {c['drawn']} designs drawn, "
             + (", ".join(f"{c['prescreen_' + r]} refused by {r}" for r in prescreen.REASONS if c["prescreen_" + r]) or "none refused")
             + ".", "",
             f"Screen: {c['designs']} designs, {c['ranked']} ranked by the map's residual; rejected: "
             + (", ".join(f"{c[r]} by {r}" for r in search.REASONS if c[r]) or "none")
             + " (screen.csv's `rejected`: 0 ranked, then " + ", ".join(f"{i + 1} {r}" for i, r in enumerate(search.REASONS)) + ").", ""]
    if doc["fixed_point"] is not None:
        fp = doc["fixed_point"]
        lines += [(f"Gait: {'a fixed point' if doc['periodic'] else 'NO fixed point'} (scaled residual {doc['residual']:.3g}); "
                   f"apex {fp.get('apex_z_m', float('nan')):.4g} m, forward speed {fp.get('apex_dx_mps', float('nan')):.4g} m/s, "
                   f"swing {fp['swing_s']:.4g} s."), ""]
        if doc["eigenvalues"]:
            lines += ["Eigenvalues of dF/dx: " + ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in doc["eigenvalues"])
                      + f" ({'stable' if doc['stable'] else 'unstable'}).", ""]
        lines += ["| limit | bound | value | margin |", "|---|---|---|---|"]
        for k, e in doc["limits"].items():
            lines.append(f"| {k} | {e['bound']:.4g} | {e['value']} | {100 * e['margin']:.1f} % |")
        lines.append("")
    cands = doc["screen"]["candidates"]
    if cands:
        lines += ["Solved candidates (screen index: residual, fixed point, stable): "
                  + "; ".join(f"{c['screen_index']}: {c['residual']:.3g}, {c['periodic']}, {c['stable']}" for c in cands), ""]
    lines += ["What binds:", ""] + [f"- {b}" for b in doc["binding"]] + [""]
    return "\n".join(lines)


def _figure(path: Path, res: dict[str, Any]) -> None:
    """The screen: each ranked design's residual against its flight's forward speed."""
    import matplotlib  # lazy: matplotlib is slow to import

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = res["rows"]
    ok = [r for r in rows if not r["rejected"]]
    fig, ax = plt.subplots(figsize=(6, 4))
    if ok:
        ax.scatter([r["apex_dx_mps"] for r in ok], [max(r["residual"], 1e-12) for r in ok], s=12, label="ranked designs")
    g = res["gait"]
    if g is not None and g.record is not None:
        ax.scatter([g.record.apex_dx_mps], [max(g.residual, 1e-12)], marker="*", s=120, color="C3", label="the gait (solved)")
    ax.set_yscale("log")
    ax.set_xlabel("forward speed in flight [m/s]")
    ax.set_ylabel("scaled residual |F(x0) - x0|")
    ax.set_title(f"gait search: {len(ok)} of {len(rows)} designs ranked")
    if ok or g is not None:
        ax.legend(loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
