"""The controlled strides in the engines (validate.control.engine_run), checked against independent routes:

- open loop, the re-planned reference is the periodic one, so the run must give the per-stride
  numbers of the open-loop stride runner (validate.stride.engines.engine_run), a separate loop;
- a push P at the COM in flight changes the flight's speed by P / m (momentum; m the engine's own
  whole mass);
- a step down h under the flying leg raises its apex above the ground by h (translation);
- Drake's friction patch: a sliding toe's |Ff| / Fn is Coulomb's mu, 0.45 on the patched stance
  and the gait's 0.6 before and after it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stride import control
from leglab.stride.disturbances import CASES
from validate.control import engine_run
from validate.control.legs import MujocoLeg
from validate.control.run import nominal
from validate.stride.engines import engine_run as open_loop_run

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def setup():
    base, swing, _ = GAITS["periodic"]
    nom = nominal(load_params(None, [], base=base), swing)
    open_loop = control.design("open", nom["x_star"], nom["u_star"], np.eye(3), np.eye(3),
                               control.input_bounds(nom["p"], nom["u_star"]))
    return nom, open_loop


def _run(setup, engine, case, n=3):
    nom, ctl = setup
    return engine_run.run(engine, nom["p"], nom["ref"].stance, ctl, case, n, nom["t_kick_s"], nom["gait"]["apex_z_m"])


@pytest.mark.parametrize("engine", ["mujoco", "drake"])
def test_open_loop_is_the_open_loop_stride_runner(setup, engine):
    nom, _ = setup
    ref = open_loop_run(engine, nom["p"], nom["ref"], float(nom["x_star"][1]), float(nom["x_star"][2]), 3)["strides"]
    got = _run(setup, engine, CASES["engine_servos"])["strides"]
    assert len(got) == 3
    for a, b in zip(ref, got):
        # the same steps on the same reference (t - T_i instead of t mod T: equal to rounding)
        assert b["apex_z_m"] == pytest.approx(a["apex_z_m"], rel=1e-9)
        assert b["apex_dx_mps"] == pytest.approx(a["apex_dx_mps"], rel=1e-9)
        assert b["t_td_s"] + b["duration_s"] == pytest.approx(a["touchdown_s"], abs=1.5e-4)  # one step


def test_a_push_in_mujoco_changes_the_flight_speed_by_p_over_m(setup):
    base = _run(setup, "mujoco", CASES["engine_servos"])["strides"]
    pushed = _run(setup, "mujoco", dataclasses.replace(CASES["push_0p5Ns"], stride=2))["strides"]
    assert pushed[0]["apex_dx_mps"] == base[0]["apex_dx_mps"]  # before the push: the same stride
    m = MujocoLeg(setup[0]["p"]).total_mass()
    # MuJoCo's Euler steps keep the flying COM's momentum to ~5e-5 of the push over the flight
    assert pushed[1]["apex_dx_mps"] - base[1]["apex_dx_mps"] == pytest.approx(0.5 / m, rel=1e-4)


def test_a_step_down_in_mujoco_raises_the_apex_above_the_ground_by_its_height(setup):
    base = _run(setup, "mujoco", CASES["engine_servos"])["strides"]
    down = _run(setup, "mujoco", dataclasses.replace(CASES["step_down_1cm"], stride=2))["strides"]
    assert down[1]["apex_z_m"] - base[1]["apex_z_m"] == pytest.approx(0.01, rel=1e-9)


def test_drakes_friction_patch_bounds_the_sliding_toe_at_its_mu(setup):
    res = _run(setup, "drake", dataclasses.replace(CASES["friction_patch"], stride=2))
    s = res["series"]
    loaded = s["Fn"] > 0.3 * setup[0]["p"].body_weight  # the stance, not the landing's first contact
    ratios = []
    for row in res["strides"]:
        sel = loaded & (s["t"] >= row["t_td_s"] + 0.005) & (s["t"] < row["t_td_s"] + row["duration_s"])
        ratios.append(float(np.max(np.abs(s["Ff"][sel]) / s["Fn"][sel])))
    assert ratios == pytest.approx([0.6, 0.45, 0.6], rel=1e-8)
