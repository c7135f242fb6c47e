"""Validation level 1: MuJoCo's model, mapped to q = (phi1, phi2, phi3), is leglab's consistent model.

At random states, with the toe held at rest and the rack level (the toe slides and the rack's
hinge eliminated through Jq = d(qpos)/dq):
mass matrix Jq^T M Jq, bias Jq^T (M Jq' q' + qfrc_bias), gravity, spring forces (both laws) and
the points of the leg, against leglab.dynamics / leglab.kinematics (derived independently).
The four-bar links are left out here (sim.link_mass = 0): they are not in the paper's model.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from leglab import dynamics, kinematics
from leglab.params import default_params
from validate import mjmodel as mm

RTOL = 1e-9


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
        _close(jq.T @ full @ jq, dynamics.mass_matrix(p, q))


def test_bias_and_gravity(setup) -> None:
    p, model, data = setup
    for q, qd, _ in _states():
        # q'' = 0: mj_inverse gives Jq^T (M Jq' q' + qfrc_bias) = c(q, q') + g(q).
        jq = mm.set_state(model, data, q, qd, np.zeros(3))
        mujoco.mj_inverse(model, data)
        _close(jq.T @ data.qfrc_inverse, dynamics.centrifugal(p, q, qd) + dynamics.gravity(p, q))
        jq = mm.set_state(model, data, q, np.zeros(3), np.zeros(3))
        mujoco.mj_inverse(model, data)
        _close(jq.T @ data.qfrc_inverse, dynamics.gravity(p, q))


def test_spring_forces(setup) -> None:
    p, model, data = setup
    idx = mm.Index.of(model)
    for q, qd, k in _states():
        jq = mm.set_state(model, data, q, qd)
        data.ctrl[:] = 0.0
        data.ctrl[idx.spring] = k
        mujoco.mj_forward(model, data)
        # The actuator's generalized force is -dVs/dq.
        _close(jq.T @ mm.actuator_qfrc(model, data, idx.spring), -dynamics.spring(p, q, k))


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
        _close(tau, dynamics.generalized_forces(p, q, qd, qdd, k))
        # With the toe free, only the GRF translates the leg: the toe-slide entries are (Ff, Fn).
        slides = data.qfrc_inverse[[idx.dof[n] for n in mm.SLIDES]]
        _close(slides, dynamics.grf(p, q, qd, qdd))


def test_points_and_velocities(setup) -> None:
    p, model, data = setup
    sites = ("toe", "ankle", "knee", "hip", "T", "H")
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
            _close(data.ten_length[model.tendon("linear_spring").id], dynamics.spring_length(p, q), rtol=1e-12)


def test_jacobian_by_finite_differences(setup) -> None:
    """Jq from MuJoCo's site Jacobian equals the derivative of set_state's qpos."""
    _, model, data = setup
    h = 1e-6
    for q, _, _ in _states(3):
        jq = mm.set_state(model, data, q, np.zeros(3))
        fd = np.zeros_like(jq)
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = h
            mm.set_state(model, data, q + dq, np.zeros(3))
            plus = data.qpos.copy()
            mm.set_state(model, data, q - dq, np.zeros(3))
            fd[:, j] = (plus - data.qpos) / (2 * h)
        np.testing.assert_allclose(jq, fd, atol=1e-8)
