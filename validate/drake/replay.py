"""Drake's replays of a planned stance, behind the same contract as validate/mujoco/replay.py (MuJoCo's).

From leglab only the parameter set and the plan's trajectories are used (``stance.t, q, qd,
qdd, k``); every reported force, torque and deflection is Drake's own: joint reaction forces
(toe pinned) or point-contact results (frictional ground), the servo torques computed from
Drake's state, Drake's inverse dynamics for the feed-forward.

Inverse replay. The plan's q, q', q'' are set with the toe at rest on the ground point in the
plant without contact ("free": planar toe joint), and ``CalcInverseDynamics`` (gravity and the
spring k(t) as applied forces) gives the generalized force the whole system needs: its toe x, z
entries are the GRF on the leg (only the GRF translates the whole leg), its projection A^T onto
q = (phi1, phi2, phi3) is (tau1, tau2, ankle residual).

Forward replay. The servo law of the MuJoCo replay (:mod:`validate.drake.servo`): each motor
gives kp (phi_ref - phi) + kv (dphi_ref - dphi) + tau_ff (gains from p.sim, tau_ff Drake's
inverse replay of the plan), the spring k(t) acts on Drake's own state, the ankle is free; v
lives at half steps as in the MuJoCo replay, and the reported velocity is the mean of the two
half-step values. Signals are sampled on :func:`validate.mujoco.replay.sim_times` (linear
interpolation where Drake's steps fall between).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces

from leglab.errors import ConfigError, SimulationError
from leglab.model.params import Params
from validate.drake import model as dm
from validate.drake import servo
from validate.mujoco.replay import resample, sim_times

INVERSE_COLUMNS = ("t", "tau1", "tau2", "Ff", "Fn", "ankle_residual")


def drake_times(p: Params) -> np.ndarray:
    """Drake's step times over the stance: 0, h, 2 h, ... up to te [s]."""
    n = int(np.floor(p.plan.te / p.drake.time_step + 1e-9))
    return np.arange(n + 1) * p.drake.time_step


def _inverse(leg: dm.DrakeLeg, p: Params, ref: Any) -> np.ndarray:
    """(tau1, tau2, ankle_residual, Ff, Fn) at every sample of ref, shape (5, N)."""
    plant = leg.plant
    _, pc = leg.context()
    forces = MultibodyForces(plant)
    out = np.zeros((5, len(ref.t)))
    k = np.broadcast_to(np.asarray(ref.k, float), np.shape(ref.t))
    vdot = np.zeros(plant.num_velocities())
    for i in range(len(ref.t)):
        leg.set_state(pc, ref.q[:, i], ref.qd[:, i])
        vdot[:] = 0.0
        vdot[leg.hinge_v] = dm.A @ ref.qdd[:, i]
        plant.CalcForceElementsContribution(pc, forces)  # gravity
        spring, _ = leg.spring_force(pc, p, float(k[i]))
        forces.mutable_generalized_forces()[:] += spring
        tau = plant.CalcInverseDynamics(pc, vdot, forces)
        out[:3, i] = leg.to_q(tau)
        out[3:, i] = tau[leg.slide_v]
    if not np.all(np.isfinite(out)):
        bad = int(np.argmax(~np.all(np.isfinite(out), axis=0)))
        raise SimulationError(f"Drake inverse replay: non-finite result at t = {ref.t[bad]:.6f} s", time_s=ref.t[bad])
    return out


def inverse_replay(p: Params, stance: Any) -> dict[str, np.ndarray]:
    """tau1, tau2, ankle_residual [N m] and Ff, Fn [N] (on the leg at the toe) from Drake's
    inverse dynamics, at the stance's own samples (t (N,), q, qd, qdd (3, N), k (N,))."""
    leg = dm.build(p, "free")
    t = np.asarray(stance.t, float)
    out = _inverse(leg, p, stance)
    return dict(zip(INVERSE_COLUMNS, (t, out[0], out[1], out[3], out[4], out[2])))


def grf(leg: dm.DrakeLeg, pc) -> tuple[np.ndarray, float, float]:
    """(Ff, Fn) on the leg at the toe [N] for the step from this state, 1 if the toe pushes, and
    Drake's slip speed at the contact point [m/s] (0 without contact)."""
    plant = leg.plant
    foot = plant.GetBodyByName("foot")
    if leg.ground == "pinned":  # the toe revolute's reaction on the foot, at the toe, in the foot frame
        f = plant.get_reaction_forces_output_port().Eval(pc)[leg.toe_joint.index()]
        world = plant.EvalBodyPoseInWorld(pc, foot).rotation().matrix() @ f.translational()
        return world[[0, 2]], 1.0, 0.0
    results = plant.get_contact_results_output_port().Eval(pc)
    total, slip = np.zeros(3), 0.0
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        sign = 1.0 if info.bodyB_index() == foot.index() else -1.0  # contact_force acts on body B
        total += sign * info.contact_force()
        slip = max(slip, info.slip_speed())
    return total[[0, 2]], float(total[2] > 0), slip


def forward_replay(p: Params, stance: Any, ground: str | None = None, feedforward: bool = True) -> dict[str, np.ndarray]:
    """Servo-track phi1, phi2 and drive k(t) in Drake; everything measured from Drake.

    Args:
        p: the parameter set (p.drake: time step, contact; p.sim: kp, kv).
        stance: the plan (t, q, qd, qdd, k).
        ground: "pinned" or "contact" (default p.sim.ground).
        feedforward: add Drake's inverse-replay torques of the plan to the servos.

    Returns:
        On :func:`validate.mujoco.replay.sim_times`: the plan.csv columns (t, phi1..ddphi3, k, x, z,
        dx, dz [hip relative to the ground point], Ff, Fn [N, on the leg at the toe], tau1, tau2
        [N m, applied motor torques], ankle_residual [zero: passive]) plus track_phi1,
        track_phi2 [rad], toe_dx, toe_dz, toe_drift [m] (toe vs the ground point), toe_vx, toe_vz [m/s] (the toe point's velocity;
        it includes the sphere's rolling), slip_speed [m/s] (Drake's, at the contact point), contact [1 if
        the toe pushes on the floor], spring_length [m], tau1_ff, tau2_ff [N m], xz_<point>
        (N, 2) [m] for toe, ankle, knee, hip, T, H, and elapsed_s (the wall time of the run).
    """
    start = time.perf_counter()
    ground = p.sim.ground if ground is None else ground
    if ground not in ("pinned", "contact"):
        raise ConfigError(f"ground = {ground!r}: allowed for the forward replay: pinned, contact")
    h = p.drake.time_step
    td = drake_times(p)
    ref = resample(stance, td)
    n = len(td)
    ff = np.zeros((2, n))
    leg = dm.build(p, ground)
    inv = _inverse(dm.build(p, "free"), p, ref) if feedforward or ground == "contact" else None
    if feedforward:
        ff = inv[:2]
    plant = leg.plant
    ctx, pc = leg.context()
    slides = (0.0, 0.0)
    if ground == "contact":  # start at the quasi-static penetration of Drake's own Fn(0)
        slides = (0.0, -max(inv[4, 0], 0.0) / p.drake.stiffness)
    leg.set_state(pc, ref.q[:, 0], servo.start_velocity(p, ref.qd[:, 0], ref.qdd[:, 0]), slides)

    nq, nv = plant.num_positions(), plant.num_velocities()
    pos, vel = np.zeros((n, nq)), np.zeros((n, nv))
    tau, toe_force, contact, length, slip = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros(n), np.zeros(n), np.zeros(n)
    pts = np.zeros((n, len(dm.POINTS), 3))
    hip_jac = np.zeros((n, 3, nv))
    world, rack = plant.world_frame(), plant.GetBodyByName("rack").body_frame()
    for i, tau_i, length_i in servo.steps(leg, ctx, pc, p, ref, ff, td):
        tau[i], length[i] = tau_i, length_i
        pos[i], vel[i] = plant.GetPositions(pc), plant.GetVelocities(pc)
        toe_force[i], contact[i], slip[i] = grf(leg, pc)
        x = leg.world_points(pc)
        pts[i] = [x[name] for name in dm.POINTS]
        hip_jac[i] = plant.CalcJacobianTranslationalVelocity(
            pc, JacobianWrtVariable.kV, rack, np.zeros((3, 1)), world, world)
    # the velocity after step i is the next sample's; after the last step, the context's
    vel_next = np.concatenate([vel[1:], plant.GetVelocities(pc)[None]])

    v_mid = 0.5 * (vel + vel_next)  # velocity at t_i (the staggered half steps' mean)
    q, qd, qdd = leg.q_of(pos), leg.qd_of(v_mid), leg.qd_of((vel_next - vel) / h)
    hip_vel = np.einsum("nkv,nv->nk", hip_jac, v_mid)
    toe = pts[:, 0] - leg.toe_origin
    toe_v = v_mid[:, leg.slide_v] if len(leg.slide_v) else np.zeros((n, 2))  # planar joint: world x, z
    hip = pts[:, 3] - leg.toe_origin
    ground_pt = np.array([leg.toe_origin[0], leg.toe_origin[2]])
    sig: dict[str, np.ndarray] = {
        "phi1": q[0], "phi2": q[1], "phi3": q[2], "phi": q[2] - q[0],
        "dphi1": qd[0], "dphi2": qd[1], "dphi3": qd[2], "ddphi1": qdd[0], "ddphi2": qdd[1], "ddphi3": qdd[2],
        "k": np.asarray(ref.k, float), "x": hip[:, 0], "z": hip[:, 2], "dx": hip_vel[:, 0], "dz": hip_vel[:, 2],
        "Ff": toe_force[:, 0], "Fn": toe_force[:, 1], "tau1": tau[:, 0], "tau2": tau[:, 1], "ankle_residual": np.zeros(n),
        "track_phi1": q[0] - ref.q[0], "track_phi2": q[1] - ref.q[1],
        "toe_dx": toe[:, 0], "toe_dz": toe[:, 2], "toe_drift": np.linalg.norm(toe, axis=1),
        "toe_vx": toe_v[:, 0], "toe_vz": toe_v[:, 1], "slip_speed": slip,
        "spring_length": length, "tau1_ff": ff[0], "tau2_ff": ff[1],
    }
    t = sim_times(p)
    out = {"t": t}
    out.update({name: np.interp(t, td, v) for name, v in sig.items()})
    step = np.minimum(np.floor(t / h + 1e-9).astype(int), n - 1)
    out["contact"] = contact[step]  # a state, not interpolated: the step that starts at or before t
    for j, name in enumerate(dm.POINTS):
        out[f"xz_{name}"] = np.stack([np.interp(t, td, pts[:, j, c]) for c in (0, 2)], axis=1) - ground_pt
    out["elapsed_s"] = np.array(time.perf_counter() - start)
    return out
