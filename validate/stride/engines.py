"""Many strides open-loop in MuJoCo and Drake on frictional ground, and the per-stride numbers.

From leglab only the inputs are used: the parameter set, the periodic reference (the motors'
phi1, phi2 and the spring's k at every step, :class:`leglab.stride.stride.Reference`) and the touch-down
state it starts from (q, q' with the toe at rest on the ground). The engines are free to fly: the
toe-rooted trees have the toe's x, z as coordinates (MuJoCo's slides, Drake's planar joint), and
the toe meets the floor through each engine's own contact. The motors are PD servos on the
reference (kp, kv of ``[sim]``) plus, in stance, the engine's own inverse dynamics of the planned
stance (toe pinned) as feed-forward, tapered to 0 over the first :data:`FF_TAPER_S` of the swing
(the flight has no engine inverse: the servos alone track it).
What is reported comes from the engines: the contact force, the toe's position, the whole
system's COM (MuJoCo ``subtree_com`` of the world, Drake ``CalcCenterOfMassPositionInWorld``).
"""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np

from leglab.errors import SimulationError
from leglab.model.params import Params
from leglab.stride.stride import FF_TAPER_S, Reference
from validate.mujoco import model as mm
from validate.mujoco import slides_ground as toe_ground
from validate.mujoco.replay import _grf, check_warnings
from validate.stride.periods import per_period

# MuJoCo's explicit servo (kp 2e4) on the light free-flying leg is unstable at the stance's 2.5e-4 s
# (measured: the default reference diverges in its first flight at 0.333 s, qvel[ankle] ~ 1e3); at
# 1e-4 s the first stride's lift-off, touch-down, apex height and speed agree with Drake's (1e-4 s)
# within 0.1 %, 0.05 %, 0.03 % and 0.3 % (mu_s = 3, --swing 0.25).
MUJOCO_STRIDE_TIMESTEP = 1e-4


def feedforward(ref: Reference, inverse: dict[str, np.ndarray], t: np.ndarray) -> np.ndarray:
    """(2, N) motor feed-forward at times t from an engine's inverse replay of the planned stance."""
    s = np.asarray(t, float) % ref.period
    ff = np.array([np.interp(np.minimum(s, ref.te), inverse["t"], inverse[k]) for k in ("tau1", "tau2")])
    return ff * np.clip(1.0 - (s - ref.te) / FF_TAPER_S, 0.0, 1.0)


def _stance_on(ref: Reference, t: np.ndarray):
    """The planned stance resampled on an engine's step times within [0, te]."""
    from validate.mujoco.replay import resample

    return resample(ref.stance, t[t <= ref.te + 1e-12])


def _initial(ref: Reference, phi: float, dphi: float) -> tuple[np.ndarray, np.ndarray]:
    q12, qd12, _, _ = ref(0.0)
    return np.array([q12[0], q12[1], q12[0] + phi]), np.array([qd12[0], qd12[1], qd12[0] + dphi])


def mujoco_strides(p: Params, ref: Reference, phi: float, dphi: float, t_end: float) -> dict[str, np.ndarray]:
    """MuJoCo, ground "contact", from the touch-down state; time series (t, Ff, Fn, toe, com)."""
    start = time.perf_counter()
    if p.sim.timestep > MUJOCO_STRIDE_TIMESTEP:
        p = p.replace(sim={"timestep": MUJOCO_STRIDE_TIMESTEP})
    model = mm.build_model(p, "contact")
    data = mujoco.MjData(model)
    idx = mm.Index.of(model)
    toe_geom = model.geom("toe").id
    dt, kp, kv = p.sim.timestep, p.sim.kp, p.sim.kv
    n = int(np.floor(t_end / dt)) + 1
    t = np.arange(n) * dt
    r = ref.arrays(t)
    q0, qd0 = _initial(ref, phi, dphi)
    mm.set_state(model, data, q0, qd0)
    from validate.mujoco.replay import inverse_replay

    ff = feedforward(ref, inverse_replay(p, _stance_on(ref, t)), t)
    ctrl = np.zeros((n, model.nu))
    ctrl[:, idx.motor1] = r["q12"][0] + (kv * r["qd12"][0] + ff[0]) / kp
    ctrl[:, idx.motor2] = r["q12"][1] + (kv * r["qd12"][1] + ff[1]) / kp
    ctrl[:, idx.spring] = r["k"]
    data.ctrl[:] = ctrl[0]
    mm.preload_constraints(model, data)
    # The slides ground (the default): Coulomb's bound mu Fn is written in before every step.
    slides = toe_ground.LaggedFriction(model, p) if toe_ground.uses_slides(p, "contact") else None
    if slides is not None:
        slides.start(model, data)
    grf, toe, com = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    ground = idx.site["ground"]
    note, i = "", 0
    try:
        for i in range(n):
            data.ctrl[:] = ctrl[i]
            # mj_step computes everything at t[i] (kinematics, COM, constraint forces) and then
            # integrates qpos, qvel only: what it leaves in data besides them is t[i]'s
            mujoco.mj_step(model, data)
            check_warnings(model, data, t[i])
            grf[i] = _grf(model, data, idx, toe_geom, slides)[0]
            toe[i] = (data.site_xpos[idx.site["toe"]] - data.site_xpos[ground])[[0, 2]]
            com[i] = (data.subtree_com[0] - data.site_xpos[ground])[[0, 2]]
            if slides is not None:
                slides.update(model, data)
        i = n
    except SimulationError as exc:
        note = f"mujoco stopped: {exc}"
    return _series(t, grf, toe, com, i, note, start)


def _series(t, grf, toe, com, i, note, start) -> dict[str, Any]:
    """The first i samples (a run that stopped keeps what it computed)."""
    return {"t": t[:i], "Ff": grf[:i, 0], "Fn": grf[:i, 1], "toe": toe[:i], "com": com[:i], "note": note,
            "elapsed_s": time.perf_counter() - start}


def drake_strides(p: Params, ref: Reference, phi: float, dphi: float, t_end: float) -> dict[str, np.ndarray]:
    """Drake, ground "contact" (its point contact), from the touch-down state; the same series."""
    from validate.drake import model as dm
    from validate.drake.replay import _check_state
    from validate.drake.replay import _grf as drake_grf

    start = time.perf_counter()
    h, kp, kv = p.drake.time_step, p.sim.kp, p.sim.kv
    n = int(np.floor(t_end / h)) + 1
    t = np.arange(n) * h
    r = ref.arrays(t)
    r_half = ref.arrays(t - 0.5 * h)  # the discrete velocity lives at the half steps
    from validate.drake.replay import inverse_replay as drake_inverse

    inv = drake_inverse(p, _stance_on(ref, t))
    ff = feedforward(ref, inv, t)
    leg = dm.build(p, "contact")
    plant = leg.plant
    ctx, pc = leg.context()
    q0, qd0 = _initial(ref, phi, dphi)
    # Start at the quasi-static penetration of Drake's own Fn(0) (as drake_replay.forward_replay).
    leg.set_state(pc, q0, qd0, (0.0, -max(float(inv["Fn"][0]), 0.0) / p.drake.stiffness))
    port = plant.get_applied_generalized_force_input_port()
    grf, toe, com = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    note, i = "", 0
    try:
        for i in range(n):
            pos, vel = plant.GetPositions(pc), plant.GetVelocities(pc)
            _check_state(leg, pos, vel, t[i])
            q, qd = leg.q_of(pos), leg.qd_of(vel)
            tau = kp * (r["q12"][:, i] - q[:2]) + kv * (r_half["qd12"][:, i] - qd[:2]) + ff[:, i]
            spring, _ = leg.spring_force(pc, p, float(r["k"][i]))
            port.FixValue(pc, leg.generalized(np.array([tau[0], tau[1], 0.0])) + spring)
            grf[i] = drake_grf(leg, pc)[0]
            toe[i] = (leg.world_points(pc)["toe"] - leg.toe_origin)[[0, 2]]
            com[i] = (plant.CalcCenterOfMassPositionInWorld(pc) - leg.toe_origin)[[0, 2]]
            pc.SetDiscreteState(plant.EvalUniquePeriodicDiscreteUpdate(pc).get_vector().value())
            ctx.SetTime(t[i] + h)
        i = n
    except (SimulationError, RuntimeError) as exc:  # RuntimeError: Drake's discrete solver failed
        note = f"drake stopped: {str(exc).splitlines()[0]}"
    return _series(t, grf, toe, com, i, note, start)


def engine_run(name: str, p: Params, ref: Reference, phi: float, dphi: float, t_end: float, n: int) -> dict[str, Any]:
    """One engine's strides: per-stride dicts, the series, and a note when it stopped early."""
    runner = mujoco_strides if name == "mujoco" else drake_strides
    series = runner(p, ref, phi, dphi, t_end)
    strides = per_period(series, ref.period, n)
    note = series["note"]
    if len(strides) < n:
        note = (note + "; " if note else "") + f"{len(strides)} periods covered (asked for {n})"
    return {"strides": strides, "series": series, "note": note}
