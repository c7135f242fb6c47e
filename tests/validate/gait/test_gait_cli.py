"""``python -m validate gait``: bad input exits 2 and writes nothing; limits or a target that exclude
every design give a result naming what binds; a short search re-finds the named gait.

Expected values: the named gait GAITS["periodic"] (its stored stance, damper, touch-down state and
swing, whose map residual the stride tests check); a fixed point is F(x0) = x0 to the solver's
RESIDUAL_TOL (its definition); the stiffness range is Sec. 4.3's (the named gait's k, 12.7-15.7
kN/m, is below it)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from leglab.model.defaults import GAITS
from leglab.stride import prescreen
from leglab.stride.gait import RESIDUAL_TOL
from validate.__main__ import main


@pytest.mark.parametrize("argv,message", [
    (["--budget", "0"], "--budget = 0: out of range"),
    (["--speed", "-1"], "--speed = -1.0: out of range"),
    (["--space", "plan.nope=1:2"], "--space 'plan.nope=1:2': out of range"),
    (["--space", "swing_s=0.3:0.2"], "--space 'swing_s=0.3:0.2': out of range"),
    (["--set", "spring.k_min=-5"], "spring.k_min = -5"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert main(["gait", "--gait", "periodic", *argv, "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_value_the_wide_search_varies_is_refused_not_dropped(tmp_path, capsys):
    """Without --gait the search varies plan.Td over WIDE_SPACE's range: a --set of it would be dropped, so it is
    refused (exit 2, the key, the range and the --space that sets it named; nothing written)."""
    out = tmp_path / "out"
    assert main(["gait", "--set", "plan.Td=0.2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "plan.Td" in err and "0.08..0.3" in err and "--space plan.Td=LO:HI" in err
    assert not out.exists()


def _fixed(swing_lo: float, swing_hi: float) -> list[str]:
    """--space pinning every axis at the named gait's value but the swing."""
    plan = GAITS["periodic"][0]["plan"]
    out = [f"plan.{k}={plan[k]!r}" for k in ("phi10_deg", "dphi10", "Td", "te", "s", "phi_m_deg", "phi0_deg", "dphi0")]
    out += [f"eq11.c{i}=1" for i in range(4)] + [f"spring.damping={GAITS['periodic'][0]['spring']['damping']!r}"]
    out += ["stride.retract_deg=0.0", f"swing_s={swing_lo!r}:{swing_hi!r}"]
    return [a for s in out for a in ("--space", s)]


def test_limits_that_exclude_every_design_name_what_binds(tmp_path):
    """At the default Sec. 4.3 range the named gait's stiffness is too low (12.7-15.7 kN/m against 27.24,
    k ~ 1 / (Td s)^2 over +-5 % of Td and s moves it by at most ~20 %): every design drawn is refused by
    k_min on its planned stance, none is run, and gait.json says so."""
    out = tmp_path / "g"
    assert main(["gait", "--gait", "periodic", "--budget", "2", "--workers", "0", "--out", str(out)]) == 0
    doc = json.loads((out / "gait.json").read_text())
    c = doc["screen"]["counts"]
    assert c["drawn"] == c["prescreen_k_min"] == prescreen.draw_cap(2) and c["designs"] == 0
    assert doc["fixed_point"] is None and not doc["periodic"]
    assert "k_min" in doc["binding"][0] and f"{c['drawn']} drawn" in doc["binding"][0]


def test_a_speed_no_design_reaches_is_named(tmp_path):
    out = tmp_path / "g"
    sw = GAITS["periodic"][1]
    assert main(["gait", "--gait", "periodic", "--set", "spring.k_min=10000", *_fixed(sw, sw), "--speed", "5",
                 "--budget", "1", "--workers", "0", "--out", str(out)]) == 0
    doc = json.loads((out / "gait.json").read_text())
    assert doc["screen"]["counts"]["speed"] == 1 and doc["fixed_point"] is None
    assert "speed" in doc["binding"][0] and "target 5" in doc["binding"][0]


def test_a_short_search_refinds_the_named_gait(tmp_path):
    """The named gait's design with its swing screened over +-1 %, 2 designs, spring.k_min relaxed to
    10 kN/m (stated: the gait is below Sec. 4.3's range): the solve lands on a fixed point
    (residual < RESIDUAL_TOL), the named gait's (swing within 1e-4 s, touch-down state within
    1e-3 deg and 1e-3 rad/s), stable (every eigenvalue inside the unit circle)."""
    out = tmp_path / "g"
    sw = GAITS["periodic"][1]
    assert main(["gait", "--gait", "periodic", "--set", "spring.k_min=10000", *_fixed(0.99 * sw, 1.01 * sw),
                 "--budget", "2", "--workers", "0", "--out", str(out)]) == 0
    doc = json.loads((out / "gait.json").read_text())
    assert doc["periodic"] and doc["residual"] < RESIDUAL_TOL
    plan = GAITS["periodic"][0]["plan"]
    assert abs(doc["fixed_point"]["swing_s"] - sw) < 1e-4
    assert abs(np.rad2deg(doc["fixed_point"]["phi_rad"]) - plan["phi0_deg"]) < 1e-3
    assert abs(doc["fixed_point"]["dphi_radps"] - plan["dphi0"]) < 1e-3
    assert doc["stable"] and all(np.hypot(*e) < 1 for e in doc["eigenvalues"])
    assert not any(e["binding"] for e in doc["limits"].values())
    for f in ("screen.csv", "gait.md", "gait.png", "timing.json"):
        assert (out / f).stat().st_size > 0
    import csv

    ranked = [r for r in csv.DictReader((out / "screen.csv").open()) if float(r["rejected"]) == 0]
    assert ranked and all(float(r["landing_impulse_Nms"]) > 0 for r in ranked)  # the rigid landing's, ideal servos
    assert doc["command"].startswith("python -m validate gait --gait periodic --set spring.k_min=10000")
