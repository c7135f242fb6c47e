"""A plan the planner refuses is that plan's result, never the end of the run.

The stance of the design search (leglab.model.defaults.STANCES["feasible"]) is possible with the consistent
formulation; the printed formulation's plan of the same values needs a negative spring stiffness near te
(leglab.stance.feasibility's rule k > 0). Expected from the rule, not from a reading: every case of the
refused plan carries the planner's own message and the verdict "impossible plan"; every other plan is
replayed and judged as usual; ``--check`` fails where an impossible plan's cases are expected to agree
(the consistent formulation, a named stance) and not for the printed formulation's (it is not the chain's
physics: that its plan needs k < 0 is a finding about it, as its difference from MuJoCo is).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import validate.run
from leglab.cli import EXIT_DIVERGED
from leglab.errors import PlanError
from leglab.model.defaults import STANCES
from leglab.model.params import load_params
from leglab.stance.planner import plan_stance
from validate.__main__ import main as validate_main
from validate.judge.cases import FORMULATIONS, REPLAYS, Case
from validate.judge.verdict import short
from validate.run import check_failures, expectation_of, impossible_cases, impossible_plan, time_grid

FEASIBLE = STANCES["feasible"][0]
SETS = [f"plan.{k}={v}" for k, v in FEASIBLE.items() if k != "formulation"]
ARTIFACTS = ("metrics.json", "report.md", "config.toml", "model_pinned.xml", "model_contact.xml", "validation.rrd",
             "figures/verdicts.png")


def _printed_error() -> PlanError:
    """The planner's own refusal of the printed plan of the feasible stance, on the run's time base."""
    p = load_params(sets=[*SETS, "plan.formulation=printed"])
    with pytest.raises(PlanError) as info:
        plan_stance(p, t_eval=time_grid(p))
    return info.value


def test_the_printed_plan_of_the_feasible_stance_is_refused_and_parsed() -> None:
    exc = _printed_error()
    why = impossible_plan(exc)
    assert why["message"] == str(exc)
    # the quantity, value and time the message names (feasibility's "k = ... N/m at t = ... s")
    assert why["quantity"] == "k" and why["unit"] == "N/m" and why["value"] < 0
    assert f"k = {why['value']:.6g} N/m at t = {why['t_s']:.6g} s" in why["message"]
    assert 0 < why["t_s"] <= FEASIBLE["te"]


def test_a_message_without_a_named_quantity_keeps_its_text() -> None:
    why = impossible_plan(PlanError("phi1 ODE (RK45) failed: too stiff"))
    assert why == {"message": "phi1 ODE (RK45) failed: too stiff", "quantity": None, "value": None, "unit": None,
                   "t_s": None}


def _case(name: str, replay: str, ground: str, passed: bool, impossible: bool) -> Case:
    c = Case(name, replay, ground, np.zeros(1), {}, {}, expectation=expectation_of(name, replay, ground), passed=passed)
    c.impossible = {"message": "the plan needs k > 0"} if impossible else None
    return c


@pytest.mark.parametrize("refused, expected_rc", [("printed", 0), ("consistent", EXIT_DIVERGED)])
def test_check_fails_for_a_refused_plan_expected_to_agree(monkeypatch, tmp_path, capsys, refused, expected_rc) -> None:
    """A refused plan expected to agree exits 3 (as a divergence: the run is recorded whole), with or without
    --check; the printed formulation's refused plan is a finding: exit 0 either way."""
    cases = [_case(f, r, g, passed=f != refused, impossible=f == refused) for f in FORMULATIONS for r, g in REPLAYS]
    monkeypatch.setattr(validate.run, "run", lambda *a, **k: (cases, {}))
    assert validate_main(["--quiet", "--out", str(tmp_path / "o")]) == expected_rc
    assert validate_main(["--quiet", "--out", str(tmp_path / "o"), "--overwrite", "--check"]) == expected_rc
    assert sorted(impossible_cases(cases)) == sorted(f"{refused}/{r}/{g}" for r, g in REPLAYS)
    assert bool(check_failures(cases)) == (refused == "consistent")
    out = capsys.readouterr().out
    assert all(f"{refused}/{r}/{g}" in out for r, g in REPLAYS) and "impossible plan" in out


def test_the_run_records_the_refused_plan_and_replays_the_others(monkeypatch, tmp_path, capsys) -> None:
    """The whole command on the feasible stance's values (the named stance itself left out: the consistent
    plan of these values is the same stance, replayed once)."""
    monkeypatch.setattr(validate.run, "STANCES", {})
    out = tmp_path / "run"
    assert validate_main([*[a for s in SETS for a in ("--set", s)], "--quiet", "--check", "--out", str(out)]) == 0
    for name in ARTIFACTS:
        assert (out / name).is_file(), name
    message = str(_printed_error())
    cases = {c["id"]: c for c in json.loads((out / "metrics.json").read_text())["cases"]}
    assert sorted(cases) == sorted(f"{f}/{r}/{g}" for f in FORMULATIONS for r, g in REPLAYS)
    for r, g in REPLAYS:
        printed, consistent = cases[f"printed/{r}/{g}"], cases[f"consistent/{r}/{g}"]
        assert printed["impossible"]["message"] == message and printed["signals"] == {} and printed["pass"] is False
        assert printed["expectation"] == expectation_of("printed", r, g)
        # the other plan: replayed and judged as in any run (these values are the design search's stance)
        assert consistent["impossible"] is None and consistent["diverged"] is None
        assert consistent["signals"] and consistent["pass"] is True
    report = (out / "report.md").read_text()
    assert "### Impossible plans" in report and message in report
    stdout = capsys.readouterr().out
    assert "the printed plan is impossible: " + message in stdout
    rows = [line for line in stdout.splitlines() if line.startswith("printed/")]
    assert len(rows) == 3 and all("impossible plan" in row and message in row for row in rows)
    assert short(Case("printed", "inverse", "pinned", np.zeros(1), {}, {}, impossible={"message": ""})) == "impossible plan"
