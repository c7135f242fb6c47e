"""Batch replay through mujoco.rollout vs the single-case reference validate.replay.forward_replay.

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

from leglab.batch import plan_batch
from leglab.errors import SimulationError
from leglab.params import default_params
from leglab.planner import plan_stance
from validate import batch_replay, replay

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
        from leglab import constraints

        single = constraints.evaluate(ref["t"], ref["dx"], ref["z"], ref["Ff"], ref["Fn"], p.plan.mu_s)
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


def test_contact_ground_adds_slip_and_liftoff() -> None:
    _, _, verdict = _batch("consistent", "contact")
    assert {"toe_slip", "toe_contact"} <= set(verdict)
    for j in range(len(POINTS)):
        if not (verdict["toe_slip"]["pass"][j] and verdict["toe_contact"]["pass"][j]):
            assert not verdict["all_pass"][j]
        assert verdict["binding"][j] in verdict or verdict["binding"][j] == ""


def test_divergence_raises_with_time_and_quantity() -> None:
    p = default_params().replace(sim={"timestep": 2e-3})  # 8x the default: the servos go unstable
    t = replay.sim_times(p)
    stance = plan_batch(p, np.deg2rad([37.0, 40.0]), np.array([0.0, 0.0]), t)
    with pytest.raises(SimulationError, match=r"t = \d+\.\d+ s: .*(diverged|warning)") as info:
        batch_replay.replay_batch(p, stance, "pinned")
    assert list(info.value.diverged) == [0, 1] and len(info.value.messages) == 2


def test_only_the_diverging_point_is_flagged() -> None:
    """One point of a batch diverges (printed plan, contact ground, end of stance); the others,
    on the same thread's MjData after it, are unaffected (rollout resets each rollout)."""
    p = default_params().replace(plan={"formulation": "printed"})
    t = replay.sim_times(p)
    phi, dphi = np.deg2rad([37.0, 40.0, 37.0]), np.array([-1.5, 0.0, -0.2])
    stance = plan_batch(p, phi, dphi, t)
    try:
        batch_replay.replay_batch(p, stance, "contact")
    except SimulationError as exc:
        err = exc
    else:
        pytest.skip("with this model no point of the batch diverges")
    assert "point 0: t = " in str(err) and list(err.diverged) == [0]
    for j in (1, 2):  # the good points' partial outputs equal a replay without the bad one
        alone = batch_replay.replay_batch(p, SimpleNamespace(t=t, q=stance.q[:, j:j + 1], qd=stance.qd[:, j:j + 1],
                                                             qdd=stance.qdd[:, j:j + 1], k=stance.k[j:j + 1]), "contact")
        np.testing.assert_array_equal(err.partial["Fn"][j], alone["Fn"][0])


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
