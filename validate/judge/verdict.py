"""A case's expectation and verdict in words, the same in the report, the CLI table and the recording.

Expectations (what the project finds, set by :mod:`validate.run`):

- ``agree``: the consistent formulation is the chain's physics, so MuJoCo must reproduce the plan
  within tolerance (``--check`` enforces these);
- ``reference``: on frictional ground (either formulation) MuJoCo must reproduce the analytic
  contact reference of the same plan (leglab.contact.reference: the toe sticks, slides or lifts as Coulomb
  friction and the normal constraint say), signal by signal and on the slip figures;
- ``differ``: the printed formulation is not the chain's physics (docs/design.md sec. 3), so MuJoCo
  must differ from its plan; the diagnosis says how much each printed term explains.

``case.passed`` is "turned out as expected". A signal row's status says whether it is within its
tolerance: "pass"/"FAIL" where agreement is expected, "within"/"off" where it is not.

A plan the planner refuses (``case.impossible``: a PlanError, e.g. a spring stiffness k <= 0) is the
verdict "impossible plan" of each of its cases; nothing is replayed. It fails ``--check`` where
agreement is expected (``validate.run.check_failures``); a printed plan's is a finding about the printed
equations, as its difference from MuJoCo is.
"""

from __future__ import annotations

from validate.judge.cases import Case

EXPECTATION_TEXT = {
    "agree": "MuJoCo reproduces the plan within tolerance",
    "reference": "on frictional ground MuJoCo reproduces the analytic contact reference of the same plan (sticking or sliding)",
    "differ": "the printed formulation differs from physics, so MuJoCo differs from the plan",
}


def short(c: Case) -> str:
    """A few words, e.g. ``agrees: pass``, ``matches the reference``, ``differs as expected``."""
    if c.impossible:
        return "impossible plan"
    if c.expectation == "agree":
        return "agrees: pass" if c.passed else "FAIL: outside tolerance"
    if c.expectation == "reference":
        return "matches the reference" if c.passed else "FAIL: off the reference"
    if c.expectation == "differ":
        return "differs as expected" if c.passed else "UNEXPECTED: agrees"
    return "as expected" if c.passed else "UNEXPECTED"


def row_status(c: Case, within: bool) -> str:
    """Status of one signal row, in words that cannot contradict the case's verdict."""
    if c.expectation in ("agree", "reference"):
        return "pass" if within else "FAIL"
    return "within" if within else "off"
