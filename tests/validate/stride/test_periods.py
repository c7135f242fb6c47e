"""One definition of a stride for every route (validate.stride.periods) and how routes are compared
(validate.stride.routes.parts_at).

Expected values come from a synthetic hop whose numbers are known by construction: the toe leaves
the ground at a stated time and lands at another, the COM moves at a stated speed, so the flight's
lift-off, touch-down, apex and speed are what was put in. The comparison's threshold is the
stated PARTED_PCT of the compared value itself.
"""

from __future__ import annotations

import numpy as np

from validate.stride.periods import LANDING_WINDOW_S, LandingWatch, per_period
from validate.stride.routes import PARTED_PCT, parts_at

DT = 1e-4  # [s] the synthetic series' step
PERIOD = 0.4  # [s]
LIFT, LAND = 0.30, 0.46  # [s] the hop leaves inside the period and lands after its end (a late landing)
SPEED = 0.25  # [m/s] forward speed in flight


def _hop(t_end: float) -> dict[str, np.ndarray]:
    """A toe on the ground except on (LIFT, LAND), 5 cm up; the COM 0.5 m up plus a parabola in
    flight with its apex 0.5 + 0.02 m at mid-flight, moving forward at SPEED."""
    t = np.arange(0.0, t_end, DT)
    air = (t > LIFT) & (t < LAND)
    mid, half = 0.5 * (LIFT + LAND), 0.5 * (LAND - LIFT)
    z = 0.5 + np.where(air, 0.02 * (1 - ((t - mid) / half) ** 2), 0.0)
    return {"t": t, "Ff": np.zeros_like(t), "Fn": np.where(air, 0.0, 30.0), "toe": np.c_[SPEED * t, 0.05 * air],
            "com": np.c_[SPEED * t, z]}


def _stop(series: dict[str, np.ndarray], t_from: float) -> float:
    watch = LandingWatch(t_from)
    return next(float(t) for t, z in zip(series["t"], series["toe"][:, 1]) if watch.done(t, z))


def test_a_run_goes_on_until_the_last_flight_has_landed():
    """The watch stops the run one landing window after the flight that left before the period's
    end lands (LAND + LANDING_WINDOW_S), not at the period's end: a fixed pad of 0.1 period (0.44 s)
    would cut this flight in mid-air and the stride would count as one without a flight."""
    full = _hop(1.0)
    t_stop = _stop(full, PERIOD)
    assert abs(t_stop - (LAND + LANDING_WINDOW_S)) <= 2 * DT
    cut = {k: v[full["t"] <= 1.1 * PERIOD] for k, v in full.items()}
    assert np.isnan(per_period(cut, PERIOD, 1)[0]["apex_z_m"])  # the old pad: no flight in the period
    ran = {k: v[full["t"] <= t_stop] for k, v in full.items()}
    row = per_period(ran, PERIOD, 1)[0]
    assert abs(row["liftoff_s"] - LIFT) <= 2 * DT and abs(row["touchdown_s"] - LAND) <= 2 * DT
    assert abs(row["apex_z_m"] - 0.52) < 1e-6
    assert abs(row["apex_dx_mps"] - SPEED) < 1e-9
    assert np.all(np.isfinite(row["landing_impulse_Ns"]))


def test_the_friction_ratio_is_the_largest_where_the_ground_pushes():
    """Ff = 0.3 Fn on the ground, one sample at 0.5 Fn, and 7 N of friction in the air (a toe in flight has
    Fn = 0: a ratio there would be infinite, and it is not the ground's): the ratio is 0.5."""
    hop = _hop(1.0)
    ff = 0.3 * hop["Fn"] + np.where(hop["Fn"] == 0.0, 7.0, 0.0)
    ff[1000] = 0.5 * hop["Fn"][1000]
    row = per_period({**hop, "Ff": ff}, PERIOD, 1)[0]
    assert row["max_friction_ratio"] == 0.5


def test_a_landing_window_the_series_does_not_cover_is_nan_not_a_partial_integral():
    full = _hop(1.0)
    short = {k: v[full["t"] <= LAND + 0.3 * LANDING_WINDOW_S] for k, v in full.items()}
    assert np.all(np.isnan(per_period(short, PERIOD, 1)[0]["landing_impulse_Ns"]))


def test_the_watch_on_the_ground_at_the_period_end_stops_after_one_window():
    """A route already on the ground at t_from has nothing in the air: it stops LANDING_WINDOW_S
    after its last landing or at t_from, whichever is later."""
    full = _hop(1.0)
    assert abs(_stop(full, 0.2) - 0.2) <= 2 * DT  # down since 0 s: stops at t_from
    bounce = _hop(1.0)
    bounce["toe"][(bounce["t"] > 0.6) & (bounce["t"] < 0.6005), 1] = 2e-4  # a 0.5 ms hop above the clearance
    assert abs(_stop(bounce, 0.6003) - (0.6005 + LANDING_WINDOW_S)) <= 2 * DT  # t_from inside the hop


def _row(z: float, dx: float) -> dict[str, float]:
    return {"apex_z_m": z, "apex_dx_mps": dx}


def test_parts_at_compares_the_speed_relative_to_the_speed_itself():
    """0.25 m/s against 0.26 m/s is 4 %: parted (> PARTED_PCT = 2 %), although the difference,
    0.01 m/s, is under 2 % of 1 m/s (the floor this comparison no longer has); 0.25 vs 0.254 is
    1.6 %: not parted."""
    assert PARTED_PCT == 2.0
    a = [_row(0.55, 0.25)] * 3
    assert parts_at(a, [_row(0.55, 0.25), _row(0.55, 0.26), _row(0.55, 0.25)]) == {"stride": 2, "why": "forward speed"}
    assert parts_at(a, [_row(0.55, 0.254)] * 3) is None
    assert parts_at(a, [_row(0.55 * 1.021, 0.25)] * 3) == {"stride": 1, "why": "apex height"}
    assert parts_at(a, a[:2]) == {"stride": 3, "why": "stopped"}
    assert parts_at(a[:1], a) == {"stride": 2, "why": "the first route stopped"}  # not "agree" over one stride


def test_leglab_and_mujoco_run_one_stride_until_its_late_landing():
    """The default stance with a 0.15 s swing lands after its period's end (T = 0.35 s): leglab's
    route and MuJoCo's each run past T until that flight has landed and its landing window is
    covered, so the stride has a flight and a finite landing impulse (with the old 0.1 T pad,
    0.385 s, both would have been cut in the air)."""
    from leglab.model.params import default_params
    from leglab.stride.stride import Reference
    from validate.stride.engines import engine_run
    from validate.stride.routes import analytic_strides, route_series, route_strides

    p = default_params()
    ref = Reference(p, 0.15)
    recs, note = analytic_strides(p, ref, 1, 0.0, 0.0)
    assert not note and recs[-1].touchdown_s > 1.1 * ref.period
    assert route_series(recs)["t"][-1] >= recs[-1].touchdown_s + LANDING_WINDOW_S - 1e-9
    runs = {"leglab": route_strides(recs, ref, 1), "mujoco": engine_run("mujoco", p, ref, 0.0, 0.0, 1)}
    assert not runs["mujoco"]["note"]
    runs["mujoco"] = runs["mujoco"]["strides"]
    for name, rows in runs.items():
        assert len(rows) == 1 and rows[0]["touchdown_s"] > 1.1 * ref.period, name
        assert np.all(np.isfinite(rows[0]["landing_impulse_Ns"])), name
