"""Tests for leglab.stance.eq10 (Eq. 10) on hand-made arrays.

Expected values come from reading Eq. 10 directly: min(x') > 0, |z(lift) - z(stand)| < 0.01 m,
min(Fn) > 0, max(|Ff|/Fn) < mu_s, all strict; the first violation time is the first sample
where a predicate fails (lift-off for the height rule).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from leglab.stance import eq10

T = np.array([0.0, 0.05, 0.1, 0.15, 0.2])
NAMES = ["forward_velocity", "height_return", "normal_force", "friction"]


def _good():
    """A stance that meets every predicate with margin."""
    return {
        "t": T.copy(),
        "dx": np.array([0.5, 0.6, 0.7, 0.6, 0.5]),
        "z": np.array([0.30, 0.28, 0.27, 0.28, 0.295]),  # |dz| = 0.005 m
        "Ff": np.array([-5.0, -2.0, 0.0, 3.0, 4.0]),
        "Fn": np.array([20.0, 40.0, 60.0, 40.0, 20.0]),  # max |Ff|/Fn = 5/20 = 0.25
    }


def _eval(case, mu_s=0.6):
    return eq10.evaluate_arrays(case["t"], case["dx"], case["z"], case["Ff"], case["Fn"], mu_s)


def test_all_predicates_pass():
    res = _eval(_good())
    assert list(res) == NAMES
    for name in NAMES:
        assert bool(res[name]["pass"]), name
        assert np.isnan(res[name]["first_violation_t"]), name
    assert bool(eq10.all_pass(res))
    assert eq10.binding(res) == ""
    assert float(res["forward_velocity"]["value"]) == 0.5
    assert float(res["height_return"]["value"]) == pytest.approx(0.005, abs=1e-15)
    assert float(res["normal_force"]["value"]) == 20.0
    assert float(res["friction"]["value"]) == 0.25
    assert res["height_return"]["limit"] == 0.01 and res["friction"]["limit"] == 0.6


def test_forward_velocity_fails_at_first_non_positive_sample():
    case = _good()
    case["dx"] = np.array([0.5, 0.2, 0.0, -0.1, 0.3])  # x' = 0 is not "> 0"
    res = _eval(case)
    assert not res["forward_velocity"]["pass"]
    assert res["forward_velocity"]["first_violation_t"] == 0.1
    assert float(res["forward_velocity"]["value"]) == -0.1
    assert eq10.binding(res) == "forward_velocity"


@pytest.mark.parametrize("z_end, ok", [(0.009, True), (0.01, False), (-0.02, False)])
def test_height_return(z_end, ok):
    case = _good()
    case["z"] = np.array([0.0, -0.01, -0.02, -0.01, z_end])
    res = _eval(case)
    assert bool(res["height_return"]["pass"]) is ok
    assert float(res["height_return"]["value"]) == pytest.approx(abs(z_end), abs=1e-17)
    if ok:
        assert np.isnan(res["height_return"]["first_violation_t"])
    else:  # judged at lift-off
        assert res["height_return"]["first_violation_t"] == 0.2
        assert eq10.binding(res) == "height_return"


def test_normal_force_and_friction_ratio_where_fn_not_positive():
    case = _good()
    case["Fn"] = np.array([20.0, 40.0, 60.0, 0.0, -5.0])
    res = _eval(case)
    assert not res["normal_force"]["pass"]
    assert res["normal_force"]["first_violation_t"] == 0.15
    # a foot that is not pressed down cannot hold any friction force
    ratio = eq10.friction_ratio(case["Ff"], case["Fn"])
    np.testing.assert_array_equal(ratio[:3], np.abs(case["Ff"][:3]) / case["Fn"][:3])
    assert np.isinf(ratio[3]) and np.isinf(ratio[4])
    assert not res["friction"]["pass"] and res["friction"]["first_violation_t"] == 0.15
    assert np.isinf(res["friction"]["value"])
    assert eq10.binding(res) in ("normal_force", "friction")  # both fail first at t = 0.15


def test_friction_ratio_with_zero_friction_and_zero_load():
    ratio = eq10.friction_ratio([0.0, 0.0, 3.0], [10.0, 0.0, -1.0])
    assert ratio[0] == 0.0 and np.isinf(ratio[1]) and np.isinf(ratio[2])


@pytest.mark.parametrize("ff, ok, first", [(11.9, True, None), (12.0, False, 0.05), (-13.0, False, 0.05)])
def test_friction_limit_is_strict_and_uses_the_magnitude(ff, ok, first):
    case = _good()
    case["Ff"] = np.array([-5.0, ff, 0.0, 3.0, 4.0])  # Fn = 40 at t = 0.05: ratio 0.2975, 0.3, 0.325
    res = _eval(case, mu_s=0.3)
    assert bool(res["friction"]["pass"]) is ok
    if first is None:
        assert np.isnan(res["friction"]["first_violation_t"])
    else:
        assert res["friction"]["first_violation_t"] == first
        assert eq10.binding(res) == "friction"


def test_binding_is_the_earliest_violation():
    case = _good()
    case["dx"] = np.array([0.5, 0.5, 0.5, -0.1, 0.5])  # fails at 0.15
    case["Ff"] = np.array([-5.0, 30.0, 0.0, 3.0, 4.0])  # 30/40 > 0.6 at 0.05
    case["z"] = np.array([0.3, 0.3, 0.3, 0.3, 0.4])  # fails at lift-off
    res = _eval(case)
    assert [bool(res[n]["pass"]) for n in NAMES] == [False, False, True, False]
    assert not bool(eq10.all_pass(res))
    assert eq10.binding(res) == "friction"


def test_grid_axes_are_evaluated_independently():
    good, bad = _good(), _good()
    bad["Fn"] = np.array([20.0, -1.0, 60.0, 40.0, 20.0])
    stacked = {k: np.stack([good[k], bad[k]]) for k in ("dx", "z", "Ff", "Fn")}
    res = eq10.evaluate_arrays(T, stacked["dx"], stacked["z"], stacked["Ff"], stacked["Fn"], 0.6)
    np.testing.assert_array_equal(res["normal_force"]["pass"], [True, False])
    np.testing.assert_array_equal(res["normal_force"]["first_violation_t"], [np.nan, 0.05])
    np.testing.assert_array_equal(eq10.all_pass(res), [True, False])
    assert list(eq10.binding(res)) == ["", "normal_force"]


def test_evaluate_is_json_ready():
    case = _good()
    case["dx"][2] = -1.0
    out = eq10.evaluate(case["t"], case["dx"], case["z"], case["Ff"], case["Fn"], 0.6)
    assert list(out) == NAMES
    for r in out.values():
        assert set(r) == {"rule", "value", "limit", "pass", "first_violation_t"}
        assert type(r["pass"]) is bool and type(r["value"]) is float
    assert out["forward_velocity"] == {"rule": "min(dx) > 0", "value": -1.0, "limit": 0.0, "pass": False,
                                       "first_violation_t": 0.1}
    assert out["normal_force"]["first_violation_t"] is None


def test_evaluate_stance_reads_the_stance_fields():
    case = _good()
    stance = SimpleNamespace(t=case["t"], dx=case["dx"], z=case["z"], Ff=case["Ff"], Fn=case["Fn"])
    out = eq10.evaluate_stance(stance, 0.1)  # 5/20 = 0.25 > 0.1 at t = 0
    assert out["friction"]["pass"] is False and out["friction"]["first_violation_t"] == 0.0
    assert all(out[n]["pass"] for n in NAMES[:3])
