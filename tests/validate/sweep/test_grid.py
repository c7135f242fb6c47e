"""Sweep grid specs: parsing and the errors bad specs get before any work starts."""

import numpy as np
import pytest

from leglab.errors import ConfigError
from leglab.model.params import default_params
from validate.sweep.grid import default_blocks, make_block, parse_axis


def test_range_is_inclusive_and_counted_by_hand():
    # -1.5..1.5 step 0.01 has (1.5 - -1.5)/0.01 + 1 = 301 values (Table III's dphi10 grid).
    axis = parse_axis("plan.dphi10=-1.5:1.5:0.01")
    assert axis.values.size == 301
    assert axis.values[0] == -1.5 and axis.values[-1] == pytest.approx(1.5)


def test_list_axis():
    assert parse_axis("plan.phi10_deg=37, 40,47").values.tolist() == [37.0, 40.0, 47.0]


def test_default_blocks_are_table3():
    blocks = default_blocks(default_params())
    assert [b.name for b in blocks] == ["Td0.14", "Td0.15"]
    assert blocks[0].size == 11 * 301
    assert (blocks[1].base.plan.Td, blocks[1].base.plan.te, blocks[1].base.plan.s) == (0.15, 0.21, 0.924)


def test_groups_split_non_batched_axes():
    block = make_block("b", default_params(), ["plan.phi10_deg=37:39:1", "plan.s=0.9,0.95", "plan.dphi10=0,0.1"])
    groups = block.groups()
    assert len(groups) == 2
    assert [g[0].plan.s for g in groups] == [0.9, 0.95]
    assert all(g[1].size == 6 for g in groups)


@pytest.mark.parametrize(
    "spec, message",
    [
        ("plan.dphi10=1:0:0.1", "--grid 'plan.dphi10=1:0:0.1': empty range (STOP 0.0 < START 1.0); allowed: STOP >= START"),
        ("plan.dphi10=0:1:0", "--grid 'plan.dphi10=0:1:0': step = 0.0; allowed: step > 0"),
        ("plan.dphi10=0:1:-0.1", "--grid 'plan.dphi10=0:1:-0.1': step = -0.1; allowed: step > 0"),
        ("plan.dphi10=", "--grid 'plan.dphi10=': empty list; allowed: one value or more"),
        ("plan.dphi10=a:1:0.1", "--grid 'plan.dphi10=a:1:0.1': 'a' is not a number; allowed: START:STOP:STEP or V1,V2,..."),
        ("plan.dphi10=0:nan:0.1", "--grid 'plan.dphi10=0:nan:0.1': 'nan' is not finite; allowed: finite numbers"),
        ("plan.formulation=1", "--grid 'plan.formulation=1': 'plan.formulation' is not a numeric parameter; allowed: numeric keys"),
        ("plan.dphi10", "--grid 'plan.dphi10': malformed; allowed: section.key=START:STOP:STEP or section.key=V1,V2,..."),
    ],
)
def test_bad_specs(spec, message):
    with pytest.raises(ConfigError) as err:
        make_block("b", default_params(), [spec])
    assert str(err.value) == message


def test_unknown_key_lists_allowed():
    with pytest.raises(ConfigError, match=r"unknown key 'plan.nope'; allowed: .*plan.dphi10"):
        parse_axis("plan.nope=1")


def test_grid_values_checked_against_parameter_rules():
    with pytest.raises(ConfigError, match="resonance"):
        make_block("b", default_params(), ["plan.s=0.9,1.0"])
    with pytest.raises(ConfigError, match=r"plan.Td = -0.1: out of range"):
        make_block("b", default_params(), ["plan.Td=-0.1:0.1:0.1"])


def test_duplicate_key_rejected():
    with pytest.raises(ConfigError, match="given twice"):
        make_block("b", default_params(), ["plan.s=0.9", "plan.s=0.8"])


def test_batch_keys_meshgrid_order():
    block = make_block("b", default_params(), ["plan.phi10_deg=37,38", "plan.dphi10=0,0.5,1"])
    (_, phi10, dphi10), = block.groups()
    assert np.allclose(phi10, [37, 37, 37, 38, 38, 38]) and np.allclose(dphi10, [0, 0.5, 1] * 2)
