"""The sensors of the batch replay (:mod:`validate.mujoco.batch_replay`) and how their data are read.

They are added with MjSpec to a copy of :func:`validate.mujoco.model.build_spec`'s spec:

- ``framelinacc`` of every moving body at its COM (acceleration-stage sensors: MuJoCo's body
  accelerations after the constraint solve, gravity included as -g): the GRF on the leg is the
  momentum balance F = sum_b m_b (a_b + g) = M_tot (a_com + g), the only external forces being
  the GRF and gravity. It equals forward_replay's constraint-force GRF to ~1e-12 N pinned and
  within 0.015 N on contact ground (tests/validate/mujoco/test_batch_replay.py). The finite
  difference of the root's ``subtreelinvel`` over one step (F = M_tot dv_com/dt + M_tot g) was
  measured too: it is only first order in dt (0.7 % of body weight at dt = 2.5e-4 s, 1.4 % at 5e-4 s, in the
  first milliseconds), so it is not used. Armature is joint-space inertia: it does not enter.
- ``framepos`` of the hip and toe sites in the ground site's frame: x, z of Eq. 10 and the
  toe's displacement (slip: > :data:`validate.judge.tolerances.TOE_SLIP_LIMIT`).
- ``framelinvel`` of the hip site (the rack's point mass, "the body mass" of Eq. 10): with
  Euler, qvel lives at t_i - dt/2, so dx at t_i is the central difference of the hip's
  ``framepos`` (forward_replay's mean of the two half-step velocities to ~1e-6 m/s); the
  velocity sensor closes the first sample (:func:`velocity_at_steps`).
- (contact ground, slides model: the default) a ``jointlimitfrc`` sensor on toe_z: Fn, lift-off
  when it is 0. The friction bound mu Fn changes every step (:mod:`validate.mujoco.slides_ground`), so this
  ground steps through ``mujoco.batch`` (the same states and sensordata as a rollout, the bound
  rewritten between steps: :func:`validate.mujoco.slides_ground.rollout_lagged`).
- (contact ground, stock ``geom`` model) a ``contact`` sensor toe/floor (found, force): lift-off
  when the toe has no contact or no compressive normal force.

Sensordata row i is computed in step i's ``mj_forward``, i.e. at the state of time t_i, so
the outputs are on :func:`validate.mujoco.replay.sim_times` exactly like forward_replay's; one extra
step (control held) gives the hip position at t_N + dt for the last velocity sample.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from leglab.model.params import Params
from validate.mujoco import model as mm
from validate.mujoco import slides_ground

# Sensor name -> (type, objtype, objname, reftype, refname); dims from the compiled model.
SENSORS = (
    ("hip_pos", mujoco.mjtSensor.mjSENS_FRAMEPOS, mujoco.mjtObj.mjOBJ_SITE, "hip", mujoco.mjtObj.mjOBJ_SITE, "ground"),
    ("toe_pos", mujoco.mjtSensor.mjSENS_FRAMEPOS, mujoco.mjtObj.mjOBJ_SITE, "toe", mujoco.mjtObj.mjOBJ_SITE, "ground"),
    ("hip_vel", mujoco.mjtSensor.mjSENS_FRAMELINVEL, mujoco.mjtObj.mjOBJ_SITE, "hip", None, None),
)
# The contact sensor's intprm (data = found | force, reduce = mindist, num = 1), as MuJoCo's
# own MJCF parser sets it for <contact geom1 geom2 num="1" data="found force" reduce="mindist">.
_CONTACT_XML = """<mujoco><worldbody><geom name="a" type="plane" size="1 1 1"/><body><freejoint/>
<geom name="b" type="sphere" size="0.1"/></body></worldbody><sensor><contact name="c" geom1="b" geom2="a"
num="1" data="found force" reduce="mindist"/></sensor></mujoco>"""


def _contact_intprm() -> list[int]:
    spec = mujoco.MjSpec.from_string(_CONTACT_XML)
    return [int(v) for v in spec.sensors[0].intprm]


def moving_bodies(model: mujoco.MjModel) -> list[str]:
    """Every body with mass below the world: together they are the whole moving system."""
    return [model.body(i).name for i in range(1, model.nbody) if model.body_mass[i] > 0]


def sensor_spec(p: Params, ground: str) -> mujoco.MjSpec:
    """build_spec(p, ground) with the batch replay's sensors added (the module docstring)."""
    spec = mm.build_spec(p, ground)
    for body in moving_bodies(spec.compile()):
        spec.add_sensor(name=f"acc_{body}", type=mujoco.mjtSensor.mjSENS_FRAMELINACC,
                        objtype=mujoco.mjtObj.mjOBJ_BODY, objname=body)  # mjOBJ_BODY: at the body's COM
    for name, typ, objtype, objname, reftype, refname in SENSORS:
        kw: dict[str, Any] = {"name": name, "type": typ, "objtype": objtype, "objname": objname}
        if reftype is not None:
            kw.update(reftype=reftype, refname=refname)
        spec.add_sensor(**kw)
    if slides_ground.uses_slides(p, ground):  # the toe_z limit's force is Fn; lift-off when it is 0
        spec.add_sensor(name="toe_fn", type=mujoco.mjtSensor.mjSENS_JOINTLIMITFRC, objtype=mujoco.mjtObj.mjOBJ_JOINT,
                        objname="toe_z")
    elif ground == "contact":
        s = spec.add_sensor(name="toe_contact", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=mujoco.mjtObj.mjOBJ_GEOM,
                            objname="toe", reftype=mujoco.mjtObj.mjOBJ_GEOM, refname="floor")
        s.intprm[:3] = _contact_intprm()
    return spec


def velocity_at_steps(x: np.ndarray, v: np.ndarray, dt: float, staggered: bool) -> np.ndarray:
    """Velocity at t_0 .. t_{N-1} from positions x (G, N+1) and the velocity sensor v (G, N+1).

    With Euler, qvel lives at t_i - dt/2 and a velocity sensor reads J(q_i) qvel_i; forward_replay
    reports J(q_i) (qvel_i + qvel_{i+1}) / 2, the velocity at t_i. The central difference
    (x_{i+1} - x_{i-1}) / (2 dt) equals that to O(dt^2) (1e-6 m/s measured); at t_0,
    J(q_0) qvel_1 is the trapezoid 2 (x_1 - x_0) / dt - J(q_1) qvel_1.
    """
    if not staggered:  # RK4: the state's velocity is at t_i, as forward_replay reports it
        return v[:, :-1]
    out = np.empty((x.shape[0], x.shape[1] - 1))
    out[:, 1:] = (x[:, 2:] - x[:, :-2]) / (2 * dt)
    out[:, 0] = 0.5 * (v[:, 0] + 2 * (x[:, 1] - x[:, 0]) / dt - v[:, 1])
    return out
