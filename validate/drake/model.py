"""The leg as a Drake MultibodyPlant, built from a parameter set (the second engine).

Same physics as models/leg.xml, written for Drake. The plant lives in the x-z plane (x forward,
z up); every joint turns about +-y. Bodies are defined in the straight pose (all segments
vertical); each segment's frame is its lower joint.

Topology. The tree is rooted at the toe: world -> ``foot`` by a planar joint ``toe_planar``
(toe x, toe z, rotation phi3 about -y; the ground "contact" and "free") or by a revolute
``toe`` about the toe point (ground "pinned": its joint reaction force is the GRF) -> ``shank``
(``ankle``) -> ``thigh`` (``knee``) -> ``rack`` (welded at the hip). Why:

- The rack is a point mass m at the hip that never rotates (Sec. 2.1). A point mass has no
  rotational inertia, so welding it to the thigh at the hip gives it exactly the level rack's
  kinetic and potential energy: no constraint is needed (TAMSI and Lagged support none but
  contact), and nothing can let it tilt.
- What holds the rack level is the world; it takes the motors' reaction torques. So the motor
  torques enter as generalized forces on phi1 and phi2 (Q = (tau1, tau2, 0) on q), mapped to
  the joints by ``A^-T``; a pure torque changes no linear momentum, so the GRF is untouched.
- Motor 2's four-bar is left out: for a parallelogram with massless links (the paper's) the
  crank angle is phi2 and the crank torque is exactly the generalized force on phi2. This is
  MuJoCo's ``sim.link_mass = 0`` model (its default 1 g links add 0.1-0.5 % of the torques).
- Rooted at the toe, pinned and free/contact differ only in the first joint, and the toe's
  generalized coordinates (planar x, z) are the GRF's own directions.

Joint angles vs the elevation angles q = (phi1, phi2, phi3): qj = A q,

    toe = phi3 (axis -y), ankle = phi2 + phi3 (+y), knee = phi1 + phi2 (-y).

Ankle spring (docs/design.md sec. 2), computed from Drake's state: torsional, torque
k l30^2 (phi3 - phi1) between thigh and foot; or linear, a spring from T (thigh, l30 above the
knee) to H (foot line, l30 beyond the ankle) with rest length l2, tension k (|T - H| - l2)
applied at T and H through Drake's point Jacobians; plus the damper spring.damping on the
spring's own rate (phi', or d|T - H|/dt).

Contact (ground "contact"): a sphere of radius ``drake.toe_radius`` centred at the toe point on
the foot against the floor (top face z = 0), point contact with stiffness ``drake.stiffness`` and
Hunt-Crossley dissipation ``drake.dissipation`` (each geometry gets 2 k so the pair's series
stiffness is k), Coulomb friction mu (plan.mu_k, else plan.mu_s; Drake's discrete solvers use
the dynamic coefficient), regularized below ``drake.stiction`` m/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import AddContactMaterial, Box, ProximityProperties, SceneGraph, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import (
    AddMultibodyPlantSceneGraph,
    CoulombFriction,
    DiscreteContactApproximation,
    MultibodyPlant,
)
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    JacobianWrtVariable,
    PlanarJoint,
    RevoluteJoint,
    RotationalInertia,
    SpatialInertia,
    WeldJoint,
)
from pydrake.systems.framework import Context, Diagram, DiagramBuilder

from leglab.errors import ConfigError
from leglab.model.params import Params

GROUNDS = ("pinned", "contact", "free")
APPROXIMATIONS = {
    "tamsi": DiscreteContactApproximation.kTamsi,
    "lagged": DiscreteContactApproximation.kLagged,
    "sap": DiscreteContactApproximation.kSap,
    "similar": DiscreteContactApproximation.kSimilar,
}
#: qj = A q: rows toe, ankle, knee; columns phi1, phi2, phi3 (module docstring).
A = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 1.0], [1.0, 1.0, 0.0]])
A_INV_T = np.linalg.inv(A).T
_Y = np.array([0.0, 1.0, 0.0])
_FLOOR = 10.0  # [m] the floor box's width (y) and depth (z)
_FLOOR_LENGTH = 1e3  # [m] and its length along the walk (x), centred on the start: ~10^4 strides of ~0.1 m each way
POINTS = ("toe", "ankle", "knee", "hip", "T", "H")


@dataclass
class DrakeLeg:
    """One built plant and where its coordinates are."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    ground: str
    hinge_v: np.ndarray  # velocity indices of the toe, ankle, knee rotations
    hinge_q: np.ndarray  # position indices of the same
    slide_v: np.ndarray  # velocity indices of toe x, z (empty when pinned)
    slide_q: np.ndarray
    toe_joint: object  # the first joint (its reaction force is the pinned GRF)
    toe_origin: np.ndarray  # world position of the toe point at zero slides [m]
    points: dict  # name -> (frame, position in that frame [m])

    def context(self) -> tuple[Context, Context]:
        """A fresh (diagram context, plant context)."""
        ctx = self.diagram.CreateDefaultContext()
        return ctx, self.plant.GetMyMutableContextFromRoot(ctx)

    def set_state(self, pctx: Context, q, qd, slides=(0.0, 0.0), dslides=(0.0, 0.0)) -> None:
        """Positions and velocities from q, q' [rad, rad/s] (toe slides x, z [m, m/s] if free)."""
        pos, vel = np.zeros(self.plant.num_positions()), np.zeros(self.plant.num_velocities())
        pos[self.hinge_q], vel[self.hinge_v] = A @ np.asarray(q, float), A @ np.asarray(qd, float)
        if len(self.slide_q):
            pos[self.slide_q], vel[self.slide_v] = slides, dslides
        self.plant.SetPositions(pctx, pos)
        self.plant.SetVelocities(pctx, vel)

    def q_of(self, pos: np.ndarray) -> np.ndarray:
        """(phi1, phi2, phi3) of a position (or velocity) vector: q = A^-1 qj."""
        return np.linalg.solve(A, np.asarray(pos)[..., self.hinge_q].T) if np.ndim(pos) > 1 else \
            np.linalg.solve(A, np.asarray(pos)[self.hinge_q])

    def qd_of(self, vel: np.ndarray) -> np.ndarray:
        """(phi1', phi2', phi3') of a velocity vector (rows: (N, nv) -> (3, N))."""
        vel = np.asarray(vel)
        return np.linalg.solve(A, vel[..., self.hinge_v].T) if vel.ndim > 1 else np.linalg.solve(A, vel[self.hinge_v])

    def generalized(self, q_force: np.ndarray) -> np.ndarray:
        """Joint-space force (nv,) of a force on q = (phi1, phi2, phi3): A^-T Q (virtual work)."""
        out = np.zeros(self.plant.num_velocities())
        out[self.hinge_v] = A_INV_T @ q_force
        return out

    def to_q(self, joint_force: np.ndarray) -> np.ndarray:
        """The force on q of a joint-space force (nv,): A^T Qj."""
        return A.T @ np.asarray(joint_force)[self.hinge_v]

    def world_points(self, pctx: Context) -> dict[str, np.ndarray]:
        """World positions (3,) of the leg points [m]."""
        world = self.plant.world_frame()
        return {n: self.plant.CalcPointsPositions(pctx, f, p.reshape(3, 1), world)[:, 0]
                for n, (f, p) in self.points.items()}

    def spring_force(self, pctx: Context, p: Params, k: float) -> tuple[np.ndarray, float]:
        """The ankle's spring and damper, as a generalized force on the joints (nv,) [N m, N], and
        the spring length |T - H| [m], from the state in ``pctx``.

        Torsional: torque k l30^2 phi + c phi' on the foot, its reaction on the thigh
        (Q_q = (tau, 0, -tau)). Linear: tension k (|T - H| - l2) + c d|T - H|/dt pulling T and H
        together, through Drake's point Jacobians. c = spring.damping (Rayleigh damper on the
        spring's own rate, as leglab.model.consistent and MuJoCo's tendon damping).
        """
        plant, world = self.plant, self.plant.world_frame()
        c = p.spring.get("damping", 0.0)
        (ft, pt), (fh, ph) = self.points["T"], self.points["H"]
        xt = plant.CalcPointsPositions(pctx, ft, pt.reshape(3, 1), world)[:, 0]
        xh = plant.CalcPointsPositions(pctx, fh, ph.reshape(3, 1), world)[:, 0]
        d = xh - xt
        length = float(np.linalg.norm(d))
        if p.spring.law == "torsional":
            q, qd = self.q_of(plant.GetPositions(pctx)), self.qd_of(plant.GetVelocities(pctx))
            tau = k * p.spring.l30**2 * (q[2] - q[0]) + c * (qd[2] - qd[0])
            return self.generalized(np.array([tau, 0.0, -tau])), length
        jac = [plant.CalcJacobianTranslationalVelocity(pctx, JacobianWrtVariable.kV, f, x.reshape(3, 1), world, world)
               for f, x in ((ft, pt), (fh, ph))]
        u = d / length
        grad = jac[1].T @ u - jac[0].T @ u  # d|T - H| / dv
        tension = k * (length - p.leg.l2) + c * float(grad @ plant.GetVelocities(pctx))
        return -tension * grad, length


def check(p: Params, ground: str) -> None:
    """Raise ConfigError for a ground or approximation this module does not build."""
    if ground not in GROUNDS:
        raise ConfigError(f"ground = {ground!r}: unknown option; allowed: {', '.join(GROUNDS)}")
    if p.drake.approximation not in APPROXIMATIONS:
        raise ConfigError(f"drake.approximation = {p.drake.approximation!r}: unknown option; "
                          f"allowed: {', '.join(APPROXIMATIONS)}")


def friction(p: Params) -> float:
    """The Coulomb coefficient Drake uses: plan.mu_k when the parameter set has it, else mu_s."""
    mu_k = p.plan.get("mu_k")
    return float(p.plan.mu_s if mu_k is None else mu_k)


def _inertia(mass: float, com_z: float, j: float) -> SpatialInertia:
    """Mass at (0, 0, com_z) in the body frame with central inertia (J, J, J) [kg, m, kg m^2]."""
    return SpatialInertia.MakeFromCentralInertia(mass, np.array([0.0, 0.0, com_z]), RotationalInertia(j, j, j))


def _material(p: Params) -> ProximityProperties:
    props = ProximityProperties()
    mu = friction(p)
    AddContactMaterial(dissipation=p.drake.dissipation, point_stiffness=2.0 * p.drake.stiffness,
                       friction=CoulombFriction(mu, mu), properties=props)
    return props


def build(p: Params, ground: str = "pinned") -> DrakeLeg:
    """The finalized plant (discrete, ``drake.time_step``) with its scene graph, for ``ground``.

    "pinned": revolute toe on the ground point; "contact": planar toe joint plus the toe sphere
    on the half-space; "free": planar toe joint, no contact (inverse dynamics, identity checks).
    """
    check(p, ground)
    leg, l30 = p.leg, p.spring.l30
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=p.drake.time_step)
    plant.SetUseSampledOutputPorts(False)  # ports report the step from the context's own state
    plant.set_discrete_contact_approximation(APPROXIMATIONS[p.drake.approximation])
    plant.set_stiction_tolerance(p.drake.stiction)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -leg.g])

    foot = plant.AddRigidBody("foot", _inertia(leg.m3, leg.l3 - leg.ls3, leg.J3))
    shank = plant.AddRigidBody("shank", _inertia(leg.m2, leg.l2 - leg.ls2, leg.J2))
    thigh = plant.AddRigidBody("thigh", _inertia(leg.m1, leg.l1 - leg.ls1, leg.J1))
    rack = plant.AddRigidBody("rack", _inertia(leg.m, 0.0, 0.0))  # a point mass at the hip

    r_toe = p.drake.toe_radius if ground == "contact" else 0.0
    origin = np.array([0.0, 0.0, r_toe])  # the toe point: the sphere's centre, one radius up
    world = plant.world_frame()
    if ground == "pinned":
        toe = plant.AddJoint(RevoluteJoint("toe", world, foot.body_frame(), -_Y))
    else:
        # Planar joint frame F: x = world x, y = world z, z = world -y (rotation about -y = phi3).
        rot = RotationMatrix.MakeXRotation(np.pi / 2)
        f = plant.AddFrame(FixedOffsetFrame("toe_F", world, RigidTransform(rot, origin)))
        m = plant.AddFrame(FixedOffsetFrame("toe_M", foot.body_frame(), RigidTransform(rot, np.zeros(3))))
        toe = plant.AddJoint(PlanarJoint("toe_planar", f, m))
    ankle_f = plant.AddFrame(FixedOffsetFrame("ankle_F", foot.body_frame(), RigidTransform([0.0, 0.0, leg.l3])))
    plant.AddJoint(RevoluteJoint("ankle", ankle_f, shank.body_frame(), _Y))
    knee_f = plant.AddFrame(FixedOffsetFrame("knee_F", shank.body_frame(), RigidTransform([0.0, 0.0, leg.l2])))
    plant.AddJoint(RevoluteJoint("knee", knee_f, thigh.body_frame(), -_Y))
    hip_f = plant.AddFrame(FixedOffsetFrame("hip_F", thigh.body_frame(), RigidTransform([0.0, 0.0, leg.l1])))
    plant.AddJoint(WeldJoint("hip", hip_f, rack.body_frame(), RigidTransform()))

    if ground == "contact":
        plant.RegisterCollisionGeometry(foot, RigidTransform(), Sphere(r_toe), "toe", _material(p))
        # The floor: a box whose top face is z = 0 (a HalfSpace works the same but makes Drake
        # warn, at every run, that half spaces take no part in deformable contact).
        floor = RigidTransform([0.0, 0.0, -0.5 * _FLOOR])
        plant.RegisterCollisionGeometry(plant.world_body(), floor, Box(_FLOOR_LENGTH, _FLOOR, _FLOOR), "floor",
                                        _material(p))
    plant.Finalize()
    diagram = builder.Build()

    hinges = [toe, plant.GetJointByName("ankle"), plant.GetJointByName("knee")]
    if ground == "pinned":
        hinge_q = [j.position_start() for j in hinges]
        hinge_v = [j.velocity_start() for j in hinges]
        slide_q = slide_v = []
    else:  # planar joint: (x, y, theta) in F
        hinge_q = [toe.position_start() + 2] + [j.position_start() for j in hinges[1:]]
        hinge_v = [toe.velocity_start() + 2] + [j.velocity_start() for j in hinges[1:]]
        slide_q = [toe.position_start(), toe.position_start() + 1]
        slide_v = [toe.velocity_start(), toe.velocity_start() + 1]
    points = {
        "toe": (foot.body_frame(), np.zeros(3)), "ankle": (shank.body_frame(), np.zeros(3)),
        "knee": (thigh.body_frame(), np.zeros(3)), "hip": (rack.body_frame(), np.zeros(3)),
        "T": (thigh.body_frame(), np.array([0.0, 0.0, l30])), "H": (foot.body_frame(), np.array([0.0, 0.0, leg.l3 + l30])),
    }
    return DrakeLeg(diagram, plant, scene_graph, ground, np.array(hinge_v), np.array(hinge_q, int),
                    np.array(slide_v, int), np.array(slide_q, int), toe, origin, points)
