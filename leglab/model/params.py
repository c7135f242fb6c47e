"""One parameter set, from TOML and ``--set section.key=value`` overrides, validated up front.

Every check raises :class:`~leglab.errors.ConfigError` naming the key, the value and what is
allowed, before any computation starts. Units: SI, angles in rad unless the key ends ``_deg``.
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from leglab.errors import ConfigError
from leglab.model.defaults import DEFAULTS, RULES, Rule
from leglab.model.inputs import finite_number, parse_set, read_config, shown, suggestion

__all__ = ["Params", "Section", "default_params", "explicit_keys", "finite_number", "load_params", "parse_set",
           "read_config", "refuse_ignored", "to_toml", "unknown_key"]

MIN_STEPS_PER_STANCE = 20  # a MuJoCo replay needs at least this many steps over [0, te]
MAX_STEPS_PER_STANCE = 200_000  # more MuJoCo steps per replay run for minutes per case and fill memory in a sweep
# Eq. 10 takes maxima and minima over the samples. A sinusoid of angular frequency w sampled every h
# shows its peak to within 1 - cos(w h / 2) ~ (w h)^2 / 8; keeping that under 1e-3 needs w h <= 0.089.
SAMPLING_WH = 0.089


class Section(Mapping[str, Any]):
    """A read-only mapping of one TOML section with attribute access (``p.leg.m``)."""

    def __init__(self, name: str, values: dict[str, Any]):
        self._name = name
        self._values = dict(values)

    def __getattr__(self, key: str) -> Any:
        try:
            return self._values[key]
        except KeyError:
            raise AttributeError(f"{self._name}.{key}") from None

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"Section({self._name!r}, {self._values!r})"


@dataclass(frozen=True)
class Params:
    """A resolved, validated parameter set (see :data:`leglab.model.defaults.DEFAULTS`)."""

    leg: Section
    spring: Section
    plan: Section
    sim: Section
    drake: Section
    stride: Section
    control: Section
    derived: frozenset[str] = frozenset()  # "section.key" values computed from others (J_i)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Plain nested dict, JSON/TOML serializable (lists copied)."""
        return {name: copy.deepcopy(dict(getattr(self, name))) for name in DEFAULTS}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Params) and self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    @property
    def total_mass(self) -> float:
        """m + m1 + m2 + m3 [kg]."""
        leg = self.leg
        return leg.m + leg.m1 + leg.m2 + leg.m3

    @property
    def body_weight(self) -> float:
        """(m + m1 + m2 + m3) g [N]: the scale of every force comparison."""
        return self.total_mass * self.leg.g

    def replace(self, **sections: Mapping[str, Any]) -> Params:
        """A copy with some keys changed, re-validated: ``p.replace(plan={"s": 0.9})``.

        Derived values (J_i = m_i l_i^2 / 12 when not given) are derived again, so a changed
        mass or length carries its inertia with it, as it does from ``--set``.
        """
        raw = self.to_dict()
        for key in self.derived:
            sec, name = key.split(".")
            raw[sec].pop(name)
        for name, values in sections.items():
            if name not in raw:
                raise ConfigError(_unknown_section(name))
            raw[name].update(values)
        return _from_raw(raw)


def sources() -> dict[str, dict[str, str]]:
    """Where every default comes from (Table I, an assumption, a fit)."""
    return {sec: {k: src for k, (_, src) in keys.items()} for sec, keys in DEFAULTS.items()}


def _unknown_section(name: str) -> str:
    return f"unknown section [{shown(name, quote=False)}]; allowed sections: {', '.join(DEFAULTS)}{suggestion(name, DEFAULTS)}"


def unknown_key(sec: str, key: str) -> str:
    """The message for a key [sec] does not have: the allowed keys and the nearest one."""
    allowed = ", ".join(DEFAULTS[sec])
    near = suggestion(f"{sec}.{key}", [f"{sec}.{k}" for k in DEFAULTS[sec]])
    return f"unknown key '{shown(f'{sec}.{key}', quote=False)}'{near}; allowed keys in [{sec}]: {allowed}"


def _fmt(value: Any) -> str:
    return shown(value)


def _check_number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{key} = {_fmt(value)}: not a number; allowed: a finite number")
    if not math.isfinite(value):
        raise ConfigError(f"{key} = {_fmt(value)}: not finite; allowed: a finite number")
    return float(value)


def _unit(sec: str, key: str) -> str:
    """The last unit in brackets in a default's source ("... [kg] ..." -> " kg"), else ""."""
    units = re.findall(r"\[([^\[\],]+)\]", DEFAULTS[sec][key][1])  # "[0, te]" is not a unit
    return f" {units[-1]}" if units and units[-1] != "-" else ""


def _bounds(rule: Rule, key: str, unit: str = "") -> str:
    """'lo <= key <= hi unit' for a rule's bounds."""
    lo = "" if rule.lo is None else f"{rule.lo:g} {'<' if rule.lo_open else '<='} "
    hi = "" if rule.hi is None else f" {'<' if rule.hi_open else '<='} {rule.hi:g}"
    return f"{lo}{key}{hi}{unit}"


def _inside(rule: Rule, v: float) -> bool:
    lo_ok = rule.lo is None or (v > rule.lo if rule.lo_open else v >= rule.lo)
    hi_ok = rule.hi is None or (v < rule.hi if rule.hi_open else v <= rule.hi)
    return lo_ok and hi_ok


def _check_value(sec: str, key: str, value: Any) -> Any:
    """One value against its rule in :data:`leglab.model.defaults.RULES` (kind and range)."""
    name = f"{sec}.{key}"
    rule = RULES.get(sec, {}).get(key)
    if rule is None:  # a key added without its rule: tests/test_params.py::test_every_key_has_a_rule fails
        default = DEFAULTS[sec][key][0]
        rule = Rule("choice", choices=(default,)) if isinstance(default, str) else Rule("number", reason="no rule yet")
        if isinstance(default, str):
            return value
    if rule.kind == "choice":
        if value not in rule.choices:
            near = suggestion(value, rule.choices) if isinstance(value, str) else ""
            raise ConfigError(f"{name} = {_fmt(value)}: unknown option{near}; allowed: {', '.join(rule.choices)}")
        return value
    if rule.kind == "numbers":
        if not isinstance(value, list):
            raise ConfigError(f"{name} = {_fmt(value)}: not a list; allowed: a non-empty list of numbers")
        if not value:
            raise ConfigError(f"{name} = []: an empty list; allowed: a non-empty list of numbers")
        vals = [_check_number(f"{name}[{i}]", v) for i, v in enumerate(value)]
        for i, v in enumerate(vals):
            if not _inside(rule, v):
                raise ConfigError(f"{name}[{i}] = {_fmt(v)}: out of range; allowed: {_bounds(rule, 'each')} ({rule.reason})")
        return vals
    if rule.kind == "integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{name} = {_fmt(value)}: not an integer; allowed: an integer, {_bounds(rule, key)}")
        v = value
    else:
        v = _check_number(name, value)
    if not _inside(rule, v):
        raise ConfigError(f"{name} = {_fmt(v)}: out of range; allowed: {_bounds(rule, key, _unit(sec, key))} ({rule.reason})")
    return v


def _require(cond: bool, key: str, value: Any, allowed: str) -> None:
    if not cond:
        raise ConfigError(f"{key} = {_fmt(value)}: out of range; allowed: {allowed}")


def _fastest_rate(plan: Mapping[str, Any]) -> float:
    """The highest angular frequency of the plan [rad/s]: Eq. 9's w = pi / Td and w0 = w / s."""
    return math.pi / plan["Td"] * max(1.0, 1.0 / plan["s"])


def min_samples(plan: Mapping[str, Any]) -> int:
    """The fewest samples over [0, te] that show every peak of Eq. 9's motion to 1e-3 (see SAMPLING_WH)."""
    return 1 + math.ceil(plan["te"] * _fastest_rate(plan) / SAMPLING_WH)


# Rules relating several keys: (key checked, test(merged) -> bool, allowed(merged) -> str). Each is
# checked after every single-key rule of RULES passed, in this order.
RELATIONS: list[tuple[str, Any, Any]] = [
    *[(f"leg.ls{i}", (lambda r, i=i: r["leg"][f"ls{i}"] < r["leg"][f"l{i}"]),
       (lambda r, i=i: f"0 < ls{i} < l{i} = {r['leg'][f'l{i}']} m")) for i in (1, 2, 3)],
    *[(f"leg.J{i}", (lambda r, i=i: r["leg"][f"J{i}"] <= r["leg"][f"m{i}"] * r["leg"][f"l{i}"] ** 2),
       (lambda r, i=i: f"0 <= J{i} <= m{i} l{i}^2 = {r['leg'][f'm{i}'] * r['leg'][f'l{i}'] ** 2:.6g} kg m^2 (a "
                       "radius of gyration longer than the link is not a link)")) for i in (1, 2, 3)],
    ("plan.s", lambda r: r["plan"]["s"] != 1, lambda r: "s != 1 (resonance: Eq. 9 divides by 1 - s^2)"),
    ("plan.mu_k", lambda r: r["plan"]["mu_k"] <= r["plan"]["mu_s"],
     lambda r: f"0 <= mu_k <= mu_s = {r['plan']['mu_s']} (kinetic friction cannot exceed static)"),
    ("plan.n_samples", lambda r: r["plan"]["n_samples"] >= min_samples(r["plan"]),
     lambda r: f"n_samples >= {min_samples(r['plan'])} (Eq. 10's extremes over [0, te] sampled to 1e-3 of the fastest "
               f"motion, w = {_fastest_rate(r['plan']):.4g} rad/s)"),
    ("sim.friction_update_steps", lambda r: r["sim"]["friction_bound"] == "predicted" or r["sim"]["friction_update_steps"] == 1,
     lambda r: "1 with sim.friction_bound = 'solved' (a solved bound is Coulomb's at every step; holding it is "
               "the predicted bound's option)"),
    ("sim.crank_length", lambda r: r["sim"]["crank_length"] < r["leg"]["l2"],
     lambda r: f"1 mm <= crank_length < l2 = {r['leg']['l2']} m (the crank is parallel to the shank)"),
    ("sim.timestep", lambda r: r["sim"]["timestep"] <= r["plan"]["te"] / MIN_STEPS_PER_STANCE,
     lambda r: f"0 < timestep <= te / {MIN_STEPS_PER_STANCE} = {r['plan']['te'] / MIN_STEPS_PER_STANCE:g} s"),
    ("drake.time_step", lambda r: r["drake"]["time_step"] <= r["plan"]["te"] / MIN_STEPS_PER_STANCE,
     lambda r: f"0 < time_step <= te / {MIN_STEPS_PER_STANCE} = {r['plan']['te'] / MIN_STEPS_PER_STANCE:g} s"),
    ("drake.time_step", lambda r: r["plan"]["te"] / r["drake"]["time_step"] <= MAX_STEPS_PER_STANCE,
     lambda r: f"time_step >= te / {MAX_STEPS_PER_STANCE} = {r['plan']['te'] / MAX_STEPS_PER_STANCE:g} s (a longer "
               "replay runs for minutes per case)"),
    ("sim.timestep", lambda r: r["plan"]["te"] / r["sim"]["timestep"] <= MAX_STEPS_PER_STANCE,
     lambda r: f"timestep >= te / {MAX_STEPS_PER_STANCE} = {r['plan']['te'] / MAX_STEPS_PER_STANCE:g} s (a longer "
               "replay runs for minutes per case)"),
]


def _check_relations(merged: dict[str, dict[str, Any]]) -> None:
    for key, ok, allowed in RELATIONS:
        if not ok(merged):
            sec, name = key.split(".")
            if key == "plan.s":
                raise ConfigError(f"plan.s = {_fmt(merged['plan']['s'])}: resonance (Eq. 9 divides by 1 - s^2); allowed: "
                                  f"{_bounds(RULES['plan']['s'], 's')} and s != 1")
            _require(False, key, merged[sec][name], allowed(merged))


def _from_raw(raw: Mapping[str, Any]) -> Params:
    """Merge ``raw`` over the defaults, fill derived values, validate everything."""
    merged: dict[str, dict[str, Any]] = {
        sec: {k: copy.deepcopy(v) for k, (v, _) in keys.items()} for sec, keys in DEFAULTS.items()
    }
    for sec, values in raw.items():
        if sec not in DEFAULTS:
            raise ConfigError(_unknown_section(sec))
        if not isinstance(values, Mapping):
            raise ConfigError(f"[{sec}] = {_fmt(values)}: not a table; allowed: a TOML table of keys")
        for key, value in values.items():
            if key not in DEFAULTS[sec]:
                raise ConfigError(unknown_key(sec, key))
            if value is None and DEFAULTS[sec][key][0] is None:
                continue
            merged[sec][key] = _check_value(sec, key, value)
    leg = merged["leg"]
    derived = set()
    for i in (1, 2, 3):
        # Masses and lengths are checked (above, when given) before the slender-rod inertia uses them.
        if leg[f"J{i}"] is None:
            leg[f"J{i}"] = leg[f"m{i}"] * leg[f"l{i}"] ** 2 / 12.0
            derived.add(f"leg.J{i}")
    plan = merged["plan"]
    if plan["mu_k"] is None:  # one coefficient unless told otherwise: kinetic = static
        plan["mu_k"] = plan["mu_s"]
        derived.add("plan.mu_k")
    given_samples = "n_samples" in (raw.get("plan") or {})
    if not given_samples and isinstance(merged["plan"]["n_samples"], int):
        # The default sample count grows with a long or fast stance so that Eq. 10 stays meaningful.
        try:
            need = min_samples({k: _check_value("plan", k, merged["plan"][k]) for k in ("te", "Td", "s")})
        except ConfigError:
            need = 0  # reported below by the key's own rule
        if need > merged["plan"]["n_samples"]:
            merged["plan"]["n_samples"] = need
            derived.add("plan.n_samples")
    for sec, values in merged.items():  # the defaults and the derived values obey the same rules
        for key, value in values.items():
            if value is not None:
                values[key] = _check_value(sec, key, value)
    _check_relations(merged)
    return Params(**{sec: Section(sec, vals) for sec, vals in merged.items()}, derived=frozenset(derived))


def load_params(config: str | Path | None = None, sets: Iterable[str] = (),
                base: Mapping[str, Mapping[str, Any]] | None = None) -> Params:
    """Defaults, then ``base`` (overrides by section, e.g. a named gait), then the TOML file
    ``config`` (if given), then each ``--set`` override."""
    raw: dict[str, dict[str, Any]] = read_config(config) if config is not None else {}
    if raw:
        try:  # the file alone first, so that a bad value in it is reported as the file's
            _from_raw(copy.deepcopy(raw))
        except ConfigError as exc:
            raise ConfigError(f"config file '{config}': {exc}") from None
    for sec, values in (base or {}).items():
        if isinstance(raw.get(sec, {}), dict):
            raw[sec] = {**copy.deepcopy(dict(values)), **raw.get(sec, {})}
    for item in sets:
        sec, key, value = parse_set(item)
        if sec not in DEFAULTS:
            raise ConfigError(_unknown_section(sec))
        raw.setdefault(sec, {})
        if not isinstance(raw[sec], dict):
            raise ConfigError(f"[{sec}] in the config file is not a table")
        raw[sec][key] = value
    return _from_raw(raw)


def explicit_keys(config: str | Path | None = None, sets: Iterable[str] = ()) -> set[str]:
    """The "section.key" names given explicitly with a value other than the default (config file or --set).

    A value equal to the default changes nothing, so a command that would not use the key drops nothing.
    """
    raw = read_config(config) if config is not None else {}
    given = {(sec, key): v for sec, values in raw.items() if isinstance(values, Mapping) for key, v in values.items()}
    given.update({(sec, key): v for sec, key, v in map(parse_set, sets)})
    out = set()
    for (sec, key), value in given.items():
        default = DEFAULTS.get(sec, {}).get(key, (object(),))[0]
        same = value == default and type(value) is not bool
        out |= set() if same else {f"{sec}.{key}"}
    return out


def refuse_ignored(given: set[str], ignored: Mapping[str, str]) -> None:
    """ConfigError if a key a command would not use was given explicitly (``ignored``: key -> why)."""
    for key in sorted(given & set(ignored)):
        raise ConfigError(f"{key} is given but {ignored[key]}, so it would be ignored; allowed: leave it out")


def default_params() -> Params:
    """The documented defaults (Table I, Sec. 4.1)."""
    return _from_raw({})


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def to_toml(p: Params) -> str:
    """The resolved parameter set as TOML that :func:`load_params` reads back to the same values."""
    lines = ["# leglab resolved parameters (SI units; angles in rad unless the key ends in _deg)"]
    for sec, values in p.to_dict().items():
        lines += ["", f"[{sec}]"] + [f"{k} = {_toml_value(v)}" for k, v in values.items()]
    return "\n".join(lines) + "\n"
