"""Drake, the second engine: identity with leglab's consistent model, inverse and forward replays.

Expected values: leglab's analytic model (an independent route: closed-form Lagrangian vs Drake's
rigid-body algorithms), the plan itself, the agreement targets (validate/judge/tolerances.py), rolling
kinematics, and for the sliding toe the figures of an independent stick-slip computation run in the test
(leglab.contact.reference), within validate/judge/tolerances.py's contact events.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from leglab.errors import ConfigError, SimulationError
from leglab.model import consistent
from leglab.model.params import Params, load_params
from leglab.stance.planner import plan_stance
from validate.drake import model as dm
from validate.drake import replay as dr
from validate.engines import contact_summary
from validate.judge.tolerances import TOE_SLIP_LIMIT, TOLERANCES
from validate.mujoco.replay import sim_times

FWD_PINNED, FWD_CONTACT = TOLERANCES[("forward", "pinned")], TOLERANCES[("forward", "contact")]
# Drake's inverse dynamics and the plan are the same equations of the same rigid bodies (no
# four-bar links in the Drake model): they agree to rounding; 1e-9 leaves room for sum order only.
ROUNDING_REL = 1e-9


@functools.cache
def _plan(sets: tuple[str, ...] = ()):
    p = load_params(sets=sets)
    return p, plan_stance(p, t_eval=sim_times(p))


@functools.cache
def _forward(sets: tuple[str, ...] = (), ground: str = "pinned"):
    p, stance = _plan(sets)
    return dr.forward_replay(p, stance, ground)


def _bw(p: Params) -> float:
    return p.body_weight


def _rel(a, b) -> float:
    return float(np.abs(np.asarray(a) - b).max() / np.abs(b).max())


@pytest.mark.parametrize("ground", ["pinned", "free"])
@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_identity_with_the_consistent_model(ground: str, law: str) -> None:
    """Mass matrix, bias, gravity, spring and damper at random states, mapped to q by Jq = A (qj = A q)."""
    p = load_params(sets=[f"spring.law={law}"])
    damped = p.replace(spring={"damping": 0.05})
    leg = dm.build(p, ground)
    _, pc = leg.context()
    jq = np.zeros((leg.plant.num_velocities(), 3))
    jq[leg.hinge_v] = dm.A
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, qd, k = rng.uniform(-1.2, 1.2, 3), rng.uniform(-8, 8, 3), rng.uniform(100, 1e4)
        leg.set_state(pc, q, qd)
        m = jq.T @ leg.plant.CalcMassMatrix(pc) @ jq
        np.testing.assert_allclose(m, consistent.mass_matrix(p, q), rtol=0, atol=1e-12 * np.abs(m).max())
        bias = jq.T @ leg.plant.CalcBiasTerm(pc)
        np.testing.assert_allclose(bias, consistent.centrifugal(p, q, qd), rtol=0, atol=1e-12 * (1 + np.abs(bias).max()))
        grav = -jq.T @ leg.plant.CalcGravityGeneralizedForces(pc)
        np.testing.assert_allclose(grav, consistent.gravity(p, q), rtol=0, atol=1e-12 * np.abs(grav).max())
        spring, length = leg.spring_force(pc, p, k)
        np.testing.assert_allclose(-jq.T @ spring, consistent.spring(p, q, k), rtol=0, atol=1e-9)
        both, _ = leg.spring_force(pc, damped, k)
        np.testing.assert_allclose(-jq.T @ (both - spring), consistent.damping(damped, q, qd), rtol=0, atol=1e-12)
        assert length == pytest.approx(float(consistent.spring_length(p, q)), abs=1e-14)


@pytest.mark.parametrize("sets", [(), ("spring.damping=0.02",), ("spring.law=linear", "spring.damping=2.0")])
def test_inverse_replay_equals_the_plan(sets: tuple[str, ...]) -> None:
    p, stance = _plan(sets)
    inv = dr.inverse_replay(p, stance)
    for name in ("tau1", "tau2", "Ff", "Fn"):
        assert _rel(inv[name], getattr(stance, name)) < ROUNDING_REL, name
    # The plan's own residual (its row 3 is linearized), about 1e-3 N m: Drake sees the same.
    np.testing.assert_allclose(inv["ankle_residual"], stance.ankle_residual, atol=1e-9)


@pytest.mark.parametrize("sets", [(), ("spring.law=linear",)])
def test_forward_replay_pinned_meets_the_targets(sets: tuple[str, ...]) -> None:
    p, stance = _plan(sets)
    f = _forward(sets)
    np.testing.assert_allclose(f["t"], sim_times(p))
    assert np.abs(f["phi"] - stance.phi).max() < FWD_PINNED["phi"][0]
    for name in ("Ff", "Fn"):
        assert np.abs(f[name] - getattr(stance, name)).max() < FWD_PINNED[name][1] * _bw(p), name
    # The linear law's plan leaves 18x the torsional residual at its passive ankle (1.8e-2 N m,
    # its row 3 is linearized): the ankle drifts from the plan and tau1 with it, at every time
    # step alike (2.4 % at 1e-4 s and 5e-5 s), so only the torsional plan is held to tau1's target.
    for name in ("tau1", "tau2") if not sets else ("tau2",):
        assert _rel(f[name], getattr(stance, name)) < FWD_PINNED[name][1], name
    for name in ("x", "z"):
        assert np.abs(f[name] - getattr(stance, name)).max() < FWD_PINNED[name][0], name
    # The hip velocity (Drake's Jacobian times the mid-step velocity) is the rate of the hip position.
    inner = slice(2, -2)
    for pos, vel in (("x", "dx"), ("z", "dz")):
        rate = np.gradient(f[pos], f["t"])
        assert np.abs(f[vel] - rate)[inner].max() < 1e-3 * np.abs(rate).max(), vel
    assert np.all(f["toe_drift"] == 0) and np.all(f["contact"] == 1)
    np.testing.assert_allclose(f["xz_hip"], np.stack([f["x"], f["z"]], axis=1), atol=1e-12)


def test_contact_with_large_friction_sticks() -> None:
    """mu = 2: the plan stays inside the cone, so the toe only rolls (sphere centre moves -r dphi3)."""
    sets = ("plan.mu_s=2.0",)
    p, stance = _plan(sets)
    f = _forward(sets, "contact")
    assert np.abs(f["toe_dx"]).max() < 0.2 * TOE_SLIP_LIMIT  # 0.2 mm x 14 deg of rolling: 0.05 mm
    rolling = -p.drake.toe_radius * (f["phi3"] - f["phi3"][0])
    assert np.abs(f["toe_dx"] - rolling).max() < 5e-6  # the contact point itself creeps < 5 um
    assert np.all(f["contact"] == 1)
    late = f["t"] >= 0.01
    for name in ("Ff", "Fn"):
        assert np.abs(f[name] - getattr(stance, name))[late].max() < FWD_CONTACT[name][1] * _bw(p), name


def test_contact_of_the_default_plan_slides_on_the_floor() -> None:
    """Drake's slip of the default plan (onset, end of sliding, final slip, no lift-off) against the analytic
    contact reference of the same plan computed here (leglab.contact.reference with the engines' servo law: an
    independent stick-slip computation), within the contact events' tolerances (validate/judge/tolerances.py
    CONTACT_EVENTS); the toe on the floor after touch-down and Fn without spikes."""
    from leglab.contact import reference as contact
    from validate.judge.contact_metrics import reference_metrics
    from validate.judge.tolerances import CONTACT_EVENTS

    p, stance = _plan()
    f = _forward((), "contact")
    s = contact_summary(f)
    ref = reference_metrics(contact.simulate(p, stance, t_eval=sim_times(p), servo=(p.sim.kp, p.sim.kv)), p.plan.te)
    assert ref["slip_onset_s"] is not None and ref["liftoff_s"] is None  # it slides, and stays down to te
    for key, (tol_abs, tol_rel) in CONTACT_EVENTS.items():
        if ref[key] is None:
            assert s[key] is None, (key, s[key])
        else:
            assert abs(s[key] - ref[key]) <= max(tol_abs, tol_rel * abs(ref[key])), (key, s[key], ref[key])
    assert s["steps_off_floor"] == 0
    after = f["t"] >= 0.005
    assert f["Fn"][after].min() > 0
    # A rigid toe's Fn is continuous; MuJoCo's chatter jumps by more than a body weight per step.
    assert np.abs(np.diff(f["Fn"][after])).max() < 0.1 * _bw(p)
    assert np.abs(f["toe_dz"]).max() < 1e-4  # sinks at most its compliance's share: < 0.1 mm


def test_divergence_raises_with_time_and_quantity() -> None:
    p, stance = _plan(("drake.time_step=0.01",))  # the explicit servo (kp 2e4) is unstable at 10 ms
    with pytest.raises(SimulationError, match=r"t = \d+\.\d+ s: Drake diverged, v\[\d+\] = .*coordinate"):
        dr.forward_replay(p, stance, "pinned")


@pytest.mark.parametrize("item, message", [
    ("drake.approximation=convex", "drake.approximation = 'convex': unknown option; allowed: tamsi, lagged, sap, similar"),
    ("drake.time_step=0", "drake.time_step = 0.0: out of range; allowed: 1e-06 <= time_step <= 0.01 s ("),
    ("drake.dissipation=-1", "drake.dissipation = -1.0: out of range; allowed: 0 <= dissipation <= 10000 s/m ("),
    ("drake.stiffness=0", "drake.stiffness = 0.0: out of range; allowed: 1 <= stiffness <= 1e+10 N/m ("),
    ("drake.time_step=0.5", "drake.time_step = 0.5: out of range; allowed: 1e-06 <= time_step <= 0.01 s ("),
])
def test_bad_drake_settings(item: str, message: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_params(sets=[item])
    assert str(info.value).startswith(message)


def test_forward_replay_rejects_the_free_ground() -> None:
    p, stance = _plan()
    with pytest.raises(ConfigError, match="allowed for the forward replay: pinned, contact"):
        dr.forward_replay(p, stance, "free")


def test_the_floor_reaches_past_where_long_runs_go() -> None:
    """The floor is level wherever a run goes: the toe pressed 10 um in has the same penetration 20 m either side
    of the start (~200 strides at the named gait's 0.1 m a stride) as at it."""
    leg = dm.build(load_params(), "contact")
    _, pc = leg.context()
    query = leg.plant.get_geometry_query_input_port().Eval(pc)
    depths = []
    for x in (0.0, 20.0, -20.0):
        leg.set_state(pc, np.zeros(3), np.zeros(3), (x, -1e-5))
        pairs = query.ComputePointPairPenetration()
        depths.append(max((pp.depth for pp in pairs), default=0.0))
    assert depths[0] > 0.0
    np.testing.assert_allclose(depths[1:], depths[0], rtol=1e-9)
