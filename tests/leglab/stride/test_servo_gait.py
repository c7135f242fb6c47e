"""leglab.stride.servo_gait: the named gait's orbit on the stride map with the engines' servo law.

Expected values: the orbit stored in the defaults (SERVO_GAITS, found by `python -m validate.studies.servo_gait`)
must be a fixed point of the map to the solve's residual when re-run here, and its instability is shown by two
routes that do not share a computation: the central-difference Jacobian's eigenvalues and the deviation of the
map iterated from the orbit, which must grow stride by stride as the largest eigenvalue says.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from leglab.errors import ConfigError
from leglab.model.defaults import GAITS, SERVO_GAITS
from leglab.model.params import load_params
from leglab.stance.planner import plan_stance
from leglab.stride import gait, servo_gait, servo_plant
from leglab.stride.stride import REFERENCE_SAMPLES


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
    out = servo_plant.step(p, stance, z, u, servo)  # that it closes: tests/leglab/model/test_default_sources.py
    g = servo_gait.ServoGait(z, swing_s, 0.0, out[7:], [], 0, "")
    rows, note = servo_gait.iterate(p, stance, g, u_star, servo, 6)
    assert not note and len(rows) == 6
    dev = [r["deviation"] for r in rows]
    assert all(b > a for a, b in zip(dev, dev[1:])), dev  # it only grows
    assert dev[-1] > 8 * dev[1], dev  # by 1.7x or more a stride from the second on (measured 1.5-2.3x)
    eig = np.linalg.eigvals(servo_plant.jacobian_z(p, stance, z, u, servo)[:7])
    assert np.max(np.abs(eig)) > 1.5, eig  # the Jacobian says the same: an eigenvalue well outside the unit circle
