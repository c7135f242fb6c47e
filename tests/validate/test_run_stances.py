"""The named stances a run replays, and the word it gives when it does not (never dropped in silence).

Expected from the rule: a named stance (leglab.model.defaults.STANCES) was found for the default leg and
spring, so a run with another leg or spring leaves it out and says which keys differ.
"""

from __future__ import annotations

from leglab.model.defaults import STANCES
from leglab.model.params import load_params
from validate.run import planned_stances, skipped_stances


def test_the_default_run_replays_every_named_stance() -> None:
    p = load_params()
    assert skipped_stances(p) == {}
    assert [n for n, _ in planned_stances(p)] == ["consistent", "printed", *STANCES]


def test_another_spring_leaves_them_out_and_says_why() -> None:
    p = load_params(sets=["spring.law=linear"])
    skipped = skipped_stances(p)
    assert set(skipped) == set(STANCES) and all("spring.law" in why for why in skipped.values())
    assert [n for n, _ in planned_stances(p)] == ["consistent", "printed"]


def test_a_plan_setting_keeps_them() -> None:
    assert skipped_stances(load_params(sets=["plan.Td=0.15"])) == {}
