"""validate.control.engine_run.Schedule: the engine's reference clock at a touch-down. Expected values from
the definition (the phase is the touch-down's time from the planned touch-down nearest it), the same as
leglab's map counts it (leglab.stride.control.next_state)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stride import control
from validate.control import engine_run
from validate.control.run import nominal


@pytest.fixture(scope="module")
def schedule():
    base, swing, _ = GAITS["periodic"]
    nom = nominal(load_params(None, [], base=base), swing)
    ctl = control.design("open", nom["x_star"], nom["u_star"], np.eye(3), np.eye(3),
                         control.input_bounds(nom["p"], nom["u_star"]))
    ref = nom["ref"]
    t = np.arange(int(4 * ref.period / 1e-4)) * 1e-4
    inverse = {"t": np.array([0.0, ref.te]), "tau1": np.zeros(2), "tau2": np.zeros(2)}  # no feed-forward: the clock only
    return lambda: engine_run.Schedule(nom["p"], ref.stance, ctl, t, inverse), ref.period


@pytest.mark.parametrize("late_s", [0.01, 0.25])
def test_a_touch_down_is_counted_from_the_planned_touch_down_nearest_it(schedule, late_s):
    make, period = schedule
    sched = make()
    t_td = period + late_s
    sched.touchdown(round(t_td / 1e-4), t_td, np.zeros(3), np.zeros(3), (float("nan"), float("nan")))
    nearest = period if late_s < period / 2 else 2 * period  # 0.25 s is more than half the 0.363 s period late
    assert sched.start_s == pytest.approx(nearest, abs=1e-12)
    assert sched.xs[-1][0] == pytest.approx(t_td - nearest, abs=1e-12)
    rec = SimpleNamespace(touchdown_s=t_td, phi_td=0.0, dphi_td=0.0, toe_dx_td=0.0)  # leglab's map, the same landing
    assert control.next_state(rec, SimpleNamespace(period=period))[0] == pytest.approx(sched.xs[-1][0], abs=1e-12)


def test_a_flights_apex_is_its_highest_com_sample_and_its_mean_speed():
    # a ballistic flight sampled at 1 ms between two stances: z = 0.3 + 0.5 s - g s^2 / 2 (s = t - 0.03), x = 0.4 t, the toe
    # 5 cm under the COM; the apex at t = 0.03 + 0.5 / g, z = 0.3 + 0.125 / g, the mean speed 0.4 m/s (expected by hand)
    g = 9.81
    t = np.arange(0, 0.2, 1e-3)
    z = np.where((t > 0.02) & (t < 0.12), 0.3 + 0.5 * (t - 0.03) - g * (t - 0.03) ** 2 / 2, 0.25)
    com = np.column_stack([0.4 * t, z])
    toe_z = np.where((t > 0.02) & (t < 0.12), 0.01, 0.0)
    apex_z, speed, apex_x = engine_run.flight_apex(t, toe_z, com, np.zeros_like(t))
    assert apex_z == pytest.approx(0.3 + 0.125 / g, abs=2e-6)  # the 1 ms sample nearest the apex
    assert speed == pytest.approx(0.4, rel=1e-9)
    assert apex_x == pytest.approx(0.4 * (0.03 + 0.5 / g), abs=1e-3 * 0.4)
    assert all(np.isnan(engine_run.flight_apex(t, np.zeros_like(t), com, np.zeros_like(t))))  # no flight: NaN

