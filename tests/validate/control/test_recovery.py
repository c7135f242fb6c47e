"""validate.control.recovery on hand-made strides: the deviations, the stride a route stays recovered
from, the worst deviation and the totals (expected values worked out from the rows by hand)."""

from __future__ import annotations

import math

import pytest

from validate.control import recovery
from validate.judge.tolerances import RECOVERED_PCT

GAIT = {"apex_z_m": 0.4, "apex_dx_mps": 0.5}


def _rows(pcts: list[tuple[float, float]]) -> list[dict]:
    """Strides 1.. with the given (height, speed) deviations from GAIT [%]."""
    return [{"stride": i + 1, "apex_z_m": GAIT["apex_z_m"] * (1 + dz / 100), "apex_dx_mps": GAIT["apex_dx_mps"] * (1 + dv / 100)}
            for i, (dz, dv) in enumerate(pcts)]


def test_deviations_are_relative_to_the_gait():
    dev = recovery.deviations(_rows([(2.0, -3.0)]), GAIT)
    assert dev[0]["apex_z_m"] == pytest.approx(2.0) and dev[0]["apex_dx_mps"] == pytest.approx(-3.0)


def test_recovered_at_is_the_first_stride_after_which_every_stride_is_within_the_threshold():
    # disturbed at 3: out at 3 and 4, in at 5, out again at 6 (speed), in from 7 to the end (8)
    inside = 0.5 * RECOVERED_PCT
    rows = _rows([(0, 0), (0, 0), (5, 0), (0, -4), (inside, 0), (0, -1.5 * RECOVERED_PCT), (inside, -inside), (0, 0)])
    s = recovery.summary(rows, None, GAIT, 3, 8)
    assert s["recovered_at"] == 7 and s["strides_to_recover"] == 4
    assert s["worst_pct"]["apex_z_m"] == pytest.approx(5.0) and s["worst_pct"]["apex_dx_mps"] == pytest.approx(4.0)


def test_a_fall_or_a_short_run_is_never_recovered_and_a_nan_stride_is_not_within():
    rows = _rows([(0, 0)] * 4)
    assert recovery.summary(rows, {"stride": 5, "why": "x"}, GAIT, 2, 5)["recovered_at"] is None
    assert recovery.summary(rows, None, GAIT, 2, 5)["recovered_at"] is None  # 4 of 5 strides
    rows[3]["apex_dx_mps"] = math.nan  # the last stride had no flight
    assert recovery.summary(rows, None, GAIT, 2, 4)["recovered_at"] is None


def test_totals_count_runs_falls_and_recoveries_per_controller_and_route():
    ok = {"summary": {"fall": None, "recovered_at": 7}}
    fell = {"summary": {"fall": {"stride": 3}, "recovered_at": None}}
    cases = {"a": {"runs": {"open": {"mujoco": fell, "drake": ok}}}, "b": {"runs": {"open": {"mujoco": fell, "drake": fell}}}}
    t = recovery.totals(cases)
    assert t["open"]["mujoco"] == {"runs": 2, "falls": 2, "recovered": 0, "fell_in": ["a", "b"], "recovered_in": []}
    assert t["open"]["drake"] == {"runs": 2, "falls": 1, "recovered": 1, "fell_in": ["b"], "recovered_in": ["a"]}
