"""validate.output.record: the .rrd reads back with the expected entities, sample counts and report text.

The cases are synthetic (a made-up smooth stance on the design-notes geometry, MuJoCo = plan plus
a small smooth deviation), so the test needs neither the planner nor MuJoCo and runs in seconds.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from validate.judge.cases import FORMULATIONS, REPLAYS, SIGNALS, Case

L1, L2, L3, L30, CRANK = 0.145, 0.17, 0.107, 0.0325, 0.03
N = 240


def _leg_points(q: np.ndarray) -> dict[str, np.ndarray]:
    """World (x, z) of the named points for q = (phi1, phi2, phi3), shape (N, 3); toe at the origin."""
    p1, p2, p3 = q.T
    u1 = np.column_stack([-np.sin(p1), np.cos(p1)])  # knee -> hip
    u2 = np.column_stack([np.sin(p2), np.cos(p2)])  # ankle -> knee
    u3 = np.column_stack([-np.sin(p3), np.cos(p3)])  # toe -> ankle
    toe = np.zeros((len(q), 2))
    ankle = toe + L3 * u3
    knee = ankle + L2 * u2
    hip = knee + L1 * u1
    return {"toe": toe, "ankle": ankle, "knee": knee, "hip": hip,
            "T": knee + L30 * u1, "H": ankle + L30 * u3,
            "crank": hip - CRANK * u2, "coupler": knee - CRANK * u2}


def synthetic_cases(n: int = N) -> list[Case]:
    """Six cases (2 formulations x 3 replays); the printed formulation deviates ~20x more."""
    t = np.linspace(0.0, 0.2, n)
    s = t / t[-1]
    q_plan = np.column_stack([0.65 - 0.9 * s, 0.75 + 0.25 * np.sin(np.pi * s), 0.65 - 0.9 * s + 0.15 * np.sin(2 * np.pi * s)])
    cases = []
    for f_i, form in enumerate(FORMULATIONS):
        for r_i, (replay, ground) in enumerate(REPLAYS):
            amp = (0.01 if form == "consistent" else 0.2) * (1 + 0.5 * r_i)
            wobble = amp * np.sin(3 * np.pi * s + r_i)
            pts_plan = _leg_points(q_plan)
            q_mj = q_plan + 0.05 * amp * np.column_stack([wobble, -wobble, 2 * wobble])
            pts_mj = _leg_points(q_mj)
            plan = {
                "Ff": 6.0 * np.sin(2 * np.pi * s), "Fn": 28.0 + 30.0 * np.sin(np.pi * s),
                "tau1": 2.0 * np.sin(np.pi * s), "tau2": -1.5 * np.cos(np.pi * s),
                "phi": q_plan[:, 2] - q_plan[:, 0], "x": pts_plan["hip"][:, 0], "z": pts_plan["hip"][:, 1],
            }
            scale = {"Ff": 30.0, "Fn": 30.0, "tau1": 2.0, "tau2": 1.5, "phi": 0.15, "x": 0.1, "z": 0.1}
            mujoco = {k: v + amp * scale[k] * wobble for k, v in plan.items()}
            mujoco["phi"] = q_mj[:, 2] - q_mj[:, 0]
            mujoco["x"], mujoco["z"] = pts_mj["hip"][:, 0], pts_mj["hip"][:, 1]
            keep = SIGNALS[replay]
            signals = {}
            for k in keep:
                err = np.abs(mujoco[k] - plan[k])
                signals[k] = {"max_abs_err": float(err.max()), "rms_err": float(np.sqrt(np.mean(err**2))),
                              "scale": scale[k], "max_rel_err": float(err.max() / scale[k]),
                              "tol_abs": 0.05 * scale[k], "tol_rel": 0.05, "pass": bool(err.max() / scale[k] < 0.05)}
            case = Case(
                formulation=form, replay=replay, ground=ground, t=t,
                plan={k: plan[k] for k in keep}, mujoco={k: mujoco[k] for k in keep},
                points_plan={k: v for k, v in pts_plan.items() if k not in ("crank", "coupler")} if replay == "forward" else {},
                points_mujoco=pts_mj if replay == "forward" else {},
                extras={"tracking_error": amp * 1e-3 * np.abs(wobble),
                        **({"toe_displacement": 1e-4 * s} if ground == "contact" else {}),
                        **({"contact": (s < 0.97)} if ground == "contact" else {})},
                signals=signals,
            )
            case.passed = all(v["pass"] for v in signals.values())
            cases.append(case)
    return cases


REPORT = "# leglab validation\n\n| case | pass |\n|---|---|\n| consistent/forward/pinned | yes |\n"


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    from validate.output.record import write_recording

    out = tmp_path_factory.mktemp("rec")
    path = out / "validation.rrd"
    cases = synthetic_cases()
    write_recording(path, cases, REPORT)
    return path, cases


def _read(path: Path):
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    rows: dict[str, int] = defaultdict(int)
    static: dict[str, list] = defaultdict(list)
    for chunk in reader.stream():
        if chunk.is_static:
            static[chunk.entity_path].append(chunk.to_record_batch().to_pydict())
        else:
            assert chunk.timeline_names == ["time"], chunk.entity_path
            rows[chunk.entity_path] += chunk.num_rows
    return reader, rows, static


def test_recording_is_complete_and_alone(recording):
    path, _ = recording
    assert path.is_file() and path.stat().st_size > 0
    assert sorted(p.name for p in path.parent.iterdir()) == ["validation.rrd"]  # no temporary left over
    reader, _, _ = _read(path)
    (rec,) = reader.recordings()
    assert rec.recording_id == "leglab-validation"
    assert len(reader.blueprints()) == 1  # the default blueprint travels with the file


def test_time_series_entities_and_counts(recording):
    path, cases = recording
    _, rows, static = _read(path)
    for c in cases:
        for sig in c.compared:
            for kind in ("plan", "mujoco", "error"):
                entity = f"/signals/{sig}/{c.id}/{kind}"
                assert rows[entity] == N, entity
                assert entity in static, f"{entity}: SeriesLines style not logged static"
        for name in c.extras:
            assert rows[f"/extras/{name}/{c.id}"] == N


def _series(path: Path, entities: set[str]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """entity -> (time [s], scalar values) of the temporal Scalars chunks, in time order."""
    from rerun.chunk import RrdReader

    parts: dict[str, list] = defaultdict(list)
    for chunk in RrdReader(path).stream():
        if chunk.is_static or chunk.entity_path not in entities:
            continue
        rb = chunk.to_record_batch()
        t_ns = rb.column("time").to_numpy().astype("timedelta64[ns]").astype(np.int64)
        values = rb.column("Scalars:scalars").flatten().to_numpy()
        assert values.size == t_ns.size, chunk.entity_path  # one scalar per row
        parts[chunk.entity_path].append((t_ns, values))
    out = {}
    for entity, chunks in parts.items():
        t_ns = np.concatenate([c[0] for c in chunks])
        values = np.concatenate([c[1] for c in chunks])
        order = np.argsort(t_ns, kind="stable")
        out[entity] = (t_ns[order] * 1e-9, values[order])
    return out


def test_signal_values_read_back(recording):
    """The error series is MuJoCo - plan of the synthetic case (computed here from its inputs), on
    the case's time axis; plan and MuJoCo series are the case's arrays."""
    path, cases = recording
    wanted = {f"/signals/Ff/{c.id}/{kind}" for c in cases for kind in ("plan", "mujoco", "error")}
    series = _series(path, wanted)
    assert set(series) == wanted
    for c in cases:
        expected = {"plan": c.plan["Ff"], "mujoco": c.mujoco["Ff"], "error": c.mujoco["Ff"] - c.plan["Ff"]}
        for kind, values in expected.items():
            t, got = series[f"/signals/Ff/{c.id}/{kind}"]
            np.testing.assert_allclose(t, c.t, rtol=0, atol=1e-9, err_msg=kind)  # stored in ns
            np.testing.assert_array_equal(got, values, err_msg=f"{c.id} {kind}")
        assert np.abs(expected["error"]).max() > 0  # a real deviation was recorded


def test_leg_entities_and_counts(recording):
    path, cases = recording
    _, rows, static = _read(path)
    forward = [c for c in cases if c.replay == "forward"]
    assert forward
    for c in forward:
        for part in ("segments", "fourbar", "spring", "points", "grf"):
            assert rows[f"/leg/{c.id}/mujoco/{part}"] == N, (c.id, part)
        for part in ("segments", "spring", "points", "grf"):
            assert rows[f"/leg/{c.id}/plan/{part}"] == N, (c.id, part)
        assert f"/leg/{c.id}/plan/fourbar" not in rows  # the plan has no four-bar points
        assert f"/leg/{c.id}/ground" in static
    assert not any(k.startswith("/leg/") and "/inverse/" in k for k in rows)


def test_report_text_document(recording):
    path, _ = recording
    _, _, static = _read(path)
    (doc,) = static["/report"]
    assert doc["TextDocument:text"] == [[REPORT]]
    assert doc["TextDocument:media_type"] == [["text/markdown"]]


def test_bad_case_writes_nothing(tmp_path):
    from leglab.errors import LeglabError
    from validate.output.record import write_recording

    cases = synthetic_cases(50)
    cases[0].mujoco["Ff"] = cases[0].mujoco["Ff"][:-1]  # wrong length
    path = tmp_path / "validation.rrd"
    with pytest.raises(LeglabError, match="Ff"):
        write_recording(path, cases, REPORT)
    assert list(tmp_path.iterdir()) == []


def test_default_blueprint_lays_out_leg_signals_and_report(recording):
    from rerun.chunk import RrdReader

    path, cases = recording
    reader = RrdReader(path)
    views, queries = {}, []
    for chunk in reader.stream(store=reader.blueprints()[0]):
        rb = chunk.to_record_batch()
        cols = {f.name: rb.column(i).to_pylist() for i, f in enumerate(rb.schema) if f.name.startswith("View")}
        if "ViewBlueprint:space_origin" in cols:
            views[cols["ViewBlueprint:space_origin"][0][0]] = cols["ViewBlueprint:class_identifier"][0][0]
        if "ViewContents:query" in cols:
            queries.append(cols["ViewContents:query"][0])
    for c in cases:
        if c.replay == "forward":
            assert views[f"/leg/{c.id}"] == "3D"  # world x-z plane, z up
    assert views["/report"] == "TextDocument"
    assert views["/leg_key"] == "2D"
    for sig in ("Ff", "Fn", "tau1", "tau2", "phi", "x", "z"):
        assert views[f"/signals/{sig}"] == "TimeSeries"
    shown = {q[2:] for query in queries for q in query if q.startswith("+ ")}
    # Every MuJoCo and error series is in some view; one plan line per formulation and signal.
    for c in cases:
        for sig in c.compared:
            assert f"/signals/{sig}/{c.id}/mujoco" in shown and f"/signals/{sig}/{c.id}/log_error" in shown
    plans = [p for p in shown if p.endswith("/plan")]
    assert len(plans) == len({(c.formulation, s) for c in cases for s in c.compared})


def test_disabled_rerun_is_an_error(tmp_path, monkeypatch):
    from leglab.errors import LeglabError
    from validate.output.record import write_recording

    monkeypatch.setenv("RERUN", "off")
    with pytest.raises(LeglabError, match="RERUN"):
        write_recording(tmp_path / "validation.rrd", synthetic_cases(20), REPORT)
    assert list(tmp_path.iterdir()) == []


def test_log_error_is_log10_of_error_over_allowed(recording):
    """log_error = log10(|MuJoCo - plan| / (tol_abs + tol_rel x scale)), floored at -4: computed
    here from the synthetic case's inputs and tolerances."""
    path, cases = recording
    wanted = {f"/signals/Fn/{c.id}/log_error" for c in cases}
    series = _series(path, wanted)
    for c in cases:
        s = c.signals["Fn"]
        allowed = s["tol_abs"] + s["tol_rel"] * s["scale"]
        with np.errstate(divide="ignore"):
            expected = np.maximum(np.log10(np.abs(c.mujoco["Fn"] - c.plan["Fn"]) / allowed), -4.0)
        np.testing.assert_allclose(series[f"/signals/Fn/{c.id}/log_error"][1], expected, rtol=0, atol=1e-12)


def test_grf_arrows_have_one_fixed_scale(recording):
    """Every case's GRF arrow is (Ff, 0, Fn) x 0.002 m/N (1 cm = 5 N), whatever the forces' peaks."""
    from rerun.chunk import RrdReader

    path, cases = recording
    by_id = {c.id: c for c in cases}
    seen = 0
    for chunk in RrdReader(path).stream():
        e = chunk.entity_path
        if chunk.is_static or not (e.startswith("/leg/") and e.endswith("/mujoco/grf")):
            continue
        c = by_id[e[len("/leg/"):-len("/mujoco/grf")]]
        rb = chunk.to_record_batch()
        t_ns = rb.column("time").to_numpy().astype("timedelta64[ns]").astype(np.int64)
        vec = np.array(rb.column("Arrows3D:vectors").flatten().to_pylist(), float).reshape(-1, 3)
        i = np.searchsorted(np.round(np.asarray(c.t) * 1e9).astype(np.int64), t_ns)
        np.testing.assert_allclose(vec, 0.002 * np.column_stack([c.mujoco["Ff"][i], 0 * i, c.mujoco["Fn"][i]]), atol=1e-9)
        seen += 1
    assert seen >= 4


def test_time_panel_opens_slow_and_loops(recording):
    from rerun.chunk import RrdReader

    path, _ = recording
    reader = RrdReader(path)
    fields = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        rb = chunk.to_record_batch()
        for i, f in enumerate(rb.schema):
            if f.name.startswith("TimePanelBlueprint:"):
                fields[f.name.split(":")[1]] = rb.column(i).to_pylist()[0]
    assert fields["playback_speed"] == [0.1]
    assert fields["timeline"] == ["time"]
    assert fields["loop_mode"] and fields["play_state"]


def test_figures_are_images_and_the_report_points_to_them(tmp_path):
    from matplotlib.figure import Figure
    from rerun.chunk import RrdReader

    from validate.output.record import write_recording

    png = tmp_path / "Ff.png"
    Figure(figsize=(2, 1)).savefig(png)
    path = tmp_path / "validation.rrd"
    write_recording(path, synthetic_cases(20), REPORT + "\n![Ff](figures/Ff.png)\n", figures=[png])
    static = {c.entity_path: c.to_record_batch().to_pydict() for c in RrdReader(path).stream() if c.is_static}
    assert static["/figures/Ff"]["EncodedImage:blob"][0][0][:8] == list(png.read_bytes()[:8])
    text = static["/report"]["TextDocument:text"][0][0]
    assert "![" not in text and "`Ff`" in text  # rerun's markdown shows no images: the link names the tab


def test_an_error_while_recording_propagates_and_leaves_no_file(tmp_path):
    from validate.output.rrd_file import rrd_file

    target = tmp_path / "x.rrd"
    import rerun as rr

    with pytest.raises(ZeroDivisionError), rrd_file(target, "leglab_test", "test", "a recording that fails", None) as rec:
        rec.log("/a", rr.TextDocument("a"), static=True)
        raise ZeroDivisionError("a log call that fails")
    assert list(tmp_path.iterdir()) == []
