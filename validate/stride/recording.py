"""stride.rrd (rerun-sdk 0.41): the strides of ``python -m validate stride``, every route side by side.

What the file holds (timeline ``time``, a duration in seconds from the first touch-down):

- ``/legs/{route}/...`` for leglab (ideal servos), MuJoCo and Drake, each in its own 3D view of the
  x-z plane looked at along +y (x right, z up, world metres; hovering shows z up, as in
  validation.rrd): ``segments`` (toe-ankle-knee-hip, the route's colour), ``fourbar`` (MuJoCo's
  crank and coupler; leglab and Drake model motor 2 without one), ``spring`` (T-H), ``toe`` (a
  marker), ``grf`` (the ground reaction at the toe, validation.rrd's scale 1 cm = 5 N, cut at
  :data:`GRF_SHOWN_BW` body weights), ``com_path`` (the whole leg's COM over the run, static),
  ``apex`` (each stride's apex, labelled with its stride number k, static) and ``ground``. ``/legs_key`` is
  the legend. Leg frames are thinned to :data:`LEG_DT` (the plots keep every sample).
- ``/grf/{Fn,Ff}/{route}``: the four routes' forces [N], every sample; the views' axes stop at
  GRF_SHOWN_BW body weights (named in the view), so the stance is readable and the impact spikes
  run off the top.
- ``/mode/{route}``: the contact mode from the toe (0 stick, 1 slide, 2 flight; one definition,
  :func:`contact_mode`), one strip per route.
- ``/per_stride/{apex_z,apex_dx}/{route}``: one point per stride at its apex; ``/per_stride/table``
  the per-stride numbers (apex, speed, lift-off, touch-down, slip, landing impulse) as markdown.

Colours from :mod:`validate.output.record_style` (``STRIDE_ROUTE_RGB``, the four-bar, spring, GRF and
ground colours of validation.rrd). The blueprint opens on the legs, paused at the first touch-down
(t = 0), plays at :data:`PLAYBACK_SPEED` and loops.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from leglab.stride.stride import MIN_CLEARANCE
from validate.output.record_style import (
    COM_RGB,
    FOURBAR_RGB,
    GRF_M_PER_N,
    GRF_RGB,
    GRF_SHOWN_BW,
    GROUND_RGB,
    LEG_CHAINS,
    SPRING_RGB,
    TOE_RGB,
    grf_scale_text,
    leg_polylines,
    stride_route_label,
    stride_route_rgb,
)
from validate.output.rrd_file import rrd_file

TIMELINE = "time"
PLAYBACK_SPEED = 0.25  # a 0.36 s stride plays in 1.5 s
LEG_DT = 1e-3  # [s] between the leg's frames in the views (0.25x at 60 frames/s shows one per ~4 ms)
SLIDE_SPEED = 1e-3  # [m/s]: the toe on the ground faster than this slides (the contact judge's slip end)
LEG_ROUTES = ("analytic", "mujoco", "drake")
MODE_NAMES = ("stick", "slide", "flight")
KEY_ENTITY = "/legs_key"


def contact_mode(t: np.ndarray, toe: np.ndarray) -> np.ndarray:
    """0 stick, 1 slide, 2 flight at every sample, from the toe's (x, z) [m]: flight above
    MIN_CLEARANCE (the periods' definition), slide when |dx/dt| > SLIDE_SPEED on the ground."""
    t, toe = np.asarray(t, float), np.asarray(toe, float)
    if t.size < 2:
        return np.zeros(t.size)
    v = np.gradient(toe[:, 0], t)
    return np.where(toe[:, 1] > MIN_CLEARANCE, 2.0, np.where(np.abs(v) > SLIDE_SPEED, 1.0, 0.0))


def apexes(series: Mapping[str, Any], rows: Sequence[Mapping[str, float]]) -> list[tuple[float, float, float, float]]:
    """(t, x, z, speed) of each stride's apex: the COM's highest sample between its lift-off and touch-down,
    and the stride's apex_dx_mps."""
    t, com = np.asarray(series["t"], float), np.asarray(series["com"], float)
    out = []
    for r in rows:
        lo, hi = r.get("liftoff_s"), r.get("touchdown_s")
        if lo is None or hi is None or not (np.isfinite(lo) and np.isfinite(hi)):
            continue
        sel = np.flatnonzero((t >= lo) & (t < hi))
        if sel.size:
            i = sel[np.argmax(com[sel, 1])]
            out.append((float(t[i]), float(com[i, 0]), float(com[i, 1]), float(r.get("apex_dx_mps", np.nan))))
    return out


def _world(xz: np.ndarray) -> np.ndarray:
    xz = np.asarray(xz, float)
    return np.stack([xz[..., 0], np.zeros(xz.shape[:-1]), xz[..., 1]], axis=-1)


def _thin(t: np.ndarray) -> np.ndarray:
    """Indices of the samples nearest a LEG_DT grid (the leg's frames)."""
    t = np.asarray(t, float)
    if t.size < 2:
        return np.arange(t.size)
    grid = np.arange(t[0], t[-1] + 0.5 * LEG_DT, LEG_DT)
    return np.unique(np.clip(np.searchsorted(t, grid), 0, t.size - 1))


def clipped_grf(ff: np.ndarray, fn: np.ndarray, body_weight: float) -> np.ndarray:
    """(N, 2) (Ff, Fn) [N] scaled down where |F| exceeds GRF_SHOWN_BW body weights (the arrows' cut)."""
    f = np.column_stack([ff, fn]).astype(float)
    mag = np.linalg.norm(f, axis=1)
    cap = GRF_SHOWN_BW * body_weight
    return f * np.where(mag > cap, cap / np.maximum(mag, 1e-12), 1.0)[:, None]


def bounds(legs: Mapping[str, Mapping[str, Any]]) -> tuple[float, float, float, float]:
    """World x0, x1, z0, z1 covering every route's leg, the ground and the arrows' height, with a margin."""
    xz = np.concatenate([np.asarray(s["leg"], float).reshape(-1, 2) for s in legs.values() if len(s["t"])] or [np.zeros((1, 2))])
    x0, x1 = float(np.nanmin(xz[:, 0])), float(np.nanmax(xz[:, 0]))
    z0, z1 = min(float(np.nanmin(xz[:, 1])), 0.0), float(np.nanmax(xz[:, 1]))
    pad = 0.06 * max(x1 - x0, z1 - z0, 1e-3)
    return x0 - pad, x1 + pad, z0 - pad, z1 + pad


def eye(box: tuple[float, float, float, float], aspect: float, fov_y_deg: float = 55.0) -> dict[str, list[float]]:
    """A camera looking along +y at ``box`` (x0, x1, z0, z1), z up, for a view ``aspect`` wide per unit high."""
    x0, x1, z0, z1 = box
    xc, zc = 0.5 * (x0 + x1), 0.5 * (z0 + z1)
    half = 0.5 * max(z1 - z0, (x1 - x0) / aspect)
    dist = 1.02 * half / np.tan(np.radians(fov_y_deg) / 2)
    return {"position": [xc, -dist, zc], "look_target": [xc, 0.0, zc], "eye_up": [0.0, 0.0, 1.0]}


def _times(rr, t: np.ndarray):
    return [rr.TimeColumn(TIMELINE, duration=np.asarray(t, float))]


def _log_leg(rec, rr, route: str, s: Mapping[str, Any], rows: Sequence[Mapping[str, float]], body_weight: float,
             box: tuple[float, float, float, float]) -> None:
    root = f"/legs/{route}"
    rec.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    keep = _thin(s["t"])
    t = np.asarray(s["t"], float)[keep]
    names = list(s["leg_points"])
    legs = np.asarray(s["leg"], float)[keep]
    pts = {n: _world(legs[:, i]) for i, n in enumerate(names)}
    colour = stride_route_rgb(route)
    for part, chain in LEG_CHAINS.items():
        runs = leg_polylines(pts, chain)
        if not runs:
            continue
        strips = [np.stack([pts[n][i] for n in run]) for i in range(t.size) for run in runs]
        rec.send_columns(f"{root}/{part}", indexes=_times(rr, t),
                         columns=rr.LineStrips3D.columns(strips=strips).partition(np.full(t.size, len(runs), np.int64)))
        part_rgb = colour if part == "segments" else (FOURBAR_RGB if part == "fourbar" else SPRING_RGB)
        rec.log(f"{root}/{part}", rr.LineStrips3D.from_fields(
            colors=[part_rgb], radii=rr.Radius.ui_points(3.0 if part == "segments" else 1.5)), static=True)
    rec.send_columns(f"{root}/toe", indexes=_times(rr, t), columns=rr.Points3D.columns(positions=pts["toe"]))
    rec.log(f"{root}/toe", rr.Points3D.from_fields(colors=[TOE_RGB], radii=rr.Radius.ui_points(5.0)), static=True)
    f = clipped_grf(np.asarray(s["Ff"], float)[keep], np.asarray(s["Fn"], float)[keep], body_weight)
    rec.send_columns(f"{root}/grf", indexes=_times(rr, t),
                     columns=rr.Arrows3D.columns(vectors=_world(GRF_M_PER_N * f), origins=pts["toe"]))
    rec.log(f"{root}/grf", rr.Arrows3D.from_fields(colors=[GRF_RGB], radii=rr.Radius.ui_points(2.5)), static=True)
    com = _world(np.asarray(s["com"], float)[keep])
    rec.log(f"{root}/com_path", rr.LineStrips3D([com], colors=[COM_RGB], radii=rr.Radius.ui_points(1.0)), static=True)
    marks = apexes(s, rows)
    if marks:
        rec.log(f"{root}/apex", rr.Points3D(_world(np.array([[m[1], m[2]] for m in marks])), colors=[COM_RGB],
                                            radii=rr.Radius.ui_points(4.0), labels=[f"{k + 1}" for k in range(len(marks))],
                                            show_labels=True), static=True)
    x0, x1 = box[0], box[1]
    rec.log(f"{root}/ground", rr.LineStrips3D([[[x0, 0.0, 0.0], [x1, 0.0, 0.0]]], colors=[GROUND_RGB],
                                              radii=rr.Radius.ui_points(1.0)), static=True)


def key_items() -> list[tuple[str, tuple[int, int, int], float]]:
    """(label, colour, line width [ui points]) of the legs' legend."""
    legs = [(f"{stride_route_label(r).split(' (')[0]} leg", stride_route_rgb(r), 3.0) for r in LEG_ROUTES]
    return legs + [("four-bar (MuJoCo)", FOURBAR_RGB, 1.5), ("spring T-H", SPRING_RGB, 1.5), ("toe", TOE_RGB, 3.0),
                   (f"GRF {grf_scale_text()}, cut {GRF_SHOWN_BW:g} BW", GRF_RGB, 2.5),
                   ("COM path, apex k: k", COM_RGB, 1.0), ("ground z=0", GROUND_RGB, 1.0)]


KEY_COLUMNS, KEY_DX, KEY_DY = 4, 16.5, 3.0  # the key's grid: items per row, column and row pitch (the view's units)


def key_bounds() -> tuple[list[float], list[float]]:
    """x and y ranges of the key view (y down)."""
    rows = -(-len(key_items()) // KEY_COLUMNS)
    return [-0.5, KEY_COLUMNS * KEY_DX], [-1.5, KEY_DY * rows - 0.5]


def _log_key(rec, rr) -> None:
    """A sample line per item with its label under it, in a grid of KEY_COLUMNS columns."""
    for i, (label, colour, width) in enumerate(key_items()):
        x, y = KEY_DX * (i % KEY_COLUMNS), KEY_DY * (i // KEY_COLUMNS)
        rec.log(f"{KEY_ENTITY}/{i}", rr.LineStrips2D([[[x, y - 0.5], [x + 1.5, y - 0.5]]], colors=[colour],
                                                     radii=rr.Radius.ui_points(width)), static=True)
        rec.log(f"{KEY_ENTITY}/{i}/label", rr.Points2D([[x + 0.75, y + 0.3]], colors=[colour], radii=rr.Radius.ui_points(0.1),
                                                       labels=[label], show_labels=True), static=True)


def _series_line(rec, rr, entity: str, t, values, name: str, colour, width: float = 1.5) -> None:
    rec.log(entity, rr.SeriesLines(names=name, colors=[colour], widths=width), static=True)
    rec.send_columns(entity, indexes=_times(rr, t), columns=rr.Scalars.columns(scalars=np.asarray(values, float)))


def stride_table(routes: Mapping[str, Sequence[Mapping[str, Any]]]) -> str:
    """The per-stride numbers of every route as markdown (SI; the touch-down state: time, slip, impulse)."""
    head = ("| stride | route | apex z [m] | speed [m/s] | lift-off [s] | touch-down [s] | slip [mm] | max abs(Ff) / Fn | "
            "landing impulse Fn [N s] |")
    lines = ["# Per stride", "", "apex = the whole leg's COM in the stride's flight; slip = the toe on the ground; "
             "max abs(Ff) / Fn = where the ground pushes (Coulomb allows mu); landing impulse = Fn over the first 1 ms "
             "after the touch-down (leglab's impact included).", "", head, "|" + "---|" * 9]
    fmt = lambda v, k=1.0, d=4: "-" if v is None or not np.isfinite(v) else f"{k * v:.{d}g}"  # noqa: E731
    n = max((len(r) for r in routes.values()), default=0)
    for k in range(n):
        for name, rows in routes.items():
            if k >= len(rows):
                continue
            r = rows[k]
            imp = r.get("landing_impulse_Ns") or [None, None]
            lines.append(f"| {k + 1} | {stride_route_label(name)} | {fmt(r.get('apex_z_m'))} | {fmt(r.get('apex_dx_mps'))} | "
                         f"{fmt(r.get('liftoff_s'))} | {fmt(r.get('touchdown_s'))} | {fmt(r.get('slip_m'), 1e3, 3)} | "
                         f"{fmt(r.get('max_friction_ratio'), 1.0, 3)} | {fmt(imp[1], 1.0, 3)} |")
    return "\n".join(lines)


def build_blueprint(box: tuple[float, float, float, float], routes: Sequence[str], leg_routes: Sequence[str], body_weight: float):
    """Legs (one view per route, stacked) and their key | tabs: GRF and contact modes, per stride."""
    import rerun.blueprint as rrb

    aspect = 1600 / 2 / (1000 * 0.85 / max(len(leg_routes), 1))  # half the 1600x1000 window, legs share 85 % of it
    legs = [rrb.Spatial3DView(origin=f"/legs/{r}", name=f"{stride_route_label(r)}" + (" (no four-bar)" if r != "mujoco" else ""),
                              line_grid=False, eye_controls=rrb.EyeControls3D(kind="orbital", **eye(box, aspect)))
            for r in leg_routes]
    kx, ky = key_bounds()
    key = rrb.Spatial2DView(origin=KEY_ENTITY, name="legs key", visual_bounds=rrb.VisualBounds2D(x_range=kx, y_range=ky))
    left = rrb.Vertical(*legs, key, row_shares=[6] * len(legs) + [3], name="legs")
    cap = GRF_SHOWN_BW * body_weight
    legend = rrb.PlotLegend(corner="lefttop", visible=True)
    fn = rrb.TimeSeriesView(origin="/grf/Fn", name=f"Fn [N] (axis cut at {GRF_SHOWN_BW:g} body weights, {cap:.0f} N: impacts run off the top)",
                            axis_y=rrb.ScalarAxis(range=(-0.1 * cap, 1.35 * cap)), plot_legend=legend)
    ff = rrb.TimeSeriesView(origin="/grf/Ff", name=f"Ff [N] (axis cut at +-{GRF_SHOWN_BW / 2:g} body weights)",
                            axis_y=rrb.ScalarAxis(range=(-0.5 * cap, 0.9 * cap)), plot_legend=legend)
    modes = [rrb.TimeSeriesView(origin=f"/mode/{r}", name=f"contact mode, {stride_route_label(r)} (0 stick, 1 slide, 2 flight)",
                                axis_y=rrb.ScalarAxis(range=(-0.3, 2.3)), plot_legend=rrb.PlotLegend(visible=False))
             for r in routes]
    grf_tab = rrb.Vertical(fn, ff, rrb.Vertical(*modes, name="contact modes"), row_shares=[3, 2, 3], name="GRF and contact")
    per = rrb.Vertical(rrb.TimeSeriesView(origin="/per_stride/apex_z", name="apex height of the COM per stride [m]", plot_legend=legend),
                       rrb.TimeSeriesView(origin="/per_stride/apex_dx", name="forward speed in flight per stride [m/s]",
                                          plot_legend=legend),
                       rrb.TextDocumentView(origin="/per_stride/table", name="per stride, every route"),
                       row_shares=[1, 1, 2], name="per stride")
    main = rrb.Horizontal(left, rrb.Tabs(grf_tab, per, name="plots"), column_shares=[1, 1])
    time_panel = rrb.TimePanel(state="collapsed", timeline=TIMELINE, playback_speed=PLAYBACK_SPEED, play_state="paused",
                               loop_mode="all")
    return rrb.Blueprint(main, rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"), time_panel)


def write_recording(path: Path, series: Mapping[str, Mapping[str, Any] | None], legs: Mapping[str, Mapping[str, Any] | None],
                    routes: Mapping[str, Sequence[Mapping[str, Any]]], body_weight: float) -> Path:
    """stride.rrd from every route's time series (``series``: t, Ff, Fn, toe, com), the legs of
    LEG_ROUTES (``legs``: t, Ff, Fn, com, ``leg`` (N, P, 2) [m] and ``leg_points`` (P names)) and the
    per-stride rows (stride.json's ``strides``); written under a temporary name and moved into place."""
    import rerun as rr

    series = {k: v for k, v in series.items() if v is not None and len(v["t"])}
    legs = {k: legs[k] for k in LEG_ROUTES if legs.get(k) is not None and len(legs[k]["t"]) and "leg" in legs[k]}
    box = bounds(legs)
    path = Path(path)
    with rrd_file(path, "leglab_stride", "stride", "leglab stride: leglab vs MuJoCo vs Drake",
                  build_blueprint(box, list(series), list(legs), body_weight)) as rec:
        for name, s in legs.items():
            _log_leg(rec, rr, name, s, routes.get(name, []), body_weight, box)
        _log_key(rec, rr)
        for name, s in series.items():
            colour, label = stride_route_rgb(name), stride_route_label(name)
            _series_line(rec, rr, f"/grf/Fn/{name}", s["t"], s["Fn"], f"Fn {label}", colour)
            _series_line(rec, rr, f"/grf/Ff/{name}", s["t"], s["Ff"], f"Ff {label}", colour)
            _series_line(rec, rr, f"/mode/{name}", s["t"], contact_mode(s["t"], s["toe"]), f"mode {label}", colour)
            marks = apexes(s, routes.get(name, []))
            for key, values in (("apex_z", [m[2] for m in marks]), ("apex_dx", [m[3] for m in marks])):
                if not marks:
                    continue
                entity = f"/per_stride/{key}/{name}"
                rec.log(entity, rr.SeriesPoints(names=label, colors=[colour], marker_sizes=5.0), static=True)
                rec.send_columns(entity, indexes=_times(rr, [m[0] for m in marks]),
                                 columns=rr.Scalars.columns(scalars=np.asarray(values, float)))
        rec.log("/per_stride/table", rr.TextDocument(stride_table(routes), media_type=rr.MediaType.MARKDOWN), static=True)
    return path
