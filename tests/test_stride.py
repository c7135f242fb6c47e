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
