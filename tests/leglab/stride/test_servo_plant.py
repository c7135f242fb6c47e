"""leglab.stride.servo_plant: the controller designed on the servo law's own map, against the one designed on
ideal servos, both run on the servo law's map (the route leglab_servo) with the motors' torque bound lifted.

Expected values: the recovery band (validate.judge.tolerances.RECOVERED_PCT of the gait's apex height and speed,
the gait from leglab's ideal-servo map), and the ideal design's offset on the servo law measured by
``python -m validate control --disturbance engine_servos --routes mujoco,drake,leglab_servo --set
leg.motor_torque_max=10000`` (the design one landing from the gait: the stored orbit does not close with the torque
bound lifted) (8.1 % slow from stride 8 on with the stiffness held): switching the design is the
only change between the two runs.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stride import control, servo_plant
from leglab.stride.disturbances import CASES
from validate.control.run import nominal
from validate.judge.tolerances import RECOVERED_PCT

STRIDES = 12


def _deviations(nom, run) -> np.ndarray:
    g = nom["gait"]
    return np.array([[100 * (r["apex_z_m"] / g["apex_z_m"] - 1), 100 * (r["apex_dx_mps"] / g["apex_dx_mps"] - 1)]
                     for r in run["strides"]])


@pytest.mark.slow
def test_the_servo_laws_own_design_holds_the_gait_where_the_ideal_design_drifts():
    base, swing, _ = GAITS["periodic"]
    nom = nominal(load_params(None, ["leg.motor_torque_max=10000"], base=base), swing)
    pd, stance = nom["p"], nom["ref"].stance
    bounds = control.input_bounds(pd, nom["u_star"])
    apex = np.array([nom["gait"]["apex_z_m"], nom["gait"]["apex_dx_mps"]])
    servo = (pd.sim.kp, pd.sim.kv)
    op = servo_plant.one_landing(pd, stance, nom["x_star"], nom["u_star"], servo)
    ctls, found = servo_plant.design(pd, stance, op, nom["x_star"], bounds, apex)
    assert len(found["y_s"]) == len(control.READING) and ctls["fixed"].gain.shape == (2, 7)
    held = control.run_map(pd, stance, ctls["fixed"], CASES["engine_servos"], STRIDES, nom["t_kick_s"], servo)
    assert held["fall"] is None and len(held["strides"]) == STRIDES
    assert np.all(np.abs(_deviations(nom, held)) <= RECOVERED_PCT)  # every stride within the band

    a, b = control.linearise(pd, stance, nom["x_star"], nom["u_star"])
    ideal = control.design("fixed", nom["x_star"], nom["u_star"], a, b, bounds, nom["y_star"])
    drift = control.run_map(pd, stance, ideal, CASES["engine_servos"], STRIDES, nom["t_kick_s"], servo)
    assert np.all(_deviations(nom, drift)[7:, 1] < -5.0)  # the measured 8.1 % slow from stride 8 on
