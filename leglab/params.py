"""One parameter set, from TOML and ``--set section.key=value`` overrides, validated up front.

Every check raises :class:`~leglab.errors.ConfigError` naming the key, the value and what is
allowed, before any computation starts. Units: SI, angles in rad unless the key ends ``_deg``.
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping

from leglab.defaults import (CONES, CONTACT_MODELS, DEFAULTS, DRAKE_APPROXIMATIONS, FORMULATIONS, GROUNDS, INTEGRATORS,
                             SPRING_LAWS, TOE_GEOMS)
from leglab.errors import ConfigError

_CHOICES = {
    ("spring", "law"): SPRING_LAWS,
    ("plan", "formulation"): FORMULATIONS,
    ("sim", "ground"): GROUNDS,
    ("sim", "integrator"): INTEGRATORS,
    ("sim", "contact_model"): CONTACT_MODELS,
    ("sim", "cone"): CONES,
    ("sim", "toe_geom"): TOE_GEOMS,
    ("drake", "approximation"): DRAKE_APPROXIMATIONS,
}
_INTEGER = {("plan", "n_samples")}
_COUNT = {("sim", "noslip_iterations"): 0, ("sim", "solver_iterations"): 1, ("sim", "friction_update_steps"): 1}  # integer keys -> minimum
MIN_STEPS_PER_STANCE = 20  # a MuJoCo replay needs at least this many steps over [0, te]
MAX_STANCE_S = 10.0  # s: te and Td beyond this are not a stance (and would run for hours)
MAX_SAMPLES = 1_000_000
_LIST = {("plan", "phi2_coeffs_deg")}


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
    """A resolved, validated parameter set (see :data:`leglab.defaults.DEFAULTS`)."""

    leg: Section
    spring: Section
    plan: Section
    sim: Section
    drake: Section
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

    def replace(self, **sections: Mapping[str, Any]) -> "Params":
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
    return f"unknown section [{name}]; allowed sections: {', '.join(DEFAULTS)}"


def _fmt(value: Any) -> str:
    return repr(value) if isinstance(value, str) else str(value)


def _check_number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{key} = {_fmt(value)}: not a number; allowed: a finite number")
    if not math.isfinite(value):
        raise ConfigError(f"{key} = {value}: not finite; allowed: a finite number")
    return float(value)


def _check_value(sec: str, key: str, value: Any) -> Any:
    name = f"{sec}.{key}"
    if (sec, key) in _CHOICES:
        choices = _CHOICES[(sec, key)]
        if value not in choices:
            raise ConfigError(f"{name} = {_fmt(value)}: unknown option; allowed: {', '.join(choices)}")
        return value
    if (sec, key) in _LIST:
        if not isinstance(value, list) or not value:
            raise ConfigError(f"{name} = {_fmt(value)}: not a list; allowed: a non-empty list of numbers")
        return [_check_number(f"{name}[{i}]", v) for i, v in enumerate(value)]
    if (sec, key) in _COUNT:
        low = _COUNT[(sec, key)]
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= 100_000:
            raise ConfigError(f"{name} = {_fmt(value)}: allowed: an integer, {low} <= {key} <= 100000")
        return value
    if (sec, key) in _INTEGER:
        if isinstance(value, bool) or not isinstance(value, int) or value < 2:
            raise ConfigError(f"{name} = {_fmt(value)}: allowed: an integer >= 2")
        return value
    return _check_number(name, value)


def _require(cond: bool, key: str, value: Any, allowed: str) -> None:
    if not cond:
        raise ConfigError(f"{key} = {_fmt(value)}: out of range; allowed: {allowed}")


def _check_ranges(raw: dict[str, dict[str, Any]]) -> None:
    leg, spring, plan, sim, drake = raw["leg"], raw["spring"], raw["plan"], raw["sim"], raw["drake"]
    for k in ("m", "m1", "m2", "m3"):
        _require(leg[k] > 0, f"leg.{k}", leg[k], "a mass > 0 kg")
    for i in (1, 2, 3):
        li, lsi = leg[f"l{i}"], leg[f"ls{i}"]
        _require(li > 0, f"leg.l{i}", li, "a length > 0 m")
        _require(0 < lsi < li, f"leg.ls{i}", lsi, f"0 < ls{i} < l{i} = {li} m")
        _require(leg[f"J{i}"] >= 0, f"leg.J{i}", leg[f"J{i}"], "an inertia >= 0 kg m^2")
    _require(leg["g"] >= 0, "leg.g", leg["g"], "g >= 0 m/s^2")
    _require(spring["l30"] > 0, "spring.l30", spring["l30"], "a length > 0 m")
    _require(spring["damping"] >= 0, "spring.damping", spring["damping"],
             "damping >= 0 (N m s/rad torsional, N s/m linear; a negative one adds energy)")
    for k in ("Td", "te", "mu_s", "rtol", "atol"):
        _require(plan[k] > 0, f"plan.{k}", plan[k], f"{k} > 0")
    s = plan["s"]
    _require(s > 0, "plan.s", s, "s > 0 and s != 1")
    if s == 1:
        raise ConfigError("plan.s = 1.0: resonance (Eq. 9 divides by 1 - s^2); allowed: s > 0 and s != 1")
    for k in ("timestep", "kp", "kv", "crank_length", "eq_solref", "contact_solref", "toe_radius"):
        _require(sim[k] > 0, f"sim.{k}", sim[k], f"{k} > 0")
    for k in ("link_mass", "link_armature"):
        _require(sim[k] >= 0, f"sim.{k}", sim[k], f"{k} >= 0")
    for k in ("contact_dampratio", "impratio"):
        _require(sim[k] > 0, f"sim.{k}", sim[k], f"{k} > 0")
    _require(sim["solver_tolerance"] >= 0, "sim.solver_tolerance", sim["solver_tolerance"], "solver_tolerance >= 0")
    for k in ("eq_solimp", "contact_solimp"):
        _require(0 < sim[k] < 1, f"sim.{k}", sim[k], "0 < solimp < 1")
    _require(sim["crank_length"] < leg["l2"], "sim.crank_length", sim["crank_length"],
             f"0 < crank_length < l2 = {leg['l2']} m (the crank is parallel to the shank)")
    _require(sim["timestep"] <= plan["te"] / MIN_STEPS_PER_STANCE, "sim.timestep", sim["timestep"],
             f"0 < timestep <= te / {MIN_STEPS_PER_STANCE} = {plan['te'] / MIN_STEPS_PER_STANCE:g} s")
    for k in ("time_step", "stiffness", "stiction", "toe_radius"):
        _require(drake[k] > 0, f"drake.{k}", drake[k], f"{k} > 0")
    _require(drake["dissipation"] >= 0, "drake.dissipation", drake["dissipation"], "dissipation >= 0 s/m")
    _require(drake["time_step"] <= plan["te"] / MIN_STEPS_PER_STANCE, "drake.time_step", drake["time_step"],
             f"0 < time_step <= te / {MIN_STEPS_PER_STANCE} = {plan['te'] / MIN_STEPS_PER_STANCE:g} s")
    _require(plan["te"] <= MAX_STANCE_S, "plan.te", plan["te"], f"0 < te <= {MAX_STANCE_S} s (a stance)")
    _require(plan["Td"] <= MAX_STANCE_S, "plan.Td", plan["Td"], f"0 < Td <= {MAX_STANCE_S} s")
    _require(plan["n_samples"] <= MAX_SAMPLES, "plan.n_samples", plan["n_samples"], f"2 <= n_samples <= {MAX_SAMPLES}")
    _require(abs(plan["phi10_deg"]) < 180, "plan.phi10_deg", plan["phi10_deg"], "-180 < phi10_deg < 180")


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
                allowed = ", ".join(DEFAULTS[sec])
                raise ConfigError(f"unknown key '{sec}.{key}'; allowed keys in [{sec}]: {allowed}")
            if value is None and DEFAULTS[sec][key][0] is None:
                continue
            merged[sec][key] = _check_value(sec, key, value)
    leg = merged["leg"]
    derived = set()
    for i in (1, 2, 3):
        # Masses and lengths are checked before the derived slender-rod inertia uses them.
        for k in (f"m{i}", f"l{i}"):
            _require(leg[k] > 0, f"leg.{k}", leg[k], "a mass > 0 kg" if k[0] == "m" else "a length > 0 m")
        if leg[f"J{i}"] is None:
            leg[f"J{i}"] = leg[f"m{i}"] * leg[f"l{i}"] ** 2 / 12.0
            derived.add(f"leg.J{i}")
    _check_ranges(merged)
    return Params(**{sec: Section(sec, vals) for sec, vals in merged.items()}, derived=frozenset(derived))


def parse_set(item: str) -> tuple[str, str, Any]:
    """Parse one ``section.key=value`` override; the value is read as TOML, else as a string."""
    if "=" not in item or "." not in item.split("=", 1)[0]:
        raise ConfigError(f"--set {item!r}: malformed; allowed: section.key=value (e.g. leg.m=2.5)")
    lhs, rhs = item.split("=", 1)
    sec, key = lhs.strip().split(".", 1)
    rhs = rhs.strip()
    try:
        value = tomllib.loads(f"v = {rhs}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs  # a bare word such as `linear`
    return sec, key, value


def load_params(config: str | Path | None = None, sets: Iterable[str] = ()) -> Params:
    """Defaults, then the TOML file ``config`` (if given), then each ``--set`` override."""
    raw: dict[str, dict[str, Any]] = {}
    if config is not None:
        path = Path(config)
        if not path.is_file():
            raise ConfigError(f"config file '{path}' not found; allowed: a path to a TOML file")
        try:
            raw = tomllib.loads(path.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"config file '{path}' is not valid TOML: {exc}") from None
    for item in sets:
        sec, key, value = parse_set(item)
        if sec not in DEFAULTS:
            raise ConfigError(_unknown_section(sec))
        raw.setdefault(sec, {})
        if not isinstance(raw[sec], dict):
            raise ConfigError(f"[{sec}] in the config file is not a table")
        raw[sec][key] = value
    return _from_raw(raw)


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
