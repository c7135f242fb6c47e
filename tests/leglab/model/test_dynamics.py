"""Tests for leglab.model.consistent (consistent formulation) and leglab.model.printed (Eq. 1-6 as printed).

Where each expected value comes from:

- the consistent equations of motion: a Lagrangian of the toe-rooted chain derived with sympy
  here, at test time, from the geometry alone (docs/design.md sec. 2);
- the printed blocks: Eq. 2-6 of the paper, typed in below term by term;
- energy conservation, the static GRF (total weight) and the GRF as the total mass times the
  COM acceleration (finite differences of COM positions computed by hand here).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from leglab.model import consistent, printed
from leglab.model.params import default_params

RTOL = 1e-10
LEG_KEYS = ("m", "m1", "m2", "m3", "l1", "l2", "l3", "ls1", "ls2", "ls3", "J1", "J2", "J3", "g")


def _random_params(rng, law):
    """A parameter set far from Table I, so swapped lengths or masses cannot cancel out."""
    l1, l2, l3 = rng.uniform(0.08, 0.3, 3)
    leg = {
        "m": rng.uniform(0.5, 3.0), "m1": rng.uniform(0.05, 1.0), "m2": rng.uniform(0.05, 1.0),
        "m3": rng.uniform(0.05, 1.0), "l1": l1, "l2": l2, "l3": l3,
        "ls1": l1 * rng.uniform(0.1, 0.9), "ls2": l2 * rng.uniform(0.1, 0.9), "ls3": l3 * rng.uniform(0.1, 0.9),
        "J1": rng.uniform(0.0, 5e-3), "J2": rng.uniform(0.0, 5e-3), "J3": rng.uniform(0.0, 5e-3),
        "g": rng.uniform(5.0, 15.0),
    }
    return default_params().replace(leg=leg, spring={"l30": l2 * rng.uniform(0.1, 0.4), "law": law})


def _param_set(name, law):
    if name == "table1":
        return default_params().replace(spring={"law": law})
    return _random_params(np.random.default_rng(7 if law == "torsional" else 8), law)


def _states(rng, n):
    q = rng.uniform(-np.pi, np.pi, (n, 3))
    qd = rng.normal(0.0, 5.0, (n, 3))
    qdd = rng.normal(0.0, 50.0, (n, 3))
    k = rng.uniform(1e3, 5e4, n)
    return q, qd, qdd, k


def _close(actual, expected, rtol=RTOL):
    """Relative to the size of the expected vector (entries may vanish individually)."""
    expected = np.asarray(expected, float)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * max(np.max(np.abs(expected)), 1e-300))


# ---------------------------------------------------------------------------------------------
# Independent derivation: Lagrangian of the toe-rooted chain with sympy.
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def lagrange():
    """Lambdified M, c, g, s (both laws) and energy, derived from the geometry only."""
    q = sp.symbols("q1:4")
    qd = sp.symbols("qd1:4")
    m, m1, m2, m3, l1, l2, l3, ls1, ls2, ls3, J1, J2, J3, g = sp.symbols(" ".join(LEG_KEYS))
    l30, k = sp.symbols("l30 k")
    e1 = sp.Matrix([-sp.sin(q[0]), sp.cos(q[0])])
    e2 = sp.Matrix([sp.sin(q[1]), sp.cos(q[1])])
    e3 = sp.Matrix([-sp.sin(q[2]), sp.cos(q[2])])
    ankle = l3 * e3
    knee = ankle + l2 * e2
    hip = knee + l1 * e1
    com1 = hip - ls1 * e1  # COM i at ls_i from its upper joint
    com2 = knee - ls2 * e2
    com3 = ankle - ls3 * e3
    qv, qdv = sp.Matrix(q), sp.Matrix(qd)

    def vel(r):
        return r.jacobian(qv) * qdv

    kinetic = sum(mass * (vel(r).T * vel(r))[0] for mass, r in ((m, hip), (m1, com1), (m2, com2), (m3, com3))) / 2
    kinetic += (J1 * qd[0] ** 2 + J2 * qd[1] ** 2 + J3 * qd[2] ** 2) / 2
    v_grav = g * (m * hip[1] + m1 * com1[1] + m2 * com2[1] + m3 * com3[1])
    v_tors = k * l30**2 * (q[2] - q[0]) ** 2 / 2
    d = (knee + l30 * e1) - (ankle + l30 * e3)  # thigh point T minus heel point H
    v_lin = k * (sp.sqrt(d[0] ** 2 + d[1] ** 2) - l2) ** 2 / 2

    dT_dqd = [sp.diff(kinetic, v) for v in qd]
    mass = sp.Matrix(3, 3, lambda i, j: sp.diff(dT_dqd[i], qd[j]))
    # d/dt(dT/dqd_i) - dT/dq_i = sum_j M_ij qdd_j + c_i
    cent = [sum(sp.diff(dT_dqd[i], q[j]) * qd[j] for j in range(3)) - sp.diff(kinetic, q[i]) for i in range(3)]
    grav = [sp.diff(v_grav, v) for v in q]
    s_tors = [sp.diff(v_tors, v) for v in q]
    s_lin = [sp.diff(v_lin, v) for v in q]

    args = (q, qd, (m, m1, m2, m3, l1, l2, l3, ls1, ls2, ls3, J1, J2, J3, g), (l30, k))

    def fn(expr):
        return sp.lambdify(args, expr, modules="numpy", cse=True)

    return {
        "M": fn(mass), "c": fn(cent), "g": fn(grav), "s_torsional": fn(s_tors), "s_linear": fn(s_lin),
        "V_torsional": fn(kinetic + v_grav + v_tors), "V_linear": fn(kinetic + v_grav + v_lin),
        "com": fn([(m * hip + m1 * com1 + m2 * com2 + m3 * com3)[i] / (m + m1 + m2 + m3) for i in range(2)]),
    }


def _args(p, q, qd, k=0.0):
    leg = p.leg
    return q, qd, tuple(leg[key] for key in LEG_KEYS), (p.spring.l30, k)


@pytest.mark.parametrize("law", ["torsional", "linear"])
@pytest.mark.parametrize("pset", ["table1", "random"])
def test_consistent_terms_match_sympy_lagrangian(lagrange, pset, law):
    p = _param_set(pset, law)
    rng = np.random.default_rng(1)
    for q, qd, qdd, k in zip(*_states(rng, 12)):
        a = _args(p, q, qd, k)
        mass = np.array(lagrange["M"](*a), float)
        cent = np.array(lagrange["c"](*a), float)
        grav = np.array(lagrange["g"](*a), float)
        spr = np.array(lagrange[f"s_{law}"](*a), float)
        _close(consistent.mass_matrix(p, q), mass)
        _close(consistent.centrifugal(p, q, qd), cent)
        _close(consistent.gravity(p, q), grav)
        _close(consistent.spring(p, q, k), spr)
        _close(consistent.generalized_forces(p, q, qd, qdd, k), mass @ qdd + cent + grav + spr)
        _close(consistent.energy(p, q, qd, k), float(lagrange[f"V_{law}"](*a)))


def test_vectorized_calls_match_pointwise(lagrange):
    """Arrays of states (trailing axes) give the same numbers as one state at a time."""
    p = _param_set("random", "linear")
    q, qd, qdd, k = _states(np.random.default_rng(2), 6)
    batch = consistent.generalized_forces(p, q.T.reshape(3, 2, 3), qd.T.reshape(3, 2, 3), qdd.T.reshape(3, 2, 3),
                                        k.reshape(2, 3))
    for i in range(6):
        a = _args(p, q[i], qd[i], k[i])
        ref = np.array(lagrange["M"](*a), float) @ qdd[i] + np.array(lagrange["c"](*a), float) \
            + np.array(lagrange["g"](*a), float) + np.array(lagrange["s_linear"](*a), float)
        _close(batch[:, i // 3, i % 3], ref)


# ---------------------------------------------------------------------------------------------
# The printed Eq. 2-3 (lower-right 3x3 blocks), typed in from the paper.
# ---------------------------------------------------------------------------------------------


def _paper_constants(p):
    """J11, J22, J33 and A1..A3 exactly as printed under Eq. 2."""
    L = p.leg
    m, m1, m2, m3, l1, l2, l3 = L.m, L.m1, L.m2, L.m3, L.l1, L.l2, L.l3
    return {
        "J11": 0.5 * (L.J1 + m * l1**2 + m1 * (l1 - L.ls1) ** 2),
        "J22": 0.5 * (L.J2 + m * l2**2 + m1 * l2**2 + m2 * (l2 - L.ls2) ** 2),
        "J33": 0.5 * (L.J3 + m * l3**2 + m1 * l3**2 + m2 * l3**2 + m3 * (l3 - L.ls3) ** 2),
        "A1": m * l1 * l2 + m1 * l2 * (l1 - L.ls1),
        "A2": m * l2 * l3 + m1 * l2 * l3 + m2 * l3 * (l2 - L.ls2),
        "A3": m * l1 * l3 + m1 * l3 * (l1 - L.ls1),
    }


def _paper_M(p, q):
    c = _paper_constants(p)
    p1, p2, p3 = q
    J12 = -c["A1"] * np.cos(p1 + p2)
    J13 = c["A3"] * np.cos(p1 - p3)
    J23 = -c["A2"] * np.cos(p2 + p3)
    return np.array([[2 * c["J11"], J12, J13], [J12, 2 * c["J22"], J23], [J13, J23, 2 * c["J33"]]])


def _paper_C(p, q):
    c = _paper_constants(p)
    p1, p2, p3 = q
    a1, a2, a3 = c["A1"] * np.sin(p1 + p2), c["A2"] * np.sin(p2 + p3), c["A3"] * np.sin(p1 - p3)
    return np.array([[0.0, a1, a3], [a1, 0.0, a2], [-a3, a2, 0.0]])


@pytest.mark.parametrize("pset", ["table1", "random"])
def test_printed_mass_and_centrifugal_blocks_equal_leglab(pset):
    p = _param_set(pset, "torsional")
    for q, qd, _, _ in zip(*_states(np.random.default_rng(3), 12)):
        _close(consistent.mass_matrix(p, q), _paper_M(p, q))
        _close(consistent.centrifugal(p, q, qd), _paper_C(p, q) @ qd**2)


@pytest.mark.parametrize("pset", ["table1", "random"])
def test_mass_matrix_symmetric_positive_definite(pset):
    p = _param_set(pset, "torsional")
    for q, _, _, _ in zip(*_states(np.random.default_rng(4), 200)):
        mass = consistent.mass_matrix(p, q)
        assert np.array_equal(mass, mass.T)
        assert np.linalg.eigvalsh(mass).min() > 0


def test_mass_matrix_positive_definite_without_segment_inertias():
    """With J_i = 0 the point masses alone still make M positive definite (all m_i > 0)."""
    p = default_params().replace(leg={"J1": 0.0, "J2": 0.0, "J3": 0.0})
    for q, _, _, _ in zip(*_states(np.random.default_rng(5), 200)):
        assert np.linalg.eigvalsh(consistent.mass_matrix(p, q)).min() > 0


# ---------------------------------------------------------------------------------------------
# Energy conservation of the unactuated consistent model (constant spring).
# ---------------------------------------------------------------------------------------------


def _free_motion(p, k, y0, t_end, drop_centrifugal=False):
    def rhs(_, y):
        q, qd = y[:3], y[3:]
        c = 0.0 if drop_centrifugal else consistent.centrifugal(p, q, qd)
        rest = c + consistent.gravity(p, q) + consistent.spring(p, q, k)
        return np.concatenate([qd, np.linalg.solve(consistent.mass_matrix(p, q), -rest)])

    sol = solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    assert sol.success, sol.message
    t = np.linspace(0.0, t_end, 301)
    y = sol.sol(t)
    return consistent.energy(p, y[:3], y[3:], k), y


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_energy_conserved_unactuated(law):
    p = default_params().replace(spring={"law": law})
    rng = np.random.default_rng(6)
    q0 = np.array([0.6, 0.3, 0.7]) + rng.normal(0.0, 0.05, 3)
    y0 = np.concatenate([q0, rng.normal(0.0, 1.0, 3)])
    k = 2.0e4  # N/m, the planned order of magnitude
    e, y = _free_motion(p, k, y0, 0.3)
    drift = np.max(np.abs(e - e[0])) / abs(e[0])
    assert drift < 1e-8
    # The run is not trivial: the leg falls and the spring works, so energy changes form.
    kinetic = 0.5 * np.einsum("in,ijn,jn->n", y[3:], consistent.mass_matrix(p, y[:3]), y[3:])
    assert np.ptp(kinetic) > 0.05 * abs(e[0])
    assert np.ptp(consistent.spring_energy(p, y[:3], k)) > 1e-4 * abs(e[0])


def test_energy_check_detects_a_missing_term():
    """Control: the same check fails when the centrifugal terms are left out."""
    p = default_params()
    y0 = np.array([0.6, 0.3, 0.7, 1.0, -1.0, 0.5])
    e, _ = _free_motion(p, 2.0e4, y0, 0.3, drop_centrifugal=True)
    assert np.max(np.abs(e - e[0])) / abs(e[0]) > 1e-4


# ---------------------------------------------------------------------------------------------
# Ground reaction force by the centroid theorem.
# ---------------------------------------------------------------------------------------------


def test_static_grf_is_total_weight():
    p = default_params()
    weight = (2.2 + 0.165 + 0.4 + 0.078) * 9.81  # Table I masses, g
    q = np.random.default_rng(9).uniform(-np.pi, np.pi, (3, 50))
    ff, fn = consistent.grf(p, q, np.zeros_like(q), np.zeros_like(q))
    np.testing.assert_allclose(ff, 0.0, atol=1e-12)
    np.testing.assert_allclose(fn, weight, rtol=1e-14)


def test_grf_equals_mass_times_com_acceleration_by_finite_differences(lagrange):
    p = _param_set("random", "torsional")
    a, b, w, ph = np.array([0.6, 0.3, 0.7]), np.array([0.3, -0.4, 0.2]), np.array([7.0, 11.0, 5.0]), np.array([0.1, 0.5, 1.0])
    t = np.linspace(0.0, 0.2, 9)
    q = a[:, None] + b[:, None] * np.sin(w[:, None] * t + ph[:, None])
    qd = b[:, None] * w[:, None] * np.cos(w[:, None] * t + ph[:, None])
    qdd = -b[:, None] * w[:, None] ** 2 * np.sin(w[:, None] * t + ph[:, None])
    h = 1e-4

    def com(tt):
        qq = a[:, None] + b[:, None] * np.sin(w[:, None] * tt + ph[:, None])
        return np.array(lagrange["com"](*_args(p, qq, qq)), float)

    acc = (com(t + h) - 2 * com(t) + com(t - h)) / h**2
    mt = p.leg.m + p.leg.m1 + p.leg.m2 + p.leg.m3
    expected = np.array([mt * acc[0], mt * (acc[1] + p.leg.g)])
    np.testing.assert_allclose(consistent.grf(p, q, qd, qdd), expected, rtol=0, atol=1e-5 * mt * p.leg.g)


# ---------------------------------------------------------------------------------------------
# The printed formulation, Eq. 4-6 typed in from the paper.
# ---------------------------------------------------------------------------------------------


def _paper_Gq(p, q):
    L = p.leg
    s1, s2, s3 = np.sin(q)
    return np.array([
        [L.ls1 * s1, L.l1 * s1, L.l1 * s1],
        [0.0, L.ls2 * s2, L.l2 * s2 - L.ls3 * s3],
        [0.0, 0.0, L.ls3 * s3],
    ])


def _paper_Fq(p, q):
    L = p.leg
    (c1, c2, c3), (s1, s2, s3) = np.cos(q), np.sin(q)
    return np.array([
        [-L.l1 * c1, -L.l1 * s1],
        [L.l2 * c2 + L.l3 * c3, -L.l2 * s2 + L.l3 * s3],
        [-L.l3 * c3, -L.l3 * s3],
    ])


def _paper_Msq(q):
    a = np.sin(q[0] + q[1])
    return np.array([a, a, -a])


def _grf_by_hand(p, q, qd, qdd):
    """Centroid theorem with the COM acceleration summed over the point masses by hand."""
    L = p.leg
    s, c = np.sin(q), np.cos(q)
    sign = np.array([-1.0, 1.0, -1.0])
    # acceleration of the unit vector e_i = (sign_i sin phi_i, cos phi_i)
    de = np.array([sign * (c * qdd - s * qd**2), -s * qdd - c * qd**2])  # (2, 3)
    coeff = (  # (c1, c2, c3) of each point mass, summed with its mass
        L.m * np.array([L.l1, L.l2, L.l3]) + L.m1 * np.array([L.l1 - L.ls1, L.l2, L.l3])
        + L.m2 * np.array([0.0, L.l2 - L.ls2, L.l3]) + L.m3 * np.array([0.0, 0.0, L.l3 - L.ls3])
    )
    mt = L.m + L.m1 + L.m2 + L.m3
    force = de @ coeff
    return np.array([force[0], force[1] + mt * L.g])


@pytest.mark.parametrize("pset", ["table1", "random"])
def test_printed_terms_equal_eq4_to_eq6(pset):
    p = _param_set(pset, "torsional")
    L = p.leg
    for q, qd, qdd, k in zip(*_states(np.random.default_rng(10), 12)):
        weights = np.array([L.m1 * L.g, L.m2 * L.g, L.m3 * L.g])
        _close(printed.gravity(p, q), _paper_Gq(p, q) @ weights)
        force = _grf_by_hand(p, q, qd, qdd)
        _close(consistent.grf(p, q, qd, qdd), force)
        _close(printed.grf_term(p, q, force), _paper_Fq(p, q) @ force)
        _close(printed.spring(p, q, k), _paper_Msq(q) * k * p.spring.l30**2 * (q[0] - q[2]))
        eq1 = (_paper_M(p, q) @ qdd + _paper_C(p, q) @ qd**2 + _paper_Gq(p, q) @ weights
               + _paper_Fq(p, q) @ force + _paper_Msq(q) * k * p.spring.l30**2 * (q[0] - q[2]))
        _close(printed.generalized_forces(p, q, qd, qdd, k), eq1)


@pytest.mark.parametrize("law", ["torsional", "linear"])
def test_term_comparison_differences_sum_to_printed_minus_consistent(law):
    p = _param_set("random", law).replace(spring={"damping": 0.3})  # the ankle's damper on
    q, qd, qdd, k = (a.T for a in _states(np.random.default_rng(11), 20))
    comp = printed.term_comparison(p, q, qd, qdd, k)
    assert set(comp) == {"inertia", "centrifugal", "gravity", "grf", "spring", "damping"}
    total = sum(v["diff"] for v in comp.values())
    expected = printed.generalized_forces(p, q, qd, qdd, k) - consistent.generalized_forces(p, q, qd, qdd, k)
    _close(total, expected, rtol=1e-9)
    for v in comp.values():
        np.testing.assert_array_equal(v["diff"], v["printed"] - v["consistent"])
    # Eq. 2-3 agree with the derivation (docs/design.md sec. 3); the pinned toe does no work.
    np.testing.assert_array_equal(comp["inertia"]["diff"], 0.0)
    np.testing.assert_array_equal(comp["centrifugal"]["diff"], 0.0)
    np.testing.assert_array_equal(comp["grf"]["consistent"], 0.0)
    assert np.max(np.abs(comp["gravity"]["diff"])) > 1.0  # G_q lacks the rack mass m


def test_spring_length_is_l2_at_zero_deflection():
    p = default_params()
    q = np.random.default_rng(12).uniform(-np.pi, np.pi, (3, 50))
    q[2] = q[0]
    np.testing.assert_allclose(consistent.spring_length(p, q), p.leg.l2, rtol=1e-14)
    np.testing.assert_allclose(consistent.spring(p.replace(spring={"law": "linear"}), q, 3e4), 0.0, atol=1e-10)


def test_linear_spring_is_torsional_with_arm_sin_phi1_plus_phi2_for_small_deflection():
    """By hand: |T - H| = l2 + l30 sin(phi1 + phi2) phi + O(phi^2), so the ankle torque of the linear law
    is k l30^2 sin^2(phi1 + phi2) phi to first order (the comparison the printed docstring makes)."""
    p = default_params().replace(spring={"law": "linear"})
    rng = np.random.default_rng(13)
    q = rng.uniform(-1.5, 1.5, (3, 20))
    phi = 1e-6
    q[2] = q[0] + phi
    k = 2.0e4
    arm2 = np.sin(q[0] + q[1]) ** 2
    np.testing.assert_allclose(consistent.spring(p, q, k)[2], k * p.spring.l30**2 * arm2 * phi, rtol=1e-4, atol=1e-12)
    np.testing.assert_allclose(consistent.spring_length(p, q) - p.leg.l2, p.spring.l30 * np.sin(q[0] + q[1]) * phi,
                               rtol=1e-4, atol=1e-16)
