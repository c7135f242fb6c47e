"""The paper reproduction: Table II cells, the 3.3 deg amplitude, the phi(te) = 0 rule, the l30 fit,
and a (reduced-grid) ``reproduce`` run writing its files.

Expected values are the paper's printed numbers, typed in here from the paper (not taken from
leglab.tables, which holds its own copy).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from leglab import deflection, planner, tables
from leglab.defaults import DEFAULTS
from leglab.params import default_params

# Table II of the paper: Kv for Td = 0.14..0.28 s (rows) and t1 = te - Td = 0..0.06 s (columns).
PAPER_TD = np.array([0.14, 0.15, 0.16, 0.17, 0.18, 0.19, 0.20, 0.21, 0.22, 0.23, 0.24, 0.25, 0.26, 0.27, 0.28])
PAPER_T2 = np.array([
    [129.986, 100.725, 78.843, 62.861, 50.776, 41.868, 36.236],
    [113.232, 87.743, 68.681, 54.758, 44.231, 36.472, 31.565],
    [99.520, 77.118, 60.365, 48.128, 38.875, 32.055, 27.743],
    [88.156, 68.312, 53.472, 42.632, 34.436, 28.395, 24.575],
    [78.633, 60.933, 47.695, 38.027, 30.716, 25.328, 21.920],
    [70.574, 54.687, 42.807, 34.129, 27.568, 22.732, 19.674],
    [63.693, 49.355, 38.633, 30.802, 24.880, 20.515, 17.755],
    [57.771, 44.767, 35.042, 27.938, 22.567, 18.608, 16.105],
    [52.639, 40.790, 31.928, 25.456, 20.562, 16.955, 14.674],
    [48.161, 37.320, 29.212, 23.290, 18.813, 15.513, 13.426],
    [44.231, 34.275, 26.829, 21.390, 17.278, 14.247, 12.330],
    [40.764, 31.587, 24.725, 19.713, 15.923, 13.130, 11.363],
    [37.688, 29.204, 22.860, 18.226, 14.722, 12.139, 10.506],
    [34.948, 27.081, 21.198, 16.901, 13.652, 11.257, 9.742],
    [32.496, 25.181, 19.711, 15.715, 12.694, 10.467, 9.059],
])
# The reproduction rule (reproduce.md): one s per t1 column, the same for every Td.
S_COLUMN = np.array([0.500, 0.568, 0.642, 0.719, 0.800, 0.881, 0.947])
# Errors reported in reproduce.md (rule a: fitted Mv 0.0041 %; rule b: printed Mv 0.2226 %).
TOL_FITTED_MV = 5e-5
TOL_PRINTED_MV = 2.5e-3


def _kv(mv):
    return np.pi**2 * mv / (PAPER_TD[:, None] ** 2 * S_COLUMN[None, :] ** 2)


def test_table2_copy_matches_paper():
    np.testing.assert_array_equal(tables.TABLE2_KV, PAPER_T2)
    np.testing.assert_allclose(tables.TABLE2_TD, PAPER_TD)


def test_table2_implied_s_is_one_per_column():
    fit = tables.table2_fit()
    np.testing.assert_allclose(fit["s_column"], S_COLUMN, atol=1e-12)
    assert fit["s_column_spread"].max() < 3e-5  # the same s for every Td of a column


def test_table2_fitted_mv_cells():
    mv = tables.table2_fit()["Mv"]
    assert mv == pytest.approx(0.0645345, rel=1e-5)
    assert np.max(np.abs(_kv(mv) / PAPER_T2 - 1)) < TOL_FITTED_MV


def test_table2_printed_mv_cells():
    mv = planner.generalized_mass(default_params().replace(plan={"formulation": "printed"}))
    assert mv == pytest.approx(0.064393, rel=1e-5)
    assert np.max(np.abs(_kv(mv) / PAPER_T2 - 1)) < TOL_PRINTED_MV


def test_table2_consistent_mv_is_half():
    mv = planner.generalized_mass(default_params().replace(plan={"formulation": "consistent"}))
    leg = default_params().leg
    m33 = leg.J3 + (leg.m + leg.m1 + leg.m2) * leg.l3**2 + leg.m3 * (leg.l3 - leg.ls3) ** 2
    assert mv == pytest.approx(m33, rel=1e-12)
    err = _kv(mv) / PAPER_T2 - 1
    assert np.all(np.abs(err + 0.502) < 0.001)


def test_zero_return_rule_gives_half_at_t1_zero():
    # phi(Td) = -phi_m s sin(pi/s) = 0 -> s = 1/2 (smallest root with at most one free cycle).
    for td in (0.14, 0.2, 0.28):
        s = tables.s_zero_return(td, td)
        assert s == pytest.approx(0.5, abs=1e-9)
        assert deflection.deflection(td, 0.349, td, s) == pytest.approx(0.0, abs=1e-12)


def test_zero_return_rule_differs_from_table_at_t1_positive():
    # The stated rule depends on Td; the table's s does not (and leaves phi(te) != 0).
    s14 = tables.s_zero_return(0.14, 0.20)
    s28 = tables.s_zero_return(0.28, 0.34)
    assert abs(s14 - 0.947) > 0.04 and abs(s28 - 0.947) > 0.2
    assert tables.phi_at_te_deg(0.14, 0.20, 0.947, 20.0) == pytest.approx(-0.565, abs=5e-4)


def test_deflection_amplitude_is_3_3_deg():
    st = planner.plan_stance(default_params())
    amp = np.rad2deg(np.max(np.abs(st.phi)))
    assert round(amp, 1) == 3.3
    assert amp == pytest.approx(3.326, abs=5e-4)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    from leglab.reproduce import reproduce

    out = tmp_path_factory.mktemp("reproduce")
    report = reproduce(out, quick=True)
    return out, report


def test_reproduce_writes_its_files(quick_run):
    out, report = quick_run
    for name in ("reproduce.json", "reproduce.md", "table2.csv", "table3.csv", "sec32.csv", "fig2_deflection.png",
                 "fig4_phi10_dynamics.png", "fig5_phi10_drive.png", "fig6_dphi10_dynamics.png", "fig7_dphi10_drive.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    data = json.loads((out / "reproduce.json").read_text())
    assert len(data["table2"]["cells"]) == 105
    assert {"id", "paper", "ours", "formulation", "verdict"} <= set(data["claims"][0])
    assert not any(p.name.startswith(".staging") for p in out.iterdir())
    assert "Table II" in (out / "reproduce.md").read_text()


def test_default_l30_is_the_consistent_fit(quick_run):
    _, report = quick_run
    fits = report["l30_fit"]
    assert fits["consistent"]["k_scaling_exponent"] == pytest.approx(2.0, abs=1e-6)
    assert DEFAULTS["spring"]["l30"][0] == float(f"{fits['consistent']['l30']:.4g}")
    # Sec. 4.3 ranges within a few percent at the fitted l30 (27.24-30.24, 27.47-30.65 kN/m).
    for f in ("printed", "consistent"):
        for r, paper in zip(fits[f]["ranges"], ([27240.0, 30240.0], [27470.0, 30650.0])):
            assert r["paper"] == paper
            np.testing.assert_allclose(r["ours"], paper, rtol=0.03)
