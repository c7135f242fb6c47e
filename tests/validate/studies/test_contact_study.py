"""validate.studies.contact (MuJoCo on frictional ground vs the analytic reference), rows of its --quick set.

Expected values, not the study's own readings: Eq. 10's friction demand of the plan (the planner's
max |Ff| / Fn, against mu_s) decides whether any route may slide; the engines' servo law reference
(leglab.contact.reference with kp, kv: an independent route from MuJoCo) must meet the contact targets of
validate/judge/tolerances.py; and MuJoCo's stock convex-cone contact lifts a sliding toe (its soft cone
turns tangential slip into normal separation, MuJoCo's documented contact model), which the slides
ground is built not to do.
"""

from __future__ import annotations

import functools

import numpy as np

from leglab.model.params import load_params
from leglab.stance.planner import plan_stance
from validate.judge.tolerances import TOE_SLIP_LIMIT
from validate.studies import contact as study


@functools.cache
def _row(plan: str, setting: str) -> dict:
    return study.run_one(study.PLANS[plan][1], study.SETTINGS[setting])


def _demand(plan: str) -> tuple[float, float]:
    """(max |Ff| / Fn of the plan, its mu_s): the planner's Eq. 10 friction ratio."""
    p = load_params(sets=study.PLANS[plan][1])
    st = plan_stance(p)
    return float(np.max(np.abs(st.Ff) / st.Fn)), p.plan.mu_s


def test_a_plan_inside_the_cone_sticks_in_every_route():
    demand, mu_s = _demand("sticks")
    assert demand < mu_s  # Eq. 10: the plan never asks more than mu_s, so no route should slide
    r = _row("sticks", "slides (default)")
    assert r["status"] == "ok" and r["all_pass"]
    for route in ("reference", "engine"):
        assert r[route]["slip_onset_s"] is None and r[route]["liftoff_s"] is None, route
        assert abs(r[route]["slip_final_m"]) < TOE_SLIP_LIMIT, route


def test_the_default_plan_slides_and_meets_the_servo_law_reference():
    demand, mu_s = _demand("default")
    assert demand > mu_s  # it asks 0.74 at touch-down: both routes must slide
    r = _row("default", "slides (default)")
    assert r["reference"]["slip_onset_s"] is not None and r["engine"]["slip_onset_s"] is not None
    vs = r["vs_servo_reference"]  # the reference run with the engines' own servo law
    assert vs["all_pass"], {k: v for k, v in vs.items() if isinstance(v, dict) and not v["pass"]}


def test_the_stock_contact_lifts_a_sliding_toe_and_the_slides_ground_does_not():
    stock, slides = _row("default", "geom (stock contact)"), _row("default", "slides (default)")
    assert stock["steps_off_floor"]["value"] > 0 and not stock["steps_off_floor"]["pass"]
    assert not stock["all_pass"]
    assert slides["steps_off_floor"]["value"] == 0
