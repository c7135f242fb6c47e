"""The MuJoCo leg driven by its servos: the control law, the starting state and the stepping loop.

Shared by the stance replay (:func:`validate.mujoco.replay.forward_replay`), the batch replay
(:mod:`validate.mujoco.batch_replay`, its controls and starting velocity) and the strides
(:func:`validate.stride.engines.mujoco_strides`), so that they run one servo law.

Servo law. Each motor is one position actuator (kp, kv) with
``ctrl = phi_ref + (kv dphi_ref + tau_ff) / kp``, i.e. a force kp (phi_ref - phi) +
kv (dphi_ref - dphi) + tau_ff, saturated at +-leg.motor_torque_max where the model has the
motors' forcerange (the strides; :func:`validate.mujoco.model.build_spec`); the spring's control is k(t).

Half steps. Euler and the implicit integrators update qvel, then qpos with the new qvel: qvel
lives at the half steps, t_i - dt/2 (with qpos second-order at t_i). The starting velocity is
taken there (:func:`start_velocity`), and the damping gets the velocity reference where it acts:
t_i - dt/2 (Euler, explicit), t_i + dt/2 (implicit: the end-of-step velocity). RK4 is not
staggered.

Stepping (:func:`steps`): Python steps the model once per sample with every MuJoCo warning and
a diverged state raised (autoreset is off in :func:`validate.mujoco.model.build_spec`).
"""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import numpy as np

from leglab.errors import SimulationError
from leglab.model.params import Params
from validate.mujoco import model as mm
from validate.mujoco import slides_ground
from validate.mujoco.preload import preload_constraints

VEL_LIMIT = 1e3  # [rad/s or m/s] a state beyond this has diverged
IMPLICIT = ("implicit", "implicitfast")  # integrators whose damping acts on the end-of-step velocity
JOINT_UNITS = {int(mujoco.mjtJoint.mjJNT_HINGE): "rad", int(mujoco.mjtJoint.mjJNT_SLIDE): "m"}  # of a joint's qpos


def joint_unit(model: mujoco.MjModel, joint: int, velocity: bool) -> str | None:
    """The unit of a joint's qpos (rad, m) or, ``velocity``, its qvel (rad/s, m/s); None for other joint types."""
    unit = JOINT_UNITS.get(int(model.jnt_type[joint]))
    return unit and unit + ("/s" if velocity else "")


def half_step(p: Params) -> float:
    """Where qvel lives relative to t_i [s]: dt/2 before it (Euler, implicit), 0 for RK4."""
    return 0.0 if p.sim.integrator == "RK4" else 0.5 * p.sim.timestep


def start_velocity(p: Params, qd0: np.ndarray, qdd0: np.ndarray) -> np.ndarray:
    """The starting q' at t_0 - half_step: q'(t_0) - half q''(t_0) [rad/s] (any leading shape)."""
    return qd0 - half_step(p) * qdd0


def controls(p: Params, idx: mm.Index, nu: int, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, k: np.ndarray,
             ff: np.ndarray | None = None) -> np.ndarray:
    """Controls (..., nu) of the servo law: motor j ctrl = phi_ref + (kv dphi_ref + tau_ff) / kp, spring k.

    Args:
        q, qd, qdd: the reference's phi1, phi2 (rows 0, 1; more rows are ignored), shape (>= 2, ...)
            [rad, rad/s, rad/s^2]; dphi_ref = qd -+ half_step qdd (the module docstring).
        k: the spring's stiffness [N/m], the shape of one row of q.
        ff: motor feed-forward (2, ...) [N m]; None: zero (PD only).
    """
    kp, kv = p.sim.kp, p.sim.kv
    half = half_step(p)
    vref = qd[:2] + (half if p.sim.integrator in IMPLICIT else -half) * qdd[:2]
    shape = np.shape(q[0])
    ctrl = np.zeros(shape + (nu,))
    ff = np.zeros((2,) + shape) if ff is None else ff
    ctrl[..., idx.motor1] = q[0] + (kv * vref[0] + ff[0]) / kp
    ctrl[..., idx.motor2] = q[1] + (kv * vref[1] + ff[1]) / kp
    ctrl[..., idx.spring] = k
    return ctrl


def check_warnings(model: mujoco.MjModel, data: mujoco.MjData, t: float) -> None:
    """Raise SimulationError on any MuJoCo warning or a diverged state, naming time and quantity."""
    for w in range(int(mujoco.mjtWarning.mjNWARNING)):
        if data.warning[w].number > 0:
            name = mujoco.mjtWarning(w).name
            raise SimulationError(
                f"t = {t:.6f} s: MuJoCo warning {name} (info {data.warning[w].lastinfo}); "
                f"try a smaller sim.timestep or softer sim.eq_solref", time_s=t)
    for arr, what in ((data.qpos, "qpos"), (data.qvel, "qvel")):
        bad = ~np.isfinite(arr) | (np.abs(arr) > VEL_LIMIT)
        if bad.any():
            j = int(np.argmax(bad))
            n = next(n for n in range(model.njnt) if model.jnt_dofadr[n] == j or model.jnt_qposadr[n] == j)
            jname = model.joint(n).name
            unit = joint_unit(model, n, what == "qvel")
            raise SimulationError(f"t = {t:.6f} s: diverged, {what}[{jname}] = {arr[j]:.6g}",
                                  quantity=f"{what}[{jname}]", value=arr[j], unit=unit, time_s=t)


def steps(model: mujoco.MjModel, data: mujoco.MjData, ctrl: np.ndarray, t: np.ndarray, preload: bool = True,
          slides: slides_ground.LaggedFriction | None = None) -> Iterator[int]:
    """Step ``data`` once per row of ``ctrl`` (N, nu); yields i with everything computed at t_i.

    Before the first step the soft constraints are preloaded (``preload``,
    :func:`validate.mujoco.preload.preload_constraints`) and the slides ground's first friction
    bound found (``slides``). Each step: ctrl, ``mj_forward`` (everything at t_i, whatever the
    integrator), the solved bound (sim.friction_bound = "solved"), checks, yield, ``mj_step``, checks,
    the slides ground's next bound (the prediction, or the solved bound's first guess). After the
    last step ``data`` holds the state at t_{N-1} + dt. Raises SimulationError
    (:func:`check_warnings`) where a step warns or diverges, or where its solved bound does not converge.
    """
    dt = model.opt.timestep
    for i in range(len(ctrl)):
        data.ctrl[:] = ctrl[i]
        if i == 0 and preload:
            preload_constraints(model, data)
        if i == 0 and slides is not None:  # the first bound from the starting state's Fn
            slides.start(model, data)
        mujoco.mj_forward(model, data)
        check_warnings(model, data, t[i])
        if slides is not None and slides.solved:  # its forwards' warnings are named before its convergence
            converged = slides.solve(model, data)
            check_warnings(model, data, t[i])
            if not converged:
                raise SimulationError(f"t = {t[i]:.6f} s: the slides ground's solved Coulomb bound did not converge in "
                                      f"{slides_ground.SOLVE_ITERATIONS} steps", time_s=float(t[i]))
        yield i
        mujoco.mj_step(model, data)
        check_warnings(model, data, t[i] + dt)
        if slides is not None:
            slides.update(model, data)
