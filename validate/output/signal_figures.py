"""One figure per compared signal (``figures/{signal}.png``): the plan and every replay above, the error below.

Columns: the plans (the two formulations, then any named stance such as ``feasible``). The error is
MuJoCo minus the plan (toe pinned) or minus the analytic contact reference (frictional ground, the
reference drawn too), with the allowed band where it fits; display units of
:mod:`validate.output.record_style` (phi in degrees). A case expected to differ says so in its
legend ("off, differs as expected") instead of pass/FAIL.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from validate.judge.cases import FORMULATIONS, Case
from validate.judge.compare import allowed_error
from validate.judge.tolerances import CONTACT_REFERENCE_SETTLE
from validate.judge.verdict import row_status
from validate.output.figure_style import fmt, mpl_rgb, new_figure, null_locator
from validate.output.record_style import PLAN_RGB, contact_route_rgb, display, replay_rank, replay_style, shown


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
        status = row_status(case, bool(s["pass"]))
        text += f", {status}" + (", differs as expected" if case.expectation == "differ" and status == "off" else "")
    return text


def column_title(form: str) -> str:
    """A column's title: a formulation's plan, or a named stance (planned with the consistent formulation)."""
    return f"{form} formulation" if form in FORMULATIONS else f"stance '{form}' (consistent formulation)"


def _against(c: Case) -> str:
    """What the case's error is measured against: the plan, or on frictional ground the contact reference."""
    return "reference" if c.reference else "plan"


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
        ax.set_title(column_title(form))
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
            if signal in c.reference:
                ax.plot(c.t, pl, color=mpl_rgb(contact_route_rgb("reference")), lw=1.2, ls="--", zorder=4,
                        label="analytic contact reference (frictional ground)")
            ax.plot(c.t, mj, color=mpl_rgb(style["rgb"]), lw=1.3, label=str(style["label"]), zorder=3)
            err = mj - pl
            ax_err.plot(c.t, err, color=mpl_rgb(style["rgb"]), lw=1.2,
                        label=f"(MuJoCo - {_against(c)}) " + error_label(c, signal, err, unit))
            allowed = allowed_error(c, signal) if c.signals.get(signal) else None
            if allowed is not None and allowed > 0:
                band = _shown_value(signal, allowed)
                # The allowed band, only where it does not flatten the curves (else it is in the legend).
                if band <= 3.0 * np.nan_to_num(_max_abs(err), nan=0.0):
                    for y in (-band, band):
                        ax_err.axhline(y, color=mpl_rgb(style["rgb"]), lw=0.8, ls=":", zorder=1)
        for c in mine:
            for lo, hi in _unjudged(c):
                ax_err.axvspan(lo, hi, color="0.9", zorder=0, lw=0)
        ax_err.axhline(0.0, color="0.6", lw=0.8, zorder=1)
        ax.grid(True, alpha=0.3)
        ax_err.grid(True, alpha=0.3)
        ax.set_ylabel(f"{name} [{unit}]")
        # When one replay's error dwarfs another's (> 30x), a linear axis shows the small one as a
        # flat line at zero: switch to symlog, linear up to the smallest case's max |error|.
        peaks = [_max_abs(shown(signal, c.mujoco[signal]) - shown(signal, c.reference.get(signal, c.plan[signal])))
                 for c in mine]
        peaks = [v for v in peaks if np.isfinite(v) and v > 0]
        if len(peaks) > 1 and max(peaks) > 30.0 * min(peaks):
            lo, hi = int(np.ceil(np.log10(min(peaks)))), int(np.ceil(np.log10(max(peaks))))
            stride = max(1, int(np.ceil((hi - lo + 1) / 3)))
            decades = [10.0**k for k in range(lo, hi + 1, stride)]
            ax_err.set_yscale("symlog", linthresh=10.0**lo, linscale=0.6)
            ax_err.set_yticks([-d for d in reversed(decades)] + [0.0] + decades)
            ax_err.yaxis.set_minor_locator(null_locator())
            ax_err.set_ylim(-1.5 * max(peaks), 1.5 * max(peaks))
            ax_err.set_ylabel(f"{_error_name(mine)} [{unit}]\n(symlog, linear below {fmt(10.0**lo)})")
        else:
            ax_err.set_ylabel(f"{_error_name(mine)} [{unit}]")
        ax_err.set_xlabel("time t [s]")
        ax.tick_params(labelbottom=False)
        ax.legend(fontsize=8, loc="best")
        # Below the error axes, so that it hides no curve.
        ax_err.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.30), frameon=False,
                      title="allowed |error| = tol_abs + tol_rel x scale (dotted, where they fit)\n"
                      "shaded: not judged (frictional ground: settling, after lift-off)", title_fontsize=7.5)
    contact = any(signal in c.reference for c in cases)
    fig.suptitle(f"{name}: MuJoCo vs the plan (toe pinned)" + (" and vs the analytic contact reference (frictional ground)"
                                                              if contact else "")
                 + "; columns: " + ", ".join(column_title(f) for f in forms), fontsize=11)
    return fig


def _unjudged(c: Case) -> list[tuple[float, float]]:
    """The spans [s] a frictional-ground case's error is not judged on (shaded): before the settle
    time, and after the earlier lift-off of the reference and MuJoCo (then flight, another stance)."""
    if not c.reference:
        return []
    t0, t1 = float(c.t[0]), float(c.t[-1])
    spans = [(t0, CONTACT_REFERENCE_SETTLE)]
    lifts = [fig.get("liftoff_s") for who, fig in c.contact.items() if who in ("reference", "mujoco")]
    lifts = [v for v in lifts if v is not None]
    if lifts and min(lifts) < t1:
        spans.append((min(lifts), t1))
    return spans


def _error_name(mine: Sequence[Case]) -> str:
    """The error axis' name: "MuJoCo - plan", "MuJoCo - reference" or both."""
    kinds = sorted({_against(c) for c in mine}, key=["plan", "reference"].index)
    return "MuJoCo - " + " / ".join(kinds)
