"""The design search (leglab.design.space, leglab.stance.margins, leglab.design.search) and its command lines.

Expected values: Eq. 10 computed by hand from a plan's arrays (the predicates' definitions),
the one-stance planner (leglab.stance.planner.plan_stance) as the independent route for the batched
many-stance planner, and the touch-down state's closed form for the friction ratio at t = 0.
"""

import json

import numpy as np
import pytest

from leglab.__main__ import main as leglab_main
from leglab.design.search import Budget, search
from leglab.design.space import parse_space
from leglab.design.table3 import touchdown_ratio
from leglab.errors import ConfigError
from leglab.model.params import default_params, load_params
from leglab.stance import margins as mg
from leglab.stance.planner import plan_stance

TINY = Budget(sobol_log2=7, de_popsize=5, de_maxiter=2, local_maxfev=5, n_t=101, chunk=64)
TINY_ARGS = ["--sobol-log2", "7", "--de-popsize", "5", "--de-maxiter", "2", "--local-maxfev", "5"]


def test_margins_match_hand_computed_eq10():
    p = default_params()
    st = plan_stance(p)
    m = mg.stance_metrics(p, st, p.plan.mu_s)
    weight = (p.leg.m + p.leg.m1 + p.leg.m2 + p.leg.m3) * p.leg.g
    hand = {
        "friction": 0.6 - np.max(np.abs(st.Ff) / st.Fn),
        "height_return": (0.01 - abs(st.z[-1] - st.z[0])) / 0.01,
        "normal_force": np.min(st.Fn) / weight,
        "forward_velocity": np.min(st.dx) / 0.1,
    }
    for name, v in hand.items():
        assert m[f"margin_{name}"] == pytest.approx(v, rel=1e-12, abs=1e-12)
    assert m["margin"] == pytest.approx(min(hand.values()))
    assert str(m["binding"]) == min(hand, key=hand.get)
    # Each predicate's sign is Eq. 10's verdict (leglab.stance.eq10, the plan command's check).
    from leglab.stance.eq10 import evaluate_stance

    for name, r in evaluate_stance(st, p.plan.mu_s).items():
        assert r["pass"] == (m[f"margin_{name}"] > 0)


def test_many_stance_planner_matches_the_one_stance_planner():
    base = default_params()
    rows = [dict(phi10_deg=37.0, dphi10=0.0, Td=0.14, te=0.2, s=0.947, phi_m_deg=20.0, phi0_deg=0.0, dphi0=0.0),
            dict(phi10_deg=25.0, dphi10=0.8, Td=0.25, te=0.3, s=0.8, phi_m_deg=8.0, phi0_deg=1.5, dphi0=-0.3),
            dict(phi10_deg=20.0, dphi10=1.5, Td=0.31, te=0.34, s=0.6, phi_m_deg=3.0, phi0_deg=0.0, dphi0=0.0)]
    coeffs = np.array([[2124.4, -2082.2, 503.1346, 18.6], [2000.0, -2000.0, 500.0, 18.0], [2124.4, -2082.2, 503.1346, 18.6]]).T
    vals = {"phi10": np.deg2rad([r["phi10_deg"] for r in rows]), "dphi10": np.array([r["dphi10"] for r in rows]),
            "Td": np.array([r["Td"] for r in rows]), "te": np.array([r["te"] for r in rows]),
            "s": np.array([r["s"] for r in rows]), "phi_m": np.deg2rad([r["phi_m_deg"] for r in rows]),
            "phi0": np.deg2rad([r["phi0_deg"] for r in rows]), "dphi0": np.array([r["dphi0"] for r in rows]),
            "coeffs_deg": coeffs}
    many = mg.plan_many(base, vals, 51, rtol=1e-10, atol=1e-12)
    for i, r in enumerate(rows):
        p = base.replace(plan={**r, "phi2_coeffs_deg": coeffs[:, i].tolist()})
        one = plan_stance(p, t_eval=np.linspace(0.0, r["te"], 51))
        for name in ("Ff", "Fn", "z", "dx", "k", "tau1", "phi"):
            a, b = getattr(many, name)[i], getattr(one, name)
            np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-6 * np.abs(b).max(), err_msg=f"stance {i} {name}")


def test_touchdown_ratio_is_the_plans_first_sample():
    p = default_params().replace(plan={"phi10_deg": 41.0, "dphi10": -0.3, "Td": 0.2, "s": 0.7})
    st = plan_stance(p)
    assert touchdown_ratio(p, 41.0, -0.3) == pytest.approx(abs(st.Ff[0]) / st.Fn[0], rel=1e-10)
    # Independent of Td, s, phi_m (the forcing vanishes at t = 0)
    q = p.replace(plan={"Td": 0.3, "s": 0.55, "phi_m_deg": 5.0})
    assert touchdown_ratio(q, 41.0, -0.3) == pytest.approx(touchdown_ratio(p, 41.0, -0.3), rel=1e-12)


def test_search_is_reproducible_with_its_seed():
    sp = parse_space(default_params(), [])
    a, b = search(sp, "margin", 3, TINY), search(sp, "margin", 3, TINY)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.metrics["margin"], b.metrics["margin"])
    c = search(sp, "margin", 4, TINY)
    assert not np.array_equal(a.x[:10], c.x[:10])


def test_best_sets_reproduce_the_best_stance():
    sp = parse_space(default_params(), ["plan.te=0.2:0.35", "plan.mu_s=0.7"])
    r = search(sp, "margin", 0, TINY)
    sets = sp.sets(r.best_x)
    assert "plan.mu_s=0.7" in sets
    p = load_params(None, sets)
    st = plan_stance(p, t_eval=np.linspace(0.0, p.plan.te, TINY.n_t))
    m = mg.stance_metrics(p, st, p.plan.mu_s)
    for name in mg.PREDICATES:
        assert m[f"margin_{name}"] == pytest.approx(r.metrics[f"margin_{name}"][r.best_index], abs=1e-6)


@pytest.mark.parametrize("spec, words", [
    ("plan.foo=1:2", "unknown key"), ("plan.Td=0.3:0.2", "reversed"), ("plan.Td=0.2:0.2", "empty"),
    ("leg.m=1:3", "cannot vary"), ("plan.n_samples=10:20", "cannot vary"), ("plan.s=0.9:1.2", "resonance"),
    ("plan.Td=-1:0.2", "rejected"), ("plan.phi2_coeffs_deg[7]=1:2", "coefficients"), ("plan.Td", "malformed"),
])
def test_bad_space_specs(spec, words):
    with pytest.raises(ConfigError, match=words):
        parse_space(default_params(), [spec])


def test_l30_axis_needs_the_torsional_law():
    with pytest.raises(ConfigError, match="torsional"):
        parse_space(default_params().replace(spring={"law": "linear"}), ["spring.l30=0.02:0.04"])


def test_bad_spec_cli_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "d"
    assert leglab_main(["design", "--space", "plan.Td=0.3:0.2", "--out", str(out)]) == 2
    assert "reversed" in capsys.readouterr().err
    assert not out.exists()


def test_nothing_feasible_writes_region_and_says_what_binds(tmp_path, capsys):
    out = tmp_path / "d"
    rc = leglab_main(["design", *TINY_ARGS, "--space", "plan.mu_s=0.05", "--out", str(out), "--quiet"])
    assert rc == 1
    assert "no feasible stance" in capsys.readouterr().err
    doc = json.loads((out / "design.json").read_text())
    assert doc["n_feasible"] == 0 and doc["feasible_fraction"] == 0.0
    assert doc["binding_counts_infeasible"].get("friction", 0) > 0
    assert (out / "region.csv").read_text().count("\n") > 100
    assert "No stance in this space meets Eq. 10" in (out / "design.md").read_text()


def test_a_failed_search_leaves_no_folder_and_a_foreign_out_is_refused(tmp_path, capsys, monkeypatch):
    from leglab.design import search as design

    out = tmp_path / "d"

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(design, "search", boom)
    assert leglab_main(["design", *TINY_ARGS, "--out", str(out), "--quiet"]) == 130  # interrupted
    assert not out.exists()  # the output folder appears only with a complete run
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert leglab_main(["design", *TINY_ARGS, "--out", str(other), "--quiet"]) == 2
    assert "not empty" in capsys.readouterr().err and (other / "notes.txt").read_text() == "mine"
