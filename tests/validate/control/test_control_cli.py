"""``python -m validate control``: bad input exits 2 with the field, the value and what is allowed,
and writes nothing."""

from __future__ import annotations

import pytest

from validate.__main__ import main


@pytest.mark.parametrize("argv,message", [
    (["--disturbance", "step_down_3cm"], "--disturbance = 'step_down_3cm': unknown case; allowed: step_down_1cm"),
    (["--disturbance", "push_0p5Ns", "--disturbance", "push_0p5Ns"], "given twice"),
    (["--strides", "0"], "--strides = 0: out of range; allowed: an integer 1 .. 500"),
    (["--strides", "5", "--disturbance", "push_0p5Ns"], "too few for push_0p5Ns, which acts at stride 5"),
    (["--workers", "-1"], "--workers = -1: out of range"),
    (["--routes", "mujoco,mujoco"], "a route given twice"),
    (["--set", "spring.k_min=-5"], "spring.k_min = -5"),
    (["--set", "control.read_delay_s=0"], "control.read_delay_s = 0: out of range for the route mujoco; allowed: > 0"),
    (["--set", "control.read_delay_s=0.05"], "control.read_delay_s = 0.05"),
    (["--set", "control.reference_reading=engine"], "control.reference_reading = 'engine'"),
    (["--set", "control.plant=engine"], "control.plant = 'engine'"),
    (["--set", "control.operating_point=apex"], "control.operating_point = 'apex'"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main(["control", *argv, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_an_unknown_route_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["control", "--routes", "bullet", "--out", str(tmp_path / "out")])
    assert exc.value.code == 2
    assert "allowed: routes from leglab, mujoco, drake" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_stored_orbit_that_does_not_close_is_refused(tmp_path, capsys):
    """With the torque bound lifted the servo law's map is another (the orbit was solved at the 17 N m bound):
    the design at the stored orbit is refused, naming the key and its other value."""
    out = tmp_path / "out"
    argv = ["control", "--set", "control.plant=servo", "--set", "leg.motor_torque_max=10000", "--routes", "mujoco",
            "--disturbance", "engine_servos", "--strides", "1", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "control.operating_point = 'orbit'" in err and "does not close" in err and "'one_landing'" in err
    assert not out.exists()


@pytest.mark.slow
def test_a_leglab_run_writes_every_output_and_the_push_is_rejected_only_with_control(tmp_path, capsys):
    """leglab's map alone, a push at stride 5 of 12: control.json's interface keys, the files, and the
    outcome the linear design predicts with the stiffness held (closed loop |eigenvalue| 0.46: within 1 % a few
    strides after the push; open loop 0.90: still outside it 7 strides on). With the variable stiffness the stride
    after the push sits on an edge of the map (inputs a fraction of a millisecond apart make a stride or none, README):
    whichever it is, a recovery or a fall recorded with its stride and why."""
    import json

    out = tmp_path / "out"
    assert main(["control", "--routes", "leglab", "--disturbance", "push_0p5Ns", "--strides", "12", "--workers", "0",
                 "--out", str(out), "--quiet"]) == 0
    names = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    assert names == ["config.toml", "control.json", "control.md", "control.rrd", "control_inputs.png", "control_states.png",
                     "timing.json"]
    doc = json.loads((out / "control.json").read_text())
    assert {"command", "gait", "linearisation", "controllers", "cases", "totals", "strides", "routes"} <= set(doc)
    assert doc["totals"]["fixed"]["leglab"] == {"runs": 1, "falls": 0, "recovered": 1, "fell_in": [],
                                                "recovered_in": ["push_0p5Ns"]}
    runs = doc["cases"]["push_0p5Ns"]["runs"]
    assert set(runs) == {"open", "variable", "fixed"}
    assert runs["open"]["leglab"]["summary"]["recovered_at"] is None
    s = runs["fixed"]["leglab"]["summary"]
    assert s["fall"] is None and s["recovered_at"] is not None and s["recovered_at"] <= 11, s
    s = runs["variable"]["leglab"]["summary"]
    fall = s["fall"]
    assert (fall is None and s["recovered_at"] is not None and s["recovered_at"] <= 11) or (
        fall["stride"] > 5 and fall["why"] and doc["totals"]["variable"]["leglab"]["fell_in"] == ["push_0p5Ns"]), s
    assert "push_0p5Ns" in capsys.readouterr().out
