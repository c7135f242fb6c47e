"""Figures and the rerun recording of ``python -m validate stride``.

stride_states.png: apex height and forward speed per stride, leglab vs MuJoCo vs Drake.
stride_grf.png: the GRF (Ff, Fn) over the strides, the three routes.
stride.rrd: leglab's leg animated (toe-ankle-knee-hip), each route's GRF arrow at its toe, Fn as
time series, and a marker per stride at its touch-down.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from leglab.model import kinematics
from leglab.model.params import Params
from leglab.stride.stride import Reference, StrideRecord

COLORS = {"analytic": "#1f77b4", "analytic_servo": "#9467bd", "mujoco": "#d62728", "drake": "#2ca02c"}
RGB = {"analytic": (31, 119, 180), "analytic_servo": (148, 103, 189), "mujoco": (214, 39, 40), "drake": (44, 160, 44)}
CHAIN = ("toe", "ankle", "knee", "hip")
GRF_SHOWN_BW = 6.0  # the GRF figure's range [body weights]


def analytic_series(p: Params, ref: Reference, recs: list[StrideRecord]) -> dict[str, np.ndarray]:
    """leglab's strides as one time series: t, Ff, Fn, and the leg points (N, 4, 2) in the world."""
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
            legs.append(np.stack([(toe + kinematics.point(coeffs[n], q)[0]).T for n in CHAIN], axis=1))
            ts.append(t)
    if not ts:
        return {"t": np.zeros(0), "Ff": np.zeros(0), "Fn": np.zeros(0), "leg": np.zeros((0, 4, 2))}
    return {"t": np.concatenate(ts), "Ff": np.concatenate(ff), "Fn": np.concatenate(fn), "leg": np.concatenate(legs)}


def write_figures(out: Path, p: Params, ref: Reference, series: dict[str, Any],
                  routes: dict[str, list[dict[str, float]]]) -> list[Path]:
    """The two PNGs; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for name, rows in routes.items():
        k = np.arange(1, len(rows) + 1)
        for ax, key, label in ((axes[0], "apex_z_m", "apex height of the COM [m]"),
                               (axes[1], "apex_dx_mps", "forward speed in flight [m/s]")):
            ax.plot(k, [r[key] for r in rows], "o-", color=COLORS[name], label=name)
            ax.set_ylabel(label)
    axes[0].legend()
    axes[1].set_xlabel("stride")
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
        axes[0].plot(s["t"], np.asarray(s["Fn"]) / bw, color=COLORS[name], lw=0.9, label=name)
        axes[1].plot(s["t"], np.asarray(s["Ff"]) / bw, color=COLORS[name], lw=0.9, label=name)
    # the engines' impacts are force spikes of a few steps (leglab's are impulses): the axes show the stances
    axes[0].set_ylim(-0.2, GRF_SHOWN_BW)
    axes[1].set_ylim(-GRF_SHOWN_BW, GRF_SHOWN_BW)
    axes[0].set_ylabel("Fn [body weights]")
    axes[1].set_ylabel("Ff [body weights]")
    axes[1].set_xlabel("t [s]")
    for k in range(1, int(max(s["t"][-1] for s in series.values() if s is not None and len(s["t"])) / ref.period) + 1):
        for ax in axes:
            ax.axvline(k * ref.period, color="0.8", lw=0.6, zorder=0)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"ground reaction force over the strides (grey: period ends; impact spikes above {GRF_SHOWN_BW} BW cut)")
    fig.tight_layout()
    paths.append(out / "stride_grf.png")
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths


def write_recording(path: Path, p: Params, ref: Reference, recs: list[StrideRecord], engines: dict[str, Any]) -> Path:
    """stride.rrd (rerun 0.41): the leg, GRF arrows, Fn series, a marker per stride."""
    import rerun as rr
    import rerun.blueprint as rrb

    rec = rr.RecordingStream("leglab_stride", recording_id="stride", send_properties=False)
    blueprint = rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin="/world", name="leg"),
                                             rrb.TimeSeriesView(origin="/Fn", name="Fn [N]")))
    rec.save(path, default_blueprint=blueprint)
    scale = 0.1 / (p.body_weight)  # 10 cm per body weight
    screen = lambda xz: np.asarray(xz, float) * np.array([1.0, -1.0])  # noqa: E731  z up -> screen y down
    ana = analytic_series(p, ref, recs)
    series = {"analytic": ana, **{k: v["series"] for k, v in engines.items() if v["series"] is not None}}
    for name, s in series.items():
        if not len(s["t"]):
            continue
        times = [rr.TimeColumn("time", duration=np.asarray(s["t"], float))]
        rec.log(f"/Fn/{name}", rr.SeriesLines(names=name, colors=[RGB[name]]), static=True)
        rec.send_columns(f"/Fn/{name}", indexes=times, columns=rr.Scalars.columns(scalars=np.asarray(s["Fn"], float)))
        toe = ana["leg"][:, 0] if name == "analytic" else s["toe"]
        vec = screen(scale * np.column_stack([s["Ff"], s["Fn"]]))
        rec.send_columns(f"/world/grf/{name}", indexes=times,
                         columns=rr.Arrows2D.columns(vectors=vec, origins=screen(toe)))
        rec.log(f"/world/grf/{name}", rr.Arrows2D.from_fields(colors=[RGB[name]]), static=True)
    if len(ana["t"]):
        strips = [screen(leg) for leg in ana["leg"]]
        rec.send_columns("/world/leg", indexes=[rr.TimeColumn("time", duration=ana["t"])],
                         columns=rr.LineStrips2D.columns(strips=strips).partition(np.ones(len(strips), np.int64)))
        rec.log("/world/leg", rr.LineStrips2D.from_fields(colors=[RGB["analytic"]]), static=True)
    marks = [[r.toe_x_td, 0.0] for r in recs]
    if marks:
        rec.log("/world/touchdowns", rr.Points2D(screen(marks), labels=[f"stride {i + 1}" for i in range(len(marks))],
                                                 colors=[(255, 160, 0)]), static=True)
    x = [m[0] for m in marks] + [0.0]
    rec.log("/world/ground", rr.LineStrips2D([[[min(x) - 0.3, 0.0], [max(x) + 0.3, 0.0]]], colors=[(120, 120, 120)]), static=True)
    rec.flush()
    return path
