"""PlanError and SimulationError carry what their message names (quantity, value [SI], unit, time [s]) as
fields, set where they are raised, so that validate.run reads them instead of parsing the text.

Expected values come from how each error is provoked (the sample made non-finite, the velocity set
beyond the divergence limit, the joint's type in the model), not from the code's output; the message
is the other route: its text must show the same value and time at its own precision.
"""

from __future__ import annotations

import pickle
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from leglab.errors import NoFlightError, PlanError, SimulationError
from leglab.model.params import default_params, load_params
from leglab.stance import feasibility
from leglab.stance.planner import plan_stance
from validate.drake import servo as drake_servo
from validate.mujoco import servo
from validate.mujoco.model import build_model
from validate.run import impossible_plan


def test_the_fields_default_to_none_and_survive_pickling() -> None:
    """A message alone names nothing; a worker's error keeps its fields across processes (pickle)."""
    assert vars(PlanError("x")) == vars(NoFlightError("x")) == vars(SimulationError("x")) == \
        {"quantity": None, "value": None, "unit": None, "time_s": None}
    exc = pickle.loads(pickle.dumps(PlanError("m", quantity="k", value=-2, unit="N/m", time_s=0.25)))
    assert (str(exc), exc.quantity, exc.value, exc.unit, exc.time_s) == ("m", "k", -2.0, "N/m", 0.25)


def test_a_joint_below_the_ground_names_its_height_and_time() -> None:
    # phi10 = 130 deg leans the thigh past horizontal: the hip is below the ground from t = 0.
    with pytest.raises(PlanError) as info:
        plan_stance(load_params(sets=["plan.phi10_deg=130"]))
    exc = info.value
    assert (exc.quantity, exc.unit, exc.time_s) == ("z[hip]", "m", 0.0) and exc.value < 0
    assert f"(z = {exc.value:.4g} m at t = {exc.time_s:.6g} s)" in str(exc)
    assert impossible_plan(exc) == {"message": str(exc), "quantity": "z[hip]", "value": exc.value, "unit": "m",
                                    "t_s": 0.0}


def test_a_non_finite_output_names_the_signal_and_its_sample() -> None:
    p = default_params()
    stance = plan_stance(p)
    stance.tau1[7] = np.inf
    with pytest.raises(PlanError) as info:
        feasibility.check(p, stance)
    exc = info.value
    assert (exc.quantity, exc.value, exc.unit, exc.time_s) == ("tau1", np.inf, None, float(stance.t[7]))
    assert f"tau1 is not finite at t = {exc.time_s:.6g} s" in str(exc)


def test_a_negative_stiffness_names_k() -> None:
    # s = 0.1 makes the k that balances Eq. 8's row 3 negative (tests/cli/test_bad_input.py, hand check).
    with pytest.raises(PlanError) as info:
        plan_stance(load_params(sets=["plan.s=0.1"]))
    exc = info.value
    assert (exc.quantity, exc.unit) == ("k", "N/m") and exc.value < 0 and exc.time_s >= 0
    assert f"k = {exc.value:.6g} N/m at t = {exc.time_s:.6g} s" in str(exc)


@pytest.mark.parametrize("joint, what, unit", [("knee", "qvel", "rad/s"), ("toe_x", "qpos", "m"),
                                               ("ankle", "qpos", "rad")])
def test_a_mujoco_divergence_names_the_joint_value_unit_and_time(joint, what, unit) -> None:
    """toe_x is a slide [m], the others hinges [rad] (validate.mujoco.model)."""
    model = build_model(default_params(), "pinned")
    data = mujoco.MjData(model)
    adr = model.jnt_qposadr if what == "qpos" else model.jnt_dofadr
    getattr(data, what)[adr[model.joint(joint).id]] = 2 * servo.VEL_LIMIT
    with pytest.raises(SimulationError) as info:
        servo.check_warnings(model, data, 0.125)
    exc = info.value
    assert (exc.quantity, exc.value, exc.unit, exc.time_s) == (f"{what}[{joint}]", 2 * servo.VEL_LIMIT, unit, 0.125)
    assert str(exc) == f"t = 0.125000 s: diverged, {what}[{joint}] = {2 * servo.VEL_LIMIT:.6g}"


@pytest.mark.parametrize("what, j, unit", [("v", 1, "rad/s"), ("q", 4, "m")])
def test_a_drake_divergence_names_the_coordinate_value_unit_and_time(what, j, unit) -> None:
    """Coordinates 0-2 hinges, 3-4 the toe's slides (a stand-in for validate.drake.model.DrakeLeg's indices)."""
    hinge, slide = np.arange(3), np.arange(3, 5)
    leg = SimpleNamespace(hinge_q=hinge, hinge_v=hinge, slide_q=slide, slide_v=slide)
    state = {"q": np.zeros(5), "v": np.zeros(5)}
    state[what][j] = np.nan
    with pytest.raises(SimulationError) as info:
        drake_servo.check_state(leg, state["q"], state["v"], 0.25)
    exc = info.value
    assert (exc.quantity, exc.unit, exc.time_s) == (f"{what}[{j}]", unit, 0.25) and np.isnan(exc.value)
    assert str(exc).startswith(f"t = 0.250000 s: Drake diverged, {what}[{j}] = nan (coordinate ")
