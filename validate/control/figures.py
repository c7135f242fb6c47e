"""control_states.png and control_inputs.png: per disturbance, every route and controller over the strides.

control_states.png: one row per disturbance, the apex height's and the forward speed's deviation
from the run's target [%] (the apex its controller regulates: the gait's, or the servo law's orbit's) (the recovery band of RECOVERED_PCT shaded), a route a colour, a controller a
line style, the disturbed stride marked, a fall a cross. control_inputs.png: the inputs the two
controllers chose (k_scale, swing time, retraction), the same layout.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from leglab.stride import control
from validate.judge.tolerances import RECOVERED_PCT
from validate.output.record_style import STRIDE_ROUTE_RGB

ROUTE_COLOUR = {"leglab": STRIDE_ROUTE_RGB["analytic"], "leglab_servo": STRIDE_ROUTE_RGB["analytic_servo"],
                "mujoco": STRIDE_ROUTE_RGB["mujoco"], "drake": STRIDE_ROUTE_RGB["drake"]}
MODE_STYLE = {"open": ":", "variable": "-", "fixed": "--"}
DEV_SHOWN_PCT = 30.0  # the deviation axes stop here (a fall's last strides run off them)


def _rgb(route: str) -> tuple[float, float, float]:
    return tuple(c / 255 for c in ROUTE_COLOUR[route])


def write_figures(out: Path, doc: dict[str, Any]) -> None:
    cases = doc["cases"]
    n = len(cases)
    fig, axes = plt.subplots(n, 2, figsize=(12, 2.4 * n + 0.8), squeeze=False, sharex=True)
    for row, (name, entry) in zip(axes, cases.items()):
        for m, per_route in entry["runs"].items():
            for r, run in per_route.items():
                k = [s["stride"] for s in run["strides"]]
                for ax, key in zip(row, ("apex_z_m", "apex_dx_mps")):
                    ax.plot(k, [d[key] for d in run["deviation_pct"]], MODE_STYLE[m], color=_rgb(r), lw=1.2,
                            label=f"{r}, {m}")
                    fall = run["summary"]["fall"]
                    if fall:
                        ax.plot([fall["stride"]], [0.0], "x", color=_rgb(r), ms=8)
        d = entry["disturbance"]
        for ax, what in zip(row, ("apex height", "forward speed")):
            ax.axhspan(-RECOVERED_PCT, RECOVERED_PCT, color="0.85", lw=0)
            if d["kind"] != "servos":
                ax.axvline(d["stride"], color="0.4", lw=0.8)
            ax.set_ylim(-DEV_SHOWN_PCT, DEV_SHOWN_PCT)
            ax.set_title(f"{name}: {what} vs the target [%]", fontsize=9)
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("stride")
    axes[0, 1].legend(fontsize=7, ncol=3, loc="upper right")
    fig.suptitle("validate control: deviation from each run's target apex (the gait's; the servo law's orbit's for a "
                 f"design at it) (band: recovered, +-{RECOVERED_PCT:g} %; x: a fall; "
                 f"axes cut at +-{DEV_SHOWN_PCT:g} %)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / (2.4 * n + 0.8)))  # room for the title
    fig.savefig(out / "control_states.png", dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(n, 3, figsize=(14, 2.4 * n + 0.8), squeeze=False, sharex=True)
    units = {"k_scale": "", "swing_s": " [s]", "retract_deg": " [deg]"}
    for row, (name, entry) in zip(axes, cases.items()):
        for m, per_route in entry["runs"].items():
            if m == "open":
                continue
            for r, run in per_route.items():
                k = [s["stride"] for s in run["strides"]]
                for ax, key in zip(row, control.INPUTS):
                    ax.plot(k, [s[key] for s in run["strides"]], MODE_STYLE[m], color=_rgb(r), lw=1.2, label=f"{r}, {m}")
        for ax, key in zip(row, control.INPUTS):
            ax.set_title(f"{name}: {key}{units[key]}", fontsize=9)
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("stride")
    axes[0, 2].legend(fontsize=7, ncol=2, loc="upper right")
    fig.suptitle("validate control: the inputs each controller chose (variable: all three; fixed: k_scale held at 1)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / (2.4 * n + 0.8)))
    fig.savefig(out / "control_inputs.png", dpi=110)
    plt.close(fig)
