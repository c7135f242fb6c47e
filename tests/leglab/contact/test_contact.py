"""The analytic contact reference (leglab.contact.reference, leglab.model.freetoe) against independent routes."""

from __future__ import annotations

import numpy as np
import pinocchio as pin  # a pinned test dependency: its absence fails, never skips
import pytest
from scipy.integrate import simpson, solve_ivp

from leglab.contact import reference as contact
from leglab.errors import ConfigError, PlanError
from leglab.model import consistent, freetoe, kinematics
from leglab.model.params import default_params
from leglab.stance import planner
from tests.leglab.pinocchio_leg import free_toe_chain

RNG = np.random.default_rng(8)


@pytest.fixture(scope="module")
def default_run():
    p = default_params()
    return p, planner.plan_stance(p), contact.simulate(p)


# --- the free-toe equations --------------------------------------------------------------------


def test_free_toe_equations_match_pinocchio():
    """M and h of the 5-DOF free-toe leg equal Pinocchio's CRBA and RNEA (independent rigid-body code)."""
    p = default_params()
    model, _, t = free_toe_chain(p)
    data = model.createData()
    for _ in range(5):
        q = RNG.uniform(-1.0, 1.0, 3)
        qd = RNG.uniform(-10.0, 10.0, 3)
        toe = RNG.uniform(-0.1, 0.1, 2)
        toe_v = RNG.uniform(-1.0, 1.0, 2)
        big_q = t @ np.concatenate([toe, q])
        big_v = t @ np.concatenate([toe_v, qd])
        m_pin = pin.crba(model, data, big_q)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        h_pin = pin.nonLinearEffects(model, data, big_q, big_v)
        np.testing.assert_allclose(freetoe.mass_matrix(p, q), t.T @ m_pin @ t, rtol=0, atol=1e-13)
        np.testing.assert_allclose(freetoe.bias(p, q, qd), t.T @ h_pin, rtol=0, atol=1e-11)


def test_free_toe_reduces_to_pinned_chain():
    """Lower-right block = the pinned M; h's angle rows = pinned c + g; toe rows = centroid theorem."""
    p = default_params()
    q, qd, qdd = RNG.uniform(-1, 1, 3), RNG.uniform(-5, 5, 3), RNG.uniform(-50, 50, 3)
    m5 = freetoe.mass_matrix(p, q)
    np.testing.assert_allclose(m5[2:, 2:], consistent.mass_matrix(p, q), atol=1e-15)
    h = freetoe.bias(p, q, qd)
    np.testing.assert_allclose(h[2:], consistent.centrifugal(p, q, qd) + consistent.gravity(p, q), atol=1e-12)
    np.testing.assert_allclose(m5[:2, 2:] @ qdd + h[:2], consistent.grf(p, q, qd, qdd), atol=1e-12)


# --- the hybrid simulation -------------------------------------------------------------------


def _pinned_route(p, stance, residual):
    """phi3(t) by integrating row 3 of the pinned consistent dynamics directly (an independent route)."""
    plan = p.plan
    sol = contact._Drive(p, False, None).sol  # phi1(t) as the servos get it
    m33 = consistent.inertia_constants(p)["M33"]

    def rhs(t, y):
        p1, p1d = sol.sol(t)
        a, ad, add, k, phi = planner.drive(p, t, p1, p1d)
        q, qd = np.array([a[0], a[1], y[0]]), np.array([ad[0], ad[1], y[1]])
        rest = consistent.row3(p, q, qd, np.array([add[0], add[1], 0.0]), k)  # row 3 with phi3'' = 0
        extra = 0.0
        if residual:  # the plan's own residual: row 3 at the planned phi3 = phi1 + phi
            plan_q = np.array([a[0], a[1], a[0] + phi[0]]), np.array([ad[0], ad[1], ad[0] + phi[1]])
            extra = consistent.row3(p, *plan_q, np.array([add[0], add[1], add[0] + phi[2]]), k)
        return [y[1], (extra - rest) / m33]

    y0 = [stance.q[2, 0], stance.qd[2, 0]]
    return solve_ivp(rhs, (0, plan.te), y0, method="DOP853", rtol=1e-11, atol=1e-13, t_eval=stance.t).y


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_large_mu_is_the_pinned_toe(law):
    """mu = 5 (the plan asks at most 0.74): the toe never moves; phi3 equals the pinned row-3 integration, and with the plan's
    residual at the ankle it equals the plan itself (the residual makes the plan exact)."""
    p = default_params().replace(plan={"mu_s": 5.0, "n_samples": 81}, spring={"law": law})
    stance = planner.plan_stance(p)
    passive = contact.simulate(p, stance)
    assert passive.transitions == [] and np.all(passive.mode == contact.STICK)
    assert np.max(np.abs(passive.toe_x)) == 0.0
    route = _pinned_route(p, stance, residual=False)
    np.testing.assert_allclose(passive.q[2], route[0], rtol=0, atol=1e-9)
    held = contact.simulate(p, stance, residual=True)
    np.testing.assert_allclose(held.phi, stance.phi, rtol=0, atol=1e-9)
    np.testing.assert_allclose(held.Fn, stance.Fn, rtol=0, atol=1e-6)
    np.testing.assert_allclose(held.tau1, stance.tau1, rtol=0, atol=1e-6)
    # A truly passive ankle leaves the plan by a measurable amount (the linearisation error):
    off = np.max(np.abs(passive.phi - stance.phi))
    assert 1e-5 < off < (3e-4 if law == "torsional" else 5e-3)


def _in_event_tolerance(key: str, value, expected) -> bool:
    """validate/judge/tolerances.py CONTACT_EVENTS: within max(tol_abs, tol_rel |expected|); None only with None."""
    from validate.judge.tolerances import CONTACT_EVENTS

    if value is None or expected is None:
        return value is None and expected is None
    tol_abs, tol_rel = CONTACT_EVENTS[key]
    return abs(value - expected) <= max(tol_abs, tol_rel * abs(expected))


def test_default_slides_then_sticks(default_run):
    """Default plan at mu 0.6: |Ff|/Fn = 0.74 at touch-down, so it slides from t = 0 and sticks again.

    The slip's figures (0.5 mm onset, end of sliding, final slip, no lift-off) are held to an independent
    route computed here: MuJoCo's forward replay of the same plan on its frictional ground (its own contact
    solver), against the reference run with the same servo law, within the contact events' tolerances."""
    from validate.engines import contact_summary
    from validate.judge.contact_metrics import reference_metrics
    from validate.mujoco.replay import forward_replay, sim_times

    p, stance, r = default_run
    assert r.mode[0] == contact.SLIDE_FWD and r.mode[-1] == contact.STICK
    assert [(a, b) for _, a, b in r.transitions] == [("slide+", "stick")]
    assert np.all(r.toe_z == 0.0)
    # the plan asks more than mu_s at touch-down (its own Eq. 10 ratio): sliding from t = 0 is the only mode
    assert abs(stance.Ff[0]) / stance.Fn[0] > p.plan.mu_s
    # Coulomb's law holds in every sample: |Ff| <= mu_s Fn, equality while sliding
    sliding = np.abs(r.mode) == 1
    np.testing.assert_allclose(np.abs(r.Ff[sliding]), p.plan.mu_k * r.Fn[sliding], rtol=1e-12)
    assert np.all(np.abs(r.Ff) <= p.plan.mu_s * r.Fn * (1 + 1e-12))
    t = sim_times(p)
    on_steps = planner.plan_stance(p, t_eval=t)
    servo = contact.simulate(p, on_steps, t_eval=t, servo=(p.sim.kp, p.sim.kv))
    ref = reference_metrics(servo, p.plan.te)
    engine = contact_summary(forward_replay(p, on_steps, "contact"))
    for key in ("slip_onset_s", "slip_end_s", "slip_final_m", "liftoff_s"):
        assert _in_event_tolerance(key, ref[key], engine[key]), (key, ref[key], engine[key])
    # the ideal servos' reference (the fixture) slips the same way, as far as the events can tell
    ideal = reference_metrics(r, p.plan.te)
    for key in ("slip_onset_s", "slip_final_m", "liftoff_s"):
        assert _in_event_tolerance(key, ideal[key], engine[key]), (key, ideal[key], engine[key])


def _event_value(p, r, before, after):
    """The event function of the transition ``before -> after`` on a result's samples."""
    if before == "stick" and after != "flight":
        return p.plan.mu_s * r.Fn - np.abs(r.Ff)
    if after == "flight":
        return r.Fn
    if before.startswith("slide"):
        return r.toe_dx
    return r.toe_z


def test_transitions_located_to_a_microsecond():
    """Each transition is where its event function, sampled just before it in the old mode and
    extrapolated linearly, crosses zero: to well within 1e-6 s (the required location accuracy)."""
    p = default_params().replace(plan={"mu_s": 0.4})
    r = contact.simulate(p)
    kinds = {(a, b) for _, a, b in r.transitions}
    assert {("slide+", "stick"), ("stick", "slide+"), ("slide+", "flight"), ("flight", "slide+")} <= kinds
    d1, d2 = 2e-6, 4e-6
    probes = np.sort(np.concatenate([[t - d1, t - d2] for t, _, _ in r.transitions]))
    s = contact.simulate(p, t_eval=probes)
    for t_ev, before, after in r.transitions:
        i = int(np.searchsorted(probes, t_ev - d1 - 1e-12))
        assert s.mode[i] == s.mode[i - 1] == {v: k for k, v in contact.MODES.items()}[before]
        g = _event_value(p, s, before, after)
        g1, g2 = g[i], g[i - 1]  # at t_ev - d1 and t_ev - d2
        crossing = (t_ev - d1) + g1 * (d2 - d1) / (g2 - g1)
        assert abs(crossing - t_ev) < 1e-8, (t_ev, before, after, crossing - t_ev)


@pytest.mark.parametrize("spring", [{}, {"law": "linear", "damping": 300.0}, {"damping": 0.5}],
                         ids=["torsional", "linear-damped", "torsional-damped"])
def test_work_energy_balance_while_sliding(spring):
    """Friction work + motor work + the spring's k(t) term - the damper's dissipation = change of
    kinetic + potential energy, segment by segment (the torques jump at a transition), by Simpson's rule."""
    p = default_params().replace(plan={"te": 0.06}, spring=spring)
    first = contact.simulate(p, t_eval=np.array([0.0]))
    assert first.mode[0] == contact.SLIDE_FWD
    edges = [0.0] + [t for t, _, _ in first.transitions] + [0.06]
    total_work = total_change = friction = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        t = np.linspace(a, b - (1e-9 if b < 0.06 else 0.0), 801)
        r = contact.simulate(p, t_eval=t)
        energy = [freetoe.energy(p, r.q[:, i], r.qd[:, i], r.toe_z[i], np.array([r.toe_dx[i], r.toe_dz[i]]), r.k[i])
                  for i in (0, -1)]
        dk = np.gradient(r.k, t, edge_order=2)
        dvs_dk = consistent.spring_energy(p, r.q, 1.0)  # Vs is linear in k
        power = (r.tau1 * r.qd[0] + r.tau2 * r.qd[1] + r.Ff * r.toe_dx + r.Fn * r.toe_dz + dvs_dk * dk
                 - consistent.dissipation(p, r.q, r.qd))
        total_work += simpson(power, x=t)
        total_change += energy[1] - energy[0]
        friction += simpson(r.Ff * r.toe_dx, x=t)
    assert friction < -1e-3  # sliding dissipates (about -0.03 J)
    assert abs(total_work - total_change) < 1e-7  # J, of a ~2 J change


def test_touchdown_deflection_is_the_initial_state():
    """plan.phi0_deg, plan.dphi0 set the ankle at t = 0 (toe at rest at the origin)."""
    p = default_params().replace(plan={"phi0_deg": 2.0, "dphi0": 0.5, "mu_s": 5.0, "n_samples": 61})
    stance = planner.plan_stance(p)
    r = contact.simulate(p, stance, residual=True)
    assert r.phi[0] == pytest.approx(np.deg2rad(2.0), abs=1e-15)
    assert r.qd[2, 0] - r.qd[0, 0] == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_allclose(r.phi, stance.phi, atol=1e-9)


def test_kinetic_friction_changes_the_slip(default_run):
    _, _, base = default_run
    lower = contact.simulate(default_params().replace(plan={"mu_k": 0.5}))
    assert lower.toe_x[-1] > 1.5 * base.toe_x[-1]
    first_stick = lambda r: next(t for t, a, b in r.transitions if b == "stick")  # noqa: E731
    assert first_stick(lower) > first_stick(base)


def test_printed_plan_runs_with_consistent_physics():
    """The printed plan's phi1, phi2, k(t); the GRF is the consistent (centroid theorem), not the printed one."""
    p = default_params().replace(plan={"formulation": "printed", "n_samples": 101})
    stance = planner.plan_stance(p)
    r = contact.simulate(p, stance)
    np.testing.assert_allclose(r.q[:2], stance.q[:2], atol=1e-12)
    np.testing.assert_allclose(r.k, stance.k, rtol=1e-12)
    on = r.mode == contact.STICK
    grf = consistent.grf(p, r.q[:, on], r.qd[:, on], r.qdd[:, on])
    np.testing.assert_allclose(r.Ff[on], grf[0], atol=1e-9)
    np.testing.assert_allclose(r.Fn[on], grf[1], atol=1e-9)
    assert r.meta["physics"] == "consistent" and r.meta["plan_formulation"] == "printed"


def test_result_columns(default_run):
    _, stance, r = default_run
    cols = r.columns()
    assert list(cols)[: len(planner.CSV_COLUMNS)] == list(planner.CSV_COLUMNS)
    assert list(cols)[len(planner.CSV_COLUMNS):] == list(contact.EXTRA_COLUMNS)
    np.testing.assert_array_equal(r.t, stance.t)
    hip = kinematics.point(kinematics.coefficients(default_params())["hip"], r.q)[0]
    np.testing.assert_allclose(r.x, r.toe_x + hip[0], atol=1e-15)


@pytest.mark.parametrize("mu_k", [-0.1, 0.61])
def test_mu_k_out_of_range(mu_k):
    with pytest.raises(ConfigError, match=rf"plan.mu_k = {mu_k}: .*allowed: 0 <= mu_k"):
        default_params().replace(plan={"mu_k": mu_k})


def test_mu_k_follows_mu_s():
    p = default_params()
    assert p.plan.mu_k == p.plan.mu_s
    assert p.replace(plan={"mu_s": 0.8}).plan.mu_k == 0.8
    assert "plan.mu_k" in p.derived


def test_no_consistent_mode(monkeypatch):
    """Neither slide nor flight consistent (Painleve): a toe at rest jams (sticks beyond the cone,
    recorded), a moving one is an error (PlanError), never a guess."""
    p = default_params()
    hy = contact.Hybrid(p, contact._Drive(p, False, None))
    y = contact._initial_state(hy.drive)
    into_ground = (np.array([0.0, -1.0, 0, 0, 0]), np.array([0.0, 1.0]), None, None, None)
    monkeypatch.setattr(hy, "evaluate", lambda t, y, mode: into_ground)
    assert hy.leave(0.01, y) == contact.JAM and hy.jams == [0.01]
    y[5] = 0.1
    with pytest.raises(PlanError, match="no consistent contact mode"):
        hy.leave(0.0, y)
