"""``python -m validate stride``: bad input exits 2 and writes nothing; a one-stride run writes stride.json
with the keys stride.json specifies (README) (values are the engines' and leglab's own; compared in test_stride.py)."""

from __future__ import annotations

import json

import pytest

from validate.__main__ import main

KEYS = {"apex_z_m", "apex_dx_mps", "liftoff_s", "touchdown_s", "max_Fn_N", "slip_m"}


@pytest.mark.parametrize("argv,message", [
    (["--strides", "0"], "--strides = 0: out of range"),
    (["--set", "spring.damping=-1"], "spring.damping = -1"),
    (["--swing", "-0.1"], "--swing = -0.1"),
    # a 0.05 s swing drives the toe back down before it rises 0.1 mm, stride after stride
    (["--swing", "0.05", "--strides", "1"], "swing hits the ground"),
    (["--set", "stride.retract_deg=90"], "stride.retract_deg = 90"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main(["stride", *argv, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_one_stride_writes_the_named_outputs(tmp_path):
    out = tmp_path / "s"
    assert main(["stride", "--swing", "0.15", "--strides", "1", "--out", str(out)]) == 0
    data = json.loads((out / "stride.json").read_text())
    for key in ("fixed_point", "residual", "eigenvalues", "strides"):
        assert key in data
    assert {"apex_z_m", "apex_dx_mps"} <= set(data["fixed_point"])
    assert set(data["strides"]) == {"analytic", "analytic_servo", "mujoco", "drake"}
    assert len(data["strides"]["analytic"]) == 1 and KEYS <= set(data["strides"]["analytic"][0])
    assert data["strides"]["analytic"][0]["apex_z_m"] > 0.3  # the first period's flight (m)
    for name in ("mujoco", "drake"):
        assert all(KEYS <= set(r) for r in data["strides"][name])
    for f in ("stride_states.png", "stride_grf.png", "stride.rrd", "config.toml"):
        assert (out / f).stat().st_size > 0
