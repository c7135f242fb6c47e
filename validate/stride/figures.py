"""Figures of ``python -m validate stride`` and leglab's leg for its recording (:mod:`validate.stride.recording`).

stride_states.png: apex height and forward speed per stride, every route.
stride_grf.png: the GRF (Fn, Ff) over the strides, every route, the axes cut at GRF_SHOWN_BW body weights.
Colours: :data:`validate.output.record_style.STRIDE_ROUTE_RGB` (the recording's too).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from leglab.model import kinematics
from leglab.model.params import Params
from leglab.stride.stride import Reference, StrideRecord
from validate.output.record_style import GRF_SHOWN_BW, stride_route_label, stride_route_rgb
from validate.stride.engines import LEG_POINTS


def _hex(route: str) -> str:
    return "#%02x%02x%02x" % stride_route_rgb(route)


def analytic_series(p: Params, ref: Reference, recs: list[StrideRecord]) -> dict[str, Any]:
    """leglab's strides as one time series on its stance and flight samples: t, Ff, Fn, toe (N, 2),
    com (N, 2) (interpolated from each stride's uniform series) and the leg's points ``leg`` (N, P, 2)
    [m] in the world, named by ``leg_points`` (the engines' :data:`validate.stride.engines.LEG_POINTS`)."""
    coeffs = kinematics.coefficients(p)
    ts, ff, fn, legs = [], [], [], []
    for r in recs:
        tr = r.traj
        for phase in ("stance", "flight"):
            t = tr[f"t_{phase}"]
            a = ref.arrays(t)
            q = np.array([a["q12"][0], a["q12"][1], tr[f"phi3_{phase}"]])
            if phase == "stance":  # the toe on the ground, where it sticks or slides
                toe = np.stack([tr["toe_x_stance"], np.zeros_like(t)])
                ff.append(tr["Ff"])
                fn.append(tr["Fn"])
            else:
                toe = tr["toe_xz"]
                ff.append(np.zeros_like(t))
                fn.append(np.zeros_like(t))
            legs.append(np.stack([(toe + kinematics.point(coeffs[n], q)[0]).T for n in LEG_POINTS], axis=1))
            ts.append(t)
    if not ts:
        return {"t": np.zeros(0), "Ff": np.zeros(0), "Fn": np.zeros(0), "toe": np.zeros((0, 2)), "com": np.zeros((0, 2)),
                "leg": np.zeros((0, len(LEG_POINTS), 2)), "leg_points": LEG_POINTS}
    t, leg = np.concatenate(ts), np.concatenate(legs)
    uniform = [r.traj["series"] for r in recs if r.traj.get("series") is not None]
    if uniform:
        tu = np.concatenate([u["t"] for u in uniform])
        cu = np.concatenate([np.asarray(u["com"], float) for u in uniform])
        order = np.argsort(tu, kind="stable")
        com = np.column_stack([np.interp(t, tu[order], cu[order, k]) for k in (0, 1)])
    else:
        com = np.full((t.size, 2), np.nan)
    return {"t": t, "Ff": np.concatenate(ff), "Fn": np.concatenate(fn), "toe": leg[:, 0], "com": com, "leg": leg,
            "leg_points": LEG_POINTS}


def write_figures(out: Path, p: Params, ref: Reference, series: dict[str, Any],
                  routes: dict[str, list[dict[str, float]]]) -> list[Path]:
    """The two PNGs; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    paths = []
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for name, rows in routes.items():
        k = np.arange(1, len(rows) + 1)
        for ax, key, label in ((axes[0], "apex_z_m", "apex height of the COM [m]"),
                               (axes[1], "apex_dx_mps", "forward speed in flight [m/s]")):
            ax.plot(k, [r[key] for r in rows], "o-", color=_hex(name), label=stride_route_label(name))
            ax.set_ylabel(label)
    axes[0].legend()
    axes[1].set_xlabel("stride")
    axes[1].xaxis.set_major_locator(MaxNLocator(integer=True))
    fig.suptitle("per-stride states (open-loop reference)")
    fig.tight_layout()
    paths.append(out / "stride_states.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    bw = p.body_weight
    for name, s in series.items():
        if s is None or not len(s["t"]):
            continue
        axes[0].plot(s["t"], np.asarray(s["Fn"]) / bw, color=_hex(name), lw=0.9, label=stride_route_label(name))
        axes[1].plot(s["t"], np.asarray(s["Ff"]) / bw, color=_hex(name), lw=0.9, label=stride_route_label(name))
    # the engines' impacts are force spikes of a few steps (leglab's are impulses): the axes show the stances
    axes[0].set_ylim(-0.2, GRF_SHOWN_BW)
    axes[1].set_ylim(-GRF_SHOWN_BW / 2, GRF_SHOWN_BW / 2)
    axes[0].set_ylabel("Fn [body weights]")
    axes[1].set_ylabel("Ff [body weights]")
    axes[1].set_xlabel("t [s]")
    for k in range(1, int(max(s["t"][-1] for s in series.values() if s is not None and len(s["t"])) / ref.period) + 1):
        for ax in axes:
            ax.axvline(k * ref.period, color="0.8", lw=0.6, zorder=0)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"ground reaction force over the strides, axes cut at {GRF_SHOWN_BW:g} / {GRF_SHOWN_BW / 2:g} body weights "
                 f"({bw:.3g} N):\nthe impact spikes run off the top; grey: period ends", fontsize=10)
    fig.tight_layout()
    paths.append(out / "stride_grf.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
