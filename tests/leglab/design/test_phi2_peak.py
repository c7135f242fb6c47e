"""design.md's sentence on Eq. 11's cubic (leglab.design.report): its peak comes from the coefficients used.

Expected values: the cubic's stationary points solved symbolically by sympy (phi2' = 0, phi2'' < 0), and a
cubic built by hand with its peak at 0.25 s: phi2' = -300 (t - 0.25)(t + 0.1) = -300 t^2 + 45 t + 7.5, so
phi2 = -100 t^3 + 22.5 t^2 + 7.5 t + c (phi2'' = -105 < 0 at 0.25 s).
"""

from __future__ import annotations

import pytest
import sympy as sp

from leglab.design.report import phi2_extrapolation, phi2_extrapolation_text, phi2_peak_s
from leglab.model.defaults import GAITS
from leglab.model.params import default_params

HAND = [-100.0, 22.5, 7.5, 10.0]  # deg, highest power first: peak at 0.25 s by construction


def _sympy_peak(coeffs, te):
    t = sp.symbols("t", real=True)
    phi2 = sum(sp.nsimplify(c) * t ** (len(coeffs) - 1 - i) for i, c in enumerate(coeffs))
    d1, d2 = sp.diff(phi2, t), sp.diff(phi2, t, 2)
    peaks = [float(r) for r in sp.solve(d1, t) if r.is_real and 0 < r < te and d2.subs(t, r) < 0]
    return min(peaks) if peaks else None


def test_default_coefficients_peak_at_0160_s():
    coeffs = default_params().plan.phi2_coeffs_deg
    expected = _sympy_peak(coeffs, 0.35)
    assert expected == pytest.approx(0.160, abs=5e-4)  # the sentence's old, hard-typed value holds here
    assert phi2_peak_s(coeffs, 0.35) == pytest.approx(expected, rel=1e-12)


def test_other_coefficients_give_their_own_peak_or_none():
    assert phi2_peak_s(HAND, 0.35) == pytest.approx(0.25, rel=1e-12)
    assert phi2_peak_s(HAND, 0.2) is None  # the peak lies past the stance
    gait = GAITS["periodic"][0]["plan"]["phi2_coeffs_deg"]  # phi2' has no real root: it rises throughout
    assert _sympy_peak(gait, 0.35) is None and phi2_peak_s(gait, 0.35) is None


def test_design_md_names_the_cubic_actually_used():
    hand = phi2_extrapolation({"plan.te": 0.3}, HAND)
    assert "peaks at 0.250 s" in phi2_extrapolation_text(hand) and "0.160" not in phi2_extrapolation_text(hand)
    # coefficients the search varied win over the base set's
    searched = {"plan.te": 0.3, **{f"plan.phi2_coeffs_deg[{i}]": c for i, c in enumerate(HAND)}}
    assert phi2_extrapolation(searched, default_params().plan.phi2_coeffs_deg)["peak_s"] == pytest.approx(0.25)
    gait = GAITS["periodic"][0]["plan"]["phi2_coeffs_deg"]
    assert "no peak inside the stance" in phi2_extrapolation_text(phi2_extrapolation({"plan.te": 0.3}, gait))
