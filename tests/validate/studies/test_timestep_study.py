"""validate.studies.timestep (MuJoCo's replay error against its settings), small functions of it.

Expected values: MuJoCo's Euler integrator is first order, so halving the time step about halves the
deflection's error against the plan (ratio near 2, between 1.5 and 2.5 allowing for the servo's own
lag); with the four-bar links massless and without armature MuJoCo's chain is the plan's rigid bodies,
so its inverse replay equals the plan to rounding; and at the default step the forward replay meets the
pinned targets (validate/judge/tolerances.py).
"""

from __future__ import annotations

import itertools

import numpy as np

from leglab.model.params import load_params
from validate.judge.tolerances import tolerance
from validate.studies import timestep as study


def test_the_deflection_error_is_first_order_in_the_time_step():
    errs = [study.errors(load_params(sets=[f"sim.timestep={dt}", "sim.integrator=Euler"]))["phi_deg"]
            for dt in (5e-4, 2.5e-4, 1.25e-4)]
    for coarse, fine in itertools.pairwise(errs):
        assert 1.5 < coarse / fine < 2.5, errs


def test_the_default_step_meets_the_pinned_targets():
    e = study.errors(load_params())
    assert e["status"] == "ok" and e["no_contact_steps"] == 0
    assert e["phi_deg"] < np.degrees(tolerance("forward", "pinned", "phi")[0])
    for name in ("Ff", "Fn"):
        assert e[f"{name}_bw"] < 100 * tolerance("forward", "pinned", name)[1], name
    for name in ("tau1", "tau2"):
        assert e[f"{name}_pk"] < 100 * tolerance("forward", "pinned", name)[1], name


def test_massless_links_without_armature_are_the_plans_chain():
    lines = [line for line in study.link_effect([]).splitlines() if line.startswith("| 0.0 | 0.0 |")]
    assert len(lines) == 1
    cells = [float(c) for c in lines[0].strip("|").split("|")[2:]]
    assert max(cells) < 1e-9  # % of peak / of body weight: rounding only
