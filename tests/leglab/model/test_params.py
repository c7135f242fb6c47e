"""Tests for leglab.model.params: defaults from the paper, TOML + --set precedence, and the exact
message of every rejected input (the key, the value and what is allowed).

Expected defaults are typed in from the paper: Table I and the Sec. 4.1 unified parameters,
Eq. 11's coefficients; J_i = m_i l_i^2 / 12 (slender rods, the documented assumption).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from leglab.errors import ConfigError, LeglabError
from leglab.model.params import default_params, load_params, parse_set

LEG_KEYS = "m, m1, m2, m3, l1, l2, l3, ls1, ls2, ls3, J1, J2, J3, g, motor_torque_max, motor_speed_max"


def _error(*sets, config=None) -> str:
    with pytest.raises(ConfigError) as info:
        load_params(config, list(sets))
    return str(info.value)


# ----------------------------------------------------------------------------- defaults


def test_defaults_are_table1_and_sec41():
    p = default_params()
    table1 = {"m": 2.2, "m1": 0.165, "m2": 0.4, "m3": 0.078, "l1": 0.145, "l2": 0.17, "l3": 0.107,
              "ls1": 0.04, "ls2": 0.09, "ls3": 0.035, "g": 9.81}
    for key, value in table1.items():
        assert p.leg[key] == value, key
    plan = p.plan
    assert (plan.formulation, plan.Td, plan.te, plan.s, plan.phi_m_deg, plan.mu_s) == ("consistent", 0.14, 0.2, 0.947, 20.0, 0.6)
    assert (plan.phi10_deg, plan.dphi10) == (37.0, 0.0)
    assert plan.phi2_coeffs_deg == [2124.4, -2082.2, 503.1346, 18.6]
    assert p.spring.law == "torsional"
    assert p.total_mass == pytest.approx(2.2 + 0.165 + 0.4 + 0.078, rel=1e-15)


def test_default_inertias_are_slender_rods():
    leg = default_params().leg
    assert leg.J1 == pytest.approx(0.165 * 0.145**2 / 12, rel=1e-15)
    assert leg.J2 == pytest.approx(0.4 * 0.17**2 / 12, rel=1e-15)
    assert leg.J3 == pytest.approx(0.078 * 0.107**2 / 12, rel=1e-15)


def test_inertia_default_follows_overridden_mass_and_length():
    leg = load_params(sets=["leg.m1=0.3", "leg.l3=0.12"]).leg
    assert leg.J1 == pytest.approx(0.3 * 0.145**2 / 12, rel=1e-15)
    assert leg.J3 == pytest.approx(0.078 * 0.12**2 / 12, rel=1e-15)
    assert leg.J2 == pytest.approx(0.4 * 0.17**2 / 12, rel=1e-15)
    # an explicit inertia wins over the derived one
    assert load_params(sets=["leg.m1=0.3", "leg.J1=0.002"]).leg.J1 == 0.002


def test_inertia_default_follows_mass_from_toml_file(tmp_path):
    cfg = tmp_path / "p.toml"
    cfg.write_text("[leg]\nm2 = 0.5\n")
    assert load_params(cfg).leg.J2 == pytest.approx(0.5 * 0.17**2 / 12, rel=1e-15)


def test_toml_file_then_set_precedence(tmp_path):
    cfg = tmp_path / "p.toml"
    cfg.write_text('[leg]\nm = 3.0\nl1 = 0.15\n\n[plan]\nformulation = "printed"\ns = 0.9\n\n[spring]\nlaw = "linear"\n')
    p = load_params(cfg, ["leg.m=4.0", "plan.s=0.8"])
    assert p.leg.m == 4.0  # --set beats the file
    assert p.plan.s == 0.8
    assert p.leg.l1 == 0.15  # the file beats the defaults
    assert p.plan.formulation == "printed" and p.spring.law == "linear"
    assert p.leg.m1 == 0.165 and p.plan.Td == 0.14  # untouched keys keep their defaults
    # later --set wins over an earlier one
    assert load_params(sets=["leg.m=2.0", "leg.m=2.5"]).leg.m == 2.5


def test_set_values_are_read_as_toml():
    assert parse_set("leg.m=2.5") == ("leg", "m", 2.5)
    assert parse_set("plan.formulation=printed") == ("plan", "formulation", "printed")
    assert parse_set('spring.law="linear"') == ("spring", "law", "linear")
    assert parse_set("plan.phi2_coeffs_deg=[1, 2, 3]") == ("plan", "phi2_coeffs_deg", [1, 2, 3])
    assert load_params(sets=["plan.Td=1"]).plan.Td == 1.0  # integers are numbers too
    assert load_params(sets=["plan.phi2_coeffs_deg=[1, 2.5]"]).plan.phi2_coeffs_deg == [1.0, 2.5]


def test_replace_revalidates():
    p = default_params()
    assert p.replace(plan={"s": 0.9}).plan.s == 0.9
    assert p.plan.s == 0.947  # the original is unchanged
    with pytest.raises(ConfigError) as info:
        p.replace(plan={"s": 1.0})
    assert str(info.value) == "plan.s = 1.0: resonance (Eq. 9 divides by 1 - s^2); allowed: 0.1 <= s <= 10 and s != 1"
    with pytest.raises(ConfigError) as info:
        p.replace(legs={"m": 1.0})
    assert str(info.value) == "unknown section [legs]; allowed sections: leg, spring, plan, sim, stride, control, drake (did you mean leg?)"


def test_to_dict_roundtrips_through_load(tmp_path):
    p = load_params(sets=["leg.m1=0.3", "plan.formulation=printed"])
    d = p.to_dict()
    assert set(d) == {"leg", "spring", "plan", "sim", "stride", "control", "drake"}
    d["plan"]["phi2_coeffs_deg"].append(0.0)  # a copy: the params are not changed through it
    assert p.plan.phi2_coeffs_deg == [2124.4, -2082.2, 503.1346, 18.6]


def test_config_error_is_a_leglab_error():
    assert issubclass(ConfigError, LeglabError)


# ----------------------------------------------------------------------------- bad input


def test_unknown_key():
    assert _error("leg.mass=2") == f"unknown key 'leg.mass'; allowed keys in [leg]: {LEG_KEYS}"


def test_unknown_key_in_file(tmp_path):
    cfg = tmp_path / "p.toml"
    cfg.write_text("[spring]\nk = 3\n")
    assert _error(config=cfg) == f"config file '{cfg}': unknown key 'spring.k'; allowed keys in [spring]: l30, law, damping, k_min, k_max"


def test_unknown_section():
    assert _error("legs.m=2") == "unknown section [legs]; allowed sections: leg, spring, plan, sim, stride, control, drake (did you mean leg?)"


def test_unknown_section_in_file(tmp_path):
    cfg = tmp_path / "p.toml"
    cfg.write_text("[robot]\nm = 3\n")
    assert _error(config=cfg) == f"config file '{cfg}': unknown section [robot]; allowed sections: leg, spring, plan, sim, stride, control, drake"


def test_section_that_is_not_a_table(tmp_path):
    cfg = tmp_path / "p.toml"
    cfg.write_text("leg = 3\n")
    assert _error(config=cfg) == f"config file '{cfg}': [leg] = 3: not a table; allowed: a TOML table of keys"


@pytest.mark.parametrize("item, message", [
    ("leg.m=abc", "leg.m = 'abc': not a number; allowed: a finite number"),
    ("leg.m=true", "leg.m = True: not a number; allowed: a finite number"),
    ('leg.l1="0.1"', "leg.l1 = '0.1': not a number; allowed: a finite number"),
    ("leg.m=nan", "leg.m = nan: not finite; allowed: a finite number"),
    ("plan.Td=inf", "plan.Td = inf: not finite; allowed: a finite number"),
    ("plan.te=-inf", "plan.te = -inf: not finite; allowed: a finite number"),
    ("plan.phi2_coeffs_deg=[1, nan]", "plan.phi2_coeffs_deg[1] = nan: not finite; allowed: a finite number"),
    ("plan.phi2_coeffs_deg=3", "plan.phi2_coeffs_deg = 3: not a list; allowed: a non-empty list of numbers"),
])
def test_non_numeric_and_non_finite(item, message):
    assert _error(item) == message


@pytest.mark.parametrize("item, message", [
    ("leg.m=0", "leg.m = 0.0: out of range; allowed: 0.0001 <= m <= 1000 kg ("),
    ("leg.m1=-0.1", "leg.m1 = -0.1: out of range; allowed: 0.0001 <= m1 <= 1000 kg ("),
    ("leg.m2=0", "leg.m2 = 0.0: out of range; allowed: 0.0001 <= m2 <= 1000 kg ("),
    ("leg.m3=-1", "leg.m3 = -1.0: out of range; allowed: 0.0001 <= m3 <= 1000 kg ("),
])
def test_mass_not_positive(item, message):
    assert _error(item).startswith(message)  # then the rule's reason


@pytest.mark.parametrize("item, message", [
    ("leg.l1=0", "leg.l1 = 0.0: out of range; allowed: 0.001 <= l1 <= 10 m ("),
    ("leg.l2=-0.17", "leg.l2 = -0.17: out of range; allowed: 0.001 <= l2 <= 10 m ("),
    ("leg.l3=0", "leg.l3 = 0.0: out of range; allowed: 0.001 <= l3 <= 10 m ("),
    ("spring.l30=0", "spring.l30 = 0.0: out of range; allowed: 0.0001 <= l30 <= 1 m ("),
])
def test_length_not_positive(item, message):
    assert _error(item).startswith(message)  # then the rule's reason


@pytest.mark.parametrize("item, message", [
    ("leg.ls1=0", "leg.ls1 = 0.0: out of range; allowed: 0 < ls1 m ("),
    ("leg.ls1=0.145", "leg.ls1 = 0.145: out of range; allowed: 0 < ls1 < l1 = 0.145 m"),
    ("leg.ls2=0.2", "leg.ls2 = 0.2: out of range; allowed: 0 < ls2 < l2 = 0.17 m"),
    ("leg.ls3=-0.01", "leg.ls3 = -0.01: out of range; allowed: 0 < ls3 m ("),
])
def test_com_outside_segment(item, message):
    assert _error(item).startswith(message)  # then the rule's reason


def test_com_limit_follows_overridden_length():
    assert _error("leg.l2=0.08") == "leg.ls2 = 0.09: out of range; allowed: 0 < ls2 < l2 = 0.08 m"


def test_inertia_negative():
    assert _error("leg.J2=-0.001").startswith("leg.J2 = -0.001: out of range; allowed: 0 <= J2 kg m^2 (")
    assert load_params(sets=["leg.J2=0"]).leg.J2 == 0.0  # zero is allowed


@pytest.mark.parametrize("item, message", [
    ("plan.s=0", "plan.s = 0.0: out of range; allowed: 0.1 <= s <= 10 ("),
    ("plan.s=-0.9", "plan.s = -0.9: out of range; allowed: 0.1 <= s <= 10 ("),
    ("plan.s=1", "plan.s = 1.0: resonance (Eq. 9 divides by 1 - s^2); allowed: 0.1 <= s <= 10 and s != 1"),
    ("plan.s=1.0", "plan.s = 1.0: resonance (Eq. 9 divides by 1 - s^2); allowed: 0.1 <= s <= 10 and s != 1"),
    ("plan.Td=0", "plan.Td = 0.0: out of range; allowed: 0.01 <= Td <= 10 s ("),
    ("plan.Td=-0.14", "plan.Td = -0.14: out of range; allowed: 0.01 <= Td <= 10 s ("),
    ("plan.te=0", "plan.te = 0.0: out of range; allowed: 0.01 <= te <= 10 s ("),
    ("plan.mu_s=0", "plan.mu_s = 0.0: out of range; allowed: 0 < mu_s <= 5 ("),
    ("plan.mu_s=-0.6", "plan.mu_s = -0.6: out of range; allowed: 0 < mu_s <= 5 ("),
])
def test_plan_ranges(item, message):
    assert _error(item).startswith(message)  # then the rule's reason


def test_s_above_one_is_allowed():
    assert load_params(sets=["plan.s=1.05"]).plan.s == 1.05


@pytest.mark.parametrize("item, message", [
    ("plan.formulation=paper", "plan.formulation = 'paper': unknown option; allowed: consistent, printed"),
    ("spring.law=helical", "spring.law = 'helical': unknown option; allowed: torsional, linear"),
    ("spring.law=3", "spring.law = 3: unknown option; allowed: torsional, linear"),
])
def test_unknown_option(item, message):
    assert _error(item) == message


@pytest.mark.parametrize("item", ["leg.m", "m=2", "=2", "leg.m2.5"])
def test_malformed_set(item):
    assert _error(item) == f"--set {item!r}: malformed; allowed: section.key=value (e.g. leg.m=2.5)"


def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    assert _error(config=path) == f"config file '{path}' not found; allowed: a path to a UTF-8 TOML file"


def test_directory_is_not_a_config_file(tmp_path):
    assert _error(config=tmp_path) == f"config file '{tmp_path}' is a folder, not a file; allowed: a path to a UTF-8 TOML file"


@pytest.mark.parametrize("text", ["[leg\nm = 2\n", "[leg]\nm = \n", "[leg]\nm = 2\nm = 3\n"])
def test_malformed_toml(tmp_path, text):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    with pytest.raises(tomllib.TOMLDecodeError) as parser_error:  # the parser's own words, independently
        tomllib.loads(text)
    assert _error(config=cfg) == f"config file '{cfg}' is not valid TOML: {parser_error.value}"


def test_file_that_is_not_text(tmp_path):
    cfg = tmp_path / "bin.toml"
    cfg.write_bytes(b"\xff\xfe\x00[leg]")
    assert _error(config=cfg).startswith(f"config file '{cfg}' is not UTF-8 text (byte 0: ")


def test_every_key_has_a_rule():
    """Every default has its range rule beside it (leglab/model/defaults.py, RULES: how to add one is written there)."""
    from leglab.model.defaults import DEFAULTS, RULES

    missing = [f"{sec}.{key}" for sec, keys in DEFAULTS.items() for key in keys if key not in RULES.get(sec, {})]
    assert not missing, f"add a rule to leglab.model.defaults.RULES for: {', '.join(missing)}"
    extra = [f"{sec}.{key}" for sec, rules in RULES.items() for key in rules if key not in DEFAULTS.get(sec, {})]
    assert not extra, f"rules without a default: {', '.join(extra)}"
    for sec, keys in DEFAULTS.items():  # each default obeys its own rule
        for key, (value, _) in keys.items():
            rule = RULES[sec][key]
            if rule.kind == "choice":
                assert value in rule.choices, (sec, key)
            elif value is not None and rule.kind != "numbers":
                assert (rule.lo is None or value >= rule.lo) and (rule.hi is None or value <= rule.hi), (sec, key)


@pytest.mark.parametrize("make, says", [
    (lambda d: d, "is a folder, not a file"),
    (lambda d: Path("/dev/null"), "is not a regular file (a device, pipe or socket)"),
    (lambda d: (d / "bom.toml", (d / "bom.toml").write_bytes(b"\xef\xbb\xbf[leg]\nm = 2.0\n"))[0],
     "starts with a UTF-8 byte-order mark (BOM), which TOML does not allow"),
    (lambda d: (d / "e.toml", (d / "e.toml").write_text("[plan]\nphi2_coeffs_deg = []\n"))[0],
     ": plan.phi2_coeffs_deg = []: an empty list; allowed: a non-empty list of numbers"),
])
def test_config_messages_say_what_the_file_is(tmp_path, make, says):
    path = make(tmp_path)
    msg = _error(config=path)
    assert msg.startswith(f"config file '{path}'") and says in msg
