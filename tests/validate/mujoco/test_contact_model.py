"""The frictional ground on the toe's root slides (validate/mujoco/slides_ground.py), from MuJoCo's own output.

Expected values come from Coulomb's law and the unilateral contact (the physics the model must
show), from the pinned model (an independent constraint: joint equalities), and from the analytic
contact reference leglab.contact.reference (numpy/scipy; judged by validate.judge.contact).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from leglab.contact import reference as contact
from leglab.errors import ConfigError
from leglab.model.params import default_params, load_params
from leglab.stance.planner import plan_stance
from validate.judge.contact import judge_engine
from validate.judge.contact_metrics import reference_metrics
from validate.judge.tolerances import CONTACT_REFERENCE_SETTLE
from validate.mujoco import batch_replay, replay, slides_ground
from validate.mujoco import model as mm

P = default_params()
BW = P.total_mass * P.leg.g


def _run(sets=(), ground="contact"):
    p = load_params(sets=list(sets))
    stance = plan_stance(p, t_eval=replay.sim_times(p))
    return p, stance, replay.forward_replay(p, stance, ground)


@pytest.fixture(scope="module")
def default_run():
    return _run()


def test_ground_is_one_sided() -> None:
    """Pulled up by 3 body weights at the rack, the toe leaves the floor and the floor never pulls."""
    model = mm.build_model(P, "contact")
    data = mujoco.MjData(model)
    q = np.deg2rad([37.0, 18.6, 37.0])
    mm.set_state(model, data, q, np.zeros(3))
    idx = mm.Index.of(model)
    data.ctrl[idx.motor1], data.ctrl[idx.motor2], data.ctrl[idx.spring] = q[0], q[1], 1e4  # hold the pose
    data.xfrc_applied[model.body("rack").id, 2] = 3 * BW
    fric = slides_ground.LaggedFriction(model, P)
    fn, z = [], []
    for _ in range(200):
        mujoco.mj_step(model, data)
        fric.update(model, data)
        fn.append(fric.normal_force(data))
        z.append(data.qpos[model.jnt_qposadr[model.joint("toe_z").id]])
    assert min(fn) >= 0.0  # a limit constraint pushes only
    assert z[-1] > 1e-3 and fn[-1] == 0.0  # lifted: no force holds it down


def test_friction_is_coulomb_bounded(default_run) -> None:
    """|Ff| <= mu Fn in MuJoCo's constraint forces, and |Ff| = mu Fn while the toe slides.

    After the first 5 ms (the servos' start transient, where Fn falls by 12 N in 1 ms): the
    bound is mu times Fn predicted one step ahead, exact to O(dt^2 Fn''); 1e-3 BW allows that."""
    p, _, f = default_run
    late = f["t"] >= CONTACT_REFERENCE_SETTLE
    assert np.all(f["Fn"] >= 0.0)
    excess = np.abs(f["Ff"]) - p.plan.mu_s * f["Fn"]
    assert excess[late].max() < 1e-3 * BW
    v = np.gradient(f["toe_dx"], f["t"])
    sliding = late & (np.abs(v) > 0.01) & (f["t"] < 0.035)  # the default plan slides forward until ~41 ms
    assert sliding.sum() > 50
    np.testing.assert_allclose(np.abs(f["Ff"][sliding]), p.plan.mu_s * f["Fn"][sliding], rtol=1e-2)  # the predicted Fn: 0.5 % early on
    assert np.all(f["Ff"][sliding] * v[sliding] < 0)  # friction on the leg opposes the toe's velocity


def test_large_friction_sticks_like_the_pin() -> None:
    """mu_s = 2: the toe stays put (0.05 mm) and the GRF is the pinned model's (joint equalities)."""
    sets = ("plan.mu_s=2.0",)
    p, _, contact = _run(sets)
    _, _, pinned = _run(sets, "pinned")
    assert np.abs(contact["toe_dx"]).max() < 5e-5 and np.abs(contact["toe_dz"]).max() < 5e-5
    for name in ("Ff", "Fn"):
        assert np.abs(contact[name] - pinned[name]).max() < 5e-3 * BW, name
    assert contact["contact"].all()


def test_toe_stays_on_the_floor_while_sliding(default_run) -> None:
    """The stock geom contact lifts a sliding toe (convex cone); the slides model never does."""
    p, _, f = default_run
    assert f["toe_dx"].max() > 5e-3  # it slides millimetres
    assert f["contact"].all() and np.abs(f["toe_dz"]).max() < 1e-6


def test_batch_replay_equals_forward_replay_on_slides_ground(default_run) -> None:
    """The batch path (mujoco.batch, the bound rewritten between steps) gives forward_replay's steps."""
    p, stance, _ = default_run
    f = replay.forward_replay(p, stance, "contact", feedforward=False)
    out = batch_replay.replay_batch(p, stance, "contact")
    for name in ("Ff", "Fn"):
        assert np.abs(out[name][0] - f[name]).max() < 1e-6, name
    assert np.abs(out["toe_dx"][0] - f["toe_dx"]).max() < 1e-9
    np.testing.assert_array_equal(out["contact"][0], f["contact"])


def test_agrees_with_the_analytic_reference_on_the_default_plan(default_run) -> None:
    """Slip onset, end, final displacement and contact within the targets; the GRF within 3 % BW
    RMS away from the stick transition (validate.studies.contact: after it, the PD servos ring)."""
    p, stance, f = default_run
    ref = contact.simulate(p, stance, t_eval=f["t"])
    c = judge_engine(p, f["t"], ref, reference_metrics(ref, p.plan.te), f)
    for key in ("slip_onset_s", "slip_end_s", "slip_final_m", "liftoff_s"):
        assert c["events"][key]["pass"], (key, c["events"][key])
    assert c["contact"]["steps_off_floor"] == 0, c["contact"]
    t = f["t"]
    away = (t >= CONTACT_REFERENCE_SETTLE) & ((t < c["events"]["slip_end_s"]["reference"] - 3e-3) | (t > 0.07))
    for name in ("Ff", "Fn"):
        err = (f[name] - getattr(ref, name))[away] / BW
        assert np.sqrt(np.mean(err**2)) < 0.03 and np.abs(err).max() < 0.10, name


def test_agrees_with_the_pd_servo_reference_within_every_target(default_run) -> None:
    """With the engines' servo law in the reference too (PD kp, kv + feed-forward), every target of
    validate.judge.contact holds on the default plan (measured: GRF 0.3 % BW RMS, 3.7 % max)."""
    p, stance, f = default_run
    ref = contact.simulate(p, stance, t_eval=f["t"], servo=(p.sim.kp, p.sim.kv))
    c = judge_engine(p, f["t"], ref, reference_metrics(ref, p.plan.te), f)
    failed = {k: v for group in ("signals", "events") for k, v in c[group].items() if not v["pass"]}
    assert c["pass"], (failed, c["contact"]["steps_off_floor"])


@pytest.mark.parametrize("key, value, match", [
    ("sim.contact_model", '"mud"', "allowed: slides, geom"),
    ("sim.cone", '"round"', "allowed: elliptic, pyramidal"),
    ("sim.toe_geom", '"cone"', "allowed: sphere, box"),
    ("sim.noslip_iterations", "-1", "noslip_iterations"),
    ("sim.solver_iterations", "0", "solver_iterations"),
    ("sim.impratio", "0", "0 < impratio <= 10000"),
    ("sim.contact_dampratio", "-1", "0 < contact_dampratio <= 100"),
    ("sim.solver_tolerance", "-1e-3", "0 <= solver_tolerance <= 0.01"),
])
def test_bad_contact_settings_are_config_errors(key, value, match) -> None:
    with pytest.raises(ConfigError, match=match):
        load_params(sets=[f"{key}={value}"])


def test_solved_bound_is_coulomb_at_every_step(default_run) -> None:
    """sim.friction_bound = "solved": |Ff| <= mu Fn at every step, the first included, and |Ff| = mu Fn
    while the toe slides, to the solve's 1e-9 (Coulomb's law, no allowance for a lag). The predicted bound,
    the same run otherwise, exceeds mu Fn by more than 20 % in the first steps (the plan asks 0.743 at t = 0)."""
    _, _, predicted = default_run
    q, _, f = _run(("sim.friction_bound=solved",))
    mu = q.plan.mu_s
    assert np.all(f["Fn"] >= 0.0)
    assert np.all(np.abs(f["Ff"]) <= mu * f["Fn"] * (1 + 1e-8) + 1e-12)
    assert np.max(np.abs(predicted["Ff"]) - 1.2 * mu * predicted["Fn"]) > 0.0
    v = np.gradient(f["toe_dx"], f["t"])
    sliding = (np.abs(v) > 0.01) & (f["t"] < 0.035)
    assert sliding.sum() > 100
    np.testing.assert_allclose(np.abs(f["Ff"][sliding]), mu * f["Fn"][sliding], rtol=1e-8)
    assert np.all(f["Ff"][sliding] * v[sliding] < 0)


def test_solve_bounds_meets_coulombs_fixed_point_on_model_grounds() -> None:
    """Model grounds Fn(b) with closed-form answers: Fn = a - c b (a bound that holds the toe back unloads
    it): b = mu a / (1 + mu c); Fn not depending on b (sticking): b = mu a; Fn = min(a + 2 b, S) (friction
    loading the toe, as at a landing, until it sticks): b = mu S, also where mu Fn(b) grows only 5 % faster
    than b (S = 1e6 N, which plain fixed-point steps reach only in ~190 steps); mu Fn jumping over b at 10 N (no root):
    the bracket's lower end, inside the cone; Fn = a + 2 b with mu = 1 (no sticking regime): not converged;
    a point left out: untouched."""
    a = np.array([50.0, 30.0, 100.0, 20.0, 10.0, 40.0, 100.0])
    mu = np.array([0.6, 0.6, 0.6, 1.0, 1.0, 0.6, 0.6])
    touched = np.zeros(a.size, bool)

    def fn_of(b):
        return np.array([a[0] - 0.4 * b[0], a[1], min(a[2] + 2 * b[2], 300.0), a[3] if b[3] < 10.0 else 0.0,
                         a[4] + 2 * b[4], a[5], min(a[6] + 1.75 * b[6], 1e6)])

    held = np.full(a.size, np.nan)  # what the model holds: each point's last evaluated bound

    def evaluate(b, active):
        touched[active] = True
        held[active] = b[active]
        return fn_of(b)

    for start in (0.0, 15.0):  # the jump's point from below its root and from above (r < 0 there)
        touched[:], held[:] = False, np.nan
        bound = np.array([5.0, 3.0, 0.0, start, 0.0, 1.0, 0.0])
        points = np.array([True] * 5 + [False, True])
        b, failed = slides_ground.solve_bounds(evaluate, bound, fn_of(bound), mu, points=points)
        np.testing.assert_array_equal(failed, [False, False, False, False, True, False, False])
        assert b[0] == pytest.approx(mu[0] * a[0] / (1 + mu[0] * 0.4), rel=1e-9)
        assert b[1] == pytest.approx(mu[1] * a[1], rel=1e-12)
        assert b[2] == pytest.approx(mu[2] * 300.0, rel=1e-9)
        assert 10.0 * (1 - 1e-8) < b[3] < 10.0 and mu[3] * fn_of(b)[3] >= b[3]
        np.testing.assert_array_equal(b[:4], held[:4])  # the model holds the bounds returned
        assert not touched[5] and b[5] == bound[5]
        assert b[6] == pytest.approx(mu[6] * 1e6, rel=1e-9)  # mu Fn(b) / b = 1.05 + 60 / b: plain fixed-point
        # steps would need ~190 steps to climb to sticking's regime
