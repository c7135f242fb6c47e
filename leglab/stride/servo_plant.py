"""The stride-to-stride controller of a leg with finite servos, designed on the servo law's own map.

With the engines' servo law (PD + feed-forward, sim.kp and sim.kv, torques saturated at leg.motor_torque_max) the
motors get no impulse at a landing, so they leave their reference and the map's touch-down state carries them:
z = (phase [s], phi [rad], phi' [rad/s], phi1, phi2 [rad], phi1', phi2' [rad/s]) after the impact
(:func:`leglab.stride.control.controlled_stride` with ``motors``). The design linearises that map at an
:class:`OperatingPoint` (z_s, u_s): the named gait's periodic orbit on it (control.operating_point = 'orbit',
:func:`leglab.stride.servo_gait.orbit`) or the state one landing from the gait gives (:func:`one_landing`, not a
fixed point), z+ - z_s = A (z - z_s) + B (u - u_s), and the stride's apex (height, speed)
a = a_s + D (z - z_s) + E (u - u_s), by central differences. The controller reads the state control.read_delay_s
after the touch-down, y = h(z) (:func:`leglab.stride.control.measure`: the same seven numbers, read later), so the
design is carried into the reading's coordinates, C = dh/dz: y+ - y_s = C A C^-1 (y - y_s) + C B (u - u_s). Two
integral states, xi+ = xi + a / a* - 1 (a* the apex regulated), take out what a constant difference between this
linearisation and a route leaves (an engine's landing is not leglab's; off a fixed point, the offset): the LQR gain
(:func:`leglab.stride.control.lqr`) is designed on (y, xi) with the motors' states weighed by MOTOR_SCALE and xi
by INTEGRAL_SCALE.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from leglab.model.params import Params
from leglab.stance.planner import Stance
from leglab.stride import control, gait

# Bryson's scales of the motors' states in the LQR weight: a motor 0.1 rad or 100 rad/s off costs as much as the
# ankle 1 deg or 1 rad/s off. Chosen by measurement (`python -m validate control --disturbance engine_servos --routes
# mujoco,drake --set leg.motor_torque_max=10000 --set control.plant=servo --set control.operating_point=one_landing`,
# the stiffness held): with 0.01 rad and 10 rad/s both engines left the gait by stride 10 (Drake 81 % slow, MuJoCo
# 171 %); with these Drake stays within 1.2 % for 50 strides. The engines' motors ring otherwise than leglab's, so a
# gain that leans on them does not carry.
MOTOR_SCALE = np.array([0.1, 0.1, 100.0, 100.0])
STATE_SCALE = np.concatenate([gait.SCALE[:3], MOTOR_SCALE])  # of z and of the reading y [s, rad, rad/s]
INTEGRAL_SCALE = 0.01  # Bryson's scale of each summed relative apex error (1 %, the recovery band)
# central-difference steps of z: the servo law's map has steps (a motor's torque bound met or not, a stick-slip
# switch) of ~1e-4 of a rate: steps of 1e-5 rad/s in phi2' give a slope 25x those of 1e-6 and 1e-4 (measured at
# the 17 N m bound)
Z_FD = np.array([1e-5, 1e-4, 1e-3, 1e-4, 1e-4, 1e-3, 1e-3])


def step(p: Params, stance: Stance, z: np.ndarray, u: np.ndarray, servo: tuple[float, float]) -> np.ndarray:
    """(F(z, u), apex): the post-impact state (7,) of the next touch-down after one stride from z under inputs u,
    then the stride's apex height [m] and speed [m/s] (9,)."""
    rec, ref = control.controlled_stride(p, stance, np.append(z[:3], 0.0), u, servo=servo, motors=z[3:])
    return np.concatenate([control.next_state(rec, ref)[:3], rec.motors_td, [rec.apex_z_m, rec.apex_dx_mps]])


@dataclasses.dataclass(frozen=True)
class OperatingPoint:
    """Where the design linearises the servo law's map: ``kind`` ('orbit', 'one_landing'), the post-impact state
    z (7,), the inputs u (3,: k_scale, swing_s, retract_deg), ``residual`` = max |F(z) - z| / STATE_SCALE (how far
    it is from a fixed point) and the apex (height [m], speed [m/s]) of the stride from it."""

    kind: str
    z: np.ndarray
    u: np.ndarray
    residual: float
    apex: np.ndarray


def point(p: Params, stance: Stance, kind: str, z: np.ndarray, u: np.ndarray,
          servo: tuple[float, float]) -> OperatingPoint:
    """The operating point at (z, u): one stride of the servo law's map from it gives its residual and apex."""
    after = step(p, stance, z, u, servo)
    return OperatingPoint(kind, np.asarray(z, float), np.asarray(u, float),
                          float(np.max(np.abs((after[:7] - z) / STATE_SCALE))), after[7:])


def one_landing(p: Params, stance: Stance, x_star: np.ndarray, u_star: np.ndarray,
                servo: tuple[float, float]) -> OperatingPoint:
    """The state one landing from the gait's x* gives under the servo law (the motors as they ring), at u*.
    Not a fixed point (residual 5.8 at the 17 N m bound, in motor 2's angle): the integral states take out the
    offset a linearisation off the fixed point leaves; :func:`leglab.stride.servo_gait.solve` starts from it."""
    on_reference = control.reference_motors(control.reference(p, stance, u_star), float(x_star[0]))
    z = step(p, stance, np.concatenate([x_star, on_reference]), u_star, servo)[:7]
    return point(p, stance, "one_landing", z, u_star, servo)


def jacobian_z(p: Params, stance: Stance, z: np.ndarray, u: np.ndarray, servo: tuple[float, float]) -> np.ndarray:
    """d(F, apex)/dz (9, 7) by central differences (steps Z_FD)."""
    return gait.central_differences(lambda zz: step(p, stance, zz, u, servo), z, Z_FD)


def design(p: Params, stance: Stance, op: OperatingPoint, x_star: np.ndarray, bounds: tuple[np.ndarray, np.ndarray],
           apex_star: np.ndarray) -> tuple[dict[str, control.Controller], dict[str, Any]]:
    """The three controllers (control.MODES) designed on the servo law's map at the operating point ``op`` in the
    reading's coordinates with the apex's integral states (the module docstring), each regulating the operating
    point's reading y_s and the apex ``apex_star`` (height [m], speed [m/s]) within the inputs' ``bounds``
    (:func:`leglab.stride.control.input_bounds`), and what the design found for control.json. The runs start at the
    orbit's post-impact state z (an orbit) or from the gait's x* with the motors on the reference (one landing)."""
    servo = (p.sim.kp, p.sim.kv)
    z_s, u_s = op.z, op.u
    jz = jacobian_z(p, stance, z_s, u_s, servo)
    ju = gait.central_differences(lambda u: step(p, stance, z_s, u, servo), u_s, control.U_FD)
    a, d, b, e = jz[:7], jz[7:], ju[:7], ju[7:]
    ref = control.reference(p, stance, u_s)
    delay = p.control.read_delay_s

    def read(z):
        return control.measure(p, ref, z[:3], delay, servo, z[3:])

    c = gait.central_differences(read, z_s, Z_FD)
    y_s, c_inv, w = read(z_s), np.linalg.inv(c), np.diag(1.0 / np.asarray(apex_star, float))
    a_aug = np.block([[c @ a @ c_inv, np.zeros((7, 2))], [w @ d @ c_inv, np.eye(2)]])
    b_aug = np.vstack([c @ b, w @ e])
    scale = np.concatenate([STATE_SCALE, [INTEGRAL_SCALE] * 2])
    info = {"plant": "servo"}  # the design itself is control.json's servo_design
    start = z_s if op.kind == "orbit" else None
    x0 = z_s[:3] if op.kind == "orbit" else np.asarray(x_star, float)
    ctls = {}
    for m in control.MODES:
        full = control.design(m, x0, u_s, a_aug, b_aug, bounds, y_s, scale, info)
        ctls[m] = dataclasses.replace(full, gain=full.gain[:, :7], integral_gain=full.gain[:, 7:],
                                      apex_star=np.asarray(apex_star, float), start=start)
    found = {"state": list(control.READING), "operating_point": op.kind, "z_s": z_s.tolist(), "u_s": u_s.tolist(),
             "operating_point_residual": op.residual, "y_s": y_s.tolist(), "apex_s": op.apex.tolist(),
             "apex_regulated": np.asarray(apex_star, float).tolist(), "A": a.tolist(), "B": b.tolist(),
             "C": c.tolist(), "D": d.tolist(), "E": e.tolist(), "open_loop_eigenvalues": control.eigenvalues(a),
             "z_steps": Z_FD.tolist(), "u_steps": control.U_FD.tolist(), "motor_scale": MOTOR_SCALE.tolist(),
             "integral_scale": INTEGRAL_SCALE}
    return ctls, found
