"""``python -m validate family``: bad input exits 2 and writes nothing; a target speed beyond the
continuation's reach is refused, naming the reach and the start's speed (the named gait's, from its
stored stride: 0.388 m/s)."""

from __future__ import annotations

import pytest

from leglab.stride import family
from validate.__main__ import main


@pytest.mark.parametrize("argv,message", [
    (["--speeds", "0"], "--speeds: 0 m/s: out of range"),
    (["--speeds", "0.2,0.2"], "a speed given twice"),
    (["--workers", "-1"], "--workers = -1: out of range"),
    (["--set", "spring.k_min=-5"], "spring.k_min = -5"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main(["family", *argv, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("argv", [["--speeds", "fast"], ["--along", "plan.mu_s"]])
def test_unparsable_arguments_exit_2(tmp_path, capsys, argv):
    with pytest.raises(SystemExit) as exc:
        main(["family", *argv, "--out", str(tmp_path / "out")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "allowed: speeds in m/s" in err or "invalid choice: 'plan.mu_s'" in err
    assert not (tmp_path / "out").exists()


def test_a_speed_out_of_reach_is_refused_before_the_continuation(tmp_path, capsys):
    far = 0.388 + family.MAX_STEPS * family.STEP_MPS + 0.1
    out = tmp_path / "out"
    assert main(["family", "--speeds", f"{far:.3f}", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{far:.3f} m/s: out of reach" in err and "0.388 m/s" in err
    assert not out.exists()
