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
