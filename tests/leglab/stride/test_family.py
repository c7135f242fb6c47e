"""Gaits at stated speeds (leglab.stride.family).

Expected values: a gait is a fixed point F(x0) = x0 of the stride map (its definition, checked with
leglab.stride.stride.stride_map, not the continuation's own residual) whose flight has the target
speed (the target is the input); the predictor's slope is the implicit function theorem's
J dz/dv = -dr/dv, solved exactly for a Jacobian with a known curve."""

from __future__ import annotations

import numpy as np
import pytest

from leglab.errors import ConfigError
from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stride import family, gait
from leglab.stride.stride import Reference, stride_map


def test_tangent_is_the_implicit_function_slope():
    """Equations r(z, v) = A z - b v with r5's v-dependence -1/(0.01 v) near v: on the curve z(v) = A^+ b v the
    slope is A^+ b, and tangent() must return it for a consistent A (rank 4, 5 rows)."""
    rng = np.random.default_rng(0)
    a = rng.normal(size=(5, 4))
    slope = rng.normal(size=4)
    v = 0.4
    # the speed equation's derivative in v is -1/(SPEED_SCALE_REL v): A slope must equal (0,0,0,0, 1/(0.01 v))
    rhs = np.zeros(5)
    rhs[4] = 1.0 / (family.SPEED_SCALE_REL * v)
    a[4] = a[4] * (rhs[4] / (a[4] @ slope))  # make A slope = rhs exactly in row 5
    a[:4] -= np.outer(a[:4] @ slope, slope) / (slope @ slope)  # and 0 in rows 1-4
    assert np.allclose(family.tangent(a, v), slope, rtol=1e-9)


@pytest.mark.parametrize("speeds,message", [([0.0], "0 m/s: out of range"), ([float("nan")], "nan m/s: out of range"),
                                            ([0.2, 0.2], "a speed given twice"), ([9.0], "9 m/s: out of range")])
def test_bad_targets_are_refused(speeds, message):
    with pytest.raises(ConfigError, match=message):
        family.check_targets(speeds)


def test_a_target_out_of_reach_is_refused():
    reach = family.MAX_STEPS * family.STEP_MPS
    family.check_reach(0.4, [0.4 + reach])  # at the edge: allowed
    with pytest.raises(ConfigError, match="out of reach; allowed: within"):
        family.check_reach(0.4, [0.4 + reach + 0.01])


@pytest.mark.slow
def test_one_step_reaches_a_fixed_point_at_the_target_speed():
    """From the named gait (0.388 m/s) one continuation step in plan.Td to 0.40 m/s: the map returns the
    touch-down state it started from, and the flight's speed is the target."""
    base, swing, _ = GAITS["periodic"]
    p = load_params(None, [], base=base)
    z0 = [p.plan.phi0_deg, p.plan.dphi0, swing, p.plan.Td]
    v0 = gait.one_stride(p, z0[:3])[0].apex_dx_mps
    (pt,) = family.branch(p, "plan.Td", z0, v0, [0.40])
    assert pt.periodic
    phi0, dphi0, sw, td = pt.z
    q = p.replace(plan={"Td": td, "phi0_deg": phi0, "dphi0": dphi0})
    ref = Reference(q, sw)
    x0 = np.array([0.0, np.deg2rad(phi0), dphi0, 0.0])
    assert np.all(np.abs(stride_map(q, ref, x0) - x0) / gait.SCALE < gait.RESIDUAL_TOL)
    assert abs(gait.one_stride(q, pt.z[:3])[0].apex_dx_mps - 0.40) < 1e-6 * 0.40
    assert td != pytest.approx(p.plan.Td, rel=1e-3)  # the freed axis moved
    assert pt.cost_of_transport > 0 and len(pt.eigenvalues) == 4
