"""MuJoCo's and Drake's free-flying legs behind one interface for the controlled strides.

Each wraps its engine's stride set-up (:mod:`validate.stride.engines`: the toe-rooted tree, its own
contact, the motors' torque limits) and its servo loop (:func:`validate.mujoco.servo.steps`,
:func:`validate.drake.servo.steps`), which read the reference's rows at every step, so the
controller can rewrite them ahead of the step. Beyond stepping, a leg reads its own state
(:meth:`read`) and takes the disturbances: a translation of the flying leg (:meth:`shift`), the
body's mass (:meth:`set_mass`) and the ground's friction (:meth:`set_friction`); a push's speed
change is the impulse over the engine's own whole mass (:meth:`total_mass`).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import mujoco
import numpy as np

from leglab.model.params import Params
from validate.mujoco import model as mm
from validate.mujoco import replay as mj_replay
from validate.mujoco import servo as mj_servo
from validate.mujoco import slides_ground
from validate.mujoco.preload import preload_constraints
from validate.stride.engines import LEG_POINTS, MUJOCO_STRIDE_TIMESTEP


class MujocoLeg:
    """MuJoCo, ground "contact", at the strides' time step."""

    name = "mujoco"

    def __init__(self, p: Params):
        if p.sim.timestep > MUJOCO_STRIDE_TIMESTEP:
            p = p.replace(sim={"timestep": MUJOCO_STRIDE_TIMESTEP})
        self.p, self.dt = p, p.sim.timestep
        self.model = mm.build_model(p, "contact", motor_limits=True)
        self.data = mujoco.MjData(self.model)
        self.idx = mm.Index.of(self.model)
        self.toe_geom = self.model.geom("toe").id
        self.slides = slides_ground.LaggedFriction(self.model, p) if slides_ground.uses_slides(p, "contact") else None
        self.rack = self.model.body("rack").id
        self.landing = False  # started at a landing's first touch (start's toe_v), not at rest

    def inverse(self, stance_samples) -> dict[str, np.ndarray]:
        """MuJoCo's inverse dynamics of the planned stance (the feed-forward's source)."""
        return mj_replay.inverse_replay(self.p, stance_samples)

    def start(self, q0: np.ndarray, qd0: np.ndarray, qdd0: np.ndarray, fn0: float, toe_v=None,
              toe_a=(0.0, 0.0)) -> None:
        """The state at t_0 with the toe on the ground point: q, q', q'' [rad, rad/s, rad/s^2]. toe_v None: at
        rest (a stride's start), the toe's load preloaded; else a landing's first touch, the toe moving at toe_v
        with acceleration toe_a (x, z) [m/s, m/s^2], not pressed in. ``fn0``: the contact's (Drake's)."""
        mm.set_state(self.model, self.data, q0, mj_servo.start_velocity(self.p, qd0, qdd0))
        self.landing = toe_v is not None
        if self.landing:
            toe = [self.idx.dof["toe_x"], self.idx.dof["toe_z"]]
            self.data.qvel[toe] = mj_servo.start_velocity(self.p, np.asarray(toe_v, float), np.asarray(toe_a, float))

    def steps(self, ref, ff: np.ndarray, t: np.ndarray) -> Iterator[int]:
        """The servo loop on the reference's rows (read at each step; ``ref`` has q, qd, qdd, k)."""
        model, idx = self.model, self.idx
        ctrl = _LazyControls(self.p, idx, model.nu, ref, ff)
        if self.landing:  # the loop and the level preloaded, the toe not pressed into the ground
            self.data.ctrl[:] = ctrl[0]
            preload_constraints(model, self.data, ground=False)
        yield from mj_servo.steps(model, self.data, ctrl, t, preload=not self.landing, slides=self.slides)

    def read(self) -> dict[str, Any]:
        m, d, idx = self.model, self.data, self.idx
        ground = d.site_xpos[idx.site["ground"]]
        grf = mj_replay.grf(m, d, idx, self.toe_geom, self.slides)[0]
        q, qd = mm.q_of_qpos(m, d.qpos, idx), mm.qd_of_qvel(m, d.qvel, idx)
        return {"toe": (d.site_xpos[idx.site["toe"]] - ground)[[0, 2]], "com": (d.subtree_com[0] - ground)[[0, 2]],
                "q": q, "qd": qd, "Fn": float(grf[1]), "Ff": float(grf[0]),
                "tau": d.actuator_force[[idx.motor1, idx.motor2]].copy(), "speed": qd[:2]}

    def points(self) -> np.ndarray:
        """The leg's LEG_POINTS (x, z) relative to the ground point [m], (P, 2)."""
        d, site = self.data, self.idx.site
        return (d.site_xpos[[site[n] for n in LEG_POINTS]] - d.site_xpos[site["ground"]])[:, [0, 2]]

    def total_mass(self) -> float:
        """The model's whole mass [kg] (the four-bar's links included)."""
        return float(self.model.body_subtreemass[0])

    def shift(self, dz: float, dvx: float) -> None:
        self.data.qpos[self.idx.qpos["toe_z"]] += dz
        self.data.qvel[self.idx.dof["toe_x"]] += dvx

    def set_mass(self, m: float) -> None:
        """The rack's mass [kg]; the subtree masses (the COM's) follow."""
        dm = m - self.model.body_mass[self.rack]
        self.model.body_mass[self.rack] = m
        b = self.rack
        while True:
            self.model.body_subtreemass[b] += dm
            if b == 0:
                break
            b = int(self.model.body_parentid[b])

    def set_friction(self, p: Params) -> None:
        """The ground's friction of parameter set p (mu_s, mu_k as the model is built with them)."""
        if self.slides is not None:
            self.slides.mu_s, self.slides.mu_k = slides_ground.mu_pair(p)
        else:
            self.model.geom_friction[:, 0] = slides_ground.mu_pair(p)[1]


class _LazyControls:
    """The servo law's controls row by row from the reference's current arrays (len and [i] only)."""

    def __init__(self, p: Params, idx: mm.Index, nu: int, ref, ff: np.ndarray):
        self.p, self.idx, self.nu, self.ref, self.ff = p, idx, nu, ref, ff

    def __len__(self) -> int:
        return len(self.ref.k)

    def __getitem__(self, i: int) -> np.ndarray:
        r = self.ref
        return mj_servo.controls(self.p, self.idx, self.nu, r.q[:, i], r.qd[:, i], r.qdd[:, i], r.k[i], self.ff[:, i])


class DrakeLeg:
    """Drake, ground "contact" (its point contact), at drake.time_step."""

    name = "drake"

    def __init__(self, p: Params):
        from validate.drake import model as dm  # lazy: pydrake takes seconds to import

        self.p, self.dt = p, p.drake.time_step
        self.leg = dm.build(p, "contact")
        self.ctx, self.pc = self.leg.context()
        self.rack = self.leg.plant.GetBodyByName("rack")

    def inverse(self, stance_samples) -> dict[str, np.ndarray]:
        from validate.drake import replay as drake_replay

        return drake_replay.inverse_replay(self.p, stance_samples)

    def start(self, q0: np.ndarray, qd0: np.ndarray, qdd0: np.ndarray, fn0: float, toe_v=None,
              toe_a=(0.0, 0.0)) -> None:
        """The touch-down state at the quasi-static penetration of Drake's own Fn(0) [N] (as the strides), the
        toe at rest (toe_v None: a stride's start) or moving at toe_v with acceleration toe_a (x, z) [m/s, m/s^2]
        (a landing's first touch)."""
        from validate.drake import servo as drake_servo

        penetration = -max(fn0, 0.0) / self.p.drake.stiffness
        toe = np.zeros(2) if toe_v is None else \
            drake_servo.start_velocity(self.p, np.asarray(toe_v, float), np.asarray(toe_a, float))
        self.leg.set_state(self.pc, q0, drake_servo.start_velocity(self.p, qd0, qdd0), (0.0, penetration), toe)

    def steps(self, ref, ff: np.ndarray, t: np.ndarray) -> Iterator[int]:
        from validate.drake import servo as drake_servo

        for i, tau, _ in drake_servo.steps(self.leg, self.ctx, self.pc, self.p, ref, ff, t, motor_limits=True):
            self._tau = tau
            yield i

    def read(self) -> dict[str, Any]:
        from validate.drake import replay as drake_replay

        leg, pc, plant = self.leg, self.pc, self.leg.plant
        frame, at = leg.points["toe"]
        toe = plant.CalcPointsPositions(pc, frame, at.reshape(3, 1), plant.world_frame())[:, 0]
        grf = drake_replay.grf(leg, pc)[0]
        q, qd = leg.q_of(plant.GetPositions(pc)), leg.qd_of(plant.GetVelocities(pc))
        return {"toe": (toe - leg.toe_origin)[[0, 2]],
                "com": (plant.CalcCenterOfMassPositionInWorld(pc) - leg.toe_origin)[[0, 2]], "q": q, "qd": qd,
                "Fn": float(grf[1]), "Ff": float(grf[0]), "tau": np.array(self._tau, float), "speed": qd[:2]}

    def points(self) -> np.ndarray:
        pts = self.leg.world_points(self.pc)
        return np.array([(pts[n] - self.leg.toe_origin)[[0, 2]] for n in LEG_POINTS])

    def total_mass(self) -> float:
        return float(self.leg.plant.CalcTotalMass(self.pc))

    def shift(self, dz: float, dvx: float) -> None:
        plant, pc, leg = self.leg.plant, self.pc, self.leg
        pos, vel = plant.GetPositions(pc).copy(), plant.GetVelocities(pc).copy()
        pos[leg.slide_q[1]] += dz
        vel[leg.slide_v[0]] += dvx
        plant.SetPositions(pc, pos)
        plant.SetVelocities(pc, vel)

    def set_mass(self, m: float) -> None:
        self.rack.SetMass(self.pc, m)

    def set_friction(self, p: Params) -> None:
        """Both geometries' Coulomb coefficient, the one Drake is built with for p (validate.drake.model.friction;
        Drake combines a pair's as 2 a b / (a + b): mu for both)."""
        from pydrake.geometry import ProximityProperties, RoleAssign
        from pydrake.multibody.plant import CoulombFriction

        from validate.drake import model as dm

        mu = dm.friction(p)

        sg = self.leg.scene_graph
        sgc = sg.GetMyMutableContextFromRoot(self.ctx)
        inspector = sg.model_inspector()
        for g in inspector.GetAllGeometryIds():
            props = ProximityProperties(inspector.GetProximityProperties(g))
            props.UpdateProperty("material", "coulomb_friction", CoulombFriction(mu, mu))
            sg.AssignRole(sgc, self.leg.plant.get_source_id(), g, props, RoleAssign.kReplace)


LEGS = {"mujoco": MujocoLeg, "drake": DrakeLeg}
