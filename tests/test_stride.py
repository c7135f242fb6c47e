"""The stride (leglab.stride): the periodic reference, lift-off at Fn = 0, touch-down at z = 0.

Expected values: the planned stance (the reference must equal it on [0, te]); the events' defining
conditions (Fn = 0 at lift-off by the centroid theorem, the toe's height 0 at touch-down); the
reference's continuity at the period boundary (C2 by the minimum-jerk swing's six boundary values).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from leglab.errors import ConfigError
from leglab.params import default_params
from leglab.planner import plan_stance
from leglab.stride import Reference, run_strides, stride

SWING_S = 0.25


@functools.cache
def _one():
    p = default_params()
    ref = Reference(p, SWING_S)
    return p, ref, stride(p, ref, 0.0, 0.0, 0.0)


def test_reference_is_the_plan_in_stance_and_c2_at_the_period():
    p, ref, _ = _one()
    t = np.linspace(0.0, p.plan.te, 57)
    st = plan_stance(p, t_eval=t)
    r = ref.arrays(t)
    np.testing.assert_allclose(r["q12"], st.q[:2], atol=1e-9)
    np.testing.assert_allclose(r["qd12"], st.qd[:2], atol=1e-7)
    np.testing.assert_allclose(r["k"], st.k, rtol=1e-8)
    eps = 1e-7
    before, after = ref.arrays(np.array([ref.period - eps])), ref.arrays(np.array([ref.period + eps]))
    np.testing.assert_allclose(after["q12"], before["q12"] + 2 * eps * before["qd12"], atol=1e-10)
    np.testing.assert_allclose(after["qd12"], before["qd12"] + 2 * eps * before["qdd12"], atol=1e-7)
    np.testing.assert_allclose(after["qdd12"], before["qdd12"], atol=0.05)  # rad/s^2, of ~100


def test_liftoff_at_zero_normal_force_and_touchdown_on_the_ground():
    p, ref, rec = _one()
    tr = rec.traj
    assert tr["Fn"][0] > 0.3 * p.total_mass * p.leg.g  # the stance is loaded
    assert abs(tr["Fn"][-1]) < 1e-6  # N: lift-off where Fn reaches 0
    assert abs(tr["toe_xz"][1][-1]) < 1e-9  # m: touch-down on the ground
    assert tr["toe_xz"][1][1:-1].min() > 0  # in the air in between
    assert rec.liftoff_s < rec.touchdown_s
    assert rec.impact["P_Ns"][1] > 0


def test_bad_stride_inputs_are_config_errors():
    p, ref, _ = _one()
    with pytest.raises(ConfigError, match="strides = 0"):
        run_strides(p, ref, 0, 0.0, 0.0)
    with pytest.raises(ConfigError, match="swing time = 0"):
        Reference(p, 0.0)


@functools.cache
def _engines():
    from validate.stride_engines import drake_strides, mujoco_strides

    p = default_params().replace(plan={"mu_s": 3.0})  # enough friction for the push-off
    ref = Reference(p, SWING_S)
    rec = stride(p, ref, 0.0, 0.0, 0.0)
    t_end = rec.touchdown_s + 0.005
    return p, rec, mujoco_strides(p, ref, 0.0, 0.0, t_end), drake_strides(p, ref, 0.0, 0.0, t_end)


def test_engines_follow_the_analytic_stance_and_push_off():
    """leglab's pinned passive-ankle stance vs MuJoCo's and Drake's open-loop run of the same
    reference: Fn within the contact tolerance (3 % of body weight after 10 ms) over the planned
    stance; in the push-off (the swing starts while the toe is loaded, until the friction demand
    reaches mu_s) the engines' servos run without feed-forward (it fades out over 20 ms), so there
    the bounds are looser: measured vs leglab 4.3 N MuJoCo, 5.1 N Drake 2-3 ms after te (< 2.6 N
    after 20 ms), MuJoCo vs Drake 2.6 N (body weight 27.9 N)."""
    from validate.tolerances import CONTACT_SETTLE_TIME, TOLERANCES

    p, rec, mj, dk = _engines()
    tr = rec.traj
    bw = p.total_mass * p.leg.g
    tol = TOLERANCES[("forward", "contact")]["Fn"][1] * bw
    t = np.linspace(CONTACT_SETTLE_TIME, p.plan.te, 300)
    for s in (mj, dk):
        assert np.abs(np.interp(t, s["t"], s["Fn"]) - np.interp(t, tr["t_stance"], tr["Fn"])).max() < tol
    ratio = np.abs(tr["Ff"]) / np.maximum(tr["Fn"], 1e-9)
    t_slip = tr["t_stance"][np.argmax(ratio > p.plan.mu_s)]  # the analytic toe would slide from here
    t = np.linspace(p.plan.te, t_slip - 0.002, 300)
    assert np.abs(np.interp(t, mj["t"], mj["Fn"]) - np.interp(t, dk["t"], dk["Fn"])).max() < 0.15 * bw
    for s in (mj, dk):
        assert np.abs(np.interp(t, s["t"], s["Fn"]) - np.interp(t, tr["t_stance"], tr["Fn"])).max() < 0.25 * bw


def test_mujoco_and_drake_agree_on_the_first_flight():
    from validate.stride_engines import per_stride

    p, rec, mj, dk = _engines()
    a, b = per_stride(p, mj, 1)[0], per_stride(p, dk, 1)[0]
    assert abs(a["liftoff_s"] - b["liftoff_s"]) < 1e-3  # s
    assert abs(a["touchdown_s"] - b["touchdown_s"]) < 2e-3
    assert abs(a["apex_z_m"] - b["apex_z_m"]) < 1e-3  # m
    assert abs(a["apex_dx_mps"] - b["apex_dx_mps"]) < 0.02 * abs(b["apex_dx_mps"])
