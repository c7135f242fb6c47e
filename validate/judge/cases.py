"""One compared case: a formulation's plan replayed one way in MuJoCo, on one time base."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable

import numpy as np

FORMULATIONS = ("consistent", "printed")
REPLAYS = (("inverse", "pinned"), ("forward", "pinned"), ("forward", "contact"))

# Signals compared per replay: inverse replay takes the plan's motion as input, so only the
# forces it produces are compared; the forward replay produces everything.
SIGNALS = {
    "inverse": ("Ff", "Fn", "tau1", "tau2"),
    "forward": ("Ff", "Fn", "tau1", "tau2", "phi", "x", "z"),
}
UNITS = {"Ff": "N", "Fn": "N", "tau1": "N m", "tau2": "N m", "phi": "rad", "x": "m", "z": "m",
         "ankle_residual": "N m", "k": "N/m", "dx": "m/s", "dz": "m/s", "toe_x": "m"}


@dataclass
class Case:
    """Plan vs MuJoCo for one (formulation, replay, ground), sampled on ``t``.

    ``plan`` and ``mujoco`` map a signal name (plan.csv column names) to an (N,) array in SI units.
    ``points_plan`` / ``points_mujoco`` map a point name (toe, ankle, knee, hip, T, H; MuJoCo adds
    the four-bar points crank and coupler) to an (N, 2) array of world (x, z) [m].
    """

    formulation: str
    replay: str
    ground: str
    t: np.ndarray
    plan: dict[str, np.ndarray]
    mujoco: dict[str, np.ndarray]
    points_plan: dict[str, np.ndarray] = field(default_factory=dict)
    points_mujoco: dict[str, np.ndarray] = field(default_factory=dict)
    extras: dict[str, np.ndarray] = field(default_factory=dict)  # tracking/loop/slip/contact series
    signals: dict[str, dict[str, Any]] = field(default_factory=dict)  # filled by compare.py
    constraints: dict[str, Any] = field(default_factory=dict)  # Eq. 10 on MuJoCo's output
    plan_constraints: dict[str, Any] = field(default_factory=dict)  # Eq. 10 on the plan
    ankle_residual_max: float | None = None
    diagnosis: dict[str, Any] = field(default_factory=dict)
    # Other engines' forward replays of the same plan (validate.engines.engine_record), by name.
    engines: dict[str, dict[str, Any]] = field(default_factory=dict)
    # "agree": the signals must match the plan (toe pinned); "reference": on frictional ground they
    # must match the analytic contact reference, the physics of that plan (sticking or sliding).
    expectation: str = "agree"
    passed: bool = False
    # frictional ground (validate.judge.contact): the reference's signals on ``t``, the contact
    # figures per route (metrics.json ``contact``), each engine's checks, the reference's settings
    reference: dict[str, np.ndarray] = field(default_factory=dict)
    contact: dict[str, Any] = field(default_factory=dict)
    contact_checks: dict[str, Any] = field(default_factory=dict)
    contact_meta: dict[str, Any] = field(default_factory=dict)
    contact_series: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # quantity -> route -> (N,)
    plan_signals: dict[str, dict[str, Any]] = field(default_factory=dict)  # frictional ground: vs the plan, for information
    # A replay that diverged is a result: its message, time [s] and quantity (signals are then NaN).
    diverged: dict[str, Any] | None = None
    # A plan the planner refuses (PlanError) is a result too: its message, the quantity, value and time
    # it names; nothing is replayed (no signals).
    impossible: dict[str, Any] | None = None

    @property
    def id(self) -> str:
        """e.g. ``consistent/forward/pinned``."""
        return f"{self.formulation}/{self.replay}/{self.ground}"

    @property
    def compared(self) -> tuple[str, ...]:
        return SIGNALS[self.replay]


def compared_signals(cases: Iterable[Case]) -> list[str]:
    """Signals compared by at least one case (present in its plan and engine data), in a fixed order."""
    cases = list(cases)
    order = list(dict.fromkeys([*SIGNALS["forward"], *SIGNALS["inverse"]]))
    found = {s for c in cases for s in c.compared if s in c.plan and s in c.mujoco}
    return [s for s in order if s in found] + sorted(found - set(order))
