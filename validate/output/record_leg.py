"""The animated leg of one forward case in the rerun recording (3D view of the x-z plane, z up).

Entities under ``/leg/{case_id}``: ``mujoco/{segments,fourbar,spring,points,grf}`` (the leg as
MuJoCo moved it), ``plan/{segments,spring,points,grf}`` (the planned leg, thin, drawn 1 mm in
front so both stay visible where they agree), ``ground`` (z = 0); ``/leg_key`` is the legend of
every leg view (static, its own view). World coordinates (x, y = 0, z) [m], so hovering shows z up; the GRF
arrows use one fixed scale (:data:`validate.output.record_style.GRF_M_PER_N`), stated in the key.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from validate.judge.cases import Case
from validate.output.record_style import (
    FOURBAR_RGB,
    GRF_M_PER_N,
    GRF_RGB,
    GROUND_RGB,
    LEG_CHAINS,
    MUJOCO_LEG_RGB,
    PLAN_LEG_RGB,
    SPRING_RGB,
    grf_scale_text,
    leg_polylines,
)

TIMELINE = "time"
PLAN_FRONT = -1e-3  # m along y: the plan is drawn just in front of the MuJoCo leg (camera at -y)


def _time(c: Case):
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    return [rr.TimeColumn(TIMELINE, duration=np.asarray(c.t, float))]


def _world(xz: np.ndarray, y: float = 0.0) -> np.ndarray:
    """(..., 2) world (x, z) -> (..., 3) (x, y, z)."""
    xz = np.asarray(xz, float)
    return np.stack([xz[..., 0], np.full(xz.shape[:-1], y), xz[..., 1]], axis=-1)


def bounds(c: Case) -> tuple[float, float, float, float]:
    """World x0, x1, z0, z1 covering both legs, the GRF arrows and the ground, with a margin."""
    xz = [np.asarray(v, float) for v in (*c.points_mujoco.values(), *c.points_plan.values())]
    if "toe" in c.points_mujoco and "Ff" in c.mujoco and "Fn" in c.mujoco:
        f = np.column_stack([c.mujoco["Ff"], c.mujoco["Fn"]]).astype(float)
        tips = np.asarray(c.points_mujoco["toe"], float) + GRF_M_PER_N * f
        # Spikes (frictional contact) would shrink the leg: cover the arrows up to their 95th percentile.
        xz.append(np.nanpercentile(tips, [5, 95], axis=0))
    allxz = np.concatenate(xz)
    x0, x1 = float(np.nanmin(allxz[:, 0])), float(np.nanmax(allxz[:, 0]))
    z0, z1 = min(float(np.nanmin(allxz[:, 1])), 0.0), float(np.nanmax(allxz[:, 1]))
    pad = 0.08 * max(x1 - x0, z1 - z0, 1e-3)
    return x0 - pad, x1 + pad, z0 - pad, z1 + pad


def key_items() -> list[tuple[str, tuple[int, int, int], float]]:
    """(label, colour, line width [ui points]) of the leg view's legend."""
    return [("MuJoCo leg", MUJOCO_LEG_RGB, 3.0),
            ("plan leg", PLAN_LEG_RGB, 1.2),
            ("four-bar", FOURBAR_RGB, 1.5),
            ("spring T-H", SPRING_RGB, 1.5),
            (f"GRF {grf_scale_text()}", GRF_RGB, 2.0)]


def log_leg(rec, c: Case) -> None:
    """Log the case's leg (time series of strips, points, GRF), the ground and the key."""
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    root = f"/leg/{c.id}"
    rec.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    sources = [("mujoco", c.points_mujoco, c.mujoco, MUJOCO_LEG_RGB, 3.0, 0.0),
               ("plan", c.points_plan, c.plan, PLAN_LEG_RGB, 1.2, PLAN_FRONT)]
    for who, points, forces, colour, width, y in sources:
        if not points:
            continue
        pts = {k: _world(v, y) for k, v in points.items()}
        for part, chain in LEG_CHAINS.items():
            runs = leg_polylines(pts, chain)
            if not runs:
                continue
            part_rgb = colour if who == "plan" or part == "segments" else (FOURBAR_RGB if part == "fourbar" else SPRING_RGB)
            _send_strips(rec, f"{root}/{who}/{part}", c, pts, runs)
            rec.log(f"{root}/{who}/{part}", rr.LineStrips3D.from_fields(
                colors=[part_rgb], radii=rr.Radius.ui_points(width if part == "segments" else 0.5 * width)), static=True)
        _send_points(rec, f"{root}/{who}/points", c, pts, colour, 4.0 if who == "mujoco" else 2.5)
        if "toe" in pts and "Ff" in forces and "Fn" in forces:
            f = np.column_stack([np.asarray(forces["Ff"], float), np.asarray(forces["Fn"], float)])
            vectors = np.nan_to_num(_world(GRF_M_PER_N * f))
            rec.send_columns(f"{root}/{who}/grf", indexes=_time(c),
                             columns=rr.Arrows3D.columns(vectors=vectors, origins=np.nan_to_num(pts["toe"])))
            rec.log(f"{root}/{who}/grf", rr.Arrows3D.from_fields(
                colors=[GRF_RGB if who == "mujoco" else PLAN_LEG_RGB],
                radii=rr.Radius.ui_points(3.0 if who == "mujoco" else 1.5)), static=True)
    x0, x1, z0, z1 = bounds(c)
    rec.log(f"{root}/ground", rr.LineStrips3D([[[x0, 0.0, 0.0], [x1, 0.0, 0.0]]], colors=[GROUND_RGB],
                                              radii=rr.Radius.ui_points(1.0)), static=True)


KEY_ENTITY = "/leg_key"


def log_key(rec) -> None:
    """The legend of every leg view, drawn once in its own small view: a sample line per item
    with its label under it (2D, y down, the view's own units)."""
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    items = key_items() + [("ground z=0", GROUND_RGB, 1.0)]
    for i, (label, colour, width) in enumerate(items):
        y = 2.0 * i
        rec.log(f"{KEY_ENTITY}/{i}", rr.LineStrips2D([[[0.0, y], [1.0, y]]], colors=[colour],
                                                     radii=rr.Radius.ui_points(width)), static=True)
        rec.log(f"{KEY_ENTITY}/{i}/label", rr.Points2D([[0.5, y + 0.8]], colors=[colour], radii=rr.Radius.ui_points(0.1),
                                                       labels=[label], show_labels=True), static=True)


def key_bounds() -> tuple[list[float], list[float]]:
    """x and y ranges of the key view."""
    n = len(key_items()) + 1
    return [-1.5, 2.5], [-1.0, 2.0 * n]


def eye(c: Case, fov_y_deg: float = 55.0) -> dict[str, list[float]]:
    """Camera looking along +y at the case's bounds, z up."""
    x0, x1, z0, z1 = bounds(c)
    xc, zc = 0.5 * (x0 + x1), 0.5 * (z0 + z1)
    half = 0.5 * max(z1 - z0, (x1 - x0) / 1.6)
    dist = 1.05 * half / np.tan(np.radians(fov_y_deg) / 2)
    return {"position": [xc, -dist, zc], "look_target": [xc, 0.0, zc], "eye_up": [0.0, 0.0, 1.0]}


def _send_strips(rec, entity: str, c: Case, pts: Mapping[str, np.ndarray], runs: list[list[str]]) -> None:
    """One row per sample holding the chain's polylines; a row with a non-finite point holds none."""
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    arrays = [np.stack([pts[name] for name in run], axis=1) for run in runs]  # each (n, len(run), 3)
    oks = [np.isfinite(a).all(axis=(1, 2)) for a in arrays]
    strips = [a[i] for i in range(len(c.t)) for a, ok in zip(arrays, oks) if ok[i]]
    lengths = np.sum(oks, axis=0).astype(np.int64)
    if not strips:
        return
    rec.send_columns(entity, indexes=_time(c), columns=rr.LineStrips3D.columns(strips=strips).partition(lengths))


def _send_points(rec, entity: str, c: Case, pts: Mapping[str, np.ndarray], colour, radius: float) -> None:
    """Every named point, labelled (names on hover); non-finite points are left out of their row."""
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    names = list(pts)
    xyz = np.stack([pts[k] for k in names], axis=1)  # (n, k, 3)
    ok = np.isfinite(xyz).all(axis=-1)
    labels = np.broadcast_to(np.array(names, dtype=object), ok.shape)
    columns = [*rr.Points3D.columns(positions=xyz[ok], labels=list(labels[ok])).partition(ok.sum(axis=1))]
    rec.send_columns(entity, indexes=_time(c), columns=columns)
    rec.log(entity, rr.Points3D.from_fields(colors=[colour], radii=rr.Radius.ui_points(radius), show_labels=False),
            static=True)
