"""The stride (leglab.stride.stride): the periodic reference and the leg's hybrid motion under it.

Expected values: the planned stance (the reference must equal it on [0, te]); the reference's
continuity at the period boundary (C2 by the minimum-jerk swing's six boundary values); the knee
bump's definition 64 D tau^3 (1 - tau)^3; physics: Coulomb's law in stance (|Ff| <= mu_s Fn, the
toe at rest while it sticks), the slip against MuJoCo's replay of the plan, the COM ballistic in flight
(z + g t^2 / 2 linear in t, so the apex from the lift-off state is exact), the toe on the ground at
touch-down and above it between; the engines' first flight against leglab's with their servo law.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from leglab.errors import ConfigError, NoFlightError
from leglab.model.params import default_params
from leglab.stance.planner import plan_stance
from leglab.stride.stride import Reference, stride

SWING_S = 0.15  # the default stance's swing that flies (the toe lands after the period end)


@functools.cache
def _one():
    p = default_params()
    ref = Reference(p, SWING_S)
    return p, ref, stride(p, ref, 0.0, 0.0, 0.0)


def test_reference_is_the_plan_in_stance_and_c2_at_the_period():
    p, ref, _ = _one()
    t = np.linspace(0.0, p.plan.te, 57)
    st = plan_stance(p, t_eval=t)
    r = ref.arrays(t)
    np.testing.assert_allclose(r["q12"], st.q[:2], atol=1e-9)
    np.testing.assert_allclose(r["qd12"], st.qd[:2], atol=1e-7)
    np.testing.assert_allclose(r["k"], st.k, rtol=1e-8)
    eps = 1e-7
    before, after = ref.arrays(np.array([ref.period - eps])), ref.arrays(np.array([ref.period + eps]))
    np.testing.assert_allclose(after["q12"], before["q12"] + 2 * eps * before["qd12"], atol=1e-10)
    np.testing.assert_allclose(after["qd12"], before["qd12"] + 2 * eps * before["qdd12"], atol=1e-7)
    np.testing.assert_allclose(after["qdd12"], before["qdd12"], atol=0.05)  # rad/s^2, of ~100


def test_knee_bump_is_c2_and_peaks_at_mid_swing():
    p = default_params()
    d = np.deg2rad(25.0)
    plain, bumped = Reference(p, 0.2), Reference(p.replace(stride={"retract_deg": 25.0}), 0.2)
    te = p.plan.te
    tau = np.linspace(0.0, 1.0, 41)
    t = te + 0.2 * tau
    a, b = plain.arrays(t), bumped.arrays(t)
    np.testing.assert_allclose(b["q12"][0], a["q12"][0], atol=1e-12)  # the thigh is not touched
    np.testing.assert_allclose(b["q12"][1] - a["q12"][1], 64 * d * tau**3 * (1 - tau) ** 3, atol=1e-9)
    assert b["q12"][1][20] - a["q12"][1][20] == pytest.approx(d, abs=1e-9)
    for key, tol in (("qd12", 1e-6), ("qdd12", 1e-3)):  # rate and acceleration continuous at both ends
        np.testing.assert_allclose(b[key][:, [0, -1]], a[key][:, [0, -1]], atol=tol)


def test_stance_obeys_coulomb_and_the_stuck_toe_rests():
    p, ref, rec = _one()
    tr = rec.traj
    mu = p.plan.mu_s
    loaded = tr["Fn"] > 0
    assert loaded.mean() > 0.9
    assert np.all(np.abs(tr["Ff"][loaded]) <= mu * tr["Fn"][loaded] + 1e-9)  # the toe slides rather than exceed it
    stuck = tr["mode_stance"] == 0
    runs = np.split(tr["toe_x_stance"][stuck], np.flatnonzero(np.diff(np.flatnonzero(stuck)) > 1) + 1)
    for x in runs:
        assert np.ptp(x) < 1e-12  # m: a sticking toe does not move
    # The slip against an independent route: MuJoCo's forward replay of the same plan on its frictional ground
    # (the toe sticks from ~41 ms to lift-off, so the stance's slip is the replay's slip at te), within the
    # contact events' final-slip tolerance (validate/judge/tolerances.py: 5 % or 0.2 mm).
    from validate.engines import contact_summary
    from validate.judge.tolerances import CONTACT_EVENTS
    from validate.mujoco.replay import forward_replay, sim_times

    engine = contact_summary(forward_replay(p, plan_stance(p, t_eval=sim_times(p)), "contact"))["slip_final_m"]
    tol_abs, tol_rel = CONTACT_EVENTS["slip_final_m"]
    assert abs(rec.slip_m - engine) <= max(tol_abs, tol_rel * engine), (rec.slip_m, engine)


def test_flight_is_ballistic_and_lands_on_the_ground():
    p, ref, rec = _one()
    tr = rec.traj
    t, z = tr["t_flight"] - rec.liftoff_s, tr["com_z_flight"]
    lin = z + 0.5 * p.leg.g * t**2  # a ballistic COM: linear in t
    fit = np.polyfit(t, lin, 1)
    assert np.abs(np.polyval(fit, t) - lin).max() < 1e-8  # m
    assert z.max() <= rec.apex_z_m + 1e-12 and z.max() > rec.apex_z_m - 2e-6  # the exact apex vs 200 samples
    assert abs(tr["toe_xz"][1][-1]) < 1e-9  # m: touch-down on the ground
    assert tr["toe_xz"][1][1:-1].min() > 0  # in the air in between
    assert tr["toe_xz"][1].max() >= 1e-4  # a flight, not a hop within the stance
    assert rec.liftoff_s < rec.touchdown_s and rec.impact["P_Ns"][1] > 0
    assert any(abs(t_ - rec.liftoff_s) < 1e-12 and to == "flight" for t_, _, to in rec.transitions)


def test_bad_stride_inputs_are_config_errors():
    p, ref, _ = _one()
    with pytest.raises(ConfigError, match="swing time = 0"):
        Reference(p, 0.0)


@functools.cache
def _engines():
    from validate.stride.engines import drake_strides, mujoco_strides
    from validate.stride.periods import flights

    p, ref, rec = _one()
    servo = stride(p, ref, 0.0, 0.0, 0.0, servo=(p.sim.kp, p.sim.kv), with_series=True)
    t_end = servo.touchdown_s + 0.005
    series = {"mujoco": mujoco_strides(p, ref, 0.0, 0.0, t_end), "drake": drake_strides(p, ref, 0.0, 0.0, t_end)}
    series["leglab"] = servo.traj["series"]
    first = {k: {**flights(v)[0], "hop_m": _hop(v, flights(v)[0])} for k, v in series.items()}
    return p, rec, servo, first


def _hop(series, flight) -> float:
    """How far the COM rises in a flight above its height at the lift-off [m] (apex - z at lift-off)."""
    t, com = np.asarray(series["t"]), np.asarray(series["com"])
    return flight["apex_z_m"] - float(com[np.searchsorted(t, flight["liftoff_s"]), 1])


# The apex height is compared on the hop itself, not on the COM's height (2 % of 0.30 m is 6 mm, over three
# times this 12 ms hop of ~1.8 mm): in flight h = vz^2 / (2 g) (ballistic), so the stride target's 2 % on a
# speed (the take-off's vz) is 4 % on the hop.
HOP_REL = 2 * 0.02


def test_engines_follow_leglab_with_their_servo_law_on_the_first_flight():
    """The reference open-loop in MuJoCo and Drake (PD servos kp, kv with their own feed-forward,
    their own frictional contact) vs leglab's contact physics with the same servo law, each route's
    first flight by one definition (validate.stride.periods.flights): the contact target for
    lift-off (2 ms); touch-down within 2 ms; the hop (apex above the lift-off height) within HOP_REL; the
    forward speed, near 0 here, within 0.02 m/s."""
    p, _, servo, first = _engines()
    ref = first["leglab"]
    assert 0 <= ref["liftoff_s"] - servo.liftoff_s < 3e-3  # the toe crosses the 0.1 mm clearance after it leaves
    assert ref["hop_m"] > 0  # a flight that rises
    for name in ("mujoco", "drake"):
        e = first[name]
        assert abs(e["liftoff_s"] - ref["liftoff_s"]) < 2e-3, name
        assert abs(e["touchdown_s"] - ref["touchdown_s"]) < 2e-3, name
        assert abs(e["hop_m"] - ref["hop_m"]) < HOP_REL * ref["hop_m"], (name, e["hop_m"], ref["hop_m"])
        assert abs(e["apex_dx_mps"] - ref["apex_dx_mps"]) < 0.02, name


def test_the_servo_law_is_what_parts_the_engines_from_the_ideal_stride():
    """Switching leglab's servos from ideal to the engines' law moves the lift-off by > 20 ms
    (measured 32.5 ms: the ideal motors hold the toe down into the swing); with it the engines are
    within 2 ms (above)."""
    _, ideal, servo, first = _engines()
    assert ideal.liftoff_s - servo.liftoff_s > 0.02
    for name in ("mujoco", "drake"):
        assert abs(first[name]["liftoff_s"] - ideal.liftoff_s) > 0.02


def test_mujoco_and_drake_agree_on_the_first_flight():
    _, _, _, first = _engines()
    a, b = first["mujoco"], first["drake"]
    assert abs(a["liftoff_s"] - b["liftoff_s"]) < 1e-3  # s
    assert abs(a["touchdown_s"] - b["touchdown_s"]) < 2e-3
    assert abs(a["apex_z_m"] - b["apex_z_m"]) < 1e-3  # m
    assert abs(a["hop_m"] - b["hop_m"]) < HOP_REL * b["hop_m"]
    assert abs(a["apex_dx_mps"] - b["apex_dx_mps"]) < 0.01  # m/s


def test_a_reference_that_straightens_the_knee_is_refused():
    """A stance whose knee angle theta1 = pi - phi1 - phi2 (Sec. 2.2) passes 180 deg (straight: the
    four-bar's toggle, where MuJoCo and Drake diverge) is bad input; the planned stance itself shows
    it (theta1 computed here from its phi1, phi2)."""
    plan = {"phi10_deg": 24.8099, "dphi10": 0.8622, "Td": 0.2595, "te": 0.1626, "s": 0.5288, "phi_m_deg": 25.2279,
            "phi2_coeffs_deg": [2059.37, -2443.88, 253.73, 26.61]}
    p = default_params().replace(plan=plan)
    st = plan_stance(p)
    assert np.max(np.pi - st.q[0] - st.q[1]) > np.pi  # hyperextended within the stance
    with pytest.raises(ConfigError, match="knee angle"):
        Reference(p, 0.19)
    default = default_params()
    Reference(default, SWING_S)  # the paper's stance keeps theta1 within 99-139 deg


def test_the_motors_landing_impulse_is_the_rigid_impacts_with_pinocchios_mass_matrix():
    """A plastic touch-down that sticks, solved independently: M dv = S^T lam with S picking the toe's x, z
    and phi1, phi2 (the toe stops, ideal servos hold their rates), so lam = -(S M^-1 S^T)^-1 S v-, M from
    Pinocchio's CRBA. lam's last two are the motors' impulses, its first two the ground's."""
    import pinocchio as pin

    from leglab.contact import modes
    from leglab.stride.stride import motor_impulse
    from tests.leglab.pinocchio_leg import free_toe_chain

    p = default_params().replace(plan={"mu_s": 5.0, "mu_k": 5.0})  # the widest cone allowed: these stick
    model, _, t = free_toe_chain(p)
    data = model.createData()
    rng = np.random.default_rng(3)
    s = np.eye(5)[:4]
    for _ in range(4):
        q = rng.uniform([0.2, 0.1, 0.0], [0.8, 0.6, 0.4])
        v = np.concatenate([rng.uniform([-0.5, -1.0], [0.5, -0.1]), rng.uniform(-5.0, 5.0, 3)])
        m_pin = pin.crba(model, data, t @ np.concatenate([[0.0, 0.0], q]))
        m = t.T @ (np.triu(m_pin) + np.triu(m_pin, 1).T) @ t
        lam = -np.linalg.solve(s @ np.linalg.solve(m, s.T), s @ np.concatenate([v[:2], [0.0, 0.0], [0.0]]))
        after, grf, mode = modes.impact(p, q, v, ideal=True)
        assert mode == modes.STICK
        np.testing.assert_allclose(grf, lam[:2], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(motor_impulse(p, q, v, after), lam[2:], rtol=1e-9, atol=1e-12)


def test_finite_servos_give_no_landing_impulse():
    """With the engines' servo law the impact law gives the motors no impulse, so their rows of M dv vanish."""
    p, ref, _ = _one()
    rec = stride(p, ref, 0.0, 0.0, 0.0, servo=(p.sim.kp, p.sim.kv))
    scale = np.abs(rec.impact["P_Ns"]).max() * p.leg.l1  # the ground's impulse times a segment's length
    assert np.abs(rec.impact["motor_impulse_Nms"]).max() < 1e-12 * scale


def test_a_landing_sooner_than_min_duration_is_a_bounce_the_stride_goes_on_through():
    """Continuing through a landing equals the next stride started from that landing's post-impact state
    (ideal servos, a sticking impact: the state is t, phi, phi' and the toe's place, which does not matter)."""
    p, ref, first = _one()
    second = stride(p, ref, first.touchdown_s, first.phi_td, first.dphi_td, toe_dx=first.toe_dx_td)
    assert first.impact["mode"] == "stick"
    through = stride(p, ref, 0.0, 0.0, 0.0, min_duration=first.touchdown_s + 1e-3)
    assert through.touchdown_s == pytest.approx(second.touchdown_s, rel=1e-6)
    assert through.apex_z_m == pytest.approx(second.apex_z_m, rel=1e-6)
    assert through.apex_dx_mps == pytest.approx(second.apex_dx_mps, rel=1e-6)
    assert through.liftoff_s == pytest.approx(second.liftoff_s, rel=1e-6)
    assert "flight" in through.modes and through.max_Fn_N >= second.max_Fn_N  # its stance spans the bounce
    with pytest.raises(NoFlightError):  # still within two periods of t0: the engines' fall rule
        stride(p, ref, 0.0, 0.0, 0.0, min_duration=2 * ref.period)


def test_the_recorded_landing_obeys_the_impact_law_with_pinocchios_mass_matrix():
    """The stride's own before and after velocities: M (v+ - v-) is the ground's impulse on the toe's rows,
    the recorded motor impulses on phi1, phi2 and nothing on phi3 (the ankle has only its spring and damper)."""
    import pinocchio as pin

    from tests.leglab.pinocchio_leg import free_toe_chain

    p, _, rec = _one()
    model, _, t = free_toe_chain(p)
    imp = rec.impact
    m_pin = pin.crba(model, model.createData(), t @ np.concatenate([[0.0, 0.0], imp["q_td_rad"]]))
    gen = t.T @ (np.triu(m_pin) + np.triu(m_pin, 1).T) @ t @ (np.array(imp["qdot_after"]) - np.array(imp["qdot_before"]))
    scale = np.abs(imp["P_Ns"]).max()
    np.testing.assert_allclose(gen[:2], imp["P_Ns"], rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(gen[2:4], imp["motor_impulse_Nms"], rtol=0, atol=1e-7 * scale)
    assert abs(gen[4]) < 1e-7 * scale
    assert abs(imp["motor_impulse_Nms"][1]) > 1e-3 * scale  # ideal servos do give an impulse here
