"""Tests for leglab.model.kinematics.

Expected positions are the toe-rooted zig-zag of the docs/design.md (sec. 2), written out by hand
below; velocities, accelerations and Jacobians are checked against finite differences of those
positions along a smooth q(t).
"""

from __future__ import annotations

import numpy as np
import pytest

from leglab.model import kinematics as kin
from leglab.model.params import default_params


def _params():
    """Table I geometry with an l30 unlike any segment length (so T and H are distinguishable)."""
    return default_params().replace(spring={"l30": 0.041})


def _hand_points(p, q):
    """Every named point from the chain definition: toe at the origin, then ankle, knee, hip."""
    L, l30 = p.leg, p.spring.l30
    p1, p2, p3 = q
    e1 = np.array([-np.sin(p1), np.cos(p1)])
    e2 = np.array([np.sin(p2), np.cos(p2)])
    e3 = np.array([-np.sin(p3), np.cos(p3)])
    toe = np.zeros_like(e1)
    ankle = L.l3 * e3
    knee = ankle + L.l2 * e2
    hip = knee + L.l1 * e1
    return {
        "toe": toe, "ankle": ankle, "knee": knee, "hip": hip,
        "com1": hip - L.ls1 * e1, "com2": knee - L.ls2 * e2, "com3": ankle - L.ls3 * e3,
        "T": knee + l30 * e1, "H": ankle + l30 * e3,
    }


# A smooth joint trajectory with exact derivatives: q(t) = a + b sin(w t + c).
_A = np.array([0.6, 0.3, 0.7])
_B = np.array([0.4, -0.5, 0.3])
_W = np.array([9.0, 13.0, 6.0])
_C = np.array([0.2, 1.1, -0.4])


def _q(t):
    t = np.asarray(t)
    return _A[:, None] + _B[:, None] * np.sin(_W[:, None] * t + _C[:, None])


def _qd(t):
    return _B[:, None] * _W[:, None] * np.cos(_W[:, None] * np.asarray(t) + _C[:, None])


def _qdd(t):
    return -_B[:, None] * _W[:, None] ** 2 * np.sin(_W[:, None] * np.asarray(t) + _C[:, None])


def test_positions_match_the_chain_definition():
    p = _params()
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (3, 40))
    hand = _hand_points(p, q)
    got = kin.points(p, q)
    assert set(got) == set(kin.POINT_NAMES) == set(hand)
    for name in hand:
        np.testing.assert_allclose(got[name][0], hand[name], rtol=0, atol=1e-15, err_msg=name)


def test_total_com_is_the_mass_weighted_mean():
    p = _params()
    L = p.leg
    q = np.random.default_rng(1).uniform(-np.pi, np.pi, (3, 40))
    h = _hand_points(p, q)
    expected = (L.m * h["hip"] + L.m1 * h["com1"] + L.m2 * h["com2"] + L.m3 * h["com3"]) / (L.m + L.m1 + L.m2 + L.m3)
    np.testing.assert_allclose(kin.total_com(p, q)[0], expected, rtol=0, atol=1e-15)


def test_velocities_and_accelerations_match_finite_differences():
    p = _params()
    t = np.linspace(0.0, 0.2, 11)
    got = kin.points(p, _q(t), _qd(t), _qdd(t))
    got["total_com"] = kin.total_com(p, _q(t), _qd(t), _qdd(t))
    L = p.leg

    def positions(tt):
        h = _hand_points(p, _q(tt))
        h["total_com"] = (L.m * h["hip"] + L.m1 * h["com1"] + L.m2 * h["com2"] + L.m3 * h["com3"]) / p.total_mass
        return h

    hv, ha = 1e-6, 1e-4
    plus, minus = positions(t + hv), positions(t - hv)
    plus2, mid, minus2 = positions(t + ha), positions(t), positions(t - ha)
    for name, (_, vel, acc) in got.items():
        np.testing.assert_allclose(vel, (plus[name] - minus[name]) / (2 * hv), rtol=0, atol=1e-9, err_msg=name)
        fd_acc = (plus2[name] - 2 * mid[name] + minus2[name]) / ha**2
        np.testing.assert_allclose(acc, fd_acc, rtol=0, atol=2e-5, err_msg=name)
    # The check is not vacuous: the points really move and accelerate.
    assert np.max(np.abs(got["hip"][1])) > 1.0 and np.max(np.abs(got["hip"][2])) > 10.0


def test_velocity_is_none_without_rates():
    p = _params()
    pos, vel, acc = kin.point(kin.coefficients(p)["hip"], _q(0.0)[:, 0])
    assert vel is None and acc is None
    _, vel, acc = kin.point(kin.coefficients(p)["hip"], _q(0.0)[:, 0], _qd(0.0)[:, 0])
    assert vel is not None and acc is None


@pytest.mark.parametrize("name", ["hip", "knee", "ankle", "com1", "com2", "com3", "T", "H"])
def test_jacobian_matches_finite_differences(name):
    p = _params()
    c = kin.coefficients(p)[name]
    rng = np.random.default_rng(2)
    h = 1e-6
    for q in rng.uniform(-np.pi, np.pi, (10, 3)):
        fd = np.empty((2, 3))
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = h
            fd[:, j] = (_hand_points(p, q + dq)[name] - _hand_points(p, q - dq)[name]) / (2 * h)
        np.testing.assert_allclose(kin.jacobian(c, q), fd, rtol=0, atol=1e-9)


def test_jacobian_times_rates_is_the_velocity():
    p = _params()
    q, qd = _q(np.linspace(0, 0.2, 7)), _qd(np.linspace(0, 0.2, 7))
    for name, c in kin.coefficients(p).items():
        _, vel, _ = kin.point(c, q, qd)
        np.testing.assert_allclose(np.einsum("ijn,jn->in", kin.jacobian(c, q), qd), vel, rtol=0, atol=1e-14)


def test_spring_points_are_l2_apart_at_zero_deflection():
    """phi = 0: thigh and foot parallel, so T, knee, ankle, H form a parallelogram (|TH| = l2)."""
    p = _params()
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (3, 30))
    q[2] = q[0]
    pts = kin.points(p, q)
    np.testing.assert_allclose(np.linalg.norm(pts["T"][0] - pts["H"][0], axis=0), p.leg.l2, rtol=1e-14)
    q[2] = q[0] + 0.2  # a deflection changes the length (the spring can do work)
    pts = kin.points(p, q)
    assert np.min(np.abs(np.linalg.norm(pts["T"][0] - pts["H"][0], axis=0) - p.leg.l2)) > 0.0


def test_broadcasting_keeps_trailing_shape():
    p = _params()
    q = np.random.default_rng(4).uniform(-1, 1, (3, 4, 5))
    pos, vel, acc = kin.point(kin.coefficients(p)["hip"], q, q, q)
    assert pos.shape == vel.shape == acc.shape == (2, 4, 5)
    assert kin.jacobian(kin.coefficients(p)["hip"], q).shape == (2, 3, 4, 5)
    np.testing.assert_allclose(pos[:, 2, 3], _hand_points(p, q[:, 2, 3])["hip"], atol=1e-15)


def test_knee_angle_and_deflection():
    """Sec. 2.2: theta1 = pi - phi1 - phi2, phi = phi3 - phi1."""
    q = np.array([0.5, 0.25, 0.6])
    assert kin.knee_angle(q) == pytest.approx(np.pi - 0.75)
    assert kin.deflection(q) == pytest.approx(0.1)
    # A straight knee (thigh continuing the shank) is theta1 = pi: hip, knee, ankle collinear.
    p = _params()
    q = np.array([0.3, -0.3, 0.1])
    h = _hand_points(p, q)
    u, v = h["hip"] - h["knee"], h["knee"] - h["ankle"]
    cross = u[0] * v[1] - u[1] * v[0]
    assert kin.knee_angle(q) == pytest.approx(np.pi) and abs(cross) < 1e-15
