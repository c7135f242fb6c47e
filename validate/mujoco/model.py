"""The MuJoCo leg built from a parameter set, and the map between its state and the paper's q.

``models/scene.xml`` (which includes ``models/leg.xml``) gives the topology; :func:`build_spec`
loads it into an :class:`mujoco.MjSpec` and writes every number of a :class:`~leglab.model.params.Params`
into it (Table I masses, lengths, COMs, inertias; l30; the [sim] settings), so one parameter set
drives both leglab and MuJoCo. Nothing here imports leglab's kinematics or dynamics.

Coordinates. MuJoCo's x-z plane is the paper's (x forward, z up); every hinge turns about +-y.
The tree is rooted at the toe: slides toe_x, toe_z (the toe's displacement from the ground
point) and the pivot hinge "toe"; then ankle, knee, hip (the rack, held level by the tendon
equality "level") and the four-bar on the rack. Bodies are defined in the straight pose (all
segments vertical, qpos = 0); the joint angles are the constant linear map of q:

    toe = phi3, ankle = phi2 + phi3, knee = phi1 + phi2, hip = phi1, crank = phi2, coupler = phi1 + phi2

(a hinge about +y maps (0,0,1) to (sin a, 0, cos a); thigh and foot lean the other way to the
shank, hence the -y axes). With the toe at rest on the ground point the slides are 0, so

    qpos = Jq q,   qvel = Jq q',   qacc = Jq q'',   Jq = d(qpos)/dq  (nv x 3, constant),

and generalized forces map back by Jq^T: Jq^T (M qacc + bias) are the torques on q (virtual work
with the toe fixed and the rack level), the pin, the level and loop constraints dropping out.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from leglab.errors import ConfigError
from leglab.model.params import Params
from validate.mujoco import log as mjlog
from validate.mujoco import slides_ground

MODEL_DIR = Path(__file__).resolve().parents[2] / "models"
SCENE_XML = MODEL_DIR / "scene.xml"

#: Grounds a model can be built with; "free" (no pin, no contact) is the inverse replay's.
BUILD_GROUNDS = ("pinned", "contact", "free")
_INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}
# Joint angle = _MAP[joint] @ q: the constant map of the module docstring.
_MAP = {
    "toe": (0.0, 0.0, 1.0),
    "ankle": (0.0, 1.0, 1.0),
    "knee": (1.0, 1.0, 0.0),
    "hip": (1.0, 0.0, 0.0),
    "crank": (0.0, 1.0, 0.0),
    "coupler": (1.0, 1.0, 0.0),
}
SLIDES = ("toe_x", "toe_z")
_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}
_CONTACT_CHOICES = {"contact_model": ("slides", "geom"), "cone": tuple(_CONES), "toe_geom": ("sphere", "box")}
_MIN_INERTIA = 1e-12  # [kg m^2] MuJoCo rejects moving bodies without inertia (J_i = 0 allowed)


def _solimp(d: float) -> list[float]:
    return [d, d, 0.001, 0.5, 2.0]


def check_sim(p: Params, ground: str | None = None) -> str:
    """The ground to build, with the MuJoCo settings checked; raises ConfigError before building."""
    ground = p.sim.ground if ground is None else ground
    if ground not in BUILD_GROUNDS:
        raise ConfigError(f"ground = {ground!r}: unknown option; allowed: {', '.join(BUILD_GROUNDS)}")
    if p.sim.integrator not in _INTEGRATORS:
        raise ConfigError(f"sim.integrator = {p.sim.integrator!r}: unknown option; allowed: {', '.join(_INTEGRATORS)}")
    if p.spring.law not in ("torsional", "linear"):
        raise ConfigError(f"spring.law = {p.spring.law!r}: unknown option; allowed: torsional, linear")
    for key, allowed in _CONTACT_CHOICES.items():
        if p.sim[key] not in allowed:
            raise ConfigError(f"sim.{key} = {p.sim[key]!r}: unknown option; allowed: {', '.join(allowed)}")
    for key in ("timestep", "kp", "kv", "crank_length", "toe_radius"):
        if not p.sim[key] > 0:
            raise ConfigError(f"sim.{key} = {p.sim[key]}: out of range; allowed: {key} > 0")
    if p.sim.crank_length >= p.leg.l2:
        raise ConfigError(f"sim.crank_length = {p.sim.crank_length}: allowed: 0 < crank_length < l2 = {p.leg.l2} m")
    return ground


def build_spec(p: Params, ground: str | None = None, motor_limits: bool = False) -> mujoco.MjSpec:
    """models/scene.xml with every number of ``p`` written in (see models/README.md).

    ``motor_limits``: the motors' forcerange +-leg.motor_torque_max (the stride's leg, which has
    them); off for the stance replays, which check the paper's equations and plans (planned without
    motor limits: the printed formulation's frictional replay needs 24 N m).

    ``ground``: "pinned" (the toe's slides held at 0 by joint equalities), "contact" (frictional
    ground: with sim.contact_model "slides" a one-sided limit on toe_z and Coulomb frictionloss
    on toe_x, :mod:`validate.mujoco.slides_ground`; with "geom" the toe sphere on the floor plane, friction
    plan.mu_s) or "free" (neither); default ``p.sim.ground``.
    ``sim.link_mass = 0`` leaves the four-bar bodies out: motor 2 then drives the fixed tendon
    phi2 = knee - hip, which is the massless four-bar exactly.
    """
    ground = check_sim(p, ground)
    leg, sim, l30 = p.leg, p.sim, p.spring.l30
    spec = mujoco.MjSpec.from_file(str(SCENE_XML))
    opt = spec.option
    opt.timestep = sim.timestep
    opt.integrator = _INTEGRATORS[sim.integrator]
    opt.gravity = [0.0, 0.0, -leg.g]
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET  # fail loudly, never reset silently

    r_toe, r_crank = sim.toe_radius, sim.crank_length
    spec.body("foot").pos = [0.0, 0.0, r_toe]
    spec.site("ground").pos = [0.0, 0.0, r_toe]
    spec.body("rack").mass = leg.m
    # Each segment's frame is its lower joint; its COM is ls_i below its upper joint.
    for i, name in enumerate(("thigh", "shank", "foot"), start=1):
        body = spec.body(name)
        body.mass = leg[f"m{i}"]
        body.ipos = [0.0, 0.0, leg[f"l{i}"] - leg[f"ls{i}"]]
        body.inertia = [max(leg[f"J{i}"], _MIN_INERTIA)] * 3
    spec.body("shank").pos = [0.0, 0.0, leg.l3]
    spec.body("thigh").pos = [0.0, 0.0, leg.l2]
    spec.body("rack").pos = [0.0, 0.0, leg.l1]
    spec.geom("foot").fromto = [0, 0, 0, 0, 0, leg.l3 + l30]
    spec.geom("shank").fromto = [0, 0, 0, 0, 0, leg.l2]
    spec.geom("thigh").fromto = [0, 0, 0, 0, 0, leg.l1]
    spec.site("T").pos = [0.0, 0.0, l30]
    spec.site("H").pos = [0.0, 0.0, leg.l3 + l30]
    spec.site("D").pos = [0.0, 0.0, leg.l2 + r_crank]

    opt.cone = _CONES[sim.cone]
    opt.impratio = sim.impratio
    opt.noslip_iterations = int(sim.noslip_iterations)
    opt.iterations = int(sim.solver_iterations)
    opt.tolerance = sim.solver_tolerance
    toe = spec.geom("toe")
    if sim.toe_geom == "box":  # a cube of half-size r_toe, its bottom face on the floor
        toe.type, toe.size = mujoco.mjtGeom.mjGEOM_BOX, [r_toe, r_toe, r_toe]
    else:
        toe.size = [r_toe, 0.0, 0.0]
    for geom in (toe, spec.geom("floor")):
        geom.friction = [p.plan.mu_s, 0.0, 0.0]
        geom.solref = [sim.contact_solref, sim.contact_dampratio]
        geom.solimp = _solimp(sim.contact_solimp)
    for name in ("pin_x", "pin_z", "level", "loop"):
        spec.equality(name).solref = [sim.eq_solref, 1.0]
        spec.equality(name).solimp = _solimp(sim.eq_solimp)
    # The toe geom is the only one that collides, and only with the 'geom' contact model.
    toe.contype = 1 if ground == "contact" and sim.contact_model == "geom" else 0
    if slides_ground.uses_slides(p, ground):
        slides_ground.apply(spec, p)
    if ground != "pinned":
        spec.delete(spec.equality("pin_x"))
        spec.delete(spec.equality("pin_z"))

    for name in ("motor1", "motor2"):
        act = spec.actuator(name)
        act.gainprm[0] = sim.kp
        act.biasprm[:3] = [0.0, -sim.kp, -sim.kv]
        if motor_limits:  # the motor's torque bound (leg.motor_torque_max): the servo saturates, as a real one does
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-leg.motor_torque_max, leg.motor_torque_max]
    spring = spec.actuator("spring")
    if p.spring.law == "torsional":
        spring.target, spring.gainprm[:3] = "deflection", [0.0, -(l30**2), 0.0]
    else:
        spring.target, spring.gainprm[:3] = "linear_spring", [leg.l2, -1.0, 0.0]
    # The ankle's damper: passive tendon damping on the spring's own path (force -c v along it;
    # v = phi' for the fixed tendon "deflection", d|T - H|/dt for the spatial one).
    spec.tendon(spring.target).damping = [p.spring.damping, 0.0, 0.0]

    if sim.link_mass > 0:
        _fourbar(spec, p)
    else:
        motor2 = spec.actuator("motor2")  # retarget first: deleting a joint deletes its actuator
        motor2.trntype, motor2.target = mujoco.mjtTrn.mjTRN_TENDON, "phi2"
        spec.delete(spec.equality("loop"))
        spec.delete(spec.body("crank"))
    _stance_key(spec, p)
    return spec


def _fourbar(spec: mujoco.MjSpec, p: Params) -> None:
    """Crank (length r) and coupler (length l1), each a uniform rod of mass link_mass."""
    sim, r, l1 = p.sim, p.sim.crank_length, p.leg.l1
    crank, coupler = spec.body("crank"), spec.body("coupler")
    for body, length, sign in ((crank, r, 1.0), (coupler, l1, -1.0)):
        body.mass = sim.link_mass
        body.ipos = [0.0, 0.0, sign * length / 2]
        body.inertia = [max(sim.link_mass * length**2 / 12, _MIN_INERTIA)] * 3
    coupler.pos = [0.0, 0.0, r]
    spec.geom("crank").fromto = [0, 0, 0, 0, 0, r]
    spec.geom("coupler").fromto = [0, 0, 0, 0, 0, -l1]
    spec.site("C").pos = [0.0, 0.0, -l1]
    for name in ("crank", "coupler"):
        spec.joint(name).armature = sim.link_armature


def _stance_key(spec: mujoco.MjSpec, p: Params) -> None:
    """Keyframe "stance": q = (phi10, phi2(0), phi10) (phi = 0) with the toe on the ground point.

    Its ctrl holds the servo targets phi10, phi2(0) [rad] and, from scene.xml, k [N/m] (the
    default plan's k(0)), so the leg stands from the keyframe in MuJoCo's viewer.
    """
    model = spec.compile()
    q0 = np.array([np.deg2rad(p.plan.phi10_deg), np.deg2rad(p.plan.phi2_coeffs_deg[-1]), 0.0])
    q0[2] = q0[0]
    data = mujoco.MjData(model)
    set_state(model, data, q0, np.zeros(3))
    key = spec.key("stance")
    key.qpos = data.qpos.copy()
    ctrl = np.array(key.ctrl, float)
    ctrl[[model.actuator("motor1").id, model.actuator("motor2").id]] = q0[:2]
    key.ctrl = ctrl


def build_model(p: Params, ground: str | None = None, motor_limits: bool = False) -> mujoco.MjModel:
    """The compiled model of :func:`build_spec` (MuJoCo's warnings then go to stderr, not MUJOCO_LOG.TXT)."""
    mjlog.install()
    return build_spec(p, ground, motor_limits).compile()


def save_xml(p: Params, path: str | Path, ground: str | None = None) -> Path:
    """Write the compiled variant of ``p`` as one standalone MJCF file; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(build_spec(p, ground).to_xml())
    return path


@dataclass(frozen=True)
class Index:
    """Addresses in one compiled model: qpos/dof of every joint, actuators, sites, equalities."""

    qpos: dict[str, int]
    dof: dict[str, int]
    hinges: tuple[str, ...]  # hinge joints present, in _MAP order
    motor1: int
    motor2: int
    spring: int
    site: dict[str, int]
    equality: dict[str, int]
    fourbar: bool

    @classmethod
    def of(cls, model: mujoco.MjModel) -> "Index":
        names = [model.joint(i).name for i in range(model.njnt)]
        qpos = {n: int(model.jnt_qposadr[i]) for i, n in enumerate(names)}
        dof = {n: int(model.jnt_dofadr[i]) for i, n in enumerate(names)}
        return cls(
            qpos=qpos, dof=dof, hinges=tuple(n for n in _MAP if n in qpos),
            motor1=model.actuator("motor1").id, motor2=model.actuator("motor2").id,
            spring=model.actuator("spring").id,
            site={model.site(i).name: i for i in range(model.nsite)},
            equality={model.equality(i).name: i for i in range(model.neq)}, fourbar="crank" in qpos,
        )

    def jq(self, nv: int) -> np.ndarray:
        """Jq = d(qpos)/dq = d(qvel)/dq', shape (nv, 3): zero on the toe slides."""
        jq = np.zeros((nv, 3))
        for name in self.hinges:
            jq[self.dof[name]] = _MAP[name]
        return jq


def q_of_qpos(model: mujoco.MjModel, qpos: np.ndarray, idx: Index | None = None) -> np.ndarray:
    """(phi1, phi2, phi3) [rad] of a qpos (or of qpos rows, shape (N, nq) -> (3, N)); ``idx``: the
    model's Index when the caller has it (a per-step caller)."""
    idx = idx or Index.of(model)
    qpos = np.asarray(qpos)
    hip, knee, toe = (qpos[..., idx.qpos[n]] for n in ("hip", "knee", "toe"))
    return np.array([hip, knee - hip, toe])


def qd_of_qvel(model: mujoco.MjModel, qvel: np.ndarray, idx: Index | None = None) -> np.ndarray:
    """(phi1', phi2', phi3') of a qvel (or qacc: the map is linear and constant)."""
    idx = idx or Index.of(model)
    qvel = np.asarray(qvel)
    hip, knee, toe = (qvel[..., idx.dof[n]] for n in ("hip", "knee", "toe"))
    return np.array([hip, knee - hip, toe])


def hip_of_data(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """Hip position (x, z) relative to the ground point [m] and velocity (dx, dz) [m/s]."""
    idx = Index.of(model)
    site = idx.site["hip"]
    pos = data.site_xpos[site] - data.site_xpos[idx.site["ground"]]
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jac, None, site)
    return pos[[0, 2]], (jac @ data.qvel)[[0, 2]]


def coordinate_jacobian(model: mujoco.MjModel, data: mujoco.MjData | None = None) -> np.ndarray:
    """Jq = d(qpos)/dq, shape (nv, 3): constant (the toe-rooted tree keeps the toe's slides 0)."""
    return Index.of(model).jq(model.nv)


def set_state(model: mujoco.MjModel, data: mujoco.MjData, q, qd, qdd=None) -> np.ndarray:
    """Set qpos, qvel (and qacc if qdd is given) from q, q', q'' with the toe at rest on the ground
    point (slides 0, rack level, loop closed); returns Jq. Runs mj_kinematics."""
    jq = coordinate_jacobian(model)
    data.qpos[:] = jq @ np.asarray(q, float)
    data.qvel[:] = jq @ np.asarray(qd, float)
    if qdd is not None:
        data.qacc[:] = jq @ np.asarray(qdd, float)
    mujoco.mj_kinematics(model, data)
    return jq


def actuator_moment(model: mujoco.MjModel, data: mujoco.MjData, act_id: int) -> np.ndarray:
    """d(actuator length)/d(qvel), shape (nv,): one row of MuJoCo's sparse actuator_moment."""
    row = np.zeros(model.nv)
    adr, nnz = data.moment_rowadr[act_id], data.moment_rownnz[act_id]
    row[data.moment_colind[adr:adr + nnz]] = data.actuator_moment[adr:adr + nnz]
    return row


def actuator_qfrc(model: mujoco.MjModel, data: mujoco.MjData, act_id: int) -> np.ndarray:
    """Generalized force (nv,) of one actuator: its moment row times data.actuator_force."""
    return actuator_moment(model, data, act_id) * data.actuator_force[act_id]


def fixed_tendon_row(model: mujoco.MjModel, tendon: int) -> np.ndarray:
    """d(length)/d(qvel) of a fixed tendon, shape (nv,): its joint coefficients."""
    row = np.zeros(model.nv)
    for w in range(model.tendon_adr[tendon], model.tendon_adr[tendon] + model.tendon_num[tendon]):
        row[model.jnt_dofadr[model.wrap_objid[w]]] += model.wrap_prm[w]
    return row
