"""Sweep grids: ``--grid section.key=START:STOP:STEP`` (inclusive) or ``--grid section.key=V1,V2,...``.

Axes multiply (Cartesian product). Specs are checked before any work starts: unknown keys, empty
ranges, step <= 0, non-numeric values and values the parameter set rejects all fail with a
:class:`~leglab.errors.ConfigError` naming the spec.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from leglab.errors import ConfigError
from leglab.model.defaults import DEFAULTS
from leglab.model.inputs import shown, suggestion
from leglab.model.params import Params, finite_number

# The initial state is batched inside one planner call; every other key makes a group.
BATCH_KEYS = ("plan.phi10_deg", "plan.dphi10")
MAX_POINTS = 5_000_000


@dataclass(frozen=True)
class Axis:
    key: str  # section.key
    values: np.ndarray


def _number(spec: str, text: str) -> float:
    return finite_number(text, f"--grid {shown(spec)}:", "START:STOP:STEP or V1,V2,...")


def _count(start: float, stop: float, step: float) -> int:
    """Values in START:STOP:STEP (STOP included to rounding), in exact integers (no int64 wrap, no inf)."""
    from fractions import Fraction

    span = Fraction(stop) - Fraction(start)
    ratio = span / Fraction(step)
    n = math.floor(ratio)
    if ratio - n > 1 - Fraction(1, 10**9):  # STOP reached up to rounding of the decimal inputs
        n += 1
    return n + 1


def parse_axis(spec: str) -> Axis:
    """One ``--grid`` spec -> an axis of values (a range includes STOP, to rounding)."""
    if "=" not in spec:
        raise ConfigError(f"--grid {shown(spec)}: malformed; allowed: section.key=START:STOP:STEP or section.key=V1,V2,...")
    key, rhs = (s.strip() for s in spec.split("=", 1))
    sec, _, name = key.partition(".")
    if sec not in DEFAULTS or name not in DEFAULTS[sec]:
        numeric = [f"{s}.{k}" for s, keys in DEFAULTS.items() for k, (v, _) in keys.items()
                   if isinstance(v, (int, float)) and not isinstance(v, bool) or v is None]
        raise ConfigError(f"--grid {shown(spec)}: unknown key {shown(key)}{suggestion(key, numeric)}; allowed: "
                          f"{', '.join(numeric)}")
    default = DEFAULTS[sec][name][0]
    if isinstance(default, (str, list)):
        raise ConfigError(f"--grid {shown(spec)}: '{key}' is not a numeric parameter; allowed: numeric keys")
    if ":" in rhs:
        parts = rhs.split(":")
        if len(parts) != 3:
            raise ConfigError(f"--grid {shown(spec)}: a range needs START:STOP:STEP")
        start, stop, step = (_number(spec, x) for x in parts)
        if step <= 0:
            raise ConfigError(f"--grid {shown(spec)}: step = {step}; allowed: step > 0")
        if stop < start:
            raise ConfigError(f"--grid {shown(spec)}: empty range (STOP {stop} < START {start}); allowed: STOP >= START")
        n = _count(start, stop, step)
        if n > MAX_POINTS:
            raise ConfigError(f"--grid {shown(spec)}: {n} values; allowed: at most {MAX_POINTS} points in a grid")
        values = start + step * np.arange(n)
    else:
        items = [x for x in rhs.split(",") if x.strip()]
        if not items:
            raise ConfigError(f"--grid {shown(spec)}: empty list; allowed: one value or more")
        values = np.array([_number(spec, x) for x in items])
    return Axis(key, np.round(values, 12))


@dataclass(frozen=True)
class Block:
    """A named grid over one base parameter set."""

    name: str
    base: Params
    axes: tuple[Axis, ...]

    @property
    def size(self) -> int:
        """Points in the block, an exact Python int (a product of axis sizes can pass 2^63)."""
        return math.prod(int(a.values.size) for a in self.axes)

    def groups(self) -> list[tuple[Params, np.ndarray, np.ndarray]]:
        """(params, phi10 [deg] array, dphi10 [rad/s] array) per combination of the non-batched axes."""
        batch = {a.key: a.values for a in self.axes if a.key in BATCH_KEYS}
        other = [a for a in self.axes if a.key not in BATCH_KEYS]
        phi10_deg = batch.get("plan.phi10_deg", np.array([self.base.plan.phi10_deg]))
        dphi10 = batch.get("plan.dphi10", np.array([self.base.plan.dphi10]))
        P, D = np.meshgrid(phi10_deg, dphi10, indexing="ij")
        out = []
        for combo in itertools.product(*[a.values for a in other]):
            changes: dict[str, dict[str, float]] = {}
            for a, v in zip(other, combo):
                sec, name = a.key.split(".")
                changes.setdefault(sec, {})[name] = _typed(a.key, v)
            p = self.base.replace(**changes) if changes else self.base
            out.append((p, P.ravel(), D.ravel()))
        return out


def _typed(key: str, value: float) -> float | int:
    """Grid values are floats; integer parameters (plan.n_samples) get an int when whole."""
    sec, name = key.split(".")
    default = DEFAULTS[sec][name][0]
    if isinstance(default, int) and not isinstance(default, bool) and float(value).is_integer():
        return int(value)
    return float(value)


def make_block(name: str, base: Params, specs: Sequence[str]) -> Block:
    """Parse and check every spec (and every grid value against the parameter rules) up front."""
    axes = []
    total = 1
    for spec in specs:  # the product is checked as each axis comes, before the next one is built
        axis = parse_axis(spec)
        total *= int(axis.values.size)
        if total > MAX_POINTS:
            raise ConfigError(f"--grid: {total} points (the product of the axes so far, {' x '.join(str(a.values.size) for a in axes + [axis])}); "
                              f"allowed: at most {MAX_POINTS} points in a grid")
        axes.append(axis)
    axes = tuple(axes)
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise ConfigError(f"--grid: a key is given twice ({', '.join(keys)}); allowed: each key once")
    block = Block(name, base, axes)
    for a in axes:  # every value must be a valid parameter (e.g. s = 1 is rejected here)
        sec, key = a.key.split(".")
        for v in (a.values.min(), a.values.max(), *a.values[np.isclose(a.values, 1.0)]):
            base.replace(**{sec: {key: _typed(a.key, v)}})
    return block


TABLE3_GRID = ("plan.phi10_deg=37:47:1", "plan.dphi10=-1.5:1.5:0.01")


# What the default grid fixes, so that an explicit setting of these is refused rather than dropped.
DEFAULT_GRID_FIXES = ("plan.Td", "plan.te", "plan.s", "plan.phi10_deg", "plan.dphi10")


def default_blocks(base: Params) -> list[Block]:
    """Table III's grid at Td 0.14 (te 0.2, s 0.947) and at Td 0.15 (te 0.21, s 0.924), at the base's
    mu_s (0.6, Table III's, unless set) and every other base parameter."""
    td14 = base.replace(plan={"Td": 0.14, "te": 0.2, "s": 0.947})
    td15 = base.replace(plan={"Td": 0.15, "te": 0.21, "s": 0.924})
    return [make_block("Td0.14", td14, TABLE3_GRID), make_block("Td0.15", td15, TABLE3_GRID)]
