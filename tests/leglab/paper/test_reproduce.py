"""The paper reproduction: Table II cells, the 3.3 deg amplitude, the phi(te) = 0 rule, the l30 fit,
and a (reduced-grid) ``reproduce`` run writing its files.

Expected values are the paper's printed numbers (Tables I-III, Sec. 4.1, 4.3), typed in here from
the paper (not taken from leglab.paper.tables, which holds its own copy), and what follows from them by
hand: the fitted Mv (s = 1/2 at t1 = 0), the s of each t1 column (s = pi sqrt(Mv / Kv) / Td), Mv of
either formulation from Table I, phi(te) of Eq. 9 in closed form. Tolerances follow from the
table's 3-decimal rounding (module constants below), the amplitude's from its 2 printed digits;
the l30 fit is checked to be the minimum of its residual.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from leglab.model.defaults import DEFAULTS
from leglab.model.params import default_params
from leglab.paper import tables
from leglab.stance import deflection, planner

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
# Table I of the paper (kg, m): rack m; thigh, shank, foot (m_i, l_i, ls_i). J3 is not given:
# the slender rod m3 l3^2 / 12 (leglab/model/defaults.py states the same assumption).
TABLE1 = {"m": 2.2, "m1": 0.165, "m2": 0.4, "m3": 0.078, "l1": 0.145, "l2": 0.17, "l3": 0.107,
          "ls1": 0.04, "ls2": 0.09, "ls3": 0.035}
PAPER_S_T1_006 = 0.947  # Table III (Td 0.14 s, te 0.2 s: t1 = 0.06 s, the last column)
PAPER_AMPLITUDE_DEG = 3.3  # Sec. 4.1, printed with 2 significant digits: +-0.05 deg

# Derivations from the paper's cells (Kv = pi^2 Mv / (Td^2 s^2)):
# t1 = 0: phi(te = Td) = -phi_m s sin(pi / s) = 0 => s = 1/2, so each t1 = 0 cell gives
# Mv = Kv Td^2 / (4 pi^2); their mean is the fitted Mv.
S_T1_0 = 0.5
MV_FIT = float(np.mean(PAPER_T2[:, 0] * PAPER_TD**2) / (4 * np.pi**2))
# Every other cell then implies s = pi sqrt(Mv / Kv) / Td; the reproduction rule is one s per t1
# column, rounded to 3 digits as the paper prints s (0.947).
S_IMPLIED = np.pi * np.sqrt(MV_FIT / PAPER_T2) / PAPER_TD[:, None]
S_COLUMN = np.round(S_IMPLIED.mean(axis=0), 3)
# Rounding bounds. Each cell is printed to 3 decimals: relative error <= 0.0005 / Kv. The fitted
# Mv averages the t1 = 0 column: relative error <= max(0.0005 / Kv) over that column. Kv from
# (Mv, s) exact, so a cell recomputed with the fitted Mv and the paper's s is off by at most
# CELL_BOUND (first order; the second-order terms are ~1e-9).
CELL_REL = 0.0005 / PAPER_T2
MV_REL = float(CELL_REL[:, 0].max())
CELL_BOUND = CELL_REL + MV_REL
# s ~ (Mv / Kv)^(1/2): an implied s is within s (CELL_REL + MV_REL) / 2 of the column's true s,
# the mean of a column too; the spread (std) within a column is at most s max(CELL_REL) / 2
# (Mv is common to the column).
S_BOUND = S_IMPLIED.mean(axis=0) * (CELL_REL.max(axis=0) + MV_REL) / 2
S_SPREAD_BOUND = S_IMPLIED.mean(axis=0) * CELL_REL.max(axis=0) / 2


def _table1_mv(formulation: str) -> float:
    """Mv by hand: consistent M33 = J3 + (m + m1 + m2) l3^2 + m3 (l3 - ls3)^2 (Eq. 2, 2 J33); the
    printed formulation adds l3 ((m + m1 + m2) l3 + m3 (l3 - ls3)) (Eq. 5's row 3, centroid theorem)."""
    t = TABLE1
    upper = t["m"] + t["m1"] + t["m2"]
    j3 = t["m3"] * t["l3"] ** 2 / 12
    m33 = j3 + upper * t["l3"] ** 2 + t["m3"] * (t["l3"] - t["ls3"]) ** 2
    if formulation == "consistent":
        return m33
    return m33 + t["l3"] * (upper * t["l3"] + t["m3"] * (t["l3"] - t["ls3"]))


def _kv(mv):
    return np.pi**2 * mv / (PAPER_TD[:, None] ** 2 * S_COLUMN[None, :] ** 2)


def _check_cells(mv: float) -> None:
    """Kv(mv, S_COLUMN) / paper = (mv / MV_FIT) (1 + e), |e| <= CELL_BOUND cell by cell."""
    ratio = mv / MV_FIT
    err = _kv(mv) / PAPER_T2 - 1
    assert np.all(np.abs(err - (ratio - 1)) <= ratio * CELL_BOUND * (1 + 1e-6)), np.abs(err - (ratio - 1)).max()


def test_derived_s_column_is_the_papers():
    # The two s that are known independently of the fit: 1/2 (derivation) and 0.947 (Table III).
    assert S_COLUMN[0] == S_T1_0 and S_COLUMN[-1] == PAPER_S_T1_006
    # The unrounded column means lie within rounding error of 3-digit numbers (so the paper used
    # 3-digit s), and every column's cells imply one s, within rounding.
    assert np.all(np.abs(S_IMPLIED.mean(axis=0) - S_COLUMN) <= S_BOUND)
    assert np.all(S_IMPLIED.std(axis=0) <= S_SPREAD_BOUND)


def test_table2_copy_matches_paper():
    np.testing.assert_array_equal(tables.TABLE2_KV, PAPER_T2)
    np.testing.assert_allclose(tables.TABLE2_TD, PAPER_TD)


def test_table2_implied_s_is_one_per_column():
    fit = tables.table2_fit()
    np.testing.assert_allclose(fit["s_column"], S_COLUMN, rtol=0, atol=1e-12)
    assert np.all(fit["s_column_spread"] <= S_SPREAD_BOUND)  # the same s for every Td of a column


def test_table2_fitted_mv_cells():
    mv = tables.table2_fit()["Mv"]
    assert mv == pytest.approx(MV_FIT, rel=1e-12)
    err = _kv(mv) / PAPER_T2 - 1
    assert np.all(np.abs(err) <= CELL_BOUND * (1 + 1e-6)), np.abs(err).max()


def test_table2_printed_mv_cells():
    mv = planner.generalized_mass(default_params().replace(plan={"formulation": "printed"}))
    assert mv == pytest.approx(_table1_mv("printed"), rel=1e-12)
    _check_cells(mv)  # every cell off by the Mv ratio (-0.22 %) and rounding only


def test_table2_consistent_mv_is_half():
    mv = planner.generalized_mass(default_params().replace(plan={"formulation": "consistent"}))
    assert mv == pytest.approx(_table1_mv("consistent"), rel=1e-12)
    assert 0.49 < mv / MV_FIT < 0.51
    _check_cells(mv)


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
    assert abs(s14 - PAPER_S_T1_006) > 0.04 and abs(s28 - PAPER_S_T1_006) > 0.2
    # Eq. 9 in closed form at te: phi_m (sin(pi te / Td) - s sin(pi te / (Td s))) (-0.5653 deg).
    td, te, s, phi_m = 0.14, 0.20, PAPER_S_T1_006, 20.0
    expected = phi_m * (np.sin(np.pi * te / td) - s * np.sin(np.pi * te / (td * s)))
    assert tables.phi_at_te_deg(td, te, s, phi_m) == pytest.approx(expected, rel=1e-12)
    assert expected < -0.5  # the table's s leaves half a degree at lift-off


def test_deflection_amplitude_is_3_3_deg():
    st = planner.plan_stance(default_params())
    amp = np.rad2deg(np.max(np.abs(st.phi)))
    assert abs(amp - PAPER_AMPLITUDE_DEG) <= 0.05  # the paper's 2 significant digits


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    from leglab.paper.reproduce import reproduce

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


SEC43_CASES = ([(38.0, 0.2), (42.0, 0.2)], [(37.0, 0.0)])  # Sec. 4.3: initial states of each k range
SEC43_RANGES = ([27240.0, 30240.0], [27470.0, 30650.0])  # N/m


def _log_residual(p) -> float:
    """sum over the 4 Sec. 4.3 endpoints of (log k_planned - log k_paper)^2, planned by plan_stance."""
    total = 0.0
    for cases, paper in zip(SEC43_CASES, SEC43_RANGES):
        ks = [planner.plan_stance(p.replace(plan={"phi10_deg": a, "dphi10": b})).k for a, b in cases]
        lo, hi = min(k.min() for k in ks), max(k.max() for k in ks)
        total += np.log(lo / paper[0]) ** 2 + np.log(hi / paper[1]) ** 2
    return total


def test_default_l30_is_the_consistent_fit(quick_run):
    _, report = quick_run
    fits = report["l30_fit"]
    # Torsional law: only k l30^2 enters row 3, so k ~ l30^-2 exactly.
    assert fits["consistent"]["k_scaling_exponent"] == pytest.approx(2.0, abs=1e-6)
    assert DEFAULTS["spring"]["l30"][0] == float(f"{fits['consistent']['l30']:.4g}")
    for f in ("printed", "consistent"):
        assert [r["paper"] for r in fits[f]["ranges"]] == list(SEC43_RANGES)
        # The fitted l30 minimises the log residual over the 4 endpoints: +-1 % raises it.
        p = default_params().replace(plan={"formulation": f})
        l30 = fits[f]["l30"]
        at = _log_residual(p.replace(spring={"l30": l30}))
        for factor in (0.99, 1.01):
            assert _log_residual(p.replace(spring={"l30": factor * l30})) > at, (f, factor)
