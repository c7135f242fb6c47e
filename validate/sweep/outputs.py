"""The files a sweep writes: sweep.csv, table3.md, heatmap_<formulation>.png and sweep.json."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from leglab.model.params import Params
from leglab.outputs import write_json
from validate.judge.tolerances import TOE_SLIP_LIMIT
from validate.sweep.compute import CONTACT_PREDICATES, FORMULATIONS, GROUNDS, PREDICATES, SOURCES, GroupResult
from validate.sweep.table3 import paper_rows, render_table3, survival


def _csv_columns() -> list[str]:
    cols = ["block", "group", "phi10_deg", "dphi10", "formulation", "Td", "te", "s", "mu_s", "other_axes"]
    for src in SOURCES:
        for name in (PREDICATES if src != "contact" else CONTACT_PREDICATES):
            cols += [f"{src}_{name}_value", f"{src}_{name}_pass"]
        cols += [f"{src}_pass", f"{src}_binding", f"{src}_binding_t"]
    return cols + ["plan_k_min", "plan_k_max", "status"]


def write_csv(path: Path, groups: list[GroupResult]) -> None:
    """sweep.csv: one row per grid point and formulation; SI units (rad/s, m, N, N/m), angles in deg."""
    cols = _csv_columns()
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for g in groups:
            plan = g.params.plan
            other = ";".join(f"{k}={v!r}" for k, v in g.axes.items())
            for f in FORMULATIONS:
                d = g.data
                for i in range(g.phi10_deg.size):
                    row = [g.block, g.group, repr(float(g.phi10_deg[i])), repr(float(g.dphi10[i])), f,
                           plan.Td, plan.te, plan.s, plan.mu_s, other]
                    for src in SOURCES:
                        for name in (PREDICATES if src != "contact" else CONTACT_PREDICATES):
                            row += [repr(float(d[f"{f}/{src}/{name}_value"][i])), int(d[f"{f}/{src}/{name}_pass"][i])]
                        row += [int(d[f"{f}/{src}/all_pass"][i]), str(d[f"{f}/{src}/binding"][i]),
                                repr(float(d[f"{f}/{src}/binding_t"][i]))]
                    row += [repr(float(d[f"{f}/plan/k_min"][i])), repr(float(d[f"{f}/plan/k_max"][i])), str(d[f"{f}/status"][i])]
                    w.writerow(row)



_CATEGORIES = ("plan pass, MuJoCo pass", "plan pass, MuJoCo fail", "plan fail, MuJoCo pass", "plan fail, MuJoCo fail",
               "MuJoCo diverged (counted as fail) / plan failed")
_COLORS = ("#1a9850", "#fdae61", "#74add1", "#d9d9d9", "#000000")


def write_heatmaps(out: Path, groups: list[GroupResult]) -> list[Path]:
    """heatmap_<formulation>.png: phi10 x dphi10, plan verdict x MuJoCo verdict, pinned and contact."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    paths = []
    cmap = ListedColormap(_COLORS)
    for f in FORMULATIONS:
        fig, axes = plt.subplots(len(groups), len(GROUNDS), figsize=(6.5 * len(GROUNDS), 3.2 * len(groups) + 0.8),
                                 squeeze=False, constrained_layout=True)
        for r, g in enumerate(groups):
            phis = np.unique(g.phi10_deg)
            ds = np.unique(g.dphi10)
            pi = np.searchsorted(phis, g.phi10_deg)
            di = np.searchsorted(ds, g.dphi10)
            plan = g.data[f"{f}/plan/all_pass"]
            for c, ground in enumerate(GROUNDS):
                ax = axes[r][c]
                mj = g.data[f"{f}/{ground}/all_pass"]
                cat = np.where(plan, np.where(mj, 0, 1), np.where(mj, 2, 3))
                b = g.data[f"{f}/{ground}/binding"].astype(str)
                cat = np.where((b == "diverged") | (b == "plan failed"), 4, cat)
                img = np.full((phis.size, ds.size), 3)
                img[pi, di] = cat
                extent = (ds[0] - 0.5 * _step(ds), ds[-1] + 0.5 * _step(ds), phis[0] - 0.5 * _step(phis), phis[-1] + 0.5 * _step(phis))
                ax.imshow(img, cmap=cmap, vmin=-0.5, vmax=4.5, aspect="auto", origin="lower", extent=extent, interpolation="nearest")
                for phi, (lo, hi) in paper_rows(g.params).items():
                    ax.plot([lo, hi], [phi, phi], color="k", lw=1.5)
                    ax.plot([lo, hi], [phi, phi], "|", color="k", ms=6)
                label = f"{g.block}" + (f" g{g.group}" if g.axes else "")
                ax.set_title(f"{f} plan, MuJoCo {ground} ({label})", fontsize=9)
                ax.set_xlabel("dphi10 [rad/s]")
                ax.set_ylabel("phi10 [deg]")
        handles = [Patch(color=c, label=lab) for c, lab in zip(_COLORS, _CATEGORIES)]
        handles.append(plt.Line2D([], [], color="k", lw=1.5, label="paper's Table III range"))
        fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8)
        fig.suptitle(f"Eq. 10: {f} formulation's plan vs MuJoCo's forward replay of it")
        path = out / f"heatmap_{f}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _step(v: np.ndarray) -> float:
    return float(np.min(np.diff(v))) if v.size > 1 else 1.0


def write_outputs(stage: Path, blocks, groups: list[GroupResult], base: Params, settings: dict, timings: dict) -> None:
    import mujoco


    write_csv(stage / "sweep.csv", groups)
    (stage / "table3.md").write_text(render_table3(groups, settings))
    write_heatmaps(stage, groups)
    surv = [r for g in groups for r in survival(g)]
    grid = [{"name": b.name, "size": b.size, "parameters": b.base.to_dict(),
             "axes": [{"key": a.key, "values": a.values.tolist()} for a in b.axes]} for b in blocks]
    counts = {f: {src: int(sum(int(g.data[f"{f}/{src}/all_pass"].sum()) for g in groups)) for src in SOURCES} for f in FORMULATIONS}
    for f in FORMULATIONS:
        counts[f]["not_replayed"] = int(sum(int(np.sum(g.data[f"{f}/status"] != "ok")) for g in groups))
    doc = {"schema": 1, "command": "python -m validate sweep " + " ".join(sys.argv[2:] if sys.argv[1:2] == ["sweep"] else []),
           "grid": grid, "points": int(sum(g.phi10_deg.size for g in groups)), "parameters": base.to_dict(),
           "settings": {**settings, "mujoco_version": mujoco.__version__, "timestep": base.sim.timestep,
                        "integrator": base.sim.integrator, "toe_slip_limit_m": TOE_SLIP_LIMIT,
                        "grf": "momentum balance: sum of m_b * framelinacc_b over the moving bodies (MuJoCo sensors)",
                        "csv_units": "phi10 deg; dphi10 rad/s; forward_velocity m/s; height_return m; normal_force N; "
                                     "friction -; toe_slip m; toe_contact fraction of samples lifted; k N/m"},
           "timings": timings, "pass_counts": counts, "survival": surv,
           "files": ["sweep.csv", "table3.md"] + [f"heatmap_{f}.png" for f in FORMULATIONS] + ["sweep.json"]}
    write_json(stage / "sweep.json", doc)


__all__ = ["build_parser", "main", "run_chunk", "Job", "FORMULATIONS", "GROUNDS"]
