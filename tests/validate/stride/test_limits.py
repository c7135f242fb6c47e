"""The motors' torque bound in the strides' three finite-servo routes (leglab's servo law, MuJoCo's
forcerange, Drake's effort limit), and not in the stance replays (which replay the paper's plans,
planned without motor limits).

Expected: with leg.motor_torque_max = 3 N m, below the named gait's stance need (its plan's
consistent torques peak at 6.1 N m, motor 1, and 4.3 N m, motor 2), every route's applied torque stays within +-5 N m and reaches it (the
bound binds), and the stride's margins name it."""

from __future__ import annotations

import functools

import numpy as np

from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stride.stride import Reference
from validate.mujoco import model as mm
from validate.stride.engines import drake_strides, mujoco_strides
from validate.stride.periods import per_period
from validate.stride.routes import analytic_strides, route_series

BOUND = 3.0  # [N m]


@functools.cache
def _runs():
    base, swing, _ = GAITS["periodic"]
    p = load_params(None, [f"leg.motor_torque_max={BOUND}"], base=base)
    ref = Reference(p, swing)
    phi, dphi = np.deg2rad(p.plan.phi0_deg), p.plan.dphi0
    recs, note = analytic_strides(p, ref, 1, phi, dphi, servo=(p.sim.kp, p.sim.kv))
    assert not note
    t_end = p.plan.te
    return p, ref, {"leglab": route_series(recs), "mujoco": mujoco_strides(p, ref, phi, dphi, t_end),
                    "drake": drake_strides(p, ref, phi, dphi, t_end)}


def test_every_servo_route_saturates_at_the_bound():
    _, _, runs = _runs()
    for name, s in runs.items():
        peak = np.abs(np.asarray(s["tau"])).max()
        assert peak <= BOUND * (1 + 1e-9), name
        assert peak >= BOUND * (1 - 1e-9), name  # reached: the stance needs more


def test_the_strides_margins_name_the_bound():
    p, ref, runs = _runs()
    row = per_period(runs["leglab"], ref.period, 1, p=p, ref=ref)[0]
    assert row["limits"]["torque"]["binding"] and row["limits"]["torque"]["bound"] == BOUND


def test_the_stance_replays_model_has_no_motor_limit():
    p, _, _ = _runs()
    assert not mm.build_model(p, "contact").actuator_forcelimited.any()
    limited = mm.build_model(p, "contact", motor_limits=True)
    np.testing.assert_array_equal(limited.actuator_forcerange[[limited.actuator("motor1").id]], [[-BOUND, BOUND]])
