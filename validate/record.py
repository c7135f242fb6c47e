"""The rerun recording of a validation run (rerun-sdk 0.41): ``validation.rrd``.

What the file holds (timeline ``time``, a duration in seconds from touch-down; SI units):

- ``/leg/{case_id}/mujoco/{segments,fourbar,spring,points,grf}`` for every forward case: the leg
  as MuJoCo moved it. ``segments`` is the chain toe-ankle-knee-hip, ``fourbar`` motor 2's
  parallelogram hip-crank-coupler-knee, ``spring`` the ankle spring T-H (line strips), ``points``
  every named point (names on hover), ``grf`` the ground reaction force at the toe (an arrow, scaled
  as its label says). ``/leg/{case_id}/plan/...`` is the planned leg (no four-bar), drawn
  thin and light grey over the thick blue MuJoCo leg; ``/leg/{case_id}/ground`` the floor line
  (static).
- ``/signals/{signal}/{case_id}/{plan,mujoco,error}`` for every compared signal: plan, MuJoCo
  and MuJoCo - plan as scalar series, each styled once (static ``SeriesLines``).
- ``/extras/{name}/{case_id}``: the per-case diagnostics series (tracking error, loop closure,
  toe displacement, contact state ...), when a case has them.
- ``/report``: the run's report.md as a markdown ``TextDocument``.

Default blueprint (:func:`build_blueprint`): left, a tab per forward case with its leg
(``Spatial2DView``, named with the case's pass/FAIL) above the report (``TextDocumentView``);
right, a tab per signal with, per formulation side by side, plan and MuJoCo (top) and
MuJoCo - plan (bottom) (``TimeSeriesView``), and a "diagnostics" tab of the extras. The time
panel is open on the ``time`` timeline, so the leg animates with the play button.

Rerun's 2D views draw +y downwards (2D views ignore view coordinates, rerun issue #1387), so
the leg is logged at (x, -z): up on the screen is up in the world; hovered coordinates show -z.

All time-varying data goes through ``send_columns`` (one call per entity, whole arrays); only the
static styling and the report go through ``log``. The file is written under a temporary name and
moved into place, so it appears only when complete. The recording id is fixed, the data and the
blueprint are a function of the cases alone; rerun's chunk and row ids (time-based) and the
blueprint's store, view and container ids (random) are not under our control, so two runs do
not give identical bytes.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from leglab.errors import LeglabError
from validate.contact_views import contact_tab, log_contact
from validate.cases import UNITS, Case
from validate.figures import (
    FOURBAR_RGB,
    GRF_RGB,
    LEG_CHAINS,
    SPRING_RGB,
    compared_signals,
    grf_scale,
    leg_polylines,
    replay_rank,
    replay_style,
)

APPLICATION_ID = "leglab"
TIMELINE = "time"
# The viewer is dark: the plan is drawn light grey (black in the PNG figures).
PLAN_RGB = (230, 230, 230)
PLAN_LEG_RGB = (200, 200, 200)
MUJOCO_LEG_RGB = (31, 119, 180)
GROUND_RGB = (128, 128, 128)


def write_recording(path: Path, cases: Sequence[Case], report_md: str, recording_id: str = "leglab-validation") -> None:
    """Write the run's rerun recording (with its default blueprint) to ``path``.

    Args:
        path: the ``.rrd`` to write; its folder must exist. Replaced atomically if present.
        cases: the compared cases; forward cases with points get an animated leg.
        report_md: the report (markdown), shown as a text panel.
        recording_id: fixed so that re-runs open as the same recording.

    Raises:
        LeglabError: a case's arrays do not match its time base, the folder does not exist, or
            rerun logging is disabled (``RERUN=off``). Nothing is written then.
    """
    import rerun as rr

    cases = list(cases)
    for c in cases:
        _check_case(c)
    path = Path(path)
    if not path.parent.is_dir():
        raise LeglabError(f"recording '{path}': folder '{path.parent}' does not exist; allowed: a path in an existing folder")
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id, send_properties=False)
    if not rr.is_enabled(recording=rec):
        raise LeglabError(f"recording '{path}': rerun logging is disabled (environment RERUN={os.environ.get('RERUN', '')!r}); "
                          "unset RERUN or set RERUN=on to write the recording")
    try:
        rec.save(tmp, default_blueprint=build_blueprint(cases))
        rec.send_recording_name("leglab validation: plan vs MuJoCo")
        rec.log("/report", rr.TextDocument(report_md, media_type=rr.MediaType.MARKDOWN), static=True)
        for c in sorted(cases, key=_case_order):
            _log_signals(rec, c)
            _log_extras(rec, c)
        log_contact(rec, cases)
        scale = _grf_scale(cases)
        for c in _leg_cases(cases):
            _log_leg(rec, c, scale)
        rec.flush()
        rec.disconnect()  # closes the file and writes its footer
        if not tmp.is_file():
            raise LeglabError(f"recording '{path}': rerun wrote no file")
        os.replace(tmp, path)
    finally:
        try:
            rec.disconnect()  # no-op after success; closes the file after an error
        finally:
            tmp.unlink(missing_ok=True)


# ----------------------------------------------------------------------------------------------
# checks and ordering


def _check_case(c: Case) -> None:
    """What the recording draws must be on the case's time base: compared signals, GRF, points.

    Other entries of ``plan``/``mujoco`` are not drawn and not checked; extras that are not
    numeric (N,) series are skipped when logging.
    """
    n = len(np.asarray(c.t))
    bad = []
    used = set(c.compared) | ({"Ff", "Fn"} if c.points_mujoco else set())
    for group in ("plan", "mujoco"):
        for name in sorted(used & set(getattr(c, group))):
            arr = getattr(c, group)[name]
            if np.shape(arr) != (n,):
                bad.append(f"{group}[{name!r}] has shape {np.shape(arr)}")
    for group in ("points_plan", "points_mujoco"):
        for name, arr in getattr(c, group).items():
            if np.shape(arr) != (n, 2):
                bad.append(f"{group}[{name!r}] has shape {np.shape(arr)}")
    for sig in c.compared:
        if (sig in c.plan) != (sig in c.mujoco):
            bad.append(f"signal {sig!r} is in only one of plan/mujoco")
    if bad:
        raise LeglabError(f"case {c.id}: what is drawn must have the time base's length {n} "
                          f"(signals: ({n},), points: ({n}, 2)); " + "; ".join(bad))


def _case_order(c: Case) -> tuple:
    return (c.formulation != "consistent", c.formulation, replay_rank(c), c.id)


def _leg_cases(cases: Sequence[Case]) -> list[Case]:
    return sorted((c for c in cases if c.replay == "forward" and c.points_mujoco), key=_case_order)


def _signal_cases(cases: Sequence[Case], signal: str, formulation: str) -> list[Case]:
    return sorted((c for c in cases if c.formulation == formulation and signal in c.compared
                   and signal in c.plan and signal in c.mujoco), key=_case_order)


def _formulations(cases: Sequence[Case]) -> list[str]:
    return list(dict.fromkeys(c.formulation for c in sorted(cases, key=_case_order)))


# ----------------------------------------------------------------------------------------------
# time series


def _time(c: Case):
    import rerun as rr

    return [rr.TimeColumn(TIMELINE, duration=np.asarray(c.t, float))]


def _short(c: Case) -> str:
    return f"{c.replay} {c.ground}"


def _log_series(rec, entity: str, values: np.ndarray, c: Case, name: str, rgb, width: float) -> None:
    import rerun as rr

    rec.log(entity, rr.SeriesLines(names=name, colors=[rgb], widths=width), static=True)
    rec.send_columns(entity, indexes=_time(c), columns=rr.Scalars.columns(scalars=np.asarray(values, float)))


def _log_signals(rec, c: Case) -> None:
    rgb = replay_style(c)["rgb"]
    for sig in c.compared:
        if sig not in c.plan or sig not in c.mujoco:
            continue
        plan = np.asarray(c.plan[sig], float)
        mj = np.asarray(c.mujoco[sig], float)
        base = f"/signals/{sig}/{c.id}"
        _log_series(rec, f"{base}/plan", plan, c, f"plan ({c.formulation})", PLAN_RGB, 3.0)
        _log_series(rec, f"{base}/mujoco", mj, c, f"MuJoCo {_short(c)}", rgb, 1.5)
        _log_series(rec, f"{base}/error", mj - plan, c, f"MuJoCo - plan, {_short(c)}", rgb, 1.5)


def _extra_series(c: Case) -> dict[str, np.ndarray]:
    """The case's extras that are numeric (or boolean) series on its time base, as floats."""
    out = {}
    for name, arr in sorted(c.extras.items()):
        values = np.asarray(arr)
        if values.dtype.kind in "biuf" and values.shape == (len(c.t),):
            out[name] = values.astype(float)
    return out


def _log_extras(rec, c: Case) -> None:
    for name, values in _extra_series(c).items():
        _log_series(rec, f"/extras/{name}/{c.id}", values, c, f"{c.formulation} {_short(c)}", replay_style(c)["rgb"], 1.5)


# ----------------------------------------------------------------------------------------------
# the leg


def _screen(xz: np.ndarray) -> np.ndarray:
    """World (x, z) -> rerun 2D (x, -z): rerun's 2D views point +y down."""
    xz = np.asarray(xz, float)
    return np.stack([xz[..., 0], -xz[..., 1]], axis=-1)


def _grf_scale(cases: Sequence[Case]) -> float:
    """Metres of arrow per newton: a 1-2-5 number so the largest GRF is ~half the leg's height."""
    legs = _leg_cases(cases)
    if not legs:
        return 0.0
    z = np.concatenate([np.asarray(p, float)[:, 1] for c in legs for p in c.points_mujoco.values()])
    return grf_scale(legs, float(np.nanmax(z) - min(float(np.nanmin(z)), 0.0)))


def _log_leg(rec, c: Case, scale: float) -> None:
    import rerun as rr

    root = f"/leg/{c.id}"
    # (who, points, forces, colour, line width [ui points], draw order): the plan is drawn thin
    # over the thick MuJoCo leg, so that both stay visible where they agree.
    sources = [("mujoco", c.points_mujoco, c.mujoco, MUJOCO_LEG_RGB, 3.0, 1.0),
               ("plan", c.points_plan, c.plan, PLAN_LEG_RGB, 1.2, 2.0)]
    for who, points, forces, rgb, width, order in sources:
        if not points:
            continue
        pts = {k: _screen(v) for k, v in points.items()}
        for part, chain in LEG_CHAINS.items():
            runs = leg_polylines(pts, chain)
            if not runs:
                continue
            part_rgb = rgb if who == "plan" or part == "segments" else (FOURBAR_RGB if part == "fourbar" else SPRING_RGB)
            _send_strips(rec, f"{root}/{who}/{part}", c, pts, runs)
            rec.log(f"{root}/{who}/{part}", rr.LineStrips2D.from_fields(
                colors=[part_rgb], radii=rr.Radius.ui_points(width if part == "segments" else 0.6 * width),
                draw_order=order + (0.1 if part == "segments" else 0.0)), static=True)
        _send_points(rec, f"{root}/{who}/points", c, pts, rgb, 4.0 if who == "mujoco" else 2.5, order + 0.2)
        if "toe" in pts and "Ff" in forces and "Fn" in forces and scale > 0:
            f = np.column_stack([np.asarray(forces["Ff"], float), np.asarray(forces["Fn"], float)])
            vectors = np.nan_to_num(_screen(scale * f))
            rec.send_columns(f"{root}/{who}/grf", indexes=_time(c),
                             columns=rr.Arrows2D.columns(vectors=vectors, origins=np.nan_to_num(pts["toe"])))
            label = f"GRF {'MuJoCo' if who == 'mujoco' else 'plan'} (1 cm = {0.01 / scale:.3g} N)"
            rec.log(f"{root}/{who}/grf", rr.Arrows2D.from_fields(
                colors=[GRF_RGB if who == "mujoco" else PLAN_LEG_RGB], labels=[label], show_labels=who == "mujoco",
                radii=rr.Radius.ui_points(2.0 if who == "mujoco" else 1.2), draw_order=order + 0.3), static=True)
    x0, x1, z0, z1 = _bounds(c, scale)
    rec.log(f"{root}/ground", rr.LineStrips2D([[[x0, 0.0], [x1, 0.0]]], colors=[GROUND_RGB],
                                              radii=rr.Radius.ui_points(1.0), labels=["ground z = 0"]), static=True)


def _send_strips(rec, entity: str, c: Case, pts: Mapping[str, np.ndarray], runs: list[list[str]]) -> None:
    """One row per sample holding the chain's polylines; a row with a non-finite point holds none."""
    import rerun as rr

    arrays = [np.stack([pts[name] for name in run], axis=1) for run in runs]  # each (n, len(run), 2)
    oks = [np.isfinite(a).all(axis=(1, 2)) for a in arrays]
    strips = [a[i] for i in range(len(c.t)) for a, ok in zip(arrays, oks) if ok[i]]
    lengths = np.sum(oks, axis=0).astype(np.int64)
    if not strips:
        return  # nothing finite to draw
    rec.send_columns(entity, indexes=_time(c), columns=rr.LineStrips2D.columns(strips=strips).partition(lengths))


def _send_points(rec, entity: str, c: Case, pts: Mapping[str, np.ndarray], rgb, radius: float, order: float) -> None:
    """Every named point, labelled; non-finite points are left out of their row."""
    import rerun as rr

    names = list(pts)
    xy = np.stack([pts[k] for k in names], axis=1)  # (n, k, 2)
    ok = np.isfinite(xy).all(axis=-1)  # (n, k)
    labels = np.broadcast_to(np.array(names, dtype=object), ok.shape)
    columns = [*rr.Points2D.columns(positions=xy[ok], labels=list(labels[ok])).partition(ok.sum(axis=1))]
    rec.send_columns(entity, indexes=_time(c), columns=columns)
    rec.log(entity, rr.Points2D.from_fields(colors=[rgb], radii=rr.Radius.ui_points(radius),
                                            show_labels=False, draw_order=order), static=True)


def _bounds(c: Case, scale: float) -> tuple[float, float, float, float]:
    """World x0, x1, z0, z1 covering both legs, the GRF arrows and the ground, with a margin."""
    xz = [np.asarray(v, float) for v in (*c.points_mujoco.values(), *c.points_plan.values())]
    if scale > 0 and "toe" in c.points_mujoco and "Ff" in c.mujoco and "Fn" in c.mujoco:
        f = np.column_stack([c.mujoco["Ff"], c.mujoco["Fn"]]).astype(float)
        xz.append(np.asarray(c.points_mujoco["toe"], float) + scale * f)
    allxz = np.concatenate(xz)
    x0, x1 = float(np.nanmin(allxz[:, 0])), float(np.nanmax(allxz[:, 0]))
    z0, z1 = min(float(np.nanmin(allxz[:, 1])), 0.0), float(np.nanmax(allxz[:, 1]))
    pad = 0.1 * max(x1 - x0, z1 - z0, 1e-3)
    return x0 - pad, x1 + pad, z0 - pad, z1 + pad


# ----------------------------------------------------------------------------------------------
# blueprint


def build_blueprint(cases: Sequence[Case]):
    """Default layout: leg views (tabs, one per forward case) over the report | signal tabs.

    Each signal tab shows, per formulation, plan and every replay of MuJoCo (top) and MuJoCo - plan
    (bottom); one plan line per formulation (the plans of its cases are the same trajectory).
    A last tab holds the per-case diagnostics series, when there are any.
    """
    import rerun.blueprint as rrb

    cases = list(cases)
    scale = _grf_scale(cases)
    legs = []
    for c in _leg_cases(cases):
        x0, x1, z0, z1 = _bounds(c, scale)
        status = "pass" if c.passed else "FAIL"
        legs.append(rrb.Spatial2DView(
            origin=f"/leg/{c.id}", name=f"leg {c.id} ({status})",
            visual_bounds=rrb.VisualBounds2D(x_range=[x0, x1], y_range=[-z1, -z0])))
    left = [rrb.Tabs(*legs, name="leg")] if legs else []
    left.append(rrb.TextDocumentView(origin="/report", name="report"))

    tabs = []
    for sig in compared_signals(cases):
        unit = UNITS.get(sig, "-")
        values, errors = [], []
        for form in _formulations(cases):
            mine = _signal_cases(cases, sig, form)
            if not mine:
                continue
            base = [f"/signals/{sig}/{c.id}" for c in mine]
            values.append(rrb.TimeSeriesView(
                origin=f"/signals/{sig}", name=f"{sig} [{unit}], {form}: plan vs MuJoCo",
                contents=[f"+ {base[0]}/plan", *[f"+ {b}/mujoco" for b in base]]))
            errors.append(rrb.TimeSeriesView(
                origin=f"/signals/{sig}", name=f"{sig} error [{unit}], {form}: MuJoCo - plan",
                contents=[f"+ {b}/error" for b in base]))
        tabs.append(rrb.Vertical(rrb.Horizontal(*values), rrb.Horizontal(*errors), row_shares=[3, 2], name=sig))
    extras = sorted({k for c in cases for k in _extra_series(c)})
    if extras:
        tabs.append(rrb.Grid(*[rrb.TimeSeriesView(origin=f"/extras/{k}", name=k) for k in extras], name="diagnostics"))

    contact = contact_tab(cases)
    if contact is not None:
        tabs.append(contact)
    main = rrb.Horizontal(rrb.Vertical(*left, row_shares=[3, 2] if legs else None),
                          rrb.Tabs(*tabs, name="signals") if tabs else rrb.TextDocumentView(origin="/report"),
                          column_shares=[2, 3])
    return rrb.Blueprint(main, rrb.BlueprintPanel(expanded=False), rrb.SelectionPanel(expanded=False),
                         rrb.TimePanel(expanded=True, timeline=TIMELINE))
