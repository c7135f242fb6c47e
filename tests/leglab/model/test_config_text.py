"""The parameter set as text, both ways: which keys a config file or ``--set`` gives (explicit_keys), the
resolved set written back as TOML (to_toml), and the nearest name offered for a name cut short.

Expected values: the documented rules (explicit_keys: a value equal to the default is not given; to_toml: TOML
that load_params reads back to the same values; a cut-short name gets the shortest allowed name it begins)
applied by hand to the defaults of leglab.model.defaults; TOML is read back by the standard library's
tomllib, an independent parser.
"""

from __future__ import annotations

import dataclasses
import tomllib

import pytest

from leglab.errors import ConfigError
from leglab.model.params import Section, default_params, explicit_keys, load_params, to_toml


def test_a_value_equal_to_the_default_is_not_given(tmp_path):
    """plan.Td = 0.14 s and sim.friction_update_steps = 1 are the defaults (Sec. 4.1; every step): not given."""
    assert explicit_keys(sets=["plan.Td=0.14", "sim.friction_update_steps=1"]) == set()
    assert explicit_keys(sets=["plan.Td=0.15"]) == {"plan.Td"}
    cfg = tmp_path / "config.toml"
    cfg.write_text("[plan]\nTd = 0.14\nmu_s = 0.7\n")
    assert explicit_keys(cfg) == {"plan.mu_s"}
    assert explicit_keys(cfg, ["plan.Td=0.2"]) == {"plan.mu_s", "plan.Td"}


def test_a_bool_is_not_an_integer_default():
    """TOML's true is a bool, not the count 1 (Python's True == 1 notwithstanding): given, so a command that
    would ignore the key refuses it rather than taking it as the default."""
    assert explicit_keys(sets=["sim.friction_update_steps=true"]) == {"sim.friction_update_steps"}
    assert explicit_keys(sets=["sim.noslip_iterations=false"]) == {"sim.noslip_iterations"}  # default 0


def test_to_toml_reads_back_to_the_same_parameters(tmp_path):
    """Every section and key, strings, an integer, a list and derived values: tomllib reads the text to the
    set's own values, and load_params reads the file to an equal set."""
    p = load_params(sets=["plan.formulation=printed", "spring.law=linear", "plan.n_samples=500",
                          "plan.phi2_coeffs_deg=[2000.0, -2000.0, 500.0, 20.0]", "leg.m1=0.3"])
    text = to_toml(p)
    assert tomllib.loads(text) == p.to_dict()
    cfg = tmp_path / "config.toml"
    cfg.write_text(text)
    assert load_params(cfg) == p


def test_to_toml_escapes_quotes_and_backslashes():
    """A string holding a quote and a backslash is a TOML basic string with both escaped: it reads back as is."""
    p = default_params()
    odd = 'a "quoted" \\ back\\slash'
    q = dataclasses.replace(p, sim=Section("sim", {**p.sim, "integrator": odd}))
    assert tomllib.loads(to_toml(q))["sim"]["integrator"] == odd


@pytest.mark.parametrize("item, near", [("plan.phi10=30", "plan.phi10_deg"), ("plan.phi1=30", "plan.phi10_deg"),
                                        ("leg.motor=1", "leg.motor_speed_max")])
def test_a_name_cut_short_gets_the_shortest_allowed_name_it_begins(item, near):
    """plan.phi10 begins only plan.phi10_deg (closer by letters: plan.dphi10, which it does not begin);
    leg.motor begins motor_torque_max and motor_speed_max, the shorter is offered."""
    with pytest.raises(ConfigError, match=rf"\(did you mean {near}\?\)"):
        load_params(sets=[item])


@pytest.mark.parametrize("item, near", [("plan.formulaton=printed", "plan.formulation"), ("sim.kpp=1", "sim.kp")])
def test_a_misspelt_name_gets_the_closest_name_of_its_section(item, near):
    """Not the start of any name: the closest by letters within the same section (one letter dropped or doubled)."""
    with pytest.raises(ConfigError, match=rf"\(did you mean {near}\?\)"):
        load_params(sets=[item])


def test_a_name_near_only_another_sections_key_gets_no_hint():
    """leg.mass: no [leg] key begins with it or is near it (plan.mu_s, sim.link_mass are other sections')."""
    with pytest.raises(ConfigError) as info:
        load_params(sets=["leg.mass=2"])
    assert "did you mean" not in str(info.value)
