"""Bad input found by an audit: each gets a clear message naming the key, the value and what is
allowed, before any work or file (expected texts typed from the rules in leglab/model/params.py)."""

import numpy as np
import pytest

from leglab.errors import ConfigError, PlanError
from leglab.model.defaults import RULES
from leglab.model.params import default_params, load_params
from leglab.stance.planner import plan_stance
from validate.__main__ import main as validate_main
from validate.sweep.grid import make_block


@pytest.mark.parametrize(
    "item, message",
    [
        ("sim.crank_length=0.5", "sim.crank_length = 0.5: out of range; allowed: 1 mm <= crank_length < l2 = 0.17 m (the crank is parallel to the shank)"),
        ("plan.te=0.1 sim.timestep=0.009", "sim.timestep = 0.009: out of range; allowed: 0 < timestep <= te / 20 = 0.005 s"),
        ("plan.te=100", "plan.te = 100.0: out of range; allowed: 0.01 <= te <= 10 s ("),
        ("plan.n_samples=100000000", "plan.n_samples = 100000000: out of range; allowed: 2 <= n_samples <= 1e+06 ("),
        ("plan.phi10_deg=1e6", "plan.phi10_deg = 1000000.0: out of range; allowed: -180 < phi10_deg < 180 deg ("),
    ],
)
def test_range_rules(item, message):
    with pytest.raises(ConfigError) as err:
        load_params(sets=item.split())
    assert str(err.value).startswith(message)


# The reproducers of extreme but finite values: each is refused up front, naming its key.
@pytest.mark.parametrize("item", [
    "leg.l1=1e308", "spring.l30=1e308", "plan.Td=1e-308", "plan.s=1e-308", "plan.s=1e308", "leg.g=0", "leg.m=1e-308",
    "sim.crank_length=1e-9", "sim.kv=1e308", "plan.mu_s=1e308", "sim.timestep=1e-308", "leg.J1=1e308", "plan.rtol=10",
    "plan.atol=1e308", "plan.n_samples=2", "leg.l3=1e6",
])
def test_extreme_values_are_refused(item):
    with pytest.raises(ConfigError, match=rf"^{item.split('=')[0]}"):
        load_params(sets=[item])


def _numeric_keys():
    return [(sec, key) for sec, rules in RULES.items() for key, rule in rules.items() if rule.kind in ("number", "integer")]


def _inside(rule, v: float) -> bool:
    """The key's own range as leglab/model/defaults.py RULES states it (bounds and whether each is open)."""
    lo = rule.lo is None or (v > rule.lo if rule.lo_open else v >= rule.lo)
    hi = rule.hi is None or (v < rule.hi if rule.hi_open else v <= rule.hi)
    return lo and hi


def _bounds_text(rule, key: str) -> str:
    lo = "" if rule.lo is None else f"{rule.lo:g} {'<' if rule.lo_open else '<='} "
    hi = "" if rule.hi is None else f" {'<' if rule.hi_open else '<='} {rule.hi:g}"
    return f"{lo}{key}{hi}"


# The cross-key rules a value inside its own range can still break (the README's "ls1 < l1"; a radius of
# gyration no longer than its link; the four-bar's crank shorter than the shank), with Table I's numbers:
# key -> (is the value refused, the allowed text the message must give).
_TABLE_I = default_params().leg
RELATION_ALLOWED = {
    **{f"leg.ls{i}": (lambda v, i=i: v >= getattr(_TABLE_I, f"l{i}"),
                      f"0 < ls{i} < l{i} = {getattr(_TABLE_I, f'l{i}')} m") for i in (1, 2, 3)},
    **{f"leg.J{i}": (lambda v, i=i: v > getattr(_TABLE_I, f"m{i}") * getattr(_TABLE_I, f"l{i}") ** 2,
                     (f"0 <= J{i} <= m{i} l{i}^2 = {getattr(_TABLE_I, f'm{i}') * getattr(_TABLE_I, f'l{i}') ** 2:.6g} "
                      "kg m^2 (a radius of gyration longer than the link is not a link)")) for i in (1, 2, 3)},
    "sim.crank_length": (lambda v: v >= _TABLE_I.l2,
                         f"1 mm <= crank_length < l2 = {_TABLE_I.l2} m (the crank is parallel to the shank)"),
}


def _expected_refusal(sec: str, key: str, value: str) -> str | None:
    """The one message (its text after the value) the rules give for ``sec.key = value``, or None if accepted."""
    rule, name, v = RULES[sec][key], f"{sec}.{key}", float(value)
    if rule.kind == "integer" and not value.lstrip("-").isdigit():  # "1e308" is TOML's float, not an integer
        return f"not an integer; allowed: an integer, {_bounds_text(rule, key)}"
    if not _inside(rule, v):
        return f"out of range; allowed: {_bounds_text(rule, key)}"  # then the unit and "(reason)"
    refused, allowed = RELATION_ALLOWED.get(name, (lambda v: False, ""))
    return f"out of range; allowed: {allowed}" if refused(v) else None


@pytest.mark.parametrize("sec, key", _numeric_keys())
@pytest.mark.parametrize("value", ["1e308", "-1e308", "1e-308", "-1e-308", "0"])
def test_every_numeric_key_at_extremes_is_refused_or_plans(sec, key, value):
    """Every kind of number at an extreme: exactly the error its rule gives (expected from RULES' bounds and
    reason and the cross-key rules above: the key, the value as given, what is allowed), or, inside every rule,
    accepted with a finite plan or a PlanError (never another exception, never a non-finite plan)."""
    expected, rule = _expected_refusal(sec, key, value), RULES[sec][key]
    if expected is not None:
        with pytest.raises(ConfigError) as err:
            load_params(sets=[f"{sec}.{key}={value}"])
        msg = str(err.value)
        head, _, rest = msg.partition(": ")
        assert head.startswith(f"{sec}.{key} = ") and float(head.split(" = ")[1]) == float(value), msg
        assert rest.startswith(expected), (msg, expected)
        if expected.startswith("out of range") and not _inside(rule, float(value)):
            assert rest.endswith(f"({rule.reason})"), msg
        return
    p = load_params(sets=[f"{sec}.{key}={value}"])
    assert getattr(getattr(p, sec), key) == float(value)
    try:
        stance = plan_stance(p)
    except PlanError:
        return
    for name, col in stance.columns().items():
        assert np.all(np.isfinite(col)), name


def test_a_plan_needing_negative_stiffness_is_an_error():
    # s = 0.1 (in range) makes Kv = pi^2 Mv / (Td^2 s^2) 100x its resonant value while F0 grows as
    # 1/s^2 too: the k that balances row 3 goes negative (hand check of Eq. 8).
    with pytest.raises(PlanError, match=r"the plan needs a spring stiffness k = -.* N/m at t = .*; allowed: k > 0"):
        plan_stance(load_params(sets=["plan.s=0.1"]))


def test_the_hip_below_the_ground_is_refused():
    # phi10 = 130 deg leans the thigh past horizontal: the hip is at z < 0 from t = 0.
    with pytest.raises(PlanError, match=r"the plan puts the hip below the ground \(z = -.* m at t = 0 s\)"):
        plan_stance(load_params(sets=["plan.phi10_deg=130"]))


def test_non_finite_outputs_are_refused():
    from leglab.stance import feasibility

    p = default_params()
    stance = plan_stance(p)
    stance.tau1[7] = np.inf  # as leg.J1 = 1e308 gave before the ranges
    assert feasibility.problems(p, stance).item().startswith("the plan's tau1 is not finite at t = ")
    with pytest.raises(PlanError, match="tau1 is not finite"):
        feasibility.check(p, stance)


def test_a_stiff_input_hits_the_solver_budget(monkeypatch):
    from leglab.stance import planner

    monkeypatch.setattr(planner, "MAX_RHS_CALLS", 50)  # a normal stance needs ~600
    with pytest.raises(PlanError, match=r"phi1 ODE \(RK45\) failed: more than 50 evaluations at t = "):
        plan_stance(default_params())


def test_plan_samples_follow_a_long_stance():
    # te = 2 s at the default Td, s: w0 = pi / (0.14 * 0.947) = 23.70 rad/s, so n >= 1 + 2 * 23.70 / 0.089 = 534
    p = load_params(sets=["plan.te=2", "sim.timestep=1e-3"])
    assert p.plan.n_samples == 534 and "plan.n_samples" in p.derived
    with pytest.raises(ConfigError, match=r"plan.n_samples = 401: out of range; allowed: n_samples >= 534"):
        load_params(sets=["plan.te=2", "sim.timestep=1e-3", "plan.n_samples=401"])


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
    from leglab.stance.grid import plan_verdicts

    p = load_params(sets=["plan.s=0.1", "plan.n_samples=600"])
    v = plan_verdicts(p, np.deg2rad([37.0]), np.array([0.0]), np.linspace(0, p.plan.te, 51))
    assert not v["k_positive"][0] and not v["all_pass"][0]
