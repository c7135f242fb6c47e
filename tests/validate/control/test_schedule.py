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


def test_a_flights_apex_is_the_longest_flights_highest_com_sample_and_its_mean_speed():
    # two flights sampled at 1 ms: the longer (20-120 ms) ballistic, z = 0.3 + 0.5 s - g s^2 / 2 (s = t - 0.03 s),
    # 0.4 m/s forward; a shorter hop (150-170 ms) higher (0.4 m) and faster (1 m/s); 0.1 m/s on the ground. The
    # longer flight's apex: s = 0.5 / g, z = 0.3 + 0.125 / g, its mean speed 0.4 m/s (expected by hand); the hop and
    # the stance would change both
    g = 9.81
    t = np.arange(0, 0.2, 1e-3)
    long_, hop = (t > 0.02) & (t < 0.12), (t > 0.15) & (t < 0.17)
    z = np.where(long_, 0.3 + 0.5 * (t - 0.03) - g * (t - 0.03) ** 2 / 2, np.where(hop, 0.4, 0.25))
    vx = np.where(long_, 0.4, np.where(hop, 1.0, 0.1))
    com = np.column_stack([np.concatenate([[0.0], np.cumsum(vx[1:] * 1e-3)]), z])
    toe_z = np.where(long_ | hop, 0.01, 0.0)
    apex_z, speed, apex_x = engine_run.flight_apex(t, toe_z, com, np.zeros_like(t))
    assert apex_z == pytest.approx(0.3 + 0.125 / g, abs=2e-6)  # the 1 ms sample nearest the apex
    assert speed == pytest.approx(0.4, rel=1e-9)
    top = int(np.argmin(np.abs(t - (0.03 + 0.5 / g))))
    assert apex_x == pytest.approx(com[top, 0], abs=0.4e-3)
    # a kick inside the flight: only its part after the kick counts (leglab's map measures the kicked flight so)
    kicks = (t >= 0.09).astype(float)
    assert engine_run.flight_apex(t, toe_z, com, kicks)[0] == pytest.approx(z[long_ & (t >= 0.09)].max(), abs=1e-12)
    assert all(np.isnan(engine_run.flight_apex(t, np.zeros_like(t), com, np.zeros_like(t))))  # no flight: NaN


def test_a_touch_down_sums_the_ended_strides_apex_error_before_the_next_inputs():
    # by the definition (leglab.stride.control.Controller): xi = apex / apex* - 1 of stride 1, then
    # u2 = u* - Ki xi on the swing; the reading's state part has no gain here
    base, swing, _ = GAITS["periodic"]
    nom = nominal(load_params(None, [], base=base), swing)
    lo, hi = control.input_bounds(nom["p"], nom["u_star"])
    apex_star = np.array([nom["gait"]["apex_z_m"], nom["gait"]["apex_dx_mps"]])
    ctl = control.Controller("fixed", nom["x_star"], nom["u_star"], np.zeros((1, 7)), lo, hi, ("swing_s",),
                             y_star=np.zeros(7), integral_gain=np.array([[0.05, 0.1]]), apex_star=apex_star)
    ref = nom["ref"]
    t = np.arange(int(4 * ref.period / 1e-4)) * 1e-4
    inverse = {"t": np.array([0.0, ref.te]), "tau1": np.zeros(2), "tau2": np.zeros(2)}
    sched = engine_run.Schedule(nom["p"], ref.stance, ctl, t, inverse)
    assert sched.us[0][1] == nom["u_star"][1]  # nothing summed before the first stride
    sched.touchdown(round(ref.period / 1e-4), ref.period, np.zeros(3), np.zeros(3), tuple(apex_star * [1.02, 0.97]))
    assert sched.xi == pytest.approx([0.02, -0.03])
    assert sched.us[1][1] == pytest.approx(nom["u_star"][1] - (0.05 * 0.02 + 0.1 * -0.03))
