"""The leg's limits (leglab.contact.limits): keys with their sources, margins by their definition
((bound - peak) / bound, (value - bound) / bound), saturation at the bound, contradictory limits
refused."""

from __future__ import annotations

import numpy as np
import pytest

from leglab.contact import limits
from leglab.errors import ConfigError
from leglab.model.defaults import DEFAULTS
from leglab.model.params import default_params, load_params


def test_the_stiffness_range_is_the_papers_section_4_3():
    """Sec. 4.3: 27.24-30.24 kN/m and 27.47-30.65 kN/m; the keys hold their union."""
    p = default_params()
    assert (p.spring.k_min, p.spring.k_max) == (27.24e3, 30.65e3)
    assert "Sec. 4.3" in DEFAULTS["spring"]["k_min"][1] and "assumption" in DEFAULTS["leg"]["motor_torque_max"][1]


def test_margins_by_their_definition():
    p = load_params(None, ["spring.k_min=20000", "spring.k_max=30000", "leg.motor_torque_max=10",
                           "leg.motor_speed_max=20"])
    k = np.array([25000.0, 32000.0])
    tau = np.array([[1.0, -4.0], [9.0, -12.0]])
    speed = np.array([[5.0, 1.0], [-2.0, 2.0]])
    m = limits.margins(p, k, tau, speed)
    assert m["k_min"]["margin"] == pytest.approx(0.25) and not m["k_min"]["binding"]
    assert m["k_max"]["margin"] == pytest.approx(-2000 / 30000) and m["k_max"]["binding"]
    assert m["torque"]["value"] == [4.0, 12.0] and m["torque"]["margin"] == pytest.approx(-0.2)
    assert m["speed"]["margin"] == pytest.approx(0.75) and not m["speed"]["binding"]
    named = limits.binding(m)
    assert len(named) == 2 and "spring.k_max" in named[0] and "leg.motor_torque_max" in named[1]


def test_a_torque_at_its_bound_is_binding_and_saturation_clips_to_it():
    p = load_params(None, ["leg.motor_torque_max=10"])
    tau = limits.saturate(p, np.array([[12.0, -3.0], [-40.0, 10.0]]))
    np.testing.assert_array_equal(tau, [[10.0, -3.0], [-10.0, 10.0]])
    assert limits.margins(p, tau=tau)["torque"]["binding"]


def test_contradictory_stiffness_limits_are_refused():
    p = load_params(None, ["spring.k_min=30000", "spring.k_max=20000"])
    with pytest.raises(ConfigError, match="spring.k_min = 30000: out of range; allowed: below spring.k_max"):
        limits.margins(p, k=np.array([25000.0]))
