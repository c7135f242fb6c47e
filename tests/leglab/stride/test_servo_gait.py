"""leglab.stride.servo_gait: the named gait's orbit on the stride map with the engines' servo law.

Expected values: the orbit stored in the defaults (SERVO_GAITS, found by `python -m validate.studies.servo_gait`;
that it closes on its map is tests/leglab/model/test_default_sources.py's), and its instability by two measures
of the same map (both run servo_plant.step): the central-difference Jacobian's largest |eigenvalue| (at Z_FD's
steps) must be outside the unit circle, and the map iterated from the orbit moved by servo_gait.PERTURBATION along
that eigenvector must leave it by more than ten times that, while from the orbit itself it stays (the map is
piecewise smooth: its noise-level neighbourhood is not where the engines are).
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
def test_the_servo_laws_orbit_near_the_gait_holds_only_from_itself():
    p, stance, u_star, z, swing_s = _setup()
    servo = (p.sim.kp, p.sim.kv)
    u = servo_gait.inputs(u_star, swing_s)
    out = servo_plant.step(p, stance, z, u, servo)
    jac = servo_plant.jacobian_z(p, stance, z, u, servo)[:7]
    eig = np.linalg.eigvals(jac)
    assert np.max(np.abs(eig)) > 1.5, eig  # the linearisation: an eigenvalue well outside the unit circle
    g = servo_gait.ServoGait(z, swing_s, 0.0, out[7:], list(eig), 0, "", jac)
    on, note = servo_gait.iterate(p, stance, g, u_star, servo, 6)
    assert not note and max(r["deviation"] for r in on) < 1e-4  # on the orbit it stays (measured 1.6e-6 at most)
    moved, note = servo_gait.iterate(p, stance, g, u_star, servo, 6, servo_gait.perturbed(g))
    dev = [r["deviation"] for r in moved]
    assert not note and dev[-1] > 10 * servo_gait.PERTURBATION, dev  # 1e-3 away it leaves


@pytest.mark.parametrize(("argv", "field"), [(["--strides", "0"], "--strides"), (["--budget", "0"], "--budget"),
                                             (["--set", "leg.motor_torque_max=-1"], "motor_torque_max")])
def test_the_command_refuses_bad_input_and_writes_nothing(tmp_path, capsys, argv, field):
    out = tmp_path / "servo_gait"
    assert study.main([*argv, "--out", str(out)]) == 2
    assert field in capsys.readouterr().err
    assert not out.exists()
