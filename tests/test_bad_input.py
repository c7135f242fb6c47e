"""Bad input found by an audit: each gets a clear message naming the key, the value and what is
allowed, before any work or file (expected texts typed from the rules in leglab/params.py)."""

import numpy as np
import pytest

from leglab.errors import ConfigError, PlanError
from leglab.params import default_params, load_params
from leglab.planner import plan_stance
from validate.__main__ import main as validate_main
from validate.grid import make_block


@pytest.mark.parametrize(
    "item, message",
    [
        ("sim.crank_length=0.5", "sim.crank_length = 0.5: out of range; allowed: 0 < crank_length < l2 = 0.17 m (the crank is parallel to the shank)"),
        ("sim.timestep=0.3", "sim.timestep = 0.3: out of range; allowed: 0 < timestep <= te / 20 = 0.01 s"),
        ("plan.te=100", "plan.te = 100.0: out of range; allowed: 0 < te <= 10.0 s (a stance)"),
        ("plan.n_samples=100000000", "plan.n_samples = 100000000: out of range; allowed: 2 <= n_samples <= 1000000"),
        ("plan.phi10_deg=1e6", "plan.phi10_deg = 1000000.0: out of range; allowed: -180 < phi10_deg < 180"),
    ],
)
def test_range_rules(item, message):
    with pytest.raises(ConfigError) as err:
        load_params(sets=[item])
    assert str(err.value) == message


def test_a_plan_needing_negative_stiffness_is_an_error():
    # s -> 0 makes Kv = pi^2 Mv / (Td^2 s^2) enormous while F0 grows as 1/s^2 too: hand check of
    # Eq. 8 gives phi1'' of order F0 / (A3 + M33), and the k that balances row 3 goes negative.
    with pytest.raises(PlanError, match=r"the plan needs a spring stiffness k = -.* N/m at t = .*; allowed: k > 0"):
        plan_stance(load_params(sets=["plan.s=1e-9"]))


def test_a_stiff_input_hits_the_solver_budget():
    from leglab.planner import MAX_RHS_CALLS

    with pytest.raises(PlanError, match=rf"phi1 ODE \(RK45\) needed more than {MAX_RHS_CALLS} evaluations"):
        plan_stance(load_params(sets=["plan.Td=1e-6"]))


def test_huge_grid_range_is_refused_before_it_is_built():
    with pytest.raises(ConfigError, match=r"values; allowed: at most 5000000 points"):
        make_block("b", default_params(), ["plan.dphi10=0:1e12:1e-9"])


def test_integer_grid_key():
    block = make_block("b", default_params(), ["plan.n_samples=201,401"])
    assert [g[0].plan.n_samples for g in block.groups()] == [201, 401]
    assert all(isinstance(g[0].plan.n_samples, int) for g in block.groups())


def test_unreachable_scheduler_writes_nothing(tmp_path, capsys):
    out = tmp_path / "sweep"
    rc = validate_main(["sweep", "--grid", "plan.phi10_deg=37", "--grid", "plan.dphi10=0", "--scheduler", "foo://bar",
                        "--out", str(out), "--quiet"])
    assert rc == 2
    assert "--scheduler 'foo://bar': cannot connect" in capsys.readouterr().err
    assert not out.exists()


def test_batch_verdicts_fail_non_positive_stiffness():
    from leglab.batch import plan_verdicts

    p = load_params(sets=["plan.s=1e-9"])
    v = plan_verdicts(p, np.deg2rad([37.0]), np.array([0.0]), np.linspace(0, p.plan.te, 51))
    assert not v["k_positive"][0] and not v["all_pass"][0]
