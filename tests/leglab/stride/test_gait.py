"""The periodic-gait search (leglab.stride.gait, leglab.stride.screen).

Expected values: the stride itself (leglab.stride.stride, tested in test_stride.py) evaluated at points the
search did not choose, for the claim the search makes about the default stance (the touch-down
jumps across the period end instead of reaching it); the single planner (leglab.stance.planner.plan_stance)
for the screen's batched quantities (unloading time, ballistic reach, friction demand); a synthetic
map with a fixed point and Jacobian known by hand for the solver.
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model import kinematics
from leglab.model.params import default_params
from leglab.stance.planner import plan_stance
from leglab.stride import gait
from leglab.stride.screen import HORIZON_S, screen


@pytest.mark.slow  # ~40 s: the swing-time scan of the hybrid stride
def test_default_stance_touchdown_jumps_across_the_period_end():
    """solve_swing brackets a sign change of (touch-down - period) that is a jump, not a root:
    strides at swing times across the bracket all land more than 5 ms from the period end (the
    leg flies over it or the toe strikes mid-swing)."""
    p = default_params()
    swing, info = gait.solve_swing(p, 0.0, 0.0)
    assert swing is None
    grid, errs = np.array(info["swing_grid_s"]), np.array(info["phase_error_s"])
    k = next(i for i in range(len(grid) - 1) if np.isfinite(errs[i:i + 2]).all() and errs[i] * errs[i + 1] <= 0)
    inner = [gait.phase_error(p, 0.0, 0.0, s) for s in np.linspace(grid[k], grid[k + 1], 5)[1:-1]]
    assert min(abs(e) for e in inner) > 0.005  # s


def test_screen_matches_the_single_planner():
    p = default_params()
    sc = screen(p, 64, seed=3)
    checked = 0
    flying = 0
    # two designs that unload but fall short, two that reach the touch-down posture (a stick margin to check)
    for i in [*np.flatnonzero(np.isfinite(sc.unload_s) & ~np.isfinite(sc.flight_s))[:2],
              *np.flatnonzero(np.isfinite(sc.flight_s))[:2]]:
        values = {k: v for k, v in sc.plan_values(int(i)).items() if k != "te"}
        te = float(sc.unload_s[i]) + 0.001
        st = plan_stance(p.replace(plan={**values, "te": te}), t_eval=np.linspace(0.0, te, int(te / 1e-4) + 1))
        j = int(np.flatnonzero(st.Fn <= 0)[0])
        t_star = np.interp(0.0, [st.Fn[j], st.Fn[j - 1]], [st.t[j], st.t[j - 1]])
        assert sc.unload_s[i] == pytest.approx(t_star, abs=2e-4)  # s (the screen samples 1 ms)
        pos, vel, _ = kinematics.total_com(p, st.q, st.qd)
        reach = pos[1, j - 1] + max(vel[1, j - 1], 0.0) ** 2 / (2 * p.leg.g) - pos[1, 0]
        assert sc.reach_m[i] == pytest.approx(reach, abs=2e-3)  # m, at the screen's 1 ms sampling
        # the friction demand on the screen's own 1 ms samples up to 10 ms before unloading
        grid = np.linspace(0.0, HORIZON_S, 351)
        grid = grid[grid <= sc.unload_s[i] - 0.01]
        on = plan_stance(p.replace(plan={**values, "te": te}), t_eval=grid)
        assert sc.friction[i] == pytest.approx(np.max(np.abs(on.Ff) / on.Fn), rel=1e-6)
        # the flight to the touch-down height and the landing's impulse, from the single planner's lift-off state
        # by ballistics: z(T) = z* + vz T - g T^2 / 2 = z(0) (the later root), then the COM's velocity jump
        # dV = V(0) - (vx, vz - g T) must satisfy mu_s dV_z >= |dV_x| for a sticking touch-down
        z, vz, vx = pos[1, j - 1], vel[1, j - 1], vel[0, j - 1]
        roots = np.roots([-0.5 * p.leg.g, vz, z - pos[1, 0]])
        if np.isfinite(sc.flight_s[i]):
            flight = float(max(r.real for r in roots if abs(r.imag) < 1e-12))
            assert sc.flight_s[i] == pytest.approx(flight, abs=2e-3)  # s, at the screen's 1 ms sampling
            dv = vel[:, 0] - np.array([vx, vz - p.leg.g * flight])
            assert sc.stick_margin_mps[i] == pytest.approx(p.plan.mu_s * dv[1] - abs(dv[0]), abs=0.03)  # m/s
            flying += 1
        else:  # out of reach: the ballistic COM never climbs back to the touch-down height
            assert np.all(np.abs(roots.imag) > 0) or reach < 0
        checked += 1
    assert checked == 4 and flying == 2
    # (The counts' chain unload >= reach >= stick holds by the screen's construction, so it is not asserted.)
    assert sc.counts()["designs"] == 64


def _synthetic(monkeypatch):
    """Replace the stride by a map whose fixed point and Jacobian are known by hand: touch-down at
    0.23 + 0.8 swing (period 0.2 + swing: phase root at swing 0.15 s), phi' = 0.5 phi + 0.01 rad,
    dphi' = 0.3 dphi + 1 rad/s (fixed point phi 0.02 rad, dphi 1 / 0.7 rad/s); in x the map is
    linear with eigenvalues 0.2, 0.5, 0.3 and 0."""
    from types import SimpleNamespace

    def one_stride(p, theta):
        phi0, dphi0, swing = np.deg2rad(theta[0]), theta[1], theta[2]
        rec = SimpleNamespace(touchdown_s=0.23 + 0.8 * swing, phi_td=0.5 * phi0 + 0.01, dphi_td=0.3 * dphi0 + 1.0,
                              toe_dx_td=0.0, modes=["stick"], impact={"mode": "stick", "P_Ns": [0.0, 1.0]}, slip_m=0.0,
                              apex_z_m=0.4, apex_dx_mps=0.1, liftoff_s=0.2, max_friction_ratio=0.1)
        return rec, SimpleNamespace(period=0.2 + swing)

    a = np.diag([0.2, 0.5, 0.3, 0.0])
    monkeypatch.setattr(gait, "one_stride", one_stride)
    monkeypatch.setattr(gait, "Reference", lambda p, swing: None)
    monkeypatch.setattr(gait, "stride_map", lambda p, ref, x: a @ np.asarray(x) + np.array([0.0, 0.01, 1.0, 0.0]))


def test_the_solver_finds_a_known_fixed_point_and_its_eigenvalues(monkeypatch):
    _synthetic(monkeypatch)
    g = gait.solve(default_params())
    assert g.periodic and g.residual < gait.RESIDUAL_TOL
    assert g.theta["swing_s"] == pytest.approx(0.15, abs=1e-9)
    assert g.theta["phi0_deg"] == pytest.approx(np.rad2deg(0.02), abs=1e-6)
    assert g.theta["dphi0_radps"] == pytest.approx(1 / 0.7, abs=1e-6)
    np.testing.assert_allclose(sorted(abs(np.array(g.eigenvalues))), [0.0, 0.2, 0.3, 0.5], atol=1e-6)  # toe' row 0
    assert g.stable is True


def _named():
    from leglab.model.defaults import GAITS
    from leglab.model.params import load_params

    overrides, swing, _ = GAITS["periodic"]
    p = load_params(base=overrides)
    return p, np.array([p.plan.phi0_deg, p.plan.dphi0, swing])


def test_the_named_gait_is_a_stable_fixed_point_of_the_physics():
    """leglab.model.defaults.GAITS["periodic"]: one stride of leglab.contact.reference's physics from its planned
    touch-down lands at the period end in the same state (the definition of a fixed point, to the
    search's tolerance), the impact sticks at mu_s 0.6, the knee stays short of straight (the
    Reference accepts it), and the map's eigenvalues are inside the unit circle."""
    p, theta = _named()
    assert p.plan.mu_s == 0.6 and p.plan.formulation == "consistent"
    r = gait.residual(p, theta)
    assert np.linalg.norm(r) < gait.RESIDUAL_TOL
    rec, _ = gait.one_stride(p, theta)
    assert rec.impact["mode"] == "stick" and rec.toe_dx_td == 0.0
    eig = np.linalg.eigvals(gait.jacobian(p, theta))
    assert np.max(np.abs(eig)) < 1.0


def _hops(series, rows) -> list[float]:
    """Each period's hop: the COM's apex above its height at the period's lift-off [m]."""
    t, com = np.asarray(series["t"]), np.asarray(series["com"])
    return [r["apex_z_m"] - float(com[np.searchsorted(t, r["liftoff_s"]), 1]) for r in rows]


@pytest.mark.slow  # ~30 s: two strides in MuJoCo and in Drake
def test_the_engines_run_the_named_gait_as_leglab_does_with_their_servo_law():
    """MuJoCo and Drake, open-loop on the named gait's reference, against leglab's physics with the
    engines' servo law, by one per-period definition (validate.stride.periods), each run until its
    second flight has landed: both strides' forward speed within the stride target, 2 %; the first stride's
    hop (the apex above the lift-off height, ~21 mm, not the COM's 0.37 m height) within 4 %: in flight
    h = vz^2 / (2 g), so the target's 2 % on the take-off speed is 4 % on the hop. (The second stride's hop
    is where the routes part: MuJoCo's is ~5 % above leglab's.)"""
    from leglab.stride.stride import Reference
    from validate.stride.engines import drake_strides, mujoco_strides
    from validate.stride.periods import per_period
    from validate.stride.routes import analytic_strides, route_series, route_strides

    p, theta = _named()
    ref = Reference(p, theta[2])
    phi, dphi = np.deg2rad(theta[0]), theta[1]
    recs, note = analytic_strides(p, ref, 2, phi, dphi, servo=(p.sim.kp, p.sim.kv))
    leg = route_strides(recs, ref, 2)
    assert len(leg) == 2 and not note
    leg_hops = _hops(route_series(recs), leg)
    for run in (mujoco_strides, drake_strides):  # until the second flight has landed (capped at 3 periods)
        series = run(p, ref, phi, dphi, 3 * ref.period, landed_after=2 * ref.period)
        eng = per_period(series, ref.period, 2)
        assert len(eng) == 2, run.__name__
        for a, b in zip(leg, eng):
            assert abs(b["apex_dx_mps"] - a["apex_dx_mps"]) < 0.02 * abs(a["apex_dx_mps"]), run.__name__
        hop = _hops(series, eng)[0]
        assert abs(hop - leg_hops[0]) < 2 * 0.02 * leg_hops[0], (run.__name__, hop, leg_hops[0])
