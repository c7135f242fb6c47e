"""``python -m validate spring``: bad input exits 2 with the field, the value and what is allowed, and writes nothing."""

from __future__ import annotations

import pytest

from validate.__main__ import main


@pytest.mark.parametrize("argv,message", [
    (["--k", "0"], "--k: 0 N/m: out of range; allowed: 1000 .. 100000 N/m"),
    (["--k", "14000,14000"], "a stiffness given twice"),
    (["--workers", "-1"], "--workers = -1: out of range"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main(["spring", *argv, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_unparsable_stiffness_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["spring", "--k", "stiff", "--out", str(tmp_path / "out")])
    assert exc.value.code == 2
    assert "allowed: stiffnesses in N/m" in capsys.readouterr().err
