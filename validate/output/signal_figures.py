"""One figure per compared signal (``figures/{signal}.png``): the plan and every replay above, the error below.

Columns: the formulations. The error is MuJoCo minus the plan (on frictional ground: minus the analytic
contact reference), with the allowed band where it fits; display units of
:mod:`validate.output.record_style` (phi in degrees).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from validate.judge.cases import FORMULATIONS, Case
from validate.judge.compare import allowed_error
from validate.output.figure_style import fmt, mpl_rgb, new_figure, null_locator
from validate.output.record_style import PLAN_RGB, display, replay_rank, replay_style, shown


def _max_abs(values: np.ndarray) -> float:
    """max |values| over the finite entries, NaN when there are none."""
    values = np.asarray(values, float)
    finite = values[np.isfinite(values)]
    return float(np.max(np.abs(finite))) if finite.size else float("nan")


def _shown_value(signal: str, value: float) -> float:
    return float(shown(signal, np.array([value]))[0])


def error_label(case: Case, signal: str, err: np.ndarray, unit: str) -> str:
    """Legend text of an error curve: the judged max |error| against the allowed one, and the status.

    The judged value is compare.py's ``max_abs_err`` when present (it may skip a settling window,
    e.g. the first 10 ms of frictional contact), else the max over the curve drawn.
    """
    label = str(replay_style(case)["label"]).replace("MuJoCo ", "")
    s = case.signals.get(signal) or {}
    if s.get("max_abs_err") is not None:
        max_err = _shown_value(signal, float(s["max_abs_err"]))
    else:
        max_err = _max_abs(err)
    text = f"{label}: max|e| {fmt(max_err)} {unit}"
    allowed = allowed_error(case, signal) if s else None
    if allowed is not None and allowed > 0:
        text += f" (allowed {fmt(_shown_value(signal, allowed))} {unit})"
    if "pass" in s:
        text += ", pass" if s["pass"] else ", FAIL"
    return text


def signal_figure(cases: Sequence[Case], signal: str) -> Figure:
    """Columns: formulations. Top row: plan (black) and every replay; bottom row: MuJoCo - plan."""
    forms = [f for f in FORMULATIONS if any(c.formulation == f for c in cases)]
    forms += sorted({c.formulation for c in cases} - set(forms))
    fig = new_figure(5.6 * len(forms) + 0.6, 7.4)
    grid = fig.add_gridspec(2, len(forms), height_ratios=[3.0, 1.6])
    unit = display(signal)[0]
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
        plan = shown(signal, plan_case.plan[signal])
        ax.plot(plan_case.t, plan, color=mpl_rgb(PLAN_RGB), lw=2.6, label="plan", zorder=2)
        for c in mine:
            style = replay_style(c)
            mj = shown(signal, c.mujoco[signal])
            pl = shown(signal, c.reference.get(signal, c.plan[signal]))  # frictional ground: vs the reference
            ax.plot(c.t, mj, color=mpl_rgb(style["rgb"]), lw=1.3, label=str(style["label"]), zorder=3)
            err = mj - pl
            ax_err.plot(c.t, err, color=mpl_rgb(style["rgb"]), lw=1.2, label=error_label(c, signal, err, unit))
            allowed = allowed_error(c, signal) if c.signals.get(signal) else None
            if allowed is not None and allowed > 0:
                band = _shown_value(signal, allowed)
                # The allowed band, only where it does not flatten the curves (else it is in the legend).
                if band <= 3.0 * np.nan_to_num(_max_abs(err), nan=0.0):
                    for y in (-band, band):
                        ax_err.axhline(y, color=mpl_rgb(style["rgb"]), lw=0.8, ls=":", zorder=1)
        ax_err.axhline(0.0, color="0.6", lw=0.8, zorder=1)
        ax.grid(True, alpha=0.3)
        ax_err.grid(True, alpha=0.3)
        ax.set_ylabel(f"{name} [{unit}]")
        # When one replay's error dwarfs another's (> 30x), a linear axis shows the small one as a
        # flat line at zero: switch to symlog, linear up to the smallest case's max |error|.
        peaks = [_max_abs(shown(signal, c.mujoco[signal]) - shown(signal, c.plan[signal])) for c in mine]
        peaks = [v for v in peaks if np.isfinite(v) and v > 0]
        if len(peaks) > 1 and max(peaks) > 30.0 * min(peaks):
            lo, hi = int(np.ceil(np.log10(min(peaks)))), int(np.ceil(np.log10(max(peaks))))
            stride = max(1, int(np.ceil((hi - lo + 1) / 3)))
            decades = [10.0**k for k in range(lo, hi + 1, stride)]
            ax_err.set_yscale("symlog", linthresh=10.0**lo, linscale=0.6)
            ax_err.set_yticks([-d for d in reversed(decades)] + [0.0] + decades)
            ax_err.yaxis.set_minor_locator(null_locator())
            ax_err.set_ylim(-1.5 * max(peaks), 1.5 * max(peaks))
            ax_err.set_ylabel(f"MuJoCo - plan [{unit}]\n(symlog, linear below {fmt(10.0**lo)})")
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
