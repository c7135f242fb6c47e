"""The design search's space: which plan parameters it varies, over which bounds.

An axis is named by its ``section.key`` (``plan.Td``; one coefficient of Eq. 11 as
``plan.phi2_coeffs_deg[i]``, highest power first) and has bounds in the key's own units (degrees
where the key ends ``_deg``). ``--space KEY=LO:HI`` sets or adds an axis, ``--space KEY=V`` fixes
it at V (it leaves the search). Only keys the batched planner can vary stance by stance are
axes: the stance's plan parameters, mu_s (Eq. 10 only) and l30 (torsional law: it scales k
alone). Anything else is a ConfigError naming the allowed axes.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from leglab.errors import ConfigError
from leglab.model.defaults import DEFAULTS
from leglab.model.inputs import shown, suggestion
from leglab.model.params import Params, finite_number

# The default space (bounds at least as wide as the stated design space): (key, low, high). The phi2 cubic of Eq. 11 is fitted over
# the paper's 0.2 s; te beyond it extrapolates the cubic (phi2 peaks at 0.160 s, then falls).
DEFAULT_SPACE: tuple[tuple[str, float, float], ...] = (
    ("plan.phi10_deg", 15.0, 50.0),
    ("plan.dphi10", -2.0, 2.0),
    ("plan.Td", 0.10, 0.35),
    ("plan.te", 0.12, 0.35),
    ("plan.s", 0.5, 0.99),
    ("plan.phi_m_deg", 0.0, 30.0),
)
# Opt-in axes (named in --space) with the bounds they take when given as KEY=default.
OPT_IN: dict[str, str] = {
    "plan.mu_s": "friction coefficient of Eq. 10 and of the engines' floor [-]",
    "spring.l30": "spring lever [m] (torsional law: k scales as 1 / l30^2, the motion does not change)",
    "plan.phi0_deg": "ankle deflection at touch-down [deg]",
    "plan.dphi0": "ankle deflection rate at touch-down [rad/s]",
    **{f"plan.phi2_coeffs_deg[{i}]": f"Eq. 11 coefficient of t^{3 - i} [deg/s^{3 - i}]" for i in range(4)},
}
AXES: tuple[str, ...] = tuple(k for k, _, _ in DEFAULT_SPACE) + tuple(OPT_IN)
_COEFF = re.compile(r"^plan\.phi2_coeffs_deg\[(\d+)\]$")


@dataclass(frozen=True)
class Axis:
    key: str  # section.key (or plan.phi2_coeffs_deg[i])
    low: float
    high: float

    @property
    def label(self) -> str:
        return self.key.split(".", 1)[1]


@dataclass(frozen=True)
class Space:
    """Searched axes (with bounds) over a base parameter set, plus axes fixed by ``--space KEY=V``."""

    axes: tuple[Axis, ...]
    base: Params
    fixed: tuple[tuple[str, float], ...] = ()

    @property
    def keys(self) -> list[str]:
        return [a.key for a in self.axes]

    @property
    def bounds(self) -> list[tuple[float, float]]:
        return [(a.low, a.high) for a in self.axes]

    def to_dict(self) -> dict[str, Any]:
        return {"axes": {a.key: [a.low, a.high] for a in self.axes}, "fixed": dict(self.fixed)}

    def value(self, key: str, x: np.ndarray | None = None) -> np.ndarray | float:
        """The value of ``key`` at points x (D, G), or its base value (fixed or from base)."""
        if x is not None and key in self.keys:
            return x[self.keys.index(key)]
        fixed = dict(self.fixed)
        if key in fixed:
            return fixed[key]
        return base_value(self.base, key)

    def sets(self, point: np.ndarray) -> list[str]:
        """``section.key=value`` strings reproducing the stance at ``point`` (D,) over ``base``."""
        values = {a.key: float(v) for a, v in zip(self.axes, point)}
        values.update({k: v for k, v in self.fixed})
        out, coeffs = [], None
        for key, v in values.items():
            m = _COEFF.match(key)
            if m:
                coeffs = list(self.base.plan.phi2_coeffs_deg) if coeffs is None else coeffs
                coeffs[int(m.group(1))] = v
            else:
                out.append(f"{key}={v!r}")
        if coeffs is not None:
            out.append("plan.phi2_coeffs_deg=[" + ", ".join(repr(float(c)) for c in coeffs) + "]")
        return out


def base_value(p: Params, key: str) -> float:
    m = _COEFF.match(key)
    if m:
        return float(p.plan.phi2_coeffs_deg[int(m.group(1))])
    sec, name = key.split(".", 1)
    return float(getattr(p, sec)[name])


def _parse_number(key: str, text: str, spec: str) -> float:
    return finite_number(text, f"--space {shown(spec)}: {key} bound", "KEY=LOW:HIGH or KEY=VALUE")


def _check_key(key: str, spec: str, base: Params) -> None:
    m = _COEFF.match(key)
    if m:
        n = len(base.plan.phi2_coeffs_deg)
        if int(m.group(1)) >= n:
            raise ConfigError(f"--space {shown(spec)}: {key}: Eq. 11 has {n} coefficients; allowed: "
                              f"plan.phi2_coeffs_deg[0] .. [{n - 1}]")
        return
    if key in AXES:
        if key == "spring.l30" and base.spring.law != "torsional":
            raise ConfigError(f"--space {shown(spec)}: spring.l30 is a search axis only with spring.law = 'torsional' "
                              f"(got {base.spring.law!r}); allowed axes: {', '.join(AXES)}")
        return
    sec, _, name = key.partition(".")
    if sec in DEFAULTS and name in DEFAULTS[sec]:
        raise ConfigError(f"--space {shown(spec)}: {key} is a parameter the batched planner cannot vary stance by stance "
                          f"(set it with --set); allowed axes: {', '.join(AXES)}")
    raise ConfigError(f"--space {shown(spec)}: unknown key {shown(key)}{suggestion(key, AXES)}; allowed axes: "
                      f"{', '.join(AXES)}")


def _check_bounds(base: Params, key: str, values: Iterable[float], spec: str) -> None:
    """Each bound must be a value the parameter set accepts (e.g. s != 1, te >= 20 timesteps; an Eq. 11
    coefficient within its RULES range)."""
    m = _COEFF.match(key)
    if m:
        coeffs = list(base.plan.phi2_coeffs_deg)
        for v in values:
            coeffs[int(m.group(1))] = v
            try:
                base.replace(plan={"phi2_coeffs_deg": coeffs})
            except ConfigError as exc:
                raise ConfigError(f"--space {shown(spec)}: bound {v:g} rejected: {exc}") from None
        return
    for v in values:
        try:
            base.replace(**{key.split(".")[0]: {key.split(".", 1)[1]: v}})
        except ConfigError as exc:
            raise ConfigError(f"--space {shown(spec)}: bound {v:g} rejected: {exc}") from None
    if key == "plan.s":
        lo, hi = min(values), max(values)
        if lo < 1 < hi:
            raise ConfigError(f"--space {shown(spec)}: the range crosses the resonance s = 1 (Eq. 9 divides by 1 - s^2); "
                              "allowed: a range entirely below or above 1")


def parse_space(base: Params, specs: Iterable[str]) -> Space:
    """The default space with each ``--space`` spec applied (validated before any work)."""
    bounds = {k: (lo, hi) for k, lo, hi in DEFAULT_SPACE}
    fixed: dict[str, float] = {}
    for spec in specs:
        if "=" not in spec:
            raise ConfigError(f"--space {shown(spec)}: malformed; allowed: KEY=LOW:HIGH or KEY=VALUE, KEY one of {', '.join(AXES)}")
        key, rhs = (x.strip() for x in spec.split("=", 1))
        _check_key(key, spec, base)
        parts = rhs.split(":")
        if len(parts) == 1:
            v = _parse_number(key, parts[0], spec)
            _check_bounds(base, key, [v], spec)
            bounds.pop(key, None)
            fixed[key] = v
            continue
        if len(parts) != 2:
            raise ConfigError(f"--space {shown(spec)}: malformed; allowed: KEY=LOW:HIGH or KEY=VALUE")
        lo, hi = (_parse_number(key, x, spec) for x in parts)
        if not lo < hi:
            what = "empty" if lo == hi else "reversed"
            raise ConfigError(f"--space {shown(spec)}: {what} bounds [{lo:g}, {hi:g}]; allowed: LOW < HIGH "
                              "(a single value KEY=VALUE fixes the axis)")
        _check_bounds(base, key, [lo, hi], spec)
        fixed.pop(key, None)
        bounds[key] = (lo, hi)
    if not bounds:
        raise ConfigError("--space: every axis is fixed; allowed: at least one axis with LOW:HIGH bounds")
    order = [k for k in AXES if k in bounds]
    axes = tuple(Axis(k, *bounds[k]) for k in order)
    return Space(axes=axes, base=base, fixed=tuple(sorted(fixed.items())))
