"""validate.studies.landing: MuJoCo and Drake landing from the named gait's pre-impact state.

Expected values, not the study's own readings: the gait's fixed point (GAITS["periodic"], found by
`python -m validate gait`) must come back from leglab's rigid impact of the pre-impact state; the engines'
start must carry the leg's momentum (the COM's velocity from leglab's kinematics of the pre-impact state);
and each engine's stride after the landing is held against an independent route, leglab's servo law with
its rigid plastic impact, to the recovery band (RECOVERED_PCT of each quantity's own value).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from leglab.contact import modes as hybrid
from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stride import flight, gait
from leglab.stride.stride import Reference
from validate.judge.tolerances import RECOVERED_PCT
from validate.studies import landing as study


@functools.cache
def _setup():
    overrides, swing, _ = GAITS["periodic"]
    base = load_params(base=overrides)
    theta = np.array([base.plan.phi0_deg, base.plan.dphi0, swing])
    p, sw = gait.design_params(base, theta)
    ref = Reference(p, sw)
    return p, ref, study.pre_impact(p, ref, float(np.deg2rad(theta[0])), float(theta[1]))


@functools.cache
def _row(label: str) -> dict:
    overrides, swing, _ = GAITS["periodic"]
    p0, ref, pre = _setup()
    p = gait.design_params(load_params(sets=list(study.ROWS[label].sets), base=overrides),
                           [p0.plan.phi0_deg, p0.plan.dphi0, swing])[0]
    return study.run_row(label, p, ref, pre)


def test_the_rigid_impact_of_the_pre_impact_state_is_the_gaits_touch_down():
    p, _, pre = _setup()
    after, _, mode = hybrid.impact(p, pre.q, pre.v, ideal=True)
    assert mode == hybrid.STICK and after[0] == 0.0  # the gait's touch-down sticks (|Px| / Pz 0.30)
    assert abs(pre.t0) < 1e-6  # the fixed point lands at the period's end
    assert np.rad2deg(pre.q[2] - pre.q[0]) == pytest.approx(p.plan.phi0_deg, abs=1e-4)
    assert after[4] - after[2] == pytest.approx(p.plan.dphi0, rel=1e-4)


@pytest.mark.parametrize("label", ["MuJoCo", "Drake"])
def test_an_engine_starts_with_the_legs_momentum_before_the_impact(label):
    p, _, pre = _setup()
    # leglab's kinematics of the pre-impact state: the whole leg's COM velocity before the touch-down
    _, v_com = flight.com_state(p, (0.0, 0.0), pre.v[:2], pre.q, pre.v[2:])
    s = _row(label)["_series"]
    h = s["t"][1] - s["t"][0]
    v_engine = (s["com"][1] - s["com"][0]) / h  # over the first step
    # what that step's ground force (Drake's implicit contact already pushes in it) and gravity add
    expected = v_com + h * (np.array([s["Ff"][0], s["Fn"][0]]) * p.leg.g / p.body_weight - [0.0, p.leg.g])
    # 0.5 %: the toe's velocity left out would be 33 % off (measured 0.06 % / 0.05 %: the half step's shift)
    assert np.linalg.norm(v_engine - expected) < 5e-3 * np.linalg.norm(v_com), (v_engine, expected)
    # at its first touch, not pressed in (a stride's start at rest preloads the toe into the ground)
    assert abs(s["toe"][0, 1]) < 1e-9, s["toe"][0]


def test_the_pre_impact_accelerations_are_a_ballistic_flights():
    """StrideRecord.impact's Q'' before the touch-down: the whole leg's COM, free in flight, accelerates at -g
    (the rig holds the rack level; no other external force), d/dt of leglab's COM velocity along (Q', Q'')."""
    p, _, pre = _setup()
    h = 1e-6
    vel = [flight.com_state(p, (0.0, 0.0), pre.v[:2] + s * h * pre.a[:2], pre.q + s * h * pre.v[2:],
                            pre.v[2:] + s * h * pre.a[2:])[1] for s in (-1.0, 1.0)]
    a_com = (vel[1] - vel[0]) / (2 * h)
    assert np.allclose(a_com, [0.0, -p.leg.g], rtol=0, atol=1e-4 * p.leg.g), a_com


@pytest.mark.slow
@pytest.mark.parametrize("label", ["MuJoCo", "Drake"])
def test_an_engines_stride_after_the_landing_is_leglabs_servo_law_with_the_rigid_impact(label):
    row = _row(label)
    servo, ideal = _row("leglab, servo law"), _row("leglab, ideal servos")
    study.differences({"leglab, ideal servos": ideal, "leglab, servo law": servo, label: row})
    for key in ("apex_z_pct", "apex_dx_pct"):
        assert abs(row["vs_servo_law"][key]) < RECOVERED_PCT, row["vs_servo_law"]  # measured 0.89 % at most
    # the ideal servos' landing is what the engines do not do: their stride is more than 2x the band slower
    assert row["vs_ideal"]["apex_dx_pct"] < -2 * RECOVERED_PCT, row["vs_ideal"]


@pytest.mark.slow
def test_the_stiffer_contact_takes_mujoco_onto_the_rigid_impact():
    """Switching the compliance down (solref 5e-4 -> 2e-4 s) shrinks MuJoCo's difference from the rigid
    servo-law route: the remaining difference is the contact's compliance (measured 0.89 % -> 0.06 %)."""
    rows = {n: _row(n) for n in ("leglab, servo law", "MuJoCo", "MuJoCo, contact stiffer (solref 2e-4 s)")}
    study.differences(rows)
    default, stiff = rows["MuJoCo"]["vs_servo_law"], rows["MuJoCo, contact stiffer (solref 2e-4 s)"]["vs_servo_law"]
    assert abs(stiff["apex_dx_pct"]) < 0.5 * abs(default["apex_dx_pct"]), (default, stiff)


def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "landing"
    assert study.main(["--set", "sim.kp=-1", "--out", str(out)]) == 2
    assert "sim.kp" in capsys.readouterr().err
    assert not out.exists()
