"""leglab.stride.control and leglab.stride.disturbances: the inputs, the disturbances' kicks, the LQR gain.

Expected values come from derivations: the k(t) bump's shape (64 tau^3 (1 - tau)^3 is 1 at tau = 1/2
and flat at both ends), momentum (a push P on the whole leg in flight changes the ballistic COM's
speed by P / m_tot), translation (a step down h raises the flight's apex above the ground by h),
the scalar DARE's closed form, and the open loop's contraction (0.90 a stride, issue-measured by
independent finite differences) that a closed loop must beat.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.errors import ConfigError, NoFlightError
from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.stride import control, gait
from leglab.stride.disturbances import CASES, Disturbance, check_names, kick_state
from leglab.stride.stride import Reference, stride


@pytest.fixture(scope="module")
def gait_setup():
    base, swing, _ = GAITS["periodic"]
    p = load_params(None, [], base=base)
    theta = np.array([p.plan.phi0_deg, p.plan.dphi0, swing])
    pd, sw = gait.design_params(p, theta)
    ref = Reference(pd, sw)
    rec = stride(pd, ref, 0.0, np.deg2rad(theta[0]), theta[1])
    t_apex = float(rec.traj["t_flight"][int(np.argmax(rec.traj["com_z_flight"]))])
    return pd, ref, theta, rec, t_apex


def test_bump_keeps_k_at_the_stance_ends_and_scales_it_fully_at_mid_stance(gait_setup):
    _, ref, *_ = gait_setup
    st = ref.stance
    bumped = control.bumped_stance(st, 1.2)
    k, kb = np.asarray(st.k), np.asarray(bumped.k)
    assert kb[0] == pytest.approx(k[0], rel=1e-15) and kb[-1] == pytest.approx(k[-1], rel=1e-15)
    mid = int(np.argmin(np.abs(np.asarray(st.t) - 0.5 * (st.t[0] + st.t[-1]))))
    tau = (st.t[mid] - st.t[0]) / (st.t[-1] - st.t[0])
    assert kb[mid] / k[mid] == pytest.approx(1 + 0.2 * 64 * (tau * (1 - tau)) ** 3, rel=1e-12)
    assert abs(kb[mid] / k[mid] - 1.2) < 1e-3  # the sample nearest mid-stance: the full scale


def test_a_push_in_flight_adds_p_over_m_to_the_ballistic_speed(gait_setup):
    pd, ref, theta, rec, t_apex = gait_setup
    push = CASES["push_0p5Ns"]
    kick = (t_apex, lambda y: kick_state(push, y, pd.total_mass))
    kicked = stride(pd, ref, 0.0, np.deg2rad(theta[0]), theta[1], kick=kick)
    assert kicked.kicked and kicked.touchdown_s != rec.touchdown_s  # the faster flight lands elsewhere in time
    # the speed is the ballistic COM's from the state after the kick (leglab.stride.flight.com_state), and the
    # state before it is the integrator's (rtol 1e-8): 1e-6 of the change allows for it
    assert kicked.apex_dx_mps - rec.apex_dx_mps == pytest.approx(0.5 / pd.total_mass, rel=1e-6)


def test_a_step_down_at_the_apex_raises_the_apex_above_the_ground_by_its_height(gait_setup):
    pd, ref, theta, rec, t_apex = gait_setup
    step = CASES["step_down_1cm"]
    kicked = stride(pd, ref, 0.0, np.deg2rad(theta[0]), theta[1], kick=(t_apex, lambda y: kick_state(step, y, pd.total_mass)))
    # the kick is at the sampled apex (1 ms grid): the COM is within v^2 / 2g ~ 1e-6 m of its top
    assert kicked.apex_z_m - rec.apex_z_m == pytest.approx(0.01, abs=2e-6)
    assert kicked.touchdown_s > rec.touchdown_s  # a longer fall to the lower ground


def test_a_step_up_higher_than_the_toe_meets_the_riser():
    d = Disturbance("up", "step", 0.02)
    with pytest.raises(NoFlightError, match="meets the riser"):
        d.shift(0.005, 2.8)
    assert d.shift(0.03, 2.8) == (-0.02, 0.0)


def test_friction_acts_at_one_stride_and_mass_from_it_on(gait_setup):
    pd = gait_setup[0]
    patch, mass = CASES["friction_patch"], CASES["mass_plus_10pct"]
    assert [patch.params_at(pd, i).plan.mu_s for i in (4, 5, 6)] == [0.6, 0.45, 0.6]
    assert [mass.params_at(pd, i).leg.m for i in (4, 5, 9)] == pytest.approx([2.2, 2.42, 2.42])


def test_unknown_or_repeated_disturbances_are_refused():
    with pytest.raises(ConfigError, match="unknown case; allowed: step_down_1cm"):
        check_names(["step_down_3cm"])
    with pytest.raises(ConfigError, match="given twice"):
        check_names(["push_0p5Ns", "push_0p5Ns"])
    assert [d.name for d in check_names([])] == list(CASES)


def test_lqr_matches_the_scalar_dare_for_decoupled_states():
    a, b = np.diag([0.9, -0.7, 0.2]), np.diag([2.0, -0.5, 1.0])
    us = np.array([0.1, 0.02, 3.0])
    k = control.lqr(a, b, us)
    for i in range(3):
        assert k[i, i] == pytest.approx(_scalar_lqr(a[i, i], b[i, i], 1 / gait.SCALE[i] ** 2, 1 / us[i] ** 2), rel=1e-9)
    assert np.abs(k - np.diag(np.diag(k))).max() < 1e-9 * np.abs(k).max()


def _scalar_lqr(a: float, b: float, q: float, r: float) -> float:
    """The scalar DARE's gain: P = a^2 P - a^2 b^2 P^2 / (r + b^2 P) + q, i.e. b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0,
    and K = a b P / (r + b^2 P)."""
    c1 = r * (1 - a**2) - q * b**2
    pp = (-c1 + np.sqrt(c1**2 + 4 * b**2 * q * r)) / (2 * b**2)
    return a * b * pp / (r + b**2 * pp)


@pytest.mark.parametrize("sets,lo,hi", [
    ([], [0.8, 0.17, -5.0], [1.2, 0.23, 5.0]),  # the defaults' stated ranges: 0.8-1.2, +-30 ms, +-5 deg
    (["control.k_scale_min=0.5", "control.swing_range_s=0.01", "control.retract_range_deg=12"],
     [0.5, 0.19, -12.0], [1.2, 0.21, 12.0])])
def test_inputs_are_clipped_to_the_configured_ranges(sets, lo, hi):
    p = load_params(None, sets)
    u_star = np.array([1.0, 0.2, 0.0])
    bounds = control.input_bounds(p, u_star)
    assert np.allclose(bounds[0], lo) and np.allclose(bounds[1], hi)
    ctl = control.Controller("variable", np.zeros(3), u_star, np.eye(3) * -1e3, *bounds, control.INPUTS)
    assert np.allclose(ctl(np.ones(3)), hi) and np.allclose(ctl(-np.ones(3)), lo)


def test_the_lqr_weighs_each_input_by_its_half_range():
    # decoupled states: each controlled state's gain is the scalar DARE's with r = 1 / half-range^2 (Bryson)
    a, b = np.diag([0.9, 0.8, 0.7]), np.diag([0.3, 0.02, 0.4])
    lo, hi = np.array([0.8, 0.17, -12.0]), np.array([1.2, 0.23, 12.0])
    ctl = control.design("fixed", np.zeros(3), np.array([1.0, 0.2, 0.0]), a, b, (lo, hi))
    for row, i in enumerate((1, 2)):  # fixed: the swing (state 1) and the retraction (state 2)
        assert ctl.gain[row, i] == pytest.approx(_scalar_lqr(a[i, i], b[i, i], 1 / gait.SCALE[i] ** 2,
                                                             1 / (0.5 * (hi[i] - lo[i])) ** 2), rel=1e-9)
    assert ctl.gain[:, 0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("phase,wrapped,n", [(0.01, 0.01, 0), (-0.17, -0.17, 0), (0.19, 0.19 - 0.36, 1),
                                              (0.8, 0.8 - 0.72, 2), (-0.2, -0.2 + 0.36, -1)])
def test_the_phase_is_counted_from_the_nearest_planned_touch_down(phase, wrapped, n):
    got, k = control.wrap_phase(phase, 0.36)  # a period of 0.36 s: half of it is 0.18 s
    assert got == pytest.approx(wrapped, abs=1e-12) and k == n


@pytest.mark.slow
def test_the_closed_loop_map_contracts_faster_than_the_open_loop(gait_setup):
    pd, ref, theta, *_ = gait_setup
    x_star = np.array([0.0, np.deg2rad(theta[0]), theta[1]])
    u_star = np.array([1.0, ref.swing_s, pd.stride.retract_deg])
    a, b = control.linearise(pd, ref.stance, x_star, u_star)
    assert max(abs(np.linalg.eigvals(a))) == pytest.approx(0.90, abs=0.01)  # the independent estimate
    start = x_star + np.array([0.002, 0.0, 0.0])  # touching down 2 ms late
    e0 = np.linalg.norm((start - x_star) / gait.SCALE[:3])
    for mode in ("variable", "fixed"):
        ctl = control.design(mode, x_star, u_star, a, b, control.input_bounds(pd, u_star))
        x = np.append(start, 0.0)
        for _ in range(4):
            rec, ref_i = control.controlled_stride(pd, ref.stance, x, ctl(x))
            x = control.next_state(rec, ref_i)
        e4 = np.linalg.norm((x[:3] - x_star) / gait.SCALE[:3])
        assert e4 < 0.5 * 0.90**4 * e0, (mode, e4 / e0)  # at least twice the open loop's contraction over 4 strides


def test_the_ideal_maps_reading_is_its_post_impact_state_moved_on_by_the_delay(gait_setup):
    # with ideal servos nothing rings after the impact: 1 ms later phi' is within 1 % of its post-impact value
    # (0.03 % measured) and phi has moved on by phi' x 1 ms (to first order: phi'' ~ 0.3 rad/s^2 adds ~1e-7 rad)
    pd, ref, theta, *_ = gait_setup
    x = np.array([0.0, np.deg2rad(theta[0]), theta[1], 0.0])
    y = control.measure(pd, ref, x, 1e-3)
    y0 = control.measure(pd, ref, x, 0.0)
    assert np.array_equal(y0[:3], x[:3])  # no delay: the post-impact instant itself, the motors on the reference
    r = ref.arrays(np.array([x[0]]))
    assert np.array_equal(y0[3:], np.concatenate([r["q12"][:, 0], r["qd12"][:, 0]]))
    assert y[0] == x[0]
    r1 = ref.arrays(np.array([x[0] + 1e-3]))  # ideal servos: the motors are on their reference 1 ms on
    assert y[3:] == pytest.approx(np.concatenate([r1["q12"][:, 0], r1["qd12"][:, 0]]), rel=1e-6)
    assert y[2] == pytest.approx(x[2], rel=0.01)
    assert y[1] - x[1] == pytest.approx(x[2] * 1e-3, rel=0.01)


def test_the_reading_is_the_strides_own_state_a_delay_after_its_touch_down(gait_setup):
    # the servo law's motors after a landing (off their reference: they got no impulse): measure() and the stride
    # that follows, sampled at the same instant, are the same integration of the same physics
    pd, ref, theta, *_ = gait_setup
    servo = (pd.sim.kp, pd.sim.kv)
    landed = stride(pd, ref, 0.0, np.deg2rad(theta[0]), theta[1], servo=servo)
    x = control.next_state(landed, ref)
    y = control.measure(pd, ref, x, 1e-3, servo, landed.motors_td)
    series = stride(pd, ref, x[0], x[1], x[2], 0.0, x[3], servo=servo, motors=landed.motors_td, with_series=True).traj["series"]
    t, q, qd = np.asarray(series["t"]), np.asarray(series["q"]), np.asarray(series["qd"])
    k = int(np.argmin(np.abs(t - (x[0] + 1e-3))))
    assert abs(t[k] - (x[0] + 1e-3)) < 1e-9  # the series' grid (SERIES_DT) has the instant
    assert y[1] == pytest.approx(q[k, 2] - q[k, 0], rel=1e-5) and y[2] == pytest.approx(qd[k, 2] - qd[k, 0], rel=1e-5)
    assert y[3:] == pytest.approx(np.concatenate([q[k, :2], qd[k, :2]]), rel=1e-5)  # the motors' own state
    assert abs(y[2] - x[2]) > 0.5 * abs(x[2])  # and it is not the post-impact state: the motors ring


def _integral_controller():
    """A one-input (swing) controller with no state gain, an integral gain (0.5, -1) and the gait's apex (0.4 m,
    0.5 m/s)."""
    u_star = np.array([1.0, 0.2, 0.0])
    c = control.Controller("fixed", np.zeros(3), u_star, np.zeros((1, 3)), np.array([0.8, 0.17, -5.0]),
                           np.array([1.2, 0.23, 5.0]), ("swing_s",), integral_gain=np.array([[0.5, -1.0]]),
                           apex_star=np.array([0.4, 0.5]))
    return c, u_star


def test_the_integral_sums_relative_apex_errors_and_acts_through_its_gain():
    # by the definition: xi+ = xi + apex / apex* - 1, u = u* - K (y - y*) - Ki xi
    c, u_star = _integral_controller()
    xi = c.accumulate(np.zeros(2), (0.404, 0.49), u_star)
    assert xi == pytest.approx([0.01, -0.02])
    assert c(np.zeros(3), xi)[1] == pytest.approx(0.2 - (0.5 * 0.01 - 1.0 * -0.02))  # 0.175, inside the bounds
    assert c(np.zeros(3))[1] == 0.2  # no integral given: u*


def test_the_integral_holds_while_an_input_is_on_its_bound_or_there_was_no_flight():
    c, u_star = _integral_controller()
    on_bound = u_star.copy()
    on_bound[1] = 0.23
    xi = np.array([0.1, 0.2])
    assert np.array_equal(c.accumulate(xi, (0.5, 0.6), on_bound), xi)  # anti-windup
    assert np.array_equal(c.accumulate(xi, (float("nan"), float("nan")), u_star), xi)
    assert np.array_equal(control.Controller("open", np.zeros(3), u_star, np.zeros((0, 3)), c.lo, c.hi).accumulate(
        xi, (0.5, 0.6), u_star), xi)  # no integral gain: nothing to sum

