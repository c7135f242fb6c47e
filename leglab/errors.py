"""The one exceptions module of leglab (and of validate, which re-uses it)."""

from __future__ import annotations


class LeglabError(Exception):
    """Base class: every error leglab or validate raises on purpose."""


class ConfigError(LeglabError):
    """A parameter file or a ``--set`` value is missing, malformed or out of range.

    The message names the key, the value given and what is allowed.
    """


class PlanError(LeglabError):
    """The stance planner could not produce a trajectory (e.g. the phi1 ODE failed)."""


class NoFlightError(PlanError):
    """A stride whose toe never leaves the ground (rising leglab.stride.stride.MIN_CLEARANCE) and lands again."""


class SimulationError(LeglabError):
    """A MuJoCo run diverged or raised a warning; the message gives the time and quantity."""


class OutputError(LeglabError):
    """An output file could not be written (a full disk, a read-only folder); the message names it."""
