"""The one exceptions module of leglab (and of validate, which re-uses it)."""

from __future__ import annotations


class LeglabError(Exception):
    """Base class: every error leglab or validate raises on purpose."""


class ConfigError(LeglabError):
    """A parameter file or a ``--set`` value is missing, malformed or out of range.

    The message names the key, the value given and what is allowed.
    """


class _Located(LeglabError):
    """An error whose message may name a quantity at a time; the same as keyword attributes, so that
    callers read them instead of parsing the message (None each where the message names none).

    Attributes:
        quantity: the quantity's name (e.g. "k", "qvel[knee]").
        value: its value [SI unit of ``unit``] (NaN or inf where the quantity is not finite).
        unit: its unit (e.g. "N/m"), None where it has none or it is not known.
        time_s: the time [s] at which it was found.
    """

    def __init__(self, message: str, *, quantity: str | None = None, value: float | None = None,
                 unit: str | None = None, time_s: float | None = None) -> None:
        super().__init__(message)
        self.quantity, self.unit = quantity, unit
        self.value = None if value is None else float(value)
        self.time_s = None if time_s is None else float(time_s)


class PlanError(_Located):
    """The stance planner could not produce a trajectory (e.g. the phi1 ODE failed, a spring k <= 0)."""


class NoFlightError(PlanError):
    """A stride whose toe never leaves the ground (rising leglab.stride.stride.MIN_CLEARANCE) and lands again."""


class SimulationError(_Located):
    """A MuJoCo (or Drake) run diverged or raised a warning; the message gives the time and quantity."""


class OutputError(LeglabError):
    """An output file could not be written (a full disk, a read-only folder); the message names it."""
