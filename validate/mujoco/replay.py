"""MuJoCo's replays of a planned stance: inverse (mj_inverse) and forward (servos + passive ankle).

From leglab only the parameter set and the plan's trajectories are used (``stance.t, q, qd, qdd,
k``); every reported force, torque and deflection is MuJoCo's own (see docs/design.md sec. 1).

Inverse replay. The plan's q, q', q'' are set with the toe at rest on the ground point
(:func:`validate.mujoco.model.set_state`) in the model without pin and contact (constraints off),
``ctrl = k`` for the spring, and ``mj_inverse`` gives the force the whole system needs. Its
toe-slide entries are the GRF on the leg at the toe (only the GRF translates the whole leg);
its projection Jq^T (qfrc_inverse - spring) onto q = (phi1, phi2, phi3) is (tau1, tau2, ankle
residual): the motors act on phi1 and (through the crank) phi2, the residual is what the
passive ankle would additionally need.

Forward replay. The servos of :mod:`validate.mujoco.servo` (one position actuator per motor,
``ctrl = phi_ref + (kv dphi_ref + tau_ff) / kp``), where tau_ff is MuJoCo's own inverse replay
of the plan (never leglab's dynamics); the spring's control is k(t); the ankle is free. Python
steps the model once per plan sample (:func:`validate.mujoco.servo.steps`; the plan must be
given on :func:`sim_times`, otherwise it is resampled by Hermite interpolation), with autoreset
off and every MuJoCo warning raised.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from leglab.errors import ConfigError, SimulationError
from leglab.model.params import Params
from validate.mujoco import model as mm
from validate.mujoco import servo, slides_ground

INVERSE_COLUMNS = ("t", "tau1", "tau2", "Ff", "Fn", "ankle_residual")
POINTS = ("toe", "ankle", "knee", "hip", "T", "H", "crank", "coupler")


def sim_times(p: Params) -> np.ndarray:
    """The forward replay's sample times: 0, dt, 2 dt, ... up to te [s] (one per MuJoCo step)."""
    n = int(np.floor(p.plan.te / p.sim.timestep + 1e-9))
    return np.arange(n + 1) * p.sim.timestep


def resample(stance: Any, t: np.ndarray) -> SimpleNamespace:
    """The plan's q, q', q'', k at times t: cubic Hermite in (q, q') and (q', q''), linear in k."""
    t0 = np.asarray(stance.t, float)
    if len(t0) == len(t) and np.allclose(t0, t, rtol=0, atol=1e-12):
        return SimpleNamespace(t=t, q=stance.q, qd=stance.qd, qdd=stance.qdd, k=np.asarray(stance.k))
    q = CubicHermiteSpline(t0, stance.q, stance.qd, axis=1)(t)
    qd = CubicHermiteSpline(t0, stance.qd, stance.qdd, axis=1)(t)
    qdd = np.array([np.interp(t, t0, row) for row in stance.qdd])
    return SimpleNamespace(t=t, q=q, qd=qd, qdd=qdd, k=np.interp(t, t0, stance.k))


def inverse_replay(p: Params, stance: Any) -> dict[str, np.ndarray]:
    """tau1, tau2, ankle_residual [N m] and Ff, Fn [N] (on the leg at the toe) from mj_inverse.

    Args:
        p: the parameter set (the model is built from it, with p.sim's four-bar links).
        stance: anything with t (N,), q, qd, qdd (3, N) [rad, rad/s, rad/s^2] and k (N,) [N/m].
    """
    model = mm.build_model(p, "free")
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    data = mujoco.MjData(model)
    idx = mm.Index.of(model)
    slides = [idx.dof[n] for n in mm.SLIDES]
    t = np.asarray(stance.t, float)
    k = np.broadcast_to(np.asarray(stance.k, float), t.shape)
    out = np.zeros((5, len(t)))
    for i in range(len(t)):
        jq = mm.set_state(model, data, stance.q[:, i], stance.qd[:, i], stance.qdd[:, i])
        data.ctrl[:] = 0.0
        data.ctrl[idx.spring] = k[i]
        mujoco.mj_inverse(model, data)
        mujoco.mj_fwdActuation(model, data)  # the spring's force at this state
        spring = mm.actuator_qfrc(model, data, idx.spring)
        out[:3, i] = jq.T @ (data.qfrc_inverse - spring)
        out[3:, i] = data.qfrc_inverse[slides]
    _check_finite(out, t, "inverse replay")
    return dict(zip(INVERSE_COLUMNS, (t, out[0], out[1], out[3], out[4], out[2])))


def _check_finite(arr: np.ndarray, t: np.ndarray, what: str) -> None:
    bad = ~np.all(np.isfinite(arr), axis=0)
    if bad.any():
        raise SimulationError(f"{what}: non-finite result at t = {t[np.argmax(bad)]:.6f} s", time_s=t[np.argmax(bad)])


def grf(model: mujoco.MjModel, data: mujoco.MjData, idx: mm.Index, toe_geom: int,
         slides: slides_ground.LaggedFriction | None = None) -> tuple[np.ndarray, bool]:
    """(Ff, Fn) on the leg at the toe [N] from the pin's efc_force, the toe-slide ground's
    limit and frictionloss forces, or the toe contacts."""
    if "pin_x" in idx.equality:  # joint equalities on the toe slides: their force is the GRF
        eq = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        f = [data.efc_force[eq & (data.efc_id == idx.equality[n])].sum() for n in ("pin_x", "pin_z")]
        return np.array(f), True
    if slides is not None:  # slide Jacobians are +1: the constraint forces are the GRF
        fn = slides.normal_force(data)
        return np.array([slides.friction_force(data), fn]), fn > 0
    total, touching = np.zeros(3), False
    f6 = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        if toe_geom not in (con.geom[0], con.geom[1]):
            continue
        mujoco.mj_contactForce(model, data, i, f6)
        world = con.frame.reshape(3, 3).T @ f6[:3]  # acting on geom[1]
        total += world if con.geom[1] == toe_geom else -world
        touching |= f6[0] > 0
    return total[[0, 2]], touching


def forward_replay(
    p: Params, stance: Any, ground: str | None = None, feedforward: bool = True, preload: bool = True
) -> dict[str, np.ndarray]:
    """Servo-track phi1, phi2 and drive k(t); everything measured from MuJoCo.

    Args:
        p: the parameter set (timestep, integrator, gains, contact settings from p.sim).
        stance: the plan (t, q, qd, qdd, k), ideally sampled on :func:`sim_times`.
        ground: "pinned" or "contact" (default p.sim.ground).
        feedforward: add MuJoCo's inverse-replay torques of the plan to the servos.
        preload: start the soft constraints (pin, level, loop, contact) at their quasi-static
            deflection (:func:`validate.mujoco.preload.preload_constraints`); else at zero residual.

    Returns:
        The plan.csv columns (t, phi1..ddphi3, k, x, z, dx, dz [hip relative to the ground
        point], Ff, Fn [N, on the leg at the toe], tau1, tau2 [N m, applied motor torques],
        ankle_residual [zero: the ankle is passive]) plus track_phi1, track_phi2 [rad],
        loop_closure [m] (|C - D|, 0 without four-bar), crank_error [rad], toe_dx, toe_dz,
        toe_drift [m] (toe vs the ground point), rack_tilt [rad] (the rack's rotation, held at 0
        by a soft equality), contact [1 if the toe pushes on the floor],
        spring_length [m] (|T - H|), tau1_ff, tau2_ff [N m] and xz_<point> (N, 2) [m] for the
        points toe, ankle, knee, hip, T, H, crank (crank tip), coupler (loop end C).
    """
    ground = mm.check_sim(p, ground)
    if ground == "free":
        raise ConfigError("ground = 'free': allowed for the forward replay: pinned, contact")
    t = sim_times(p)
    ref = resample(stance, t)
    n, dt = len(t), p.sim.timestep
    if feedforward:
        inv = inverse_replay(p, ref)
        ff = np.array([inv["tau1"], inv["tau2"]])
    else:
        ff = np.zeros((2, n))
    model = mm.build_model(p, ground)
    data = mujoco.MjData(model)
    idx = mm.Index.of(model)
    toe_geom = model.geom("toe").id
    # Slides ground: Coulomb's bound mu Fn of each step is written in from the step before.
    slides = slides_ground.LaggedFriction(model, p) if slides_ground.uses_slides(p, ground) else None
    kv = p.sim.kv
    implicit = p.sim.integrator in servo.IMPLICIT
    half = servo.half_step(p)
    mm.set_state(model, data, ref.q[:, 0], servo.start_velocity(p, ref.qd[:, 0], ref.qdd[:, 0]))
    ctrl = servo.controls(p, idx, model.nu, ref.q, ref.qd, ref.qdd, ref.k, ff)

    qpos, qvel = np.zeros((n, model.nq)), np.zeros((n, model.nv))
    hip_jac, jac = np.zeros((n, 2, model.nv)), np.zeros((3, model.nv))
    force, moment = np.zeros((n, model.nu)), np.zeros((n, 2, model.nv))
    toe_force, contact, sites = np.zeros((n, 2)), np.zeros(n), np.zeros((n, len(POINTS) + 3, 3))
    site_ids = [idx.site[s] for s in ("toe", "ankle", "knee", "hip", "T", "H")]
    crank_body = model.body("coupler").id if idx.fourbar else -1
    extra = [idx.site["ground"], idx.site.get("C", idx.site["toe"]), idx.site.get("D", idx.site["toe"])]
    for i in servo.steps(model, data, ctrl, t, preload, slides):
        qpos[i], qvel[i], force[i] = data.qpos, data.qvel, data.actuator_force
        for j, act in enumerate((idx.motor1, idx.motor2)):
            moment[i, j] = mm.actuator_moment(model, data, act)
        toe_force[i], contact[i] = grf(model, data, idx, toe_geom, slides)
        mujoco.mj_jacSite(model, data, jac, None, idx.site["hip"])
        hip_jac[i] = jac[[0, 2]]
        sites[i, :6] = data.site_xpos[site_ids]
        sites[i, 6] = data.xpos[crank_body] if idx.fourbar else np.nan
        sites[i, 7] = data.site_xpos[idx.site["C"]] if idx.fourbar else np.nan
        sites[i, 8:] = data.site_xpos[extra]
    # the velocity after step i is the next sample's; after the last step, data's
    qvel_next = np.concatenate([qvel[1:], data.qvel[None]])

    q = mm.q_of_qpos(model, qpos)
    # qvel at t_i -+ dt/2 (staggered): their mean is the velocity at t_i, their difference the
    # acceleration each step applied.
    vel = 0.5 * (qvel + qvel_next) if half else qvel
    qd = mm.qd_of_qvel(model, vel)
    hip_vel = np.einsum("nkv,nv->nk", hip_jac, vel)
    qdd = mm.qd_of_qvel(model, (qvel_next - qvel) / dt)
    tau = force[:, [idx.motor1, idx.motor2]].T.copy()
    if implicit:  # the damping kv acts on the end-of-step velocity (implicit integration)
        for j in range(2):
            dv = np.einsum("nv,nv->n", moment[:, j], qvel_next - qvel)
            tau[j] -= kv * dv
    ground_pt = sites[:, 8]
    toe_d = sites[:, 0] - ground_pt
    hip = sites[:, 3] - ground_pt
    out: dict[str, np.ndarray] = {
        "t": t, "phi1": q[0], "phi2": q[1], "phi3": q[2], "phi": q[2] - q[0],
        "dphi1": qd[0], "dphi2": qd[1], "dphi3": qd[2], "ddphi1": qdd[0], "ddphi2": qdd[1], "ddphi3": qdd[2],
        "k": ctrl[:, idx.spring].copy(), "x": hip[:, 0], "z": hip[:, 2],
        "dx": hip_vel[:, 0], "dz": hip_vel[:, 1],
        "Ff": toe_force[:, 0], "Fn": toe_force[:, 1], "tau1": tau[0], "tau2": tau[1], "ankle_residual": np.zeros(n),
        "track_phi1": q[0] - ref.q[0], "track_phi2": q[1] - ref.q[1],
        "loop_closure": np.linalg.norm(sites[:, 9] - sites[:, 10], axis=1) if idx.fourbar else np.zeros(n),
        "crank_error": qpos[:, idx.qpos["crank"]] - q[1] if idx.fourbar else np.zeros(n),
        "toe_dx": toe_d[:, 0], "toe_dz": toe_d[:, 2], "toe_drift": np.linalg.norm(toe_d, axis=1),
        "rack_tilt": qpos @ mm.fixed_tendon_row(model, model.tendon("rack_angle").id),
        "contact": contact, "spring_length": np.linalg.norm(sites[:, 4] - sites[:, 5], axis=1),
        "tau1_ff": ff[0], "tau2_ff": ff[1],
    }
    for j, name in enumerate(POINTS):
        out[f"xz_{name}"] = sites[:, j][:, [0, 2]]
    return out
