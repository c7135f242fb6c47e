"""The controller designed on the servo law's map at the named gait's orbit (control.plant = servo,
control.operating_point = orbit), run in leglab's servo-law map and in Drake from the orbit's landing.

Expected values:
- the orbit is unstable on leglab's servo-law map (largest |eigenvalue| 3.30; from it moved 1e-3 along the leading
  eigenvector the deviation grows 2.6x a stride, tests/leglab/stride/test_servo_gait.py), so from that moved start
  open loop the map leaves the orbit, while the LQR closed loop (its largest |eigenvalue| below 1 by construction)
  brings it back: the deviation after 6 strides below the first stride's;
- Drake's first stride from the orbit's landing is 0.48 % off leglab's map (validate.studies.servo_gait), so open
  loop Drake leaves the recovery band (validate.judge.tolerances.RECOVERED_PCT of the orbit's apex height and
  speed) within 10 strides, while closed loop with the variable stiffness it stays in the band for all of them.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from leglab.model.defaults import GAITS, SERVO_GAITS
from leglab.model.params import load_params
from leglab.stride import control, servo_gait, servo_plant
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


def test_the_design_starts_every_mode_at_the_stored_orbit(design):
    _, ctls, found = design
    z, swing_s, _ = SERVO_GAITS["periodic"]
    assert found["operating_point"] == "orbit"
    for c in ctls.values():
        assert np.array_equal(c.start, np.array(z)) and c.u_star[1] == swing_s


def test_the_controller_brings_leglabs_servo_law_map_back_to_the_orbit(design):
    nom, ctls, found = design
    pd, stance = nom["p"], nom["ref"].stance
    servo = (pd.sim.kp, pd.sim.kv)
    z, swing_s, _ = SERVO_GAITS["periodic"]
    g = servo_gait.ServoGait(np.array(z), swing_s, 0.0, np.array(found["apex_s"]), [], 0, "", np.array(found["A"]))
    start = servo_gait.perturbed(g)
    open_rows, _ = servo_gait.iterate(pd, stance, g, nom["u_star"], servo, 6, start)
    moved = dataclasses.replace(ctls["variable"], start=start, x_star=start[:3])
    run = control.run_map(pd, stance, moved, CASES["engine_servos"], 6, nom["t_kick_s"], servo)
    assert run["fall"] is None
    # the ankle's reading at each touch-down against the orbit's (stride 1's is y* itself: its inputs are u*)
    y_s = np.array(found["y_s"][:3])
    closed = np.array([np.max(np.abs((np.array([r["phase_s"], r["phi_rad"], r["dphi_radps"]]) - y_s)
                                    / servo_plant.STATE_SCALE[:3])) for r in run["strides"]])
    opened = np.array([r["deviation"] for r in open_rows])
    assert opened[-1] > 10 * opened[0]  # open loop it leaves (the measured 2.6x a stride)
    assert closed[-1] < closed[1]  # closed loop it comes back from its first measured reading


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
