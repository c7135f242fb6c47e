"""The rerun recording of a validation run (rerun-sdk 0.41): ``validation.rrd``.

What the file holds (timeline ``time``, a duration in seconds from touch-down; display units are
in every series' name, angles in degrees):

- ``/leg/{case_id}/...`` for every forward case: the leg as MuJoCo moved it and as planned, the
  GRF at one fixed scale, the ground and a legend (:mod:`validate.output.record_leg`), in a 3D view of
  the x-z plane looked at along +y (x right, z up; hovering shows world coordinates).
- ``/signals/{signal}/{case_id}/{plan,mujoco,error}``: plan, MuJoCo and MuJoCo - plan, and
  ``log_error`` = log10(|MuJoCo - plan| / allowed) (allowed = tol_abs + tol_rel x scale of
  validate/judge/tolerances.py; 0 is the tolerance, below 0 passes, floored at -4), so that a small
  error stays readable beside a large one. A frictional-ground case is judged against the analytic
  contact reference of its plan, not the plan: it has ``reference`` too, and its ``error`` and
  ``log_error`` are MuJoCo - reference. The default views show plan, reference, MuJoCo and
  log_error; ``error`` is in the file for the linear view. Series names are short (the view's
  title names the signal, its unit and the plan), so that legends fit a 1600x1000 window.
- ``/extras/{name}/{case_id}``: the per-case diagnostics series (tracking error, loop closure,
  toe displacement, contact state ...).
- ``/report``: report.md as a markdown ``TextDocument``. rerun 0.41's markdown view shows no
  images (neither relative links nor data: URIs; checked in the viewer), so the figures are
  logged as ``EncodedImage`` under ``/figures/{name}``, each in its own tab beside the report,
  and the report's image links are replaced by a pointer to those tabs.

Styling is static and comes from lookup tables (:mod:`validate.output.record_style`): a colour per
(formulation, route), so a new route or signal is one table entry. The default blueprint
(:func:`build_blueprint`): left, every case's leg at once (a grid) above the report and the
figures (tabs); right, a tab per signal (per formulation: values above, log error below) and a
diagnostics tab. Legends sit in the top left corner of each plot, above the data (the y range
leaves room for them). The time panel (collapsed to its play bar) opens paused at touch-down
(t = 0), plays at 0.1x speed (the 0.2 s stance takes 2 s) and loops over the whole recording.

All time-varying data goes through ``send_columns`` (whole arrays). The file is written under a
temporary name and moved into place. The recording id is fixed; rerun's chunk, row and blueprint
ids are not, so two runs do not give identical bytes.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from leglab.errors import LeglabError
from validate.judge.cases import Case, compared_signals
from validate.judge.compare import allowed_error
from validate.output import record_leg
from validate.output.contact_views import contact_tab, log_contact
from validate.output.record_style import LOG_ERROR_FLOOR, contact_route_rgb, display, replay_rank, rgb, route
from validate.output.rrd_file import rrd_file

APPLICATION_ID = "leglab"
TIMELINE = record_leg.TIMELINE
PLAYBACK_SPEED = 0.1  # the 0.2 s stance plays in 2 s
LEGEND_ROOM = 0.55  # fraction of a plot's data span added above it, where the legend sits
REFERENCE_RGB = contact_route_rgb("reference", dark=True)


def write_recording(path: Path, cases: Sequence[Case], report_md: str, recording_id: str = "leglab-validation",
                    figures: Sequence[Path] = ()) -> None:
    """Write the run's rerun recording (with its default blueprint) to ``path``.

    Args:
        path: the ``.rrd`` to write; its folder must exist. Replaced atomically if present.
        cases: the compared cases; forward cases with points get an animated leg.
        report_md: the report (markdown), shown as a text panel.
        recording_id: fixed so that re-runs open as the same recording.
        figures: PNG files shown as images, one tab each beside the report.

    Raises:
        LeglabError: a case's arrays do not match its time base, the folder does not exist, a
            figure is missing, or rerun logging is disabled (``RERUN=off``). Nothing is written then.
    """
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    cases = list(cases)
    for c in cases:
        _check_case(c)
    figures = [Path(f) for f in figures]
    missing = [str(f) for f in figures if not f.is_file()]
    if missing:
        raise LeglabError(f"recording '{path}': figure(s) {missing} do not exist; allowed: existing PNG files")
    path = Path(path)
    if not path.parent.is_dir():
        raise LeglabError(f"recording '{path}': folder '{path.parent}' does not exist; allowed: a path in an existing folder")
    with rrd_file(path, APPLICATION_ID, recording_id, "leglab validation: plan vs MuJoCo",
                  build_blueprint(cases, [f.stem for f in figures])) as rec:
        rec.log("/report", rr.TextDocument(viewer_markdown(report_md), media_type=rr.MediaType.MARKDOWN), static=True)
        for f in figures:
            rec.log(f"/figures/{f.stem}", rr.EncodedImage(path=f), static=True)
        for c in sorted(cases, key=_case_order):
            _log_signals(rec, c)
            _log_extras(rec, c)
        log_contact(rec, cases)
        for c in _leg_cases(cases):
            record_leg.log_leg(rec, c)
        if _leg_cases(cases):
            record_leg.log_key(rec)


def viewer_markdown(md: str) -> str:
    """report.md for rerun's text view: image links point to the figure tabs instead."""
    return re.sub(r"!\[([^\]]*)\]\(([^)]*)\)", lambda m: f"*(figure `{Path(m.group(2)).stem}`: see its tab beside this report)*", md)


# ----------------------------------------------------------------------------------------------
# checks and ordering


def _check_case(c: Case) -> None:
    """What the recording draws must be on the case's time base: compared signals, GRF, points."""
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
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    return [rr.TimeColumn(TIMELINE, duration=np.asarray(c.t, float))]


def _log_series(rec, entity: str, values: np.ndarray, c: Case, name: str, colour, width: float) -> None:
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    rec.log(entity, rr.SeriesLines(names=name, colors=[colour], widths=width), static=True)
    rec.send_columns(entity, indexes=_time(c), columns=rr.Scalars.columns(scalars=np.asarray(values, float)))


def against(c: Case, signal: str) -> np.ndarray:
    """What the case's MuJoCo is judged against [SI]: the plan, or on frictional ground the contact reference."""
    return np.asarray(c.reference[signal] if signal in c.reference else c.plan[signal], float)


def log_error(c: Case, signal: str) -> np.ndarray:
    """log10(|MuJoCo - plan| / allowed) [-] (frictional ground: MuJoCo - the contact reference),
    floored at LOG_ERROR_FLOOR; 0 = at the tolerance.

    ``allowed`` = tol_abs + tol_rel x scale (validate/judge/tolerances.py); without tolerances (no
    metrics yet) the plan's peak |value| stands in.
    """
    err = np.abs(np.asarray(c.mujoco[signal], float) - against(c, signal))
    allowed = allowed_error(c, signal) if c.signals.get(signal) else None
    if not allowed or not np.isfinite(allowed) or allowed <= 0:
        allowed = float(np.nanmax(np.abs(c.plan[signal]))) or 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.log10(err / allowed)
    return np.clip(np.nan_to_num(out, nan=LOG_ERROR_FLOOR, neginf=LOG_ERROR_FLOOR), LOG_ERROR_FLOOR, None)


def _log_signals(rec, c: Case) -> None:
    colour = rgb(c.formulation, route(c))
    for sig in c.compared:
        if sig not in c.plan or sig not in c.mujoco:
            continue
        unit, factor = display(sig)
        plan = factor * np.asarray(c.plan[sig], float)
        mj = factor * np.asarray(c.mujoco[sig], float)
        base = f"/signals/{sig}/{c.id}"
        _log_series(rec, f"{base}/plan", plan, c, "plan", rgb(c.formulation, "plan"), 3.0)
        if sig in c.reference:
            _log_series(rec, f"{base}/reference", factor * against(c, sig), c, "contact reference", REFERENCE_RGB, 2.0)
        _log_series(rec, f"{base}/mujoco", mj, c, f"MuJoCo {route(c)}", colour, 1.5)
        vs = "reference" if sig in c.reference else "plan"
        _log_series(rec, f"{base}/error", mj - factor * against(c, sig), c, f"MuJoCo {route(c)} - {vs}", colour, 1.5)
        _log_series(rec, f"{base}/log_error", log_error(c, sig), c, f"{route(c)} vs {vs}", colour, 1.5)


def _extra_series(c: Case) -> dict[str, np.ndarray]:
    """The case's extras that are numeric (or boolean) series on its time base, as floats (SI)."""
    out = {}
    for name, arr in sorted(c.extras.items()):
        values = np.asarray(arr)
        if values.dtype.kind in "biuf" and values.shape == (len(c.t),):
            out[name] = values.astype(float)
    return out


def _log_extras(rec, c: Case) -> None:
    for name, values in _extra_series(c).items():
        unit, factor = display(name)
        # Short names (the view names the quantity): the legend of a small diagnostics plot stays small.
        _log_series(rec, f"/extras/{name}/{c.id}", factor * values, c, f"{c.formulation} {c.replay[:3]}. {c.ground} [{unit}]",
                    rgb(c.formulation, route(c)), 1.5)


# ----------------------------------------------------------------------------------------------
# blueprint


def _verdict_word(c: Case) -> str:
    """The verdict in a word that fits a leg view's title: pass/FAIL, or "differs" where differing is expected."""
    if c.expectation == "differ":
        return "differs" if c.passed else "AGREES"
    return "pass" if c.passed else "FAIL"


def _finite_range(arrays: Sequence[np.ndarray]) -> tuple[float, float]:
    vals = np.concatenate([np.asarray(a, float).ravel() for a in arrays]) if arrays else np.zeros(1)
    vals = vals[np.isfinite(vals)]
    if not vals.size:
        return 0.0, 1.0
    lo, hi = float(vals.min()), float(vals.max())
    if hi - lo < 1e-12:
        lo, hi = lo - 0.5 * max(abs(lo), 1e-9), hi + 0.5 * max(abs(hi), 1e-9)
    return lo, hi


def _plot(origin: str, name: str, contents: list[str], arrays: Sequence[np.ndarray], room: float = LEGEND_ROOM):
    """A time series view whose y range leaves the top for the legend (top left corner)."""
    import rerun.blueprint as rrb  # lazy: seconds of start-up, paid only when recording

    lo, hi = _finite_range(arrays)
    span = hi - lo
    return rrb.TimeSeriesView(origin=origin, name=name, contents=contents,
                              axis_y=rrb.ScalarAxis(range=(lo - 0.05 * span, hi + room * span)),
                              plot_legend=rrb.PlotLegend(corner="lefttop", visible=True))


def build_blueprint(cases: Sequence[Case], figure_names: Sequence[str] = ()):
    """Default layout: every leg (grid) over report and figures (tabs) | a tab per signal."""
    import rerun.blueprint as rrb  # lazy: seconds of start-up, paid only when recording

    cases = list(cases)
    legs = []
    for c in _leg_cases(cases):
        legs.append(rrb.Spatial3DView(
            origin=f"/leg/{c.id}", name=f"{c.formulation} {c.ground}: {_verdict_word(c)}", line_grid=False,
            eye_controls=rrb.EyeControls3D(kind="orbital", **record_leg.eye(c))))
    docs = [rrb.TextDocumentView(origin="/report", name="report")]
    docs += [rrb.Spatial2DView(origin=f"/figures/{n}", name=f"figure {n}") for n in figure_names]
    kx, ky = record_leg.key_bounds()
    key = rrb.Spatial2DView(origin=record_leg.KEY_ENTITY, name="leg key",
                            visual_bounds=rrb.VisualBounds2D(x_range=kx, y_range=ky))
    left = [rrb.Horizontal(rrb.Grid(*legs, grid_columns=2, name="legs"), key, column_shares=[4, 1])] if legs else []
    left.append(rrb.Tabs(*docs, name="report and figures"))

    tabs = []
    for sig in compared_signals(cases):
        unit, factor = display(sig)
        values, errors = [], []
        for form in _formulations(cases):
            mine = _signal_cases(cases, sig, form)
            if not mine:
                continue
            base = [f"/signals/{sig}/{c.id}" for c in mine]
            refs = [f"+ {b}/reference" for b, c in zip(base, mine) if sig in c.reference]
            values.append(_plot(f"/signals/{sig}", f"{sig} [{unit}] {form}",
                                [f"+ {base[0]}/plan", *refs, *[f"+ {b}/mujoco" for b in base]],
                                [factor * np.asarray(mine[0].plan[sig], float)]
                                + [factor * np.asarray(c.mujoco[sig], float) for c in mine]))
            logs = [log_error(c, sig) for c in mine]
            # short titles: a third of half the 1600 px window holds ~20 characters (the tab names the signal)
            errors.append(_plot(f"/signals/{sig}", "log10(err / allowed)",
                                [f"+ {b}/log_error" for b in base], logs + [np.array([0.0])], room=0.8))
        tabs.append(rrb.Vertical(rrb.Horizontal(*values), rrb.Horizontal(*errors), row_shares=[1, 1], name=f"{sig} [{unit}]"))
    extras = sorted({k for c in cases for k in _extra_series(c)})
    if extras:
        views = []
        for k in extras:
            unit, factor = display(k)
            mine = [c for c in sorted(cases, key=_case_order) if k in _extra_series(c)]
            views.append(_plot(f"/extras/{k}", f"{k} [{unit}]", ["+ $origin/**"],
                               [factor * _extra_series(c)[k] for c in mine], room=1.3))
        tabs.append(rrb.Grid(*views, name="diagnostics"))

    contact = contact_tab(cases)
    if contact is not None:
        tabs.append(contact)
    main = rrb.Horizontal(rrb.Vertical(*left, row_shares=[3, 2] if legs else None),
                          rrb.Tabs(*tabs, name="signals") if tabs else rrb.TextDocumentView(origin="/report"),
                          column_shares=[1, 1])
    time_panel = rrb.TimePanel(state="collapsed", timeline=TIMELINE, playback_speed=PLAYBACK_SPEED, play_state="paused",
                               loop_mode="all")
    return rrb.Blueprint(main, rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"), time_panel)
