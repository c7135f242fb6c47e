"""leglab.stride.servo_gait: the named gait's orbit on the stride map with the engines' servo law.

Expected values: the orbit stored in the defaults (SERVO_GAITS, found by `python -m validate.studies.servo_gait`;
that it closes on its map is tests/leglab/model/test_default_sources.py's), and its instability by two measures
of the same map (both run servo_plant.step): the central-difference Jacobian's largest |eigenvalue| must be
outside the unit circle, and the deviation of the map iterated from the orbit must grow at every stride. They
need not agree in size: the map is piecewise smooth, and its growth per stride (1.5-2.3x) is below the
linearisation's largest |eigenvalue|.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

from leglab.errors import ConfigError
from leglab.model.defaults import GAITS, SERVO_GAITS
from leglab.model.params import load_params
from leglab.stance.planner import plan_stance
from leglab.stride import gait, servo_gait, servo_plant
from leglab.stride.stride import REFERENCE_SAMPLES
from validate.studies import servo_gait as study


@functools.cache
def _setup():
    overrides, swing, _ = GAITS["periodic"]
    base = load_params(base=overrides)
    p, sw = gait.design_params(base, [base.plan.phi0_deg, base.plan.dphi0, swing])
    stance = plan_stance(p, t_eval=np.linspace(0.0, p.plan.te, REFERENCE_SAMPLES))
    u_star = np.array([1.0, sw, p.stride.retract_deg])
    z, swing_s, _ = SERVO_GAITS["periodic"]
    return p, stance, u_star, np.array(z), swing_s


def test_a_budget_below_one_is_refused():
    p, stance, u_star, _, _ = _setup()
    with pytest.raises(ConfigError, match="budget = 0"):
        servo_gait.solve(p, stance, np.zeros(3), u_star, (p.sim.kp, p.sim.kv), budget=0)


@pytest.mark.slow
def test_the_servo_laws_orbit_near_the_gait_is_unstable():
    p, stance, u_star, z, swing_s = _setup()
    servo = (p.sim.kp, p.sim.kv)
    u = servo_gait.inputs(u_star, swing_s)
    out = servo_plant.step(p, stance, z, u, servo)
    g = servo_gait.ServoGait(z, swing_s, 0.0, out[7:], [], 0, "")
    rows, note = servo_gait.iterate(p, stance, g, u_star, servo, 6)
    assert not note and len(rows) == 6
    dev = [r["deviation"] for r in rows]
    assert all(b > a for a, b in itertools.pairwise(dev)), dev  # it only grows
    assert dev[-1] > 8 * dev[1], dev  # 8x over strides 2-6 (measured 11.8x)
    eig = np.linalg.eigvals(servo_plant.jacobian_z(p, stance, z, u, servo)[:7])
    assert np.max(np.abs(eig)) > 1.5, eig  # the Jacobian says the same: an eigenvalue well outside the unit circle


@pytest.mark.parametrize(("argv", "field"), [(["--strides", "0"], "--strides"), (["--budget", "0"], "--budget"),
                                             (["--set", "leg.motor_torque_max=-1"], "motor_torque_max")])
def test_the_command_refuses_bad_input_and_writes_nothing(tmp_path, capsys, argv, field):
    out = tmp_path / "servo_gait"
    assert study.main([*argv, "--out", str(out)]) == 2
    assert field in capsys.readouterr().err
    assert not out.exists()
