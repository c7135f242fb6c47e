"""The ankle's damper (spring.damping) in both formulations, the planner, and MuJoCo.

Where each expected value comes from:

- the consistent damping force: a Rayleigh dissipation function R = 1/2 c v^2 derived with sympy
  here from the geometry alone (v = phi' torsional, v = d|T - H|/dt linear);
- the planner's k(t) and phi1 ODE with damping: row 3 of the toe-rooted chain derived with sympy
  here (Lagrangian + Rayleigh), expanded to first order in (phi, phi', phi'') by sympy;
- the printed damper: Eq. 6's arm and signs applied to c_r (phi1' - phi3'), typed in below;
- energy: along a free motion the mechanical energy lost equals the integral of c v^2;
- MuJoCo (its passive tendon damping): inverse replay to rounding without the four-bar links,
  forward replay within validate/judge/tolerances.py's pinned tolerances, with a control that fails.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from leglab.errors import ConfigError
from leglab.model import consistent, printed
from leglab.model.formulation import generalized_forces, row3
from leglab.model.params import default_params, load_params
from leglab.stance.planner import plan_stance
from validate.judge.tolerances import TOLERANCES
from validate.mujoco import model as mm
from validate.mujoco import replay

LEG_KEYS = ("m", "m1", "m2", "m3", "l1", "l2", "l3", "ls1", "ls2", "ls3", "J1", "J2", "J3", "g")
# A large damper for each law: damping ratio ~0.3 of the planned ankle (Kv ~ 18 N m/rad, Mv ~ 0.032
# kg m^2, critical 2 sqrt(Kv Mv) ~ 1.5 N m s/rad); the linear one's equivalent c (dL/dphi)^2 is similar.
LARGE = {"torsional": 0.5, "linear": 300.0}


def _p(law="torsional", c=0.0, formulation="consistent", **sim):
    return default_params().replace(spring={"law": law, "damping": c}, plan={"formulation": formulation}, sim=sim)


@pytest.fixture(scope="module")
def symbolic():
    """sympy: the damping force dR/dq' and row 3 of the damped chain, per law, lambdified."""
    q, qd, qdd = sp.symbols("q1:4"), sp.symbols("qd1:4"), sp.symbols("qdd1:4")
    m, m1, m2, m3, l1, l2, l3, ls1, ls2, ls3, J1, J2, J3, g = sp.symbols(" ".join(LEG_KEYS))
    l30, k, c = sp.symbols("l30 k c")
    e1 = sp.Matrix([-sp.sin(q[0]), sp.cos(q[0])])
    e2 = sp.Matrix([sp.sin(q[1]), sp.cos(q[1])])
    e3 = sp.Matrix([-sp.sin(q[2]), sp.cos(q[2])])
    ankle = l3 * e3
    knee = ankle + l2 * e2
    hip = knee + l1 * e1
    coms = ((m, hip), (m1, hip - ls1 * e1), (m2, knee - ls2 * e2), (m3, ankle - ls3 * e3))
    qv, qdv = sp.Matrix(q), sp.Matrix(qd)
    kinetic = sum(mass * ((r.jacobian(qv) * qdv).T * (r.jacobian(qv) * qdv))[0] for mass, r in coms) / 2
    kinetic += (J1 * qd[0] ** 2 + J2 * qd[1] ** 2 + J3 * qd[2] ** 2) / 2
    v_grav = g * sum(mass * r[1] for mass, r in coms)
    d = (knee + l30 * e1) - (ankle + l30 * e3)
    length = sp.sqrt(d[0] ** 2 + d[1] ** 2)
    laws = {
        "torsional": (k * l30**2 * (q[2] - q[0]) ** 2 / 2, qd[2] - qd[0]),
        "linear": (k * (length - l2) ** 2 / 2, (sp.Matrix([length]).jacobian(qv) * qdv)[0]),
    }
    dT = sp.diff(kinetic, qd[2])
    inertial3 = sum(sp.diff(dT, qd[j]) * qdd[j] + sp.diff(dT, q[j]) * qd[j] for j in range(3)) - sp.diff(kinetic, q[2])
    phi, dphi, ddphi = sp.symbols("phi dphi ddphi")
    sub = {q[2]: q[0] + phi, qd[2]: qd[0] + dphi, qdd[2]: qdd[0] + ddphi}
    zero = {phi: 0, dphi: 0, ddphi: 0}
    consts = (m, m1, m2, m3, l1, l2, l3, ls1, ls2, ls3, J1, J2, J3, g)
    out = {}
    for law, (v_spring, rate) in laws.items():
        rayleigh = c * rate**2 / 2
        force = [sp.diff(rayleigh, v) for v in qd]
        r3 = inertial3 + sp.diff(v_grav + v_spring, q[2]) + force[2]
        r3 = r3.subs(sub, simultaneous=True)
        lin = {"Cv": r3.subs(zero), "Mv": sp.diff(r3, ddphi).subs(zero), "Dv": sp.diff(r3, dphi).subs(zero),
               "Kv": sp.diff(r3, phi).subs(zero)}
        args = (q[:2], qd[:2], qdd[:2], consts, (l30, k, c))
        out[law] = {
            "force": sp.lambdify((q, qd, consts, (l30, k, c)), force, modules="numpy", cse=True),
            **{name: sp.lambdify(args, expr, modules="numpy", cse=True) for name, expr in lin.items()},
        }
    return out


def _consts(p):
    return tuple(p.leg[key] for key in LEG_KEYS)


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_damping_force_is_the_rayleigh_derivative(symbolic, law):
    p = _p(law, LARGE[law])
    rng = np.random.default_rng(11)
    for _ in range(10):
        q, qd = rng.uniform(-1.5, 1.5, 3), rng.normal(0.0, 5.0, 3)
        expected = np.array(symbolic[law]["force"](q, qd, _consts(p), (p.spring.l30, 0.0, p.spring.damping)), float)
        np.testing.assert_allclose(consistent.damping(p, q, qd), expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())
        # The power it takes out is c v^2 >= 0.
        assert qd @ consistent.damping(p, q, qd) == pytest.approx(float(consistent.dissipation(p, q, qd)), rel=1e-10)


def test_printed_damper_is_eq6_style():
    p = _p("torsional", 0.3, "printed")
    q, qd = np.array([0.6, 0.4, 0.7]), np.array([1.0, -2.0, 3.0])
    f = np.sin(1.0) * 0.3 * (1.0 - 3.0)  # sin(phi1 + phi2) c (phi1' - phi3'), rows (+, +, -)
    np.testing.assert_allclose(printed.damping(p, q, qd), [f, f, -f], rtol=1e-14)
    lin = _p("linear", 300.0, "printed")  # c_r = c l30^2, as Eq. 6 turns k into k l30^2
    np.testing.assert_allclose(printed.damping(lin, q, qd), np.array([f, f, -f]) / 0.3 * 300.0 * 0.02761**2, rtol=1e-12)


@pytest.mark.parametrize("formulation,law", [("consistent", "torsional"), ("consistent", "linear"),
                                             ("printed", "torsional"), ("printed", "linear")])
def test_closed_form_row3_includes_the_damper(formulation, law):
    p = _p(law, LARGE[law], formulation)
    rng = np.random.default_rng(5)
    q, qd, qdd = rng.uniform(0.1, 1.2, (3, 20)), rng.normal(0, 5, (3, 20)), rng.normal(0, 50, (3, 20))
    k = rng.uniform(1e4, 4e4, 20)
    full = generalized_forces(formulation, p, q, qd, qdd, k)[2]
    np.testing.assert_allclose(row3(formulation, p, q, qd, qdd, k), full, rtol=0, atol=1e-11 * np.abs(full).max())
    undamped = generalized_forces(formulation, p.replace(spring={"damping": 0.0}), q, qd, qdd, k)[2]
    assert np.abs(full - undamped).max() > 1e-3 * np.abs(full).max()  # the damper is in it


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_planner_k_and_phi1_follow_the_sympy_damped_row3(symbolic, law):
    """k = (Kv - K0)/K1 and Cv + F0 sin(w t) + Dv phi' = 0 with every coefficient from sympy."""
    p = _p(law, LARGE[law])
    st = plan_stance(p)
    plan, sym = p.plan, symbolic[law]

    def ev(name, k):
        return np.asarray(sym[name](st.q[:2], st.qd[:2], st.qdd[:2], _consts(p), (p.spring.l30, k, p.spring.damping)), float)

    # st.q etc carry phi; the expansion is about phi = 0 with the same phi1, phi2 (args are rows 1-2 only).
    mv_all = np.atleast_1d(ev("Mv", 0.0))
    assert np.ptp(mv_all) < 1e-14  # constant (R3 is linear in q'', M33 constant)
    mv = float(mv_all.flat[0])
    kv = np.pi**2 * mv / (plan.Td**2 * plan.s**2)
    k0, k1 = ev("Kv", 0.0), ev("Kv", 1.0) - ev("Kv", 0.0)
    np.testing.assert_allclose(st.k, (kv - k0) / k1, rtol=1e-9)
    w = np.pi / plan.Td
    f0 = np.deg2rad(plan.phi_m_deg) * (kv - mv * w**2)
    dphi = st.qd[2] - st.qd[0]
    dv = np.broadcast_to(ev("Dv", 0.0), st.t.shape)
    assert np.abs(dv).max() > 0.1  # N m s/rad: the damper matters at this size
    np.testing.assert_allclose(ev("Cv", 0.0) + f0 * np.sin(w * st.t) + dv * dphi, 0.0, atol=1e-8 * abs(f0))
    # phi(t) is still Eq. 9's, and the plan differs from the undamped one.
    und = plan_stance(p.replace(spring={"damping": 0.0}))
    np.testing.assert_allclose(st.phi, und.phi, atol=1e-15)
    assert np.abs(st.q[0] - und.q[0]).max() > 1e-3


def _free_motion(p, k, y0, t_end):
    def rhs(_t, y):
        q, qd = y[:3], y[3:6]
        rest = consistent.centrifugal(p, q, qd) + consistent.gravity(p, q) + consistent.spring(p, q, k) + consistent.damping(p, q, qd)
        return np.concatenate([qd, np.linalg.solve(consistent.mass_matrix(p, q), -rest), [consistent.dissipation(p, q, qd)]])

    sol = solve_ivp(rhs, (0.0, t_end), np.append(y0, 0.0), method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    assert sol.success, sol.message
    y = sol.sol(np.linspace(0.0, t_end, 201))
    return consistent.energy(p, y[:3], y[3:6], k), y[6]


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_energy_lost_equals_the_dissipated_integral(law):
    p = _p(law, LARGE[law])
    y0 = np.array([0.6, 0.3, 0.75, 1.0, -1.0, 3.0])
    e, dissipated = _free_motion(p, 2.0e4, y0, 0.3)
    assert dissipated[-1] > 1e5 * 1e-8 * abs(e[0])  # J: far above the balance tolerance below
    np.testing.assert_allclose(e[0] - e, dissipated, atol=1e-8 * abs(e[0]))


def test_energy_check_detects_a_wrong_damper(monkeypatch):
    """Control: a damper force twice the Rayleigh one breaks the balance."""
    p = _p("torsional", 0.5)
    orig = consistent.damping
    monkeypatch.setattr(consistent, "damping", lambda p, q, qd: 2.0 * orig(p, q, qd))
    e, dissipated = _free_motion(p, 2.0e4, np.array([0.6, 0.3, 0.75, 1.0, -1.0, 3.0]), 0.3)
    assert np.abs(e[0] - e - dissipated).max() > 1e-3 * abs(e[0])


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_mujoco_tendon_damping_is_leglabs_damper(law):
    """Identity: MuJoCo's passive force (tendon damping only here) mapped to q is -d(q, q')."""
    p = _p(law, LARGE[law], link_mass=0.0)
    model = mm.build_model(p, "free")
    data = mujoco.MjData(model)
    rng = np.random.default_rng(2)
    for _ in range(6):
        q, qd = rng.uniform([0.1, -0.2, 0.1], [1.2, 1.3, 1.2]), rng.normal(size=3) * 5
        jq = mm.set_state(model, data, q, qd)
        mujoco.mj_forward(model, data)
        expected = -consistent.damping(p, q, qd)
        np.testing.assert_allclose(jq.T @ data.qfrc_passive, expected, rtol=0, atol=1e-10 * np.abs(expected).max())


@pytest.mark.parametrize("law", ["torsional", "linear"])
@pytest.mark.parametrize("size", ["default", "large"])
def test_inverse_replay_with_damping_equals_the_plan(law, size):
    c = 0.0 if size == "default" else LARGE[law]
    p = load_params(sets=[f"spring.law={law}", f"spring.damping={c}", "sim.link_mass=0"])
    st = plan_stance(p, t_eval=replay.sim_times(p))
    inv = replay.inverse_replay(p, st)
    for name in ("tau1", "tau2", "Ff", "Fn"):
        ref = getattr(st, name)
        assert np.abs(inv[name] - ref).max() < 1e-9 * np.abs(ref).max(), name  # rounding (test_replay.py)
    np.testing.assert_allclose(inv["ankle_residual"], st.ankle_residual, atol=1e-9)


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_forward_replay_pinned_with_large_damping_meets_the_tolerances(law):
    p = _p(law, LARGE[law])
    st = plan_stance(p, t_eval=replay.sim_times(p))
    fwd = replay.forward_replay(p, st, "pinned")
    tol = TOLERANCES[("forward", "pinned")]
    bw = p.body_weight
    assert np.abs(fwd["phi"] - st.phi).max() <= tol["phi"][0]
    for name in ("Ff", "Fn"):
        assert np.abs(fwd[name] - getattr(st, name)).max() <= tol[name][1] * bw, name
    for name in ("tau1", "tau2"):
        ref = getattr(st, name)
        assert np.abs(fwd[name] - ref).max() <= tol[name][1] * np.abs(ref).max(), name
    # Control: the same plan in MuJoCo without its damper misses phi by far more than the tolerance.
    off = replay.forward_replay(p.replace(spring={"damping": 0.0}), st, "pinned")
    assert np.abs(off["phi"] - st.phi).max() > 5 * tol["phi"][0]


def test_negative_damping_is_a_config_error():
    with pytest.raises(ConfigError, match=r"spring\.damping = -0\.1: out of range; allowed: 0 <= damping <= 1000 "):
        load_params(sets=["spring.damping=-0.1"])


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_drake_with_damping_agrees_with_the_plan(law):
    """Drake (the second engine, its spring_force carries the damper): inverse replay to rounding,
    forward pinned within the pinned tolerances, and the control without its damper fails."""
    from validate.drake import replay as dr

    p = _p(law, LARGE[law])
    st = plan_stance(p, t_eval=replay.sim_times(p))
    inv = dr.inverse_replay(p, st)
    for name in ("tau1", "tau2", "Ff", "Fn"):
        ref = getattr(st, name)
        assert np.abs(inv[name] - ref).max() < 1e-9 * np.abs(ref).max(), name
    np.testing.assert_allclose(inv["ankle_residual"], st.ankle_residual, atol=1e-9)
    fwd = dr.forward_replay(p, st, "pinned")
    tol = TOLERANCES[("forward", "pinned")]
    assert np.abs(fwd["phi"] - st.phi).max() <= tol["phi"][0]
    for name in ("Ff", "Fn"):
        assert np.abs(fwd[name] - getattr(st, name)).max() <= tol[name][1] * p.body_weight, name
    off = dr.forward_replay(p.replace(spring={"damping": 0.0}), st, "pinned")
    assert np.abs(off["phi"] - st.phi).max() > 5 * tol["phi"][0]
