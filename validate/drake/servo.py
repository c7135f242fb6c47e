"""The Drake leg driven by its servos: the control law, the starting velocity and the stepping loop.

Shared by the stance replay (:func:`validate.drake.replay.forward_replay`) and the strides
(:func:`validate.stride.engines.drake_strides`), so that they run one servo law: each motor gives
kp (phi_ref - phi) + kv (dphi_ref - dphi) + tau_ff (gains from p.sim), a generalized force on q
mapped to the joints by ``A^-T``; the spring k(t) acts on Drake's own state; the ankle is free.

The plant is stepped in Python (``EvalUniquePeriodicDiscreteUpdate``), the forces fixed at the
start of each step. Drake's step is symplectic Euler (v first, then q with the new v), so v lives
at half steps: it starts at t = -h/2 (:func:`start_velocity`) and the damping gets the velocity
reference there, dphi_ref(t_i) - h/2 phi_ref''(t_i).
"""

from __future__ import annotations

from typing import Any, Iterator

import numpy as np
from pydrake.systems.framework import Context

from leglab.errors import SimulationError
from leglab.model.params import Params
from validate.drake import model as dm

VEL_LIMIT = 1e3  # [rad/s or m/s] a state beyond this has diverged (as the MuJoCo replay)


def start_velocity(p: Params, qd0: np.ndarray, qdd0: np.ndarray) -> np.ndarray:
    """The starting q' at t_0 - h/2: q'(t_0) - h/2 q''(t_0) [rad/s]."""
    return qd0 - 0.5 * p.drake.time_step * qdd0


def check_state(leg: dm.DrakeLeg, pos: np.ndarray, vel: np.ndarray, t: float) -> None:
    """Raise SimulationError on a non-finite or huge position or velocity, naming time and coordinate."""
    for arr, what in ((pos, "q"), (vel, "v")):
        bad = ~np.isfinite(arr) | (np.abs(arr) > VEL_LIMIT)
        if bad.any():
            j = int(np.argmax(bad))
            hinge, slide = (leg.hinge_q, leg.slide_q) if what == "q" else (leg.hinge_v, leg.slide_v)
            unit = ("rad" if j in hinge else "m" if j in slide else None)
            if unit and what == "v":
                unit += "/s"
            raise SimulationError(f"t = {t:.6f} s: Drake diverged, {what}[{j}] = {arr[j]:.6g} "
                                  f"(coordinate {_coordinate(leg, what, j)}); try a smaller drake.time_step",
                                  quantity=f"{what}[{j}]", value=arr[j], unit=unit, time_s=t)


def _coordinate(leg: dm.DrakeLeg, what: str, j: int) -> str:
    names = ["toe", "ankle", "knee"]
    hinge = leg.hinge_q if what == "q" else leg.hinge_v
    slide = leg.slide_q if what == "q" else leg.slide_v
    if j in hinge:
        return names[list(hinge).index(j)]
    return ("toe_x", "toe_z")[list(slide).index(j)] if j in slide else str(j)


def steps(leg: dm.DrakeLeg, ctx: Context, pc: Context, p: Params, ref: Any, ff: np.ndarray,
          t: np.ndarray, motor_limits: bool = False) -> Iterator[tuple[int, np.ndarray, float]]:
    """Step the plant once per sample of ``t``; yields (i, tau (2,) [N m], spring length [m]) at t_i.

    ``ref``: the motors' reference with q, qd, qdd (rows 0, 1 phi1, phi2 [rad, rad/s, rad/s^2];
    more rows ignored) and k (N,) [N/m] on t; ``ff``: (2, N) feed-forward [N m], all read at each step
    (a caller may rewrite rows ahead of the step, as a stride-to-stride controller does). At each yield the
    state is t_i's and the step's applied forces are fixed (``motor_limits``: tau clipped to
    +-leg.motor_torque_max, Drake's effort limit as the strides' leg has it; the stance replays
    check the paper's plans, planned without motor limits) (Drake's output ports report this step);
    then the plant steps to t_i + h. Raises SimulationError (:func:`check_state`) where it diverges.
    """
    plant, h = leg.plant, p.drake.time_step
    kp, kv = p.sim.kp, p.sim.kv
    port = plant.get_applied_generalized_force_input_port()
    for i in range(len(t)):
        pos, vel = plant.GetPositions(pc), plant.GetVelocities(pc)
        check_state(leg, pos, vel, t[i])
        q, qd = leg.q_of(pos), leg.qd_of(vel)
        vref = ref.qd[:2, i] - 0.5 * h * ref.qdd[:2, i]
        tau = kp * (ref.q[:2, i] - q[:2]) + kv * (vref - qd[:2]) + ff[:, i]
        if motor_limits:  # the motors' effort limit (leg.motor_torque_max): the servo saturates
            tau = np.clip(tau, -p.leg.motor_torque_max, p.leg.motor_torque_max)
        spring, length = leg.spring_force(pc, p, float(ref.k[i]))
        port.FixValue(pc, leg.generalized(np.array([tau[0], tau[1], 0.0])) + spring)
        yield i, tau, length
        pc.SetDiscreteState(plant.EvalUniquePeriodicDiscreteUpdate(pc).get_vector().value())
        ctx.SetTime(t[i] + h)
        check_state(leg, plant.GetPositions(pc), plant.GetVelocities(pc), t[i] + h)
