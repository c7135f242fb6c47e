"""Why the linear spring law's forward replay misses tau1: the plan's own passive ankle, not MuJoCo.

Expected, by switching the cause: leglab's physics of the same plan (the analytic contact reference, toe held,
the engines' servo law; an independent route from MuJoCo) must agree with MuJoCo within the forward-pinned
tolerances for both laws (the routes agree whatever the spring), while the plan itself is what the linear law's
passive ankle leaves: its tau1 is off the plan by more than MuJoCo is off that reference, and the torsional
law's is not (the row-3 expansion is second order in phi there: 7e-5 rad).
"""

from __future__ import annotations

import pytest

from leglab.model.params import load_params
from validate.judge.tolerances import tolerance
from validate.studies.passive_ankle import measure


@pytest.fixture(scope="module", params=["torsional", "linear"])
def law(request):
    return request.param, measure(load_params(sets=[f"spring.law={request.param}"]))


def test_mujoco_agrees_with_the_plans_physics_whatever_the_law(law) -> None:
    _, m = law
    for name in ("tau1", "tau2"):
        assert m[name]["mujoco_vs_reference"] <= tolerance("forward", "pinned", name)[1], name
    assert m["phi"]["mujoco_vs_reference"] <= tolerance("forward", "pinned", "phi")[0]


def test_the_linear_plan_is_what_its_passive_ankle_misses(law) -> None:
    name, m = law
    if name == "linear":
        assert m["tau1"]["reference_vs_plan"] > tolerance("forward", "pinned", "tau1")[1]  # the failing example's cause
        assert m["tau1"]["reference_vs_plan"] > 2 * m["tau1"]["mujoco_vs_reference"]
    else:
        assert m["tau1"]["reference_vs_plan"] < 0.25 * tolerance("forward", "pinned", "tau1")[1]
        assert m["phi"]["reference_vs_plan"] < 1e-4
