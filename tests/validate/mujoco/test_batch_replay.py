"""Batch replay through mujoco.rollout vs the single-case reference validate.mujoco.replay.forward_replay.

Independent routes to the GRF: forward_replay reads MuJoCo's constraint/contact forces per step
in Python; the batch replay reads only rollout's state and sensordata and gets the GRF by
momentum balance (sum of m_b framelinacc_b). Both replay the same plans with the same servo
inputs (PD-only here), so they must agree to rounding; the tolerances below leave room for the
order of floating-point sums only.
"""

from __future__ import annotations

import functools
from types import SimpleNamespace

import numpy as np
import pytest

from leglab.errors import SimulationError
from leglab.model.params import default_params
from leglab.stance.grid import plan_batch
from leglab.stance.planner import plan_stance
from validate.judge.tolerances import TOE_SLIP_LIMIT
from validate.mujoco import batch_replay, replay, slides_ground

DEFAULT = default_params()

POINTS = ((37.0, 0.0), (42.0, -0.4), (46.0, 0.3))  # (phi10 [deg], dphi10 [rad/s])
# N: momentum balance vs constraint forces. Pinned: measured ~1e-12 N. Contact: up to 0.015 N
# (1.5e-4 of the force) at the toe's impacts, where the constraint solver's contact force and
# the accelerations it produced differ by its tolerance; 1e-3 body weight leaves a margin.
FORCE_TOL = {"pinned": 1e-6, "contact": 0.028}
# rad, m: the same steps from plans that differ by the planner's rounding (stacked vs single
# solve_ivp, ~1e-9 rad); on contact ground the bouncing toe amplifies that to ~1e-6.
STATE_TOL = {"pinned": 1e-7, "contact": 1e-5}
# m/s: the hip velocity at t_i from central differences of positions vs forward_replay's
# J(q_i) mean(qvel_i, qvel_i+1), equal to O(dt^2 x'''); measured 1e-6 m/s pinned; on contact
# ground up to 5e-4 m/s at the toe's impacts (velocity jumps that a difference smears).
DX_TOL = {"pinned": 1e-5, "contact": 2e-3}


@functools.cache
def _batch(formulation: str, ground: str):
    p = default_params().replace(plan={"formulation": formulation})
    t = replay.sim_times(p)
    phi = np.deg2rad([a for a, _ in POINTS])
    dphi = np.array([b for _, b in POINTS])
    stance = plan_batch(p, phi, dphi, t)
    with batch_replay.BatchReplay(p, ground, threads=2) as br:
        out = br.run(stance)
    return p, out, batch_replay.judge(p, out, ground)


@functools.cache
def _single(formulation: str, ground: str, j: int):
    p = default_params().replace(plan={"formulation": formulation, "phi10_deg": POINTS[j][0], "dphi10": POINTS[j][1]})
    stance = plan_stance(p, t_eval=replay.sim_times(p))
    return replay.forward_replay(p, stance, ground, feedforward=False)


@pytest.mark.parametrize("ground", ["pinned", "contact"])
@pytest.mark.parametrize("formulation", ["consistent", "printed"])
def test_batch_replay_equals_forward_replay(formulation: str, ground: str) -> None:
    p, out, verdict = _batch(formulation, ground)
    for j in range(len(POINTS)):
        ref = _single(formulation, ground, j)
        for name in ("Ff", "Fn"):
            np.testing.assert_allclose(out[name][j], ref[name], rtol=0, atol=FORCE_TOL[ground], err_msg=name)
        for name in ("phi1", "phi2", "phi", "x", "z", "toe_drift"):
            np.testing.assert_allclose(out[name][j], ref[name], rtol=0, atol=STATE_TOL[ground], err_msg=name)
        # dx: central difference of the hip position vs forward_replay's J(q_i) mean(qvel), O(dt^2)
        np.testing.assert_allclose(out["dx"][j], ref["dx"], rtol=0, atol=DX_TOL[ground], err_msg="dx")
        np.testing.assert_array_equal(out["contact"][j] > 0.5, ref["contact"] > 0.5)
        # Eq. 10 on MuJoCo's output: the same values and verdicts by either route.
        from leglab.stance import eq10

        single = eq10.evaluate(ref["t"], ref["dx"], ref["z"], ref["Ff"], ref["Fn"], p.plan.mu_s)
        for name, r in single.items():
            v = verdict[name]["value"][j]
            tol = {"forward_velocity": DX_TOL[ground], "normal_force": FORCE_TOL[ground],
                   "friction": FORCE_TOL[ground] / 10}.get(name, 1e-6)
            if np.isfinite(r["value"]):
                assert abs(v - r["value"]) <= tol * max(1.0, abs(r["value"])), name
            else:
                assert v == r["value"], name
            if abs(r["value"] - r["limit"]) > tol:  # a value within tolerance of its limit may flip
                assert bool(verdict[name]["pass"][j]) == r["pass"], name


def test_slides_batch_steps_the_states_forward_replay_steps() -> None:
    """The slides ground's batch (every point's Coulomb bound rewritten between two batch steps)
    integrates, point by point, the very states of forward_replay's mj_step loop (the same model
    arithmetic on one MjData per step: MuJoCo documents its batch bit-identical to such a loop),
    and the same numbers whatever the batch's composition or thread count."""
    p, out, _ = _batch("consistent", "contact")  # 3 points, 2 threads
    for j in range(len(POINTS)):
        ref = _single("consistent", "contact", j)
        for name in ("phi1", "phi2", "phi3", "x", "z", "toe_dx", "toe_dz"):
            np.testing.assert_allclose(out[name][j], ref[name], rtol=0, atol=1e-12, err_msg=name)
    t = replay.sim_times(p)
    stance = plan_batch(p, np.deg2rad([POINTS[2][0]]), np.array([POINTS[2][1]]), t)
    with batch_replay.BatchReplay(p, "contact", threads=0) as br:
        alone = br.run(stance)
    for name, a in alone.items():
        if name != "t":
            np.testing.assert_array_equal(a[0], out[name][2], err_msg=name)


def test_solved_bound_batch_steps_the_states_forward_replay_steps() -> None:
    """With sim.friction_bound = "solved" the batch solves each point's bound in its own forwards, as
    forward_replay's loop does: the same states to 1e-12, the second point's (it slides 12 mm and lifts
    off) as well, whatever the batch's composition."""
    p = DEFAULT.replace(sim={"friction_bound": "solved"})
    t = replay.sim_times(p)
    pts = POINTS[:2]
    stance = plan_batch(p, np.deg2rad([a for a, _ in pts]), np.array([b for _, b in pts]), t)
    with batch_replay.BatchReplay(p, "contact", threads=2) as br:
        out = br.run(stance)
    for j, (phi10, dphi10) in enumerate(pts):
        pj = p.replace(plan={"phi10_deg": phi10, "dphi10": dphi10})
        ref = replay.forward_replay(pj, plan_stance(pj, t_eval=t), "contact", feedforward=False)
        for name in ("phi1", "phi2", "phi3", "x", "z", "toe_dx", "toe_dz"):
            np.testing.assert_allclose(out[name][j], ref[name], rtol=0, atol=1e-12, err_msg=name)
    with batch_replay.BatchReplay(p, "contact", threads=0) as br:
        alone = br.run(plan_batch(p, np.deg2rad([pts[1][0]]), np.array([pts[1][1]]), t))
    for name in ("phi1", "phi2", "phi3", "toe_dx", "toe_dz"):
        np.testing.assert_array_equal(alone[name][0], out[name][1], err_msg=name)


def test_a_point_whose_solved_bound_fails_stops_alone(monkeypatch) -> None:
    """The solve reports point 1 of two as not converged at its 200th step (a stand-in for a ground with no
    Coulomb root): the batch raises naming only point 1 and the non-convergence, and point 0's states are
    the per-step loop's (to 1e-12, as the test above)."""
    p = DEFAULT.replace(sim={"friction_bound": "solved"})
    t = replay.sim_times(p)
    real, calls = slides_ground.solve_bounds, {"n": 0}

    def failing(evaluate, bound, fn, mu, points=None):
        b, todo = real(evaluate, bound, fn, mu, points)
        calls["n"] += 1
        return b, todo | ((calls["n"] >= 200) & (np.arange(todo.size) == 1) & (points if points is not None else True))

    monkeypatch.setattr(slides_ground, "solve_bounds", failing)
    stance = plan_batch(p, np.deg2rad([37.0, 42.0]), np.array([0.0, -0.4]), t)
    with pytest.raises(SimulationError) as info:
        batch_replay.replay_batch(p, stance, "contact")
    err = info.value
    assert list(err.diverged) == [1] and "did not converge" in err.messages[0], err.messages
    monkeypatch.setattr(slides_ground, "solve_bounds", real)
    ref = replay.forward_replay(p, plan_stance(p, t_eval=t), "contact", feedforward=False)
    for name in ("phi1", "phi2", "phi3", "toe_dx", "toe_dz"):
        np.testing.assert_allclose(err.partial[name][0], ref[name], rtol=0, atol=1e-12, err_msg=name)


def test_default_plan_slips_when_the_forward_replay_says_so() -> None:
    """The default plan (phi10 37 deg, dphi10 0) asks |Ff|/Fn > mu_s at touch-down, so on frictional
    ground its toe must slide. Independent route: the per-step forward replay's toe drift; the
    batch's toe_slip predicate must fail, at the time that drift first reaches TOE_SLIP_LIMIT."""
    assert POINTS[0] == (DEFAULT.plan.phi10_deg, DEFAULT.plan.dphi10)
    plan = plan_stance(DEFAULT, t_eval=replay.sim_times(DEFAULT))
    assert abs(plan.Ff[0]) / plan.Fn[0] > DEFAULT.plan.mu_s  # the demand no friction cone of mu_s holds
    _, _, verdict = _batch("consistent", "contact")
    ref = _single("consistent", "contact", 0)
    t, drift = ref["t"], ref["toe_drift"]
    assert drift[0] < TOE_SLIP_LIMIT and drift.max() > TOE_SLIP_LIMIT  # starts on the point, then slides
    assert not verdict["toe_slip"]["pass"][0] and not verdict["all_pass"][0]
    # The batch's drift equals the reference's within STATE_TOL (test above), so its first crossing
    # lies between the reference's first crossings of LIMIT -+ STATE_TOL.
    tol = STATE_TOL["contact"]
    earliest = t[np.argmax(drift >= TOE_SLIP_LIMIT - tol)]
    latest = t[np.argmax(drift >= TOE_SLIP_LIMIT + tol)]
    first = verdict["toe_slip"]["first_violation_t"][0]
    assert earliest <= first <= latest, (first, earliest, latest)
    assert latest - earliest <= 3e-3  # "within a few ms": the drift crosses the limit steeply
    assert verdict["toe_slip"]["value"][0] == pytest.approx(drift.max(), abs=tol)


def test_divergence_raises_with_time_and_quantity() -> None:
    p = default_params().replace(sim={"timestep": 2e-3})  # 8x the default: the servos go unstable
    t = replay.sim_times(p)
    stance = plan_batch(p, np.deg2rad([37.0, 40.0]), np.array([0.0, 0.0]), t)
    with pytest.raises(SimulationError, match=r"t = \d+\.\d+ s: .*(diverged|warning)") as info:
        batch_replay.replay_batch(p, stance, "pinned")
    assert list(info.value.diverged) == [0, 1] and len(info.value.messages) == 2


@pytest.mark.parametrize("ground", ["pinned", "contact"])
def test_only_the_diverging_point_is_flagged(ground: str) -> None:
    """Point 1 of three gets k = 1e12 N/m (beyond MuJoCo's mjMAXVAL of 1e10 for a control) from
    t_i0 = 0.05 s on: the step at t_i0 must warn, so the state at t_i0 + dt is the first bad one.
    The other points, on the same thread's MjData (rollout and the batch reload each point's
    state), must be returned exactly as a replay without point 1 gives them."""
    p = DEFAULT
    t = replay.sim_times(p)
    stance = plan_batch(p, np.deg2rad([37.0, 40.0, 42.0]), np.array([0.0, 0.0, -0.2]), t)
    i0 = int(round(0.05 / p.sim.timestep))
    k = stance.k.copy()
    k[1, i0:] = 1e12
    bad = SimpleNamespace(t=t, q=stance.q, qd=stance.qd, qdd=stance.qdd, k=k)
    with pytest.raises(SimulationError) as info:
        batch_replay.replay_batch(p, bad, ground)
    err = info.value
    assert f"point 1: t = {t[i0] + p.sim.timestep:.6f} s: " in str(err), str(err)
    assert list(err.diverged) == [1] and len(err.messages) == 1
    # MuJoCo zeroes every control of a step with a bad one: pinned, the state after that step is
    # still finite and the stalled rows name the warning; on the free toe it is already huge.
    assert "BADCTRL" in err.messages[0] or (ground == "contact" and "diverged" in err.messages[0]), err.messages
    keep = [0, 2]
    alone = batch_replay.replay_batch(p, SimpleNamespace(t=t, q=stance.q[:, keep], qd=stance.qd[:, keep],
                                                         qdd=stance.qdd[:, keep], k=stance.k[keep]), ground)
    for name, value in alone.items():
        if name != "t":
            np.testing.assert_array_equal(err.partial[name][keep], value, err_msg=name)
    assert np.isfinite(err.partial["Fn"][keep]).all() and (err.partial["Fn"][keep] > 0).any()


def test_the_plan_must_be_on_the_step_times() -> None:
    from leglab.errors import ConfigError

    p = default_params()
    stance = plan_batch(p, np.deg2rad([37.0]), np.array([0.0]), np.linspace(0, p.plan.te, 50))
    with pytest.raises(ConfigError, match="sim_times"):
        batch_replay.replay_batch(p, stance, "pinned")


def test_feedforward_is_muJoCos_inverse_replay() -> None:
    p = default_params().replace(plan={"formulation": "printed"})
    t = replay.sim_times(p)
    stance = plan_batch(p, np.deg2rad([37.0, 44.0]), np.array([0.0, 0.5]), t)
    with batch_replay.BatchReplay(p, "pinned") as br:
        ff = br.feedforward(stance.q, stance.qd, stance.qdd, stance.k)
    for j in range(2):
        ref = SimpleNamespace(t=t, q=stance.q[:, j], qd=stance.qd[:, j], qdd=stance.qdd[:, j], k=stance.k[j])
        inv = replay.inverse_replay(p, ref)
        np.testing.assert_allclose(ff[0, j], inv["tau1"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(ff[1, j], inv["tau2"], rtol=0, atol=1e-9)


def test_feedforward_replay_equals_forward_replay_with_feedforward() -> None:
    p = default_params()
    t = replay.sim_times(p)
    stance = plan_stance(p, t_eval=t)
    out = batch_replay.replay_batch(p, stance, "pinned", feedforward=True)
    ref = replay.forward_replay(p, stance, "pinned", feedforward=True)
    for name in ("Ff", "Fn"):
        np.testing.assert_allclose(out[name][0], ref[name], rtol=0, atol=FORCE_TOL["pinned"], err_msg=name)
