"""control.rrd (rerun-sdk 0.41): the controlled strides of ``python -m validate control``.

One tab per disturbance. Its 3D view (the x-z plane looked at along +y, z up, world metres) holds
MuJoCo's and Drake's legs under the variable-stiffness controller (``/{case}/legs/{engine}``:
toe-ankle-knee-hip in the engine's colour, the spring T-H), the ground as each engine met it
(``ground``: a step drawn where that engine's toe was when it came; the world's z is the engine's
plus the ground's height, since a step is the flying leg translated), the friction patch
(``patch``: the ground under the toe over the patched stance, in red) and one marker a stride
at its apex (``apex``, labelled with the stride number). Beside it the apex height and forward
speed a stride, every route and controller (``/{case}/per_stride/...``). Timeline ``time`` [s].
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from leglab.stride.disturbances import Disturbance
from validate.control.figures import ROUTE_COLOUR
from validate.control.routes import ANALYTIC_ROUTES
from validate.output.record_style import COM_RGB, GROUND_RGB, SPRING_RGB
from validate.output.rrd_file import rrd_file
from validate.stride.engines import LEG_POINTS

TIMELINE = "time"
PATCH_RGB = (214, 39, 40)
LEG_CHAIN = ("toe", "ankle", "knee", "hip")
SHOWN_MODE = "variable"  # the controller whose legs the views show


def _world(xz: np.ndarray) -> np.ndarray:
    xz = np.asarray(xz, float)
    return np.stack([xz[..., 0], np.zeros(xz.shape[:-1]), xz[..., 1]], axis=-1)


def _log_legs(rec, rr, root: str, engine: str, legs: dict[str, np.ndarray], rows: list[dict[str, Any]], case: Disturbance) -> None:
    t, pts, gz = legs["t"], legs["leg"].copy(), legs["ground_z"]
    if not len(t):
        return
    pts[..., 1] += gz[:, None]  # the engine's heights are above the ground it has met
    idx = {n: i for i, n in enumerate(LEG_POINTS)}
    chain = [_world(pts[:, idx[n]]) for n in LEG_CHAIN]
    strips = [np.stack([c[i] for c in chain]) for i in range(len(t))]
    times = [rr.TimeColumn(TIMELINE, duration=t)]
    colour = ROUTE_COLOUR[engine]
    rec.send_columns(f"{root}/segments", indexes=times, columns=rr.LineStrips3D.columns(strips=strips))
    rec.log(f"{root}/segments", rr.LineStrips3D.from_fields(colors=[colour], radii=rr.Radius.ui_points(3.0)), static=True)
    spring = [np.stack([_world(pts[i, idx["T"]]), _world(pts[i, idx["H"]])]) for i in range(len(t))]
    rec.send_columns(f"{root}/spring", indexes=times, columns=rr.LineStrips3D.columns(strips=spring))
    rec.log(f"{root}/spring", rr.LineStrips3D.from_fields(colors=[SPRING_RGB], radii=rr.Radius.ui_points(1.5)), static=True)
    # the ground as this engine met it: level pieces joined where its height changed
    toe_x = pts[:, idx["toe"], 0]
    change = np.flatnonzero(np.diff(gz) != 0) + 1
    xs = np.concatenate([[toe_x.min() - 0.1], toe_x[change], [toe_x.max() + 0.1]])
    levels = np.concatenate([[gz[0]], gz[change]])
    line = []
    for a, b, z in zip(xs[:-1], xs[1:], levels):
        line += [[a, 0.0, z], [b, 0.0, z]]
    rec.log(f"{root}/ground", rr.LineStrips3D([line], colors=[GROUND_RGB], radii=rr.Radius.ui_points(1.5)), static=True)
    if case.kind == "friction" and len(rows) >= case.stride:
        r = rows[case.stride - 1]
        x_at = np.interp([r.get("t_td_s", np.nan)], t, toe_x) if "t_td_s" in r else [toe_x.min()]
        x0 = float(x_at[0])
        rec.log(f"{root}/patch", rr.LineStrips3D([[[x0 - 0.02, 0.0, 0.0], [x0 + 0.02, 0.0, 0.0]]], colors=[PATCH_RGB],
                                                 radii=rr.Radius.ui_points(4.0)), static=True)
    apex = [(r["stride"], r["apex_x_m"], r["apex_z_m"]) for r in rows if np.isfinite(r.get("apex_x_m", np.nan))]
    if apex:
        rec.log(f"{root}/apex", rr.Points3D(_world(np.array([[a[1], a[2]] for a in apex])), colors=[COM_RGB],
                                            radii=rr.Radius.ui_points(4.0), labels=[str(a[0]) for a in apex],
                                            show_labels=True), static=True)


def _blueprint(cases: Sequence[Disturbance]):
    import rerun.blueprint as rrb

    tabs = []
    for c in cases:
        view = rrb.Spatial3DView(origin=f"/{c.name}/legs", name=f"{c.name}: MuJoCo, Drake ({SHOWN_MODE} stiffness)",
                                 line_grid=False)
        plots = rrb.Vertical(rrb.TimeSeriesView(origin=f"/{c.name}/per_stride/apex_z", name="apex height [m] a stride"),
                             rrb.TimeSeriesView(origin=f"/{c.name}/per_stride/apex_dx", name="forward speed [m/s] a stride"))
        tabs.append(rrb.Horizontal(view, plots, column_shares=[3, 2], name=c.name))
    return rrb.Blueprint(rrb.Tabs(*tabs), rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
                         rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="paused", loop_mode="all"))


def write_recording(path: Path, results: dict[tuple[str, str, str], dict[str, Any]], cases: Sequence[Disturbance],
                    routes: Sequence[str], gait: dict[str, float]) -> Path:
    """control.rrd from every run's rows and the engines' thinned legs; written under a temporary name."""
    import rerun as rr

    with rrd_file(path, "leglab_control", "control", "leglab control: the controlled gait under disturbances",
                  _blueprint(cases)) as rec:
        for c in cases:
            for engine in (r for r in routes if r not in ANALYTIC_ROUTES):
                res = results[(c.name, SHOWN_MODE, engine)]
                rec.log(f"/{c.name}/legs", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
                _log_legs(rec, rr, f"/{c.name}/legs/{engine}", engine, res["legs"], res["strides"], c)
            for (name, mode, route), res in results.items():
                if name != c.name or not res["strides"]:
                    continue
                k = np.array([s["stride"] for s in res["strides"]], float)
                for key in ("apex_z", "apex_dx"):
                    entity = f"/{c.name}/per_stride/{key}/{route}_{mode}"
                    vals = np.array([s[f"{key}_{'m' if key == 'apex_z' else 'mps'}"] for s in res["strides"]], float)
                    rec.log(entity, rr.SeriesLines(names=f"{route}, {mode}", colors=[ROUTE_COLOUR[route]]), static=True)
                    rec.send_columns(entity, indexes=[rr.TimeColumn(TIMELINE, duration=_stride_times(res, k))],
                                     columns=rr.Scalars.columns(scalars=vals))
    return path


def _stride_times(res: dict[str, Any], k: np.ndarray) -> np.ndarray:
    """Each stride's time on the timeline [s]: its start (the sum of the durations before it)."""
    d = np.array([s["duration_s"] for s in res["strides"]], float)
    return np.concatenate([[0.0], np.cumsum(d)[:-1]])[: len(k)]
