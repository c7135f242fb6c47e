"""validate.stride.recording: stride.rrd reads back with every route's leg, the GRF at validation.rrd's scale
(cut at GRF_SHOWN_BW body weights), the COM path and one apex label per stride, the per-stride panel, the
contact-mode strips, and a blueprint that opens on the legs at 0.25x from the first touch-down, looping.

The strides are synthetic (a hopping toe with a made-up leg above it, a half-sine stance force with an
impact spike), so the test needs neither leglab's strides nor an engine and runs in seconds.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.validate.output.rrd_reading import chunks, column
from validate.output.record_style import GRF_M_PER_N, GRF_SHOWN_BW, STRIDE_ROUTE_RGB, stride_route_rgb
from validate.stride.recording import LEG_ROUTES, contact_mode, write_recording

PERIOD, STANCE, SPEED, BW = 0.36, 0.23, 0.4, 27.89
N_STRIDES = 3
SPIKE_N = 700.0  # an engine's impact spike: 25 body weights


def synthetic_route(dt: float, shift: float = 0.0, fourbar: bool = False) -> dict:
    """N_STRIDES strides: the toe sticks in stance (x = k * SPEED * PERIOD), flies a parabola; the leg's points
    stand above it; Fn a half-sine of 77 N in stance with a SPIKE_N sample at each touch-down."""
    t = np.arange(0.0, N_STRIDES * PERIOD + 0.02, dt)
    k, s = np.floor(t / PERIOD), t % PERIOD
    flight = s > STANCE
    tf = np.where(flight, s - STANCE, 0.0)
    fl = PERIOD - STANCE
    toe = np.column_stack([SPEED * PERIOD * (k + np.where(flight, tf / fl, 0.0)) + shift, np.where(flight, 2.0 * tf * (fl - tf), 0.0)])
    fn = np.where(flight, 0.0, 77.0 * np.sin(np.pi * np.minimum(s, STANCE) / STANCE))
    fn[np.flatnonzero(np.diff(flight.astype(int)) == -1) + 1] = SPIKE_N
    ff = 0.2 * fn * np.where(s < STANCE / 2, 1.0, -1.0)
    up = np.array([0.0, 1.0])
    names = ["toe", "ankle", "knee", "hip", "T", "H"] + (["crank", "coupler"] if fourbar else [])
    offsets = {"toe": (0.0, 0.0), "ankle": (0.03, 0.1), "knee": (-0.02, 0.27), "hip": (0.03, 0.41), "T": (-0.01, 0.3),
               "H": (0.04, 0.13), "crank": (0.06, 0.43), "coupler": (0.01, 0.29)}
    leg = np.stack([toe + np.array(offsets[n]) * up[1] for n in names], axis=1)
    com = toe + np.array([0.02, 0.33])
    return {"t": t, "Ff": ff, "Fn": fn, "toe": toe, "com": com, "leg": leg, "leg_points": tuple(names)}


def rows_of(s: dict) -> list[dict]:
    out = []
    for k in range(N_STRIDES):
        lo, td = k * PERIOD + STANCE, (k + 1) * PERIOD
        out.append({"apex_z_m": 0.33 + 2.0 * ((PERIOD - STANCE) / 2) ** 2, "apex_dx_mps": SPEED, "liftoff_s": lo,
                    "touchdown_s": td, "max_Fn_N": 77.0, "slip_m": 0.0, "flights": 1, "landing_impulse_Ns": [0.0, 0.2]})
    return out


@pytest.fixture(scope="module")
def stride_recording(tmp_path_factory):
    series = {"analytic": synthetic_route(2.5e-4), "analytic_servo": synthetic_route(2.5e-4),
              "mujoco": synthetic_route(1e-4, fourbar=True), "drake": synthetic_route(1e-4)}
    routes = {k: rows_of(v) for k, v in series.items()}
    path = tmp_path_factory.mktemp("stride") / "stride.rrd"
    write_recording(path, series, {k: series[k] for k in LEG_ROUTES}, routes, BW)
    return path, series, routes


def test_every_route_has_its_leg_four_bar_only_for_mujoco(stride_recording):
    path, _, _ = stride_recording
    rows, static = chunks(path)
    assert sorted(p.name for p in path.parent.iterdir()) == ["stride.rrd"]  # no temporary left over
    for route in LEG_ROUTES:
        for part in ("segments", "spring", "toe", "grf"):
            assert rows[f"/legs/{route}/{part}"] > 100, (route, part)
        for part in ("com_path", "apex", "ground"):
            assert f"/legs/{route}/{part}" in static, (route, part)
        assert (f"/legs/{route}/fourbar" in rows) == (route == "mujoco")
    for route in ("analytic", "analytic_servo", "mujoco", "drake"):
        for entity in (f"/grf/Fn/{route}", f"/grf/Ff/{route}", f"/mode/{route}"):
            assert rows[entity] > 1000, entity


def test_one_apex_label_per_stride(stride_recording):
    path, _, _ = stride_recording
    _, static = chunks(path)
    for route in LEG_ROUTES:
        labels = column(static[f"/legs/{route}/apex"], ":labels")
        assert [x for batch in labels for x in batch] == [f"{k}" for k in range(1, N_STRIDES + 1)]


def test_grf_arrows_at_validation_scale_and_cut(stride_recording):
    """Arrow = 2 mm per N (1 cm = 5 N, as validation.rrd) below the cut; the impact spike (25 BW) is drawn
    GRF_SHOWN_BW body weights long, in the force's direction."""
    from rerun.chunk import RrdReader

    path, series, _ = stride_recording
    vectors = []
    for chunk in RrdReader(path).stream():
        if chunk.entity_path == "/legs/mujoco/grf" and not chunk.is_static:
            vectors += column([chunk.to_record_batch()], "Arrows3D:vectors")
    v = np.array([x for batch in vectors for x in batch], float)
    length = np.linalg.norm(v, axis=1)
    assert np.isclose(length.max(), GRF_M_PER_N * GRF_SHOWN_BW * BW, rtol=1e-6)  # the spike, cut
    stance = length[(length > 0) & (length < 0.9 * length.max())]
    assert stance.size and stance.max() <= GRF_M_PER_N * 77.0 * np.hypot(1, 0.2) * (1 + 1e-6)
    assert np.allclose(v[:, 1], 0.0)  # in the x-z plane


def test_contact_mode_from_the_toe():
    """0 stick, 1 slide (|x'| > 1 mm/s on the ground), 2 flight (above 0.1 mm): a toe that sticks, slides at
    10 mm/s, then rises."""
    t = np.linspace(0.0, 0.3, 301)
    x = np.where(t < 0.1, 0.0, np.minimum(t - 0.1, 0.1) * 0.01)
    z = np.where(t > 0.2, (t - 0.2) * 0.1, 0.0)
    mode = contact_mode(t, np.column_stack([x, z]))
    assert set(mode[(t > 0.01) & (t < 0.09)]) == {0.0}
    assert set(mode[(t > 0.11) & (t < 0.19)]) == {1.0}
    assert set(mode[t > 0.21]) == {2.0}


def test_blueprint_opens_on_the_legs_slow_and_looping(stride_recording):
    from rerun.chunk import RrdReader

    path, _, _ = stride_recording
    reader = RrdReader(path)
    assert len(reader.blueprints()) == 1
    views, names, panel = {}, [], {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        rb = chunk.to_record_batch()
        cols = {f.name: rb.column(i).to_pylist() for i, f in enumerate(rb.schema) if f.name.startswith(("View", "TimePanel"))}
        if "ViewBlueprint:space_origin" in cols:
            views[cols["ViewBlueprint:space_origin"][0][0]] = cols["ViewBlueprint:class_identifier"][0][0]
            names += [n[0] for n in cols.get("ViewBlueprint:display_name", []) if n]
        for k, v in cols.items():
            if k.startswith("TimePanelBlueprint:"):
                panel[k.split(":")[1]] = v[0]
    for route in LEG_ROUTES:
        assert views[f"/legs/{route}"] == "3D"  # x-z plane, z up, as validation.rrd
    assert views["/legs_key"] == "2D"
    assert views["/grf/Fn"] == views["/grf/Ff"] == "TimeSeries"
    assert all(views[f"/mode/{r}"] == "TimeSeries" for r in ("analytic", "analytic_servo", "mujoco", "drake"))
    assert views["/per_stride/table"] == "TextDocument"
    assert any("cut at 3.5 body weights" in n for n in names)  # the GRF axis says where it stops
    assert panel["playback_speed"] == [0.25] and panel["timeline"] == ["time"]
    assert panel["loop_mode"] and panel["play_state"]


def test_one_colour_per_route():
    colours = [stride_route_rgb(r) for r in STRIDE_ROUTE_RGB]
    assert len(set(colours)) == len(colours)
