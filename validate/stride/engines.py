"""Many strides open-loop in MuJoCo and Drake on frictional ground, and the per-stride numbers.

From leglab only the inputs are used: the parameter set, the periodic reference (the motors'
phi1, phi2 and the spring's k at every step, :class:`leglab.stride.stride.Reference`) and the touch-down
state it starts from (q, q' with the toe at rest on the ground). The engines are free to fly: the
toe-rooted trees have the toe's x, z as coordinates (MuJoCo's slides, Drake's planar joint), and
the toe meets the floor through each engine's own contact. The motors are PD servos on the
reference (kp, kv of ``[sim]``) plus, in stance, the engine's own inverse dynamics of the planned
stance (toe pinned) as feed-forward, tapered to 0 over the first :data:`FF_TAPER_S` of the swing
(the flight has no engine inverse: the servos alone track it). Each engine runs the servo loop
of its stance replay (:mod:`validate.mujoco.servo`, :mod:`validate.drake.servo`), half steps
included: the velocity starts at t = -dt/2 and the damping's reference is taken where it acts.
What is reported comes from the engines: the contact force, the toe's position, the whole
system's COM (MuJoCo ``subtree_com`` of the world, Drake ``CalcCenterOfMassPositionInWorld``).
"""

from __future__ import annotations

import time
from types import SimpleNamespace
from typing import Any

import mujoco
import numpy as np

from leglab.errors import SimulationError
from leglab.model.params import Params
from leglab.stride.stride import FF_TAPER_S, Reference
from validate.mujoco import model as mm
from validate.mujoco import replay as mj_replay
from validate.mujoco import servo as mj_servo
from validate.mujoco import slides_ground
from validate.stride.periods import LandingWatch, per_period

# MuJoCo's explicit servo (kp 2e4) on the light free-flying leg is unstable at the stance's 2.5e-4 s
# (measured: the default reference diverges in its first flight at 0.333 s, qvel[ankle] ~ 1e3); at
# 1e-4 s the first stride's lift-off, touch-down, apex height and speed agree with Drake's (1e-4 s)
# within 0.1 %, 0.05 %, 0.03 % and 0.3 % (mu_s = 3, --swing 0.25).
MUJOCO_STRIDE_TIMESTEP = 1e-4
CAP_PERIODS = 1.0  # an engine run waits at most this many periods past the last for its last landing


def feedforward(ref: Reference, inverse: dict[str, np.ndarray], t: np.ndarray) -> np.ndarray:
    """(2, N) motor feed-forward at times t from an engine's inverse replay of the planned stance."""
    s = np.asarray(t, float) % ref.period
    ff = np.array([np.interp(np.minimum(s, ref.te), inverse["t"], inverse[k]) for k in ("tau1", "tau2")])
    return ff * np.clip(1.0 - (s - ref.te) / FF_TAPER_S, 0.0, 1.0)


def stance_on(ref: Reference, t: np.ndarray) -> SimpleNamespace:
    """The planned stance resampled on an engine's step times within [0, te]."""
    return mj_replay.resample(ref.stance, t[t <= ref.te + 1e-12])


def initial_state(ref: Reference, phi: float, dphi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The touch-down state q, q' [rad, rad/s] (motors on the reference, ankle deflection phi, phi')
    and q'' [rad/s^2] for the servo loops' starting half step: the planned stance's at t = 0 (the
    strides start from the plan's touch-down)."""
    q12, qd12, _, _ = ref(0.0)
    qdd0 = np.asarray(ref.stance.qdd, float)[:, 0]
    return np.array([q12[0], q12[1], q12[0] + phi]), np.array([qd12[0], qd12[1], qd12[0] + dphi]), qdd0


# The leg's points recorded for the stride recording only (stride.json does not use them): world
# (x, z) relative to the ground point [m]. "crank" and "coupler" are MuJoCo's four-bar (Drake has none).
LEG_POINTS = ("toe", "ankle", "knee", "hip", "T", "H")
FOURBAR_POINTS = ("crank", "coupler")


def _motors(r: dict[str, np.ndarray]) -> SimpleNamespace:
    """The reference's arrays as the servo loops take them: q, qd, qdd (phi1, phi2) and k."""
    return SimpleNamespace(q=r["q12"], qd=r["qd12"], qdd=r["qdd12"], k=r["k"])


def mujoco_strides(p: Params, ref: Reference, phi: float, dphi: float, t_end: float,
                   landed_after: float | None = None) -> dict[str, Any]:
    """MuJoCo, ground "contact", from the touch-down state; time series (t, Ff, Fn, toe, com), to
    t_end [s], or (``landed_after`` [s]) until :class:`validate.stride.periods.LandingWatch` says
    every flight that left before it has landed, t_end then the cap.

    The servo loop of the stance replay (:mod:`validate.mujoco.servo`) on the periodic reference.
    """
    start = time.perf_counter()
    if p.sim.timestep > MUJOCO_STRIDE_TIMESTEP:
        p = p.replace(sim={"timestep": MUJOCO_STRIDE_TIMESTEP})
    model = mm.build_model(p, "contact", motor_limits=True)
    data = mujoco.MjData(model)
    idx = mm.Index.of(model)
    toe_geom = model.geom("toe").id
    n = int(np.floor(t_end / p.sim.timestep)) + 1
    t = np.arange(n) * p.sim.timestep
    motors = _motors(ref.arrays(t))
    q0, qd0, qdd0 = initial_state(ref, phi, dphi)
    mm.set_state(model, data, q0, mj_servo.start_velocity(p, qd0, qdd0))
    ff = feedforward(ref, mj_replay.inverse_replay(p, stance_on(ref, t)), t)
    ctrl = mj_servo.controls(p, idx, model.nu, motors.q, motors.qd, motors.qdd, motors.k, ff)
    # The slides ground (the default): Coulomb's bound mu Fn is written in before every step.
    slides = slides_ground.LaggedFriction(model, p) if slides_ground.uses_slides(p, "contact") else None
    grf, toe, com = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    tau, speed = np.zeros((n, 2)), np.zeros((n, 2))
    ground = idx.site["ground"]
    leg_sites = [idx.site[s] for s in LEG_POINTS]
    crank_body = model.body("coupler").id if idx.fourbar else -1
    names = LEG_POINTS + (FOURBAR_POINTS if idx.fourbar else ())
    legs = np.zeros((n, len(names), 2))
    note, done = "", 0
    watch = LandingWatch(landed_after) if landed_after is not None else None
    try:
        for i in mj_servo.steps(model, data, ctrl, t, preload=True, slides=slides):
            grf[i] = mj_replay.grf(model, data, idx, toe_geom, slides)[0]
            toe[i] = (data.site_xpos[idx.site["toe"]] - data.site_xpos[ground])[[0, 2]]
            com[i] = (data.subtree_com[0] - data.site_xpos[ground])[[0, 2]]
            tau[i] = data.actuator_force[[idx.motor1, idx.motor2]]
            speed[i] = mm.qd_of_qvel(model, data.qvel[None])[:2, 0]  # at the half step: a margin's scale
            legs[i, :len(LEG_POINTS)] = (data.site_xpos[leg_sites] - data.site_xpos[ground])[:, [0, 2]]
            if idx.fourbar:  # the crank's tip is the coupler body's origin; the coupler's end the site C
                legs[i, -2] = (data.xpos[crank_body] - data.site_xpos[ground])[[0, 2]]
                legs[i, -1] = (data.site_xpos[idx.site["C"]] - data.site_xpos[ground])[[0, 2]]
            done = i + 1
            if watch is not None and watch.done(t[i], toe[i, 1]):
                break
        else:
            note = _unlanded(watch, t_end)
    except SimulationError as exc:
        note = f"mujoco stopped: {exc}"
    return _series(t, grf, toe, com, done, note, start, (names, legs), (tau, speed))


def _unlanded(watch: LandingWatch | None, t_end: float) -> str:
    """The note of a run that reached its cap t_end [s] without the watch's landing."""
    return "" if watch is None else f"the last flight had not landed by the cap t = {t_end:.4g} s"


def _series(t: np.ndarray, grf: np.ndarray, toe: np.ndarray, com: np.ndarray, i: int, note: str,
            start: float, legs: tuple[tuple[str, ...], np.ndarray] | None = None,
            motors: tuple[np.ndarray, np.ndarray] | None = None) -> dict[str, Any]:
    """The first i samples (a run that stopped keeps what it computed); ``legs``: the point names and
    their (N, P, 2) positions, kept as ``leg_points`` and ``leg`` for the recording; ``motors``: the
    motors' applied torque [N m] and speed [rad/s] (N, 2), kept as ``tau`` and ``speed`` (the limits' margins)."""
    out = {"t": t[:i], "Ff": grf[:i, 0], "Fn": grf[:i, 1], "toe": toe[:i], "com": com[:i], "note": note,
           "elapsed_s": time.perf_counter() - start}
    if legs is not None:
        out["leg_points"], out["leg"] = legs[0], legs[1][:i]
    if motors is not None:
        out["tau"], out["speed"] = motors[0][:i], motors[1][:i]
    return out


def drake_strides(p: Params, ref: Reference, phi: float, dphi: float, t_end: float,
                  landed_after: float | None = None) -> dict[str, Any]:
    """Drake, ground "contact" (its point contact), from the touch-down state; the same series and
    the same stop (``landed_after``) as :func:`mujoco_strides`.

    The servo loop of Drake's stance replay (:mod:`validate.drake.servo`) on the periodic reference.
    """
    # lazy: pydrake takes seconds to import, which a MuJoCo-only caller should not pay
    from validate.drake import model as dm
    from validate.drake import replay as drake_replay
    from validate.drake import servo as drake_servo

    start = time.perf_counter()
    h = p.drake.time_step
    n = int(np.floor(t_end / h)) + 1
    t = np.arange(n) * h
    motors = _motors(ref.arrays(t))
    inv = drake_replay.inverse_replay(p, stance_on(ref, t))
    ff = feedforward(ref, inv, t)
    leg = dm.build(p, "contact")
    plant = leg.plant
    ctx, pc = leg.context()
    q0, qd0, qdd0 = initial_state(ref, phi, dphi)
    # Start at the quasi-static penetration of Drake's own Fn(0) (as the stance replay).
    penetration = -max(float(inv["Fn"][0]), 0.0) / p.drake.stiffness
    leg.set_state(pc, q0, drake_servo.start_velocity(p, qd0, qdd0), (0.0, penetration))
    grf, toe, com = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    tau, speed = np.zeros((n, 2)), np.zeros((n, 2))
    legs = np.zeros((n, len(LEG_POINTS), 2))
    note, done = "", 0
    watch = LandingWatch(landed_after) if landed_after is not None else None
    try:
        for i, tau_i, _ in drake_servo.steps(leg, ctx, pc, p, motors, ff, t, motor_limits=True):
            grf[i] = drake_replay.grf(leg, pc)[0]
            points = leg.world_points(pc)
            toe[i] = (points["toe"] - leg.toe_origin)[[0, 2]]
            legs[i] = [(points[k] - leg.toe_origin)[[0, 2]] for k in LEG_POINTS]
            com[i] = (plant.CalcCenterOfMassPositionInWorld(pc) - leg.toe_origin)[[0, 2]]
            tau[i], speed[i] = tau_i, leg.qd_of(plant.GetVelocities(pc))[:2]
            done = i + 1
            if watch is not None and watch.done(t[i], toe[i, 1]):
                break
        else:
            note = _unlanded(watch, t_end)
    except (SimulationError, RuntimeError) as exc:  # RuntimeError: Drake's discrete solver failed
        note = f"drake stopped: {str(exc).splitlines()[0]}"
    return _series(t, grf, toe, com, done, note, start, (LEG_POINTS, legs), (tau, speed))


def engine_run(name: str, p: Params, ref: Reference, phi: float, dphi: float, n: int) -> dict[str, Any]:
    """One engine's n strides, run until the last period's flight has landed (capped at
    :data:`CAP_PERIODS` periods past the last: a flight that late has stopped being a stride):
    per-stride dicts, the series, and a note when it stopped early."""
    runner = mujoco_strides if name == "mujoco" else drake_strides
    series = runner(p, ref, phi, dphi, (n + CAP_PERIODS) * ref.period, landed_after=n * ref.period)
    strides = per_period(series, ref.period, n, p=p, ref=ref)
    note = series["note"]
    if len(strides) < n:
        note = (note + "; " if note else "") + f"{len(strides)} periods covered (asked for {n})"
    return {"strides": strides, "series": series, "note": note}
