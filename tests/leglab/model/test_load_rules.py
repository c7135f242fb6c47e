"""What loading a parameter set does besides single-key ranges: the step-count relations, derived values asked for
again, the defaults held to their own rules, the sample count's documented default, and small readers.

Expected values: the documented rules (README "timestep <= te / 20"; a MuJoCo or Drake replay of at most 200,000
steps per stance; ``None`` marks a derived value, defaults.py; n_samples 401 raised only when a stance needs
more; the defaults obey the same rules as input) with the limits worked out here from te; Table I for the body
weight; the positions of the toe-rooted zig-zag typed from docs/design.md sec. 2 (ankle = l3 e3, knee = ankle
+ l2 e2, hip = knee + l1 e1), not from leglab.model.kinematics.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.errors import ConfigError
from leglab.model import kinematics as kin
from leglab.model.defaults import DEFAULTS
from leglab.model.inputs import finite_number
from leglab.model.params import default_params, load_params


@pytest.mark.parametrize("key", ["sim.timestep", "drake.time_step"])
def test_a_step_of_te_over_20_is_the_longest_allowed(key):
    """te = 0.1 s: 20 steps of 0.005 s are accepted; 0.0051 s (19.6 steps) is refused, naming te / 20 = 0.005 s."""
    assert load_params(sets=["plan.te=0.1", f"{key}=0.005"]) is not None
    name = key.split(".")[1]
    with pytest.raises(ConfigError, match=rf"^{key} = 0.0051: out of range; allowed: 0 < {name} <= te / 20 = 0.005 s$"):
        load_params(sets=["plan.te=0.1", f"{key}=0.0051"])


@pytest.mark.parametrize("key", ["sim.timestep", "drake.time_step"])
def test_more_than_200000_steps_per_stance_is_refused(key):
    """At the 1e-6 s floor: te = 0.1 s is 100,000 steps (accepted); te = 0.3 s would be 300,000 (refused, naming
    te / 200000 = 1.5e-06 s)."""
    assert load_params(sets=["plan.te=0.1", f"{key}=1e-6"]) is not None
    name = key.split(".")[1]
    with pytest.raises(ConfigError, match=rf"^{key} = 1e-06: out of range; allowed: {name} >= te / 200000 = 1\.5e-06 s"):
        load_params(sets=[f"{key}=1e-6", "plan.te=0.3"])


def test_a_solved_friction_bound_is_solved_every_step():
    """The solved bound is Coulomb's at every step (models/README.md), so holding it over steps is refused with it
    and allowed with the predicted bound; every step (the default 1) is allowed with either."""
    assert load_params(sets=["sim.friction_bound=solved"]).sim.friction_update_steps == 1
    assert load_params(sets=["sim.friction_bound=predicted", "sim.friction_update_steps=2"]) is not None
    with pytest.raises(ConfigError, match=r"^sim.friction_update_steps = 2: out of range; allowed: 1 with "
                                          r"sim.friction_bound = 'solved'"):
        load_params(sets=["sim.friction_bound=solved", "sim.friction_update_steps=2"])
    with pytest.raises(ConfigError, match=r"^sim.friction_bound = 'exact': unknown option; allowed: predicted, solved$"):
        load_params(sets=["sim.friction_bound=exact"])


def test_a_derived_value_asked_for_again_is_derived():
    """None for J1 (defaults.py: None marks a derived value) after an explicit J1: the slender rod m1 l1^2 / 12 again."""
    p = load_params(sets=["leg.J1=0.002"])
    assert p.leg.J1 == 0.002
    again = p.replace(leg={"J1": None})
    assert again.leg.J1 == pytest.approx(0.165 * 0.145**2 / 12, rel=1e-15)
    assert "leg.J1" in again.derived


def test_the_default_sample_count_is_kept_unless_the_stance_needs_more():
    """n_samples defaults to 401 over [0, te]; the default stance (te 0.2 s, Td 0.14 s, s 0.947: the fastest
    rate pi / Td / s = 23.7 rad/s needs 1 + ceil(0.2 x 23.7 / 0.089) = 55) keeps it; a 10 s stance needs
    1 + ceil(10 x 23.7 / 0.089) = 2664 and gets them, marked derived."""
    p = default_params()
    assert p.plan.n_samples == 401 and "plan.n_samples" not in p.derived
    w = np.pi / 0.14 / 0.947
    long = load_params(sets=["plan.te=10"])
    assert long.plan.n_samples == 1 + int(np.ceil(10 * w / 0.089)) == 2664
    assert "plan.n_samples" in long.derived


def test_a_default_outside_its_rule_is_refused(monkeypatch):
    """The defaults obey the same rules as input: a default servo of 1e7 N m/rad (its rule: at most 1e6) is refused."""
    monkeypatch.setitem(DEFAULTS["sim"], "kp", (1e7, "a default beyond its rule"))
    with pytest.raises(ConfigError, match=r"^sim\.kp = 10000000\.0: out of range; allowed: 1 <= kp <= 1e\+06"):
        default_params()


def test_body_weight_is_table1_mass_times_g():
    assert default_params().body_weight == pytest.approx((2.2 + 0.165 + 0.4 + 0.078) * 9.81, rel=1e-15)


def test_finite_number_reads_a_command_line_number():
    assert finite_number("2.5e-3", "--bound", "a number") == 0.0025
    assert finite_number("-7", "--bound", "a number") == -7.0
    with pytest.raises(ConfigError, match=r"^--bound 'nan' is not finite; allowed: finite numbers$"):
        finite_number("nan", "--bound", "a number")


def test_a_segment_exactly_one_metre_long_is_where_it_should_be():
    """l1 = l2 = 1 m (a coefficient of exactly 1): knee and hip from the zig-zag typed here."""
    p = default_params().replace(leg={"l1": 1.0, "l2": 1.0})
    coeffs = kin.coefficients(p)
    for q in (np.array([0.6, 0.3, 0.5]), np.array([-0.2, 1.1, 0.05])):
        e1 = np.array([-np.sin(q[0]), np.cos(q[0])])
        e2 = np.array([np.sin(q[1]), np.cos(q[1])])
        e3 = np.array([-np.sin(q[2]), np.cos(q[2])])
        knee = p.leg.l3 * e3 + 1.0 * e2
        np.testing.assert_allclose(kin.point(coeffs["knee"], q)[0], knee, rtol=0, atol=1e-15)
        np.testing.assert_allclose(kin.point(coeffs["hip"], q)[0], knee + 1.0 * e1, rtol=0, atol=1e-15)
