"""The leg at a few instants of the stance (``figures/leg.png``): plan (dashed) over MuJoCo (solid), with the GRF.

Rows: every forward case (both grounds, where the slip is); columns: :data:`LEG_INSTANTS` instants across
the stance. The GRF arrows use the recording's fixed scale (:data:`validate.output.record_style.GRF_M_PER_N`).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from validate.judge.cases import FORMULATIONS, Case
from validate.judge.verdict import short
from validate.output.figure_style import fmt, mpl_rgb, new_figure
from validate.output.record_style import (
    FOURBAR_RGB,
    GRF_M_PER_N,
    GRF_RGB,
    LEG_CHAINS,
    MUJOCO_LEG_RGB,
    PLAN_RGB,
    SPRING_RGB,
    leg_polylines,
    replay_rank,
)

LEG_INSTANTS = 5  # instants drawn in leg.png
LEG_FIGURE = "leg.png"


def _leg_bounds(cases: Sequence[Case]) -> tuple[float, float, float, float]:
    xs, zs = [], []
    for c in cases:
        for pts in (c.points_mujoco, c.points_plan):
            for arr in pts.values():
                arr = np.asarray(arr, float)
                xs.append(arr[:, 0])
                zs.append(arr[:, 1])
    x, z = np.concatenate(xs), np.concatenate(zs)
    return float(np.nanmin(x)), float(np.nanmax(x)), float(np.nanmin(z)), float(np.nanmax(z))


def _draw_leg(ax, points: Mapping[str, np.ndarray], i: int, *, plan: bool, color) -> None:
    """MuJoCo: thick solid, four-bar purple, spring green. Plan: thin dashed on top, one colour."""
    for part, chain in LEG_CHAINS.items():
        for run in leg_polylines(points, chain):
            xy = np.array([points[n][i] for n in run], float)
            if plan:
                ax.plot(xy[:, 0], xy[:, 1], ls="--", color=color, lw=1.2 if part == "segments" else 0.9, zorder=6)
            elif part == "segments":
                ax.plot(xy[:, 0], xy[:, 1], color=color, lw=3.0, zorder=4)
            elif part == "fourbar":
                ax.plot(xy[:, 0], xy[:, 1], color=mpl_rgb(FOURBAR_RGB), lw=1.2, zorder=3)
            else:
                ax.plot(xy[:, 0], xy[:, 1], color=mpl_rgb(SPRING_RGB), lw=1.6, zorder=3)
    xy = np.array([p[i] for p in points.values()], float)
    if plan:
        ax.plot(xy[:, 0], xy[:, 1], "o", ms=2.6, color=color, mfc="white", mew=0.8, zorder=7)
    else:
        ax.plot(xy[:, 0], xy[:, 1], "o", ms=3.6, color=color, zorder=5)


def _draw_grf(ax, src: Mapping[str, np.ndarray], points, i: int, scale: float, *, dashed: bool, color) -> None:
    if scale <= 0 or "toe" not in points or "Ff" not in src or "Fn" not in src:
        return
    toe = np.asarray(points["toe"][i], float)
    f = np.array([src["Ff"][i], src["Fn"][i]], float)
    if not np.isfinite(f).all() or not np.isfinite(toe).all():
        return
    ax.annotate("", xy=toe + scale * f, xytext=toe, zorder=7 if dashed else 6,
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.1 if dashed else 2.0,
                            "linestyle": "--" if dashed else "-",
                            "shrinkA": 0, "shrinkB": 0, "mutation_scale": 11})


def _instants(c: Case) -> np.ndarray:
    return np.unique(np.linspace(0, len(c.t) - 1, LEG_INSTANTS).round().astype(int))


def leg_figure(cases: Sequence[Case]) -> Figure | None:
    """Rows: every forward case (both grounds, where the slip is). Columns: instants across the stance.
    None when no case has forward-replay points."""
    forms = [f for f in FORMULATIONS] + sorted({c.formulation for c in cases} - set(FORMULATIONS))
    forward = [c for c in cases if c.replay == "forward" and c.points_mujoco]
    rows = [(f, c) for f in forms for c in sorted((c for c in forward if c.formulation == f), key=replay_rank)]
    if not rows:
        return None
    drawn = [c for _, c in rows]
    x0, x1, z0, z1 = _leg_bounds(drawn)
    scale = GRF_M_PER_N  # fixed, the same as the rerun recording's
    pad = 0.08 * max(x1 - x0, z1 - z0)
    # Room for the GRF arrows at the toe, at the instants drawn.
    arrow_tips = [(np.asarray(pts["toe"], float) + scale * np.column_stack([src["Ff"], src["Fn"]]))[_instants(c)]
                  for c in drawn for pts, src in ((c.points_mujoco, c.mujoco), (c.points_plan, c.plan))
                  if "toe" in pts and "Ff" in src and "Fn" in src]
    if arrow_tips:
        tips = np.concatenate(arrow_tips)
        x0, x1 = min(x0, float(np.nanmin(tips[:, 0]))), max(x1, float(np.nanmax(tips[:, 0])))
        z0, z1 = min(z0, float(np.nanmin(tips[:, 1]))), max(z1, float(np.nanmax(tips[:, 1])))
    z0 = min(z0, 0.0)
    fig = new_figure(2.6 * LEG_INSTANTS + 0.4, 3.5 * len(rows) + 1.0)
    axes = fig.subplots(len(rows), LEG_INSTANTS, squeeze=False, sharex=True, sharey=True)
    mj_color = mpl_rgb(MUJOCO_LEG_RGB)
    plan_color = mpl_rgb(PLAN_RGB)
    grf_color = mpl_rgb(GRF_RGB)
    for r, (form, c) in enumerate(rows):
        idx = _instants(c)
        for k, ax in enumerate(axes[r]):
            if k >= len(idx):
                ax.set_axis_off()
                continue
            i = int(idx[k])
            ax.axhline(0.0, color="0.4", lw=1.0, zorder=1)
            if c.points_plan:
                _draw_leg(ax, c.points_plan, i, plan=True, color=plan_color)
                _draw_grf(ax, c.plan, c.points_plan, i, scale, dashed=True, color=plan_color)
            _draw_leg(ax, c.points_mujoco, i, plan=False, color=mj_color)
            _draw_grf(ax, c.mujoco, c.points_mujoco, i, scale, dashed=False, color=grf_color)
            ax.set_aspect("equal")
            ax.set_xlim(x0 - pad, x1 + pad)
            ax.set_ylim(z0 - pad, z1 + pad)
            ax.grid(True, alpha=0.25)
            ax.set_title(f"t = {c.t[i]:.3f} s", fontsize=9)
            if k == 0:
                ax.set_ylabel(f"{c.id}\n{short(c)}\nz [m]", fontsize=8.5)
            if r == len(rows) - 1:
                ax.set_xlabel("x [m]", fontsize=9)
    handles = [
        Line2D([], [], color=mj_color, lw=3.0, marker="o", ms=3.6, label="MuJoCo leg (toe-ankle-knee-hip)"),
        Line2D([], [], color=plan_color, lw=1.2, ls="--", marker="o", ms=2.6, mfc="white", label="plan leg (incl. spring)"),
        Line2D([], [], color=mpl_rgb(FOURBAR_RGB), lw=1.2, label="MuJoCo four-bar (hip-crank-coupler-knee)"),
        Line2D([], [], color=mpl_rgb(SPRING_RGB), lw=1.6, label="MuJoCo ankle spring T-H"),
        Line2D([], [], color=grf_color, lw=2.0, label=f"GRF at the toe, MuJoCo (1 cm = {fmt(0.01 / scale)} N)"),
        Line2D([], [], color=plan_color, lw=1.1, ls="--", label="GRF at the toe, plan"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    scale_txt = f"; GRF arrows: 1 cm = {fmt(0.01 / scale)} N" if scale > 0 else ""
    fig.suptitle(f"Leg over the stance, plan (dashed) vs MuJoCo (solid){scale_txt}", fontsize=11)
    return fig
