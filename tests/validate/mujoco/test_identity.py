"""Validation level 1: MuJoCo's model, mapped to q = (phi1, phi2, phi3), is leglab's consistent model.

At random states, with the toe held at rest and the rack level (the toe slides and the rack's
hinge eliminated through Jq = d(qpos)/dq):
mass matrix Jq^T M Jq, bias Jq^T (M Jq' q' + qfrc_bias), gravity, spring forces (both laws) and
the points of the leg and their Jacobians d(point)/dq (mj_jacSite and finite differences of
site_xpos), against leglab.model.consistent / leglab.model.kinematics (derived independently).
The four-bar links are left out here (sim.link_mass = 0): they are not in the paper's model.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from leglab.model import consistent, kinematics
from leglab.model.params import default_params
from validate.mujoco import model as mm

RTOL = 1e-9
SITES = ("toe", "ankle", "knee", "hip", "T", "H")


def _states(n: int = 8, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = rng.uniform([0.1, -0.2, 0.1], [1.2, 1.3, 1.2])
        yield q, rng.normal(size=3) * 5, rng.uniform(1e4, 4e4)


def _close(actual, expected, rtol: float = RTOL) -> None:
    expected = np.asarray(expected)
    np.testing.assert_allclose(actual, expected, rtol=0, atol=rtol * np.abs(expected).max())


@pytest.fixture(params=["torsional", "linear"])
def setup(request):
    p = default_params().replace(sim={"link_mass": 0.0}, spring={"law": request.param})
    model = mm.build_model(p, "free")
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    return p, model, mujoco.MjData(model)


def test_mass_matrix(setup) -> None:
    p, model, data = setup
    full = np.zeros((model.nv, model.nv))
    for q, _, _ in _states():
        jq = mm.set_state(model, data, q, np.zeros(3))
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        _close(jq.T @ full @ jq, consistent.mass_matrix(p, q))


def test_bias_and_gravity(setup) -> None:
    p, model, data = setup
    for q, qd, _ in _states():
        # q'' = 0: mj_inverse gives Jq^T (M Jq' q' + qfrc_bias) = c(q, q') + g(q).
        jq = mm.set_state(model, data, q, qd, np.zeros(3))
        mujoco.mj_inverse(model, data)
        _close(jq.T @ data.qfrc_inverse, consistent.centrifugal(p, q, qd) + consistent.gravity(p, q))
        jq = mm.set_state(model, data, q, np.zeros(3), np.zeros(3))
        mujoco.mj_inverse(model, data)
        _close(jq.T @ data.qfrc_inverse, consistent.gravity(p, q))


def test_spring_forces(setup) -> None:
    p, model, data = setup
    idx = mm.Index.of(model)
    for q, qd, k in _states():
        jq = mm.set_state(model, data, q, qd)
        data.ctrl[:] = 0.0
        data.ctrl[idx.spring] = k
        mujoco.mj_forward(model, data)
        # The actuator's generalized force is -dVs/dq.
        _close(jq.T @ mm.actuator_qfrc(model, data, idx.spring), -consistent.spring(p, q, k))


def test_full_inverse_dynamics(setup) -> None:
    """All terms at once: Jq^T (qfrc_inverse - spring) = M q'' + c + g + s (tau1, tau2, tau_ankle)."""
    p, model, data = setup
    idx = mm.Index.of(model)
    rng = np.random.default_rng(3)
    for q, qd, k in _states():
        qdd = rng.normal(size=3) * 50
        jq = mm.set_state(model, data, q, qd, qdd)
        data.ctrl[idx.spring] = k
        mujoco.mj_inverse(model, data)
        mujoco.mj_fwdActuation(model, data)
        tau = jq.T @ (data.qfrc_inverse - mm.actuator_qfrc(model, data, idx.spring))
        _close(tau, consistent.generalized_forces(p, q, qd, qdd, k))
        # With the toe free, only the GRF translates the leg: the toe-slide entries are (Ff, Fn).
        slides = data.qfrc_inverse[[idx.dof[n] for n in mm.SLIDES]]
        _close(slides, consistent.grf(p, q, qd, qdd))


def test_points_and_velocities(setup) -> None:
    p, model, data = setup
    sites = SITES
    coms = {"com1": "thigh", "com2": "shank", "com3": "foot"}
    for q, qd, _ in _states():
        mm.set_state(model, data, q, qd)
        mujoco.mj_forward(model, data)
        toe = data.site("toe").xpos
        pts = kinematics.points(p, q, qd)
        for name in sites:
            _close((data.site(name).xpos - toe)[[0, 2]], pts[name][0], rtol=1e-12)
        for name, body in coms.items():
            _close((data.body(body).xipos - toe)[[0, 2]], pts[name][0], rtol=1e-12)
        hip, dhip = mm.hip_of_data(model, data)
        _close(hip, pts["hip"][0], rtol=1e-12)
        _close(dhip, pts["hip"][1], rtol=1e-12)
        if p.spring.law == "linear":
            _close(data.ten_length[model.tendon("linear_spring").id], consistent.spring_length(p, q), rtol=1e-12)


# Central differences with h = 1e-6 rad: truncation h^2/6 |d3x/dq3| <= 1e-12 * 0.5 m, rounding
# ~eps |x| / h ~ 1e-10 m (x <= 0.5 m): 1e-9 bounds both.
FD_STEP, FD_ATOL = 1e-6, 1e-9
# mj_jacSite vs closed form: sums of a few products of lengths <= 0.17 m and sin/cos, eps ~ 1e-16.
JAC_ATOL = 1e-14


def test_site_jacobians_equal_the_analytic_jacobians(setup) -> None:
    """d(site)/dq by two MuJoCo routes vs leglab.model.kinematics.jacobian (independent: MuJoCo's tree).

    (a) mj_jacSite (x, z rows) times Jq = d(qpos)/dq; (b) central differences of MuJoCo's
    site_xpos after set_state at q +- h e_j. Both must equal the analytic d(point)/dq of the
    toe-rooted zig-zag (the toe itself: zero, it is the pivot).
    """
    p, model, data = setup
    coeffs = kinematics.coefficients(p)
    jac = np.zeros((3, model.nv))
    for q, _, _ in _states(4):
        jq = mm.set_state(model, data, q, np.zeros(3))
        assert np.array_equal(jq, mm.coordinate_jacobian(model))
        mujoco.mj_forward(model, data)  # mj_jacSite needs mj_comPos (set_state runs mj_kinematics only)
        expected = {name: kinematics.jacobian(coeffs[name], q) for name in SITES}
        for name in SITES:
            mujoco.mj_jacSite(model, data, jac, None, model.site(name).id)
            np.testing.assert_allclose((jac @ jq)[[0, 2]], expected[name], rtol=0, atol=JAC_ATOL, err_msg=name)
        fd = {name: np.zeros((2, 3)) for name in SITES}
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = FD_STEP
            mm.set_state(model, data, q + dq, np.zeros(3))
            plus = {name: data.site(name).xpos[[0, 2]].copy() for name in SITES}
            mm.set_state(model, data, q - dq, np.zeros(3))
            for name in SITES:
                fd[name][:, j] = (plus[name] - data.site(name).xpos[[0, 2]]) / (2 * FD_STEP)
        for name in SITES:
            np.testing.assert_allclose(fd[name], expected[name], rtol=0, atol=FD_ATOL, err_msg=name)
        assert np.abs(expected["hip"]).max() > 0.05  # a real, non-degenerate Jacobian
