"""Static figures of a validation run: one PNG per compared signal, and the leg at a few instants.

Everything is drawn with matplotlib's object API on an Agg canvas (no pyplot, no display, no global
state), so it runs headless and can be called from any thread. Each PNG is written under a
temporary name and moved into place, so a figure appears only when complete.

The drawing conventions shared with the rerun recording (:mod:`validate.output.record`) live here too:
which points make which segment (:data:`LEG_CHAINS`), the order and colours of the replays
(:data:`REPLAY_STYLE`) and the display units (phi in degrees in the figures only).
"""

from __future__ import annotations

import os
import zlib
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from validate.judge.cases import FORMULATIONS, SIGNALS, UNITS, Case

# Chains of named points drawn as polylines, in drawing order. A missing name breaks the chain
# there (the pieces on either side are still drawn). "fourbar" is motor 2's parallelogram:
# rack pivot (hip), crank tip, coupler end on the shank, and back along the shank to the knee.
LEG_CHAINS: dict[str, tuple[str, ...]] = {
    "segments": ("toe", "ankle", "knee", "hip"),
    "fourbar": ("hip", "crank", "coupler", "knee"),
    "spring": ("T", "H"),
}
# Replays in the order they are drawn and listed, with their colour (matplotlib "tab" palette,
# RGB 0-255 so rerun can use the same colours) and a readable name.
REPLAY_STYLE: dict[tuple[str, str], dict[str, object]] = {
    ("forward", "pinned"): {"rgb": (31, 119, 180), "label": "MuJoCo forward, toe pinned"},
    ("forward", "contact"): {"rgb": (255, 127, 14), "label": "MuJoCo forward, frictional contact"},
    ("inverse", "pinned"): {"rgb": (44, 160, 44), "label": "MuJoCo inverse, toe pinned"},
}
_SPARE_RGB = ((148, 103, 189), (140, 86, 75), (227, 119, 194), (127, 127, 127))
PLAN_RGB = (0, 0, 0)
FOURBAR_RGB = (148, 103, 189)
SPRING_RGB = (44, 160, 44)
GRF_RGB = (214, 39, 40)
LEG_INSTANTS = 5  # instants drawn in leg.png
LEG_FIGURE = "leg.png"
VERDICT_FIGURE = "verdicts.png"
DPI = 110


def replay_style(case: Case) -> dict[str, object]:
    """Colour (RGB 0-255) and label of a case's replay; unknown replays get spare colours."""
    key = (case.replay, case.ground)
    if key in REPLAY_STYLE:
        return REPLAY_STYLE[key]
    spare = _SPARE_RGB[zlib.crc32("/".join(key).encode()) % len(_SPARE_RGB)]
    return {"rgb": spare, "label": f"MuJoCo {case.replay}, {case.ground}"}


def replay_rank(case: Case) -> int:
    """Sort key: forward pinned, forward contact, inverse pinned, then anything else."""
    keys = list(REPLAY_STYLE)
    key = (case.replay, case.ground)
    return keys.index(key) if key in keys else len(keys)


def compared_signals(cases: Iterable[Case]) -> list[str]:
    """Signals compared by at least one case (present in its plan and MuJoCo data), in a fixed order."""
    cases = list(cases)
    order = list(dict.fromkeys([*SIGNALS["forward"], *SIGNALS["inverse"]]))
    found = {s for c in cases for s in c.compared if s in c.plan and s in c.mujoco}
    return [s for s in order if s in found] + sorted(found - set(order))


def leg_polylines(points: Mapping[str, np.ndarray], chain: Sequence[str]) -> list[list[str]]:
    """Split ``chain`` into runs of consecutive names present in ``points`` (runs of >= 2 names)."""
    runs, run = [], []
    for name in chain:
        if name in points:
            run.append(name)
        else:
            if len(run) >= 2:
                runs.append(run)
            run = []
    if len(run) >= 2:
        runs.append(run)
    return runs


def display(signal: str, values: np.ndarray) -> tuple[np.ndarray, str]:
    """Values and unit as shown in the figures: phi in degrees, everything else in SI."""
    values = np.asarray(values, float)
    if signal == "phi":
        return np.degrees(values), "deg"
    return values, UNITS.get(signal, "-")


def pick_leg_case(cases: Sequence[Case], formulation: str) -> Case | None:
    """The forward case drawn for a formulation: pinned if there is one, else any forward case."""
    forward = [c for c in cases if c.formulation == formulation and c.replay == "forward" and c.points_mujoco]
    forward.sort(key=replay_rank)
    return forward[0] if forward else None


def write_figures(cases: Sequence[Case], out_dir: Path) -> list[Path]:
    """Write ``out_dir/figures/{signal}.png`` per compared signal and ``out_dir/figures/leg.png``.

    Args:
        cases: the compared cases (any subset of formulation x replay x ground).
        out_dir: the run's output folder; ``figures/`` is created inside it.

    Returns:
        The paths written, signal figures first (in :func:`compared_signals` order), then the leg.
        The leg figure is left out when no case has forward-replay points.
    """
    cases = list(cases)
    fig_dir = Path(out_dir) / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for signal in compared_signals(cases):
        fig = _signal_figure(cases, signal)
        written.append(_save(fig, fig_dir / f"{signal}.png"))
    fig = _leg_figure(cases)
    if fig is not None:
        written.append(_save(fig, fig_dir / LEG_FIGURE))
    fig = _verdict_figure(cases)
    if fig is not None:
        written.append(_save(fig, fig_dir / VERDICT_FIGURE))
    from validate.output.contact_views import write_contact_figure  # frictional ground: the three routes

    written += write_contact_figure(cases, fig_dir)
    return written


def _verdict_figure(cases: Sequence[Case]):
    """Every case at one glance: per signal max |MuJoCo - plan| / allowed (log colour), and the verdict."""
    from matplotlib.colors import TwoSlopeNorm

    from validate.judge.verdict import short

    judged = [c for c in cases if c.signals]
    if not judged:
        return None
    signals = compared_signals(judged)
    ratio = np.full((len(judged), len(signals)), np.nan)
    for i, c in enumerate(judged):
        for j, sig in enumerate(signals):
            s = c.signals.get(sig)
            allowed = allowed_error(c, sig) if s else None
            if s and allowed:
                ratio[i, j] = float(s["max_abs_err"]) / allowed
    fig = _new_figure(1.1 * len(signals) + 5.5, 0.55 * len(judged) + 1.9)
    ax = fig.add_subplot()
    with np.errstate(divide="ignore"):
        logr = np.log10(ratio)
    im = ax.imshow(np.clip(logr, -2, 2), cmap="RdYlGn_r", norm=TwoSlopeNorm(0.0, -2.0, 2.0), aspect="auto")
    for i in range(len(judged)):
        for j in range(len(signals)):
            if np.isfinite(ratio[i, j]):
                ax.text(j, i, f"{ratio[i, j]:.2g}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(signals)), signals)
    ax.set_yticks(range(len(judged)), [f"{c.id} (expected: {c.expectation})\n{short(c)}" for c in judged], fontsize=8)
    ax.tick_params(top=True, labeltop=True, bottom=False, labelbottom=False)
    cb = fig.colorbar(im, ax=ax, shrink=0.9)
    cb.set_label("log10(max |MuJoCo - plan| / allowed)", fontsize=8)
    ax.set_title("Every case: max error / allowed error per signal (<= 1 passes); verdict against the expectation", fontsize=9)
    return fig


# ----------------------------------------------------------------------------------------------
# drawing


def _new_figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _null_locator():
    from matplotlib.ticker import NullLocator

    return NullLocator()


def _save(fig, path: Path) -> Path:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        fig.savefig(tmp, format="png", dpi=DPI)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _rgb(rgb) -> tuple[float, float, float]:
    return tuple(v / 255.0 for v in rgb)


def _max_abs(values: np.ndarray) -> float:
    """max |values| over the finite entries, NaN when there are none."""
    values = np.asarray(values, float)
    finite = values[np.isfinite(values)]
    return float(np.max(np.abs(finite))) if finite.size else float("nan")


def _fmt(v: float) -> str:
    return "nan" if not np.isfinite(v) else f"{v:.3g}"


def allowed_error(case: Case, signal: str) -> float | None:
    """The largest |MuJoCo - plan| that passes, in SI: ``tol_abs + tol_rel * scale``.

    The rule of :mod:`validate.judge.tolerances` (numpy.isclose style); None when the case carries no
    tolerances for the signal (e.g. before compare.py filled ``case.signals``).
    """
    s = case.signals.get(signal) or {}
    try:
        return float(s.get("tol_abs") or 0.0) + float(s.get("tol_rel") or 0.0) * float(s.get("scale") or 0.0)
    except (TypeError, ValueError):
        return None


def _error_label(case: Case, signal: str, err: np.ndarray, unit: str) -> str:
    """Legend text of an error curve: the judged max |error| against the allowed one, and the status.

    The judged value is compare.py's ``max_abs_err`` when present (it may skip a settling window,
    e.g. the first 10 ms of frictional contact), else the max over the curve drawn.
    """
    label = str(replay_style(case)["label"]).replace("MuJoCo ", "")
    s = case.signals.get(signal) or {}
    if s.get("max_abs_err") is not None:
        max_err = float(display(signal, np.array([float(s["max_abs_err"])]))[0][0])
    else:
        max_err = _max_abs(err)
    text = f"{label}: max|e| {_fmt(max_err)} {unit}"
    allowed = allowed_error(case, signal) if s else None
    if allowed is not None and allowed > 0:
        text += f" (allowed {_fmt(float(display(signal, np.array([allowed]))[0][0]))} {unit})"
    if "pass" in s:
        text += ", pass" if s["pass"] else ", FAIL"
    return text


def _signal_figure(cases: Sequence[Case], signal: str):
    """Columns: formulations. Top row: plan (black) and every replay; bottom row: MuJoCo - plan."""
    forms = [f for f in FORMULATIONS if any(c.formulation == f for c in cases)]
    forms += sorted({c.formulation for c in cases} - set(forms))
    fig = _new_figure(5.6 * len(forms) + 0.6, 7.4)
    grid = fig.add_gridspec(2, len(forms), height_ratios=[3.0, 1.6])
    unit = display(signal, np.zeros(1))[1]
    name = "phi (ankle deflection)" if signal == "phi" else signal
    value_axes = []
    for j, form in enumerate(forms):
        ax = fig.add_subplot(grid[0, j], sharey=value_axes[0] if value_axes else None)
        ax_err = fig.add_subplot(grid[1, j], sharex=ax)
        value_axes.append(ax)
        mine = sorted((c for c in cases if c.formulation == form and signal in c.compared
                       and signal in c.plan and signal in c.mujoco), key=replay_rank)
        ax.set_title(f"{form} formulation")
        if not mine:
            ax.text(0.5, 0.5, f"no case compares {signal}", ha="center", va="center", transform=ax.transAxes)
            ax_err.set_axis_off()
            continue
        plan_case = mine[0]
        plan, _ = display(signal, plan_case.plan[signal])
        ax.plot(plan_case.t, plan, color=_rgb(PLAN_RGB), lw=2.6, label="plan", zorder=2)
        for c in mine:
            style = replay_style(c)
            mj, _ = display(signal, c.mujoco[signal])
            pl, _ = display(signal, c.reference.get(signal, c.plan[signal]))  # frictional ground: vs the reference
            ax.plot(c.t, mj, color=_rgb(style["rgb"]), lw=1.3, label=str(style["label"]), zorder=3)
            err = mj - pl
            ax_err.plot(c.t, err, color=_rgb(style["rgb"]), lw=1.2, label=_error_label(c, signal, err, unit))
            allowed = allowed_error(c, signal) if c.signals.get(signal) else None
            if allowed is not None and allowed > 0:
                band = float(display(signal, np.array([allowed]))[0][0])
                # The allowed band, only where it does not flatten the curves (else it is in the legend).
                if band <= 3.0 * np.nan_to_num(_max_abs(err), nan=0.0):
                    for y in (-band, band):
                        ax_err.axhline(y, color=_rgb(style["rgb"]), lw=0.8, ls=":", zorder=1)
        ax_err.axhline(0.0, color="0.6", lw=0.8, zorder=1)
        ax.grid(True, alpha=0.3)
        ax_err.grid(True, alpha=0.3)
        ax.set_ylabel(f"{name} [{unit}]")
        # When one replay's error dwarfs another's (> 30x), a linear axis shows the small one as a
        # flat line at zero: switch to symlog, linear up to the smallest case's max |error|.
        peaks = [_max_abs(display(signal, c.mujoco[signal])[0] - display(signal, c.plan[signal])[0]) for c in mine]
        peaks = [v for v in peaks if np.isfinite(v) and v > 0]
        if len(peaks) > 1 and max(peaks) > 30.0 * min(peaks):
            lo, hi = int(np.ceil(np.log10(min(peaks)))), int(np.ceil(np.log10(max(peaks))))
            stride = max(1, int(np.ceil((hi - lo + 1) / 3)))
            decades = [10.0**k for k in range(lo, hi + 1, stride)]
            ax_err.set_yscale("symlog", linthresh=10.0**lo, linscale=0.6)
            ax_err.set_yticks([-d for d in reversed(decades)] + [0.0] + decades)
            ax_err.yaxis.set_minor_locator(_null_locator())
            ax_err.set_ylim(-1.5 * max(peaks), 1.5 * max(peaks))
            ax_err.set_ylabel(f"MuJoCo - plan [{unit}]\n(symlog, linear below {_fmt(10.0**lo)})")
        else:
            ax_err.set_ylabel(f"MuJoCo - plan [{unit}]")
        ax_err.set_xlabel("time t [s]")
        ax.tick_params(labelbottom=False)
        ax.legend(fontsize=8, loc="best")
        # Below the error axes, so that it hides no curve.
        ax_err.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.30), frameon=False,
                      title="allowed |error| = tol_abs + tol_rel x scale (dotted lines, where they fit)", title_fontsize=7.5)
    fig.suptitle(f"{name}: plan vs MuJoCo, both formulations", fontsize=12)
    return fig


def grf_scale(cases: Sequence[Case], height: float) -> float:
    """Arrow length per newton [m/N], a 1-2-5 number so the largest GRF is at most ~45% of ``height``."""
    peak = 0.0
    for c in cases:
        for src in (c.mujoco, c.plan):
            if "Ff" in src and "Fn" in src:
                mag = np.hypot(np.asarray(src["Ff"], float), np.asarray(src["Fn"], float))
                if np.isfinite(mag).any():
                    peak = max(peak, float(np.nanmax(mag)))
    if peak <= 0.0 or height <= 0.0:
        return 0.0
    raw = 0.45 * height / peak
    exp = np.floor(np.log10(raw))
    for m in (5.0, 2.0, 1.0):
        if m * 10**exp <= raw:
            return float(m * 10**exp)
    return float(10**exp)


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
                ax.plot(xy[:, 0], xy[:, 1], color=_rgb(FOURBAR_RGB), lw=1.2, zorder=3)
            else:
                ax.plot(xy[:, 0], xy[:, 1], color=_rgb(SPRING_RGB), lw=1.6, zorder=3)
    xy = np.array([p[i] for p in points.values()], float)
    if plan:
        ax.plot(xy[:, 0], xy[:, 1], "o", ms=2.6, color=color, mfc="white", mew=0.8, zorder=7)
    else:
        ax.plot(xy[:, 0], xy[:, 1], "o", ms=3.6, color=color, zorder=5)


def _draw_grf(ax, case: Case, src: Mapping[str, np.ndarray], points, i: int, scale: float, *, dashed: bool, color) -> None:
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


def _leg_figure(cases: Sequence[Case]):
    """Rows: every forward case (both grounds, where the slip is). Columns: instants across the stance."""
    from validate.output.record_style import GRF_M_PER_N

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
    fig = _new_figure(2.6 * LEG_INSTANTS + 0.4, 3.5 * len(rows) + 1.0)
    axes = fig.subplots(len(rows), LEG_INSTANTS, squeeze=False, sharex=True, sharey=True)
    mj_color = _rgb(REPLAY_STYLE[("forward", "pinned")]["rgb"])
    plan_color = _rgb(PLAN_RGB)
    grf_color = _rgb(GRF_RGB)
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
                _draw_grf(ax, c, c.plan, c.points_plan, i, scale, dashed=True, color=plan_color)
            _draw_leg(ax, c.points_mujoco, i, plan=False, color=mj_color)
            _draw_grf(ax, c, c.mujoco, c.points_mujoco, i, scale, dashed=False, color=grf_color)
            ax.set_aspect("equal")
            ax.set_xlim(x0 - pad, x1 + pad)
            ax.set_ylim(z0 - pad, z1 + pad)
            ax.grid(True, alpha=0.25)
            ax.set_title(f"t = {c.t[i]:.3f} s", fontsize=9)
            if k == 0:
                from validate.judge.verdict import short

                ax.set_ylabel(f"{c.id}\n{short(c)}\nz [m]", fontsize=8.5)
            if r == len(rows) - 1:
                ax.set_xlabel("x [m]", fontsize=9)
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=mj_color, lw=3.0, marker="o", ms=3.6, label="MuJoCo leg (toe-ankle-knee-hip)"),
        Line2D([], [], color=plan_color, lw=1.2, ls="--", marker="o", ms=2.6, mfc="white", label="plan leg (incl. spring)"),
        Line2D([], [], color=_rgb(FOURBAR_RGB), lw=1.2, label="MuJoCo four-bar (hip-crank-coupler-knee)"),
        Line2D([], [], color=_rgb(SPRING_RGB), lw=1.6, label="MuJoCo ankle spring T-H"),
        Line2D([], [], color=grf_color, lw=2.0, label=f"GRF at the toe, MuJoCo (1 cm = {_fmt(0.01 / scale)} N)"),
        Line2D([], [], color=plan_color, lw=1.1, ls="--", label="GRF at the toe, plan"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    scale_txt = f"; GRF arrows: 1 cm = {_fmt(0.01 / scale)} N" if scale > 0 else ""
    fig.suptitle(f"Leg over the stance, plan (dashed) vs MuJoCo (solid){scale_txt}", fontsize=11)
    return fig
