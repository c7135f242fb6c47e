"""The controller designed on the servo law's map at the named gait's orbit (control.plant = servo,
control.operating_point = orbit), run in leglab's servo-law map and in Drake from the orbit's landing.

Expected values:
- the orbit is a fixed point of leglab's servo-law map (SERVO_GAITS, found by ``python -m
  validate.studies.servo_gait``, residual 7.2e-7), and every controller acts on a deviation from it only, so that
  map under the variable-stiffness controller stays on the orbit: the apex within 1e-4 of the orbit's;
- the orbit is unstable open loop (largest |eigenvalue| 3.30, tests/leglab/stride/test_servo_gait.py) and Drake's
  first stride from its landing is 0.5 % off leglab's (validate.studies.landing), so open loop Drake leaves the
  recovery band (validate.judge.tolerances.RECOVERED_PCT of the orbit's apex height and speed) within 10 strides,
  while closed loop with the variable stiffness it stays in the band for all of them.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model.defaults import GAITS, SERVO_GAITS
from leglab.model.params import load_params
from leglab.stride import control
from leglab.stride.disturbances import CASES
from validate.control import engine_run
from validate.control.run import finite_servo_controllers, landing, nominal, target
from validate.judge.tolerances import RECOVERED_PCT

pytestmark = pytest.mark.slow
STRIDES = 10


@pytest.fixture(scope="module")
def design():
    base, swing, _ = GAITS["periodic"]
    nom = nominal(load_params(None, ["control.plant=servo"], base=base), swing)
    pd, stance = nom["p"], nom["ref"].stance
    ctls, found = finite_servo_controllers(pd, stance, nom, {}, ("drake",), SERVO_GAITS["periodic"][:2])
    return nom, ctls, found


def _deviation_pct(rows, ctl, nom) -> np.ndarray:
    goal = target(ctl, nom["gait"])
    return np.array([[100 * (r[k] / goal[k] - 1) for k in ("apex_z_m", "apex_dx_mps")] for r in rows])


def test_the_design_is_at_the_stored_orbit(design):
    nom, ctls, found = design
    z, swing_s, _ = SERVO_GAITS["periodic"]
    assert found["operating_point"] == "orbit" and found["operating_point_residual"] < 1e-5
    assert np.array_equal(ctls["variable"].start, np.array(z)) and ctls["variable"].u_star[1] == swing_s


def test_leglabs_servo_law_map_stays_on_the_orbit_under_the_controller(design):
    nom, ctls, _ = design
    pd = nom["p"]
    run = control.run_map(pd, nom["ref"].stance, ctls["variable"], CASES["engine_servos"], 3, nom["t_kick_s"],
                          (pd.sim.kp, pd.sim.kv))
    assert run["fall"] is None
    assert np.max(np.abs(_deviation_pct(run["strides"], ctls["variable"], nom))) < 1e-2  # 1e-4 of the apex


def test_drake_leaves_the_orbit_open_loop_and_is_held_on_it_with_the_variable_stiffness(design):
    nom, ctls, _ = design
    pd, stance = nom["p"], nom["ref"].stance
    pre = landing(pd, stance, ctls["open"])
    runs = {m: engine_run.run("drake", pd, stance, ctls[m], CASES["engine_servos"], STRIDES, nom["t_kick_s"],
                              nom["gait"]["apex_z_m"], pre) for m in ("open", "variable")}
    open_dev = np.abs(_deviation_pct(runs["open"]["strides"], ctls["open"], nom))
    held = np.abs(_deviation_pct(runs["variable"]["strides"], ctls["variable"], nom))
    assert runs["variable"]["fall"] is None and len(held) == STRIDES
    assert np.all(held <= RECOVERED_PCT)
    assert np.nanmax(open_dev) > RECOVERED_PCT
