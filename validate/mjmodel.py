"""The MuJoCo leg built from a parameter set, and the map between its state and the paper's q.

``models/scene.xml`` (which includes ``models/leg.xml``) gives the topology; :func:`build_spec`
loads it into an :class:`mujoco.MjSpec` and writes every number of a :class:`~leglab.params.Params`
into it (Table I masses, lengths, COMs, inertias; l30; the [sim] settings), so one parameter set
drives both leglab and MuJoCo. Nothing here imports leglab's kinematics or dynamics: MuJoCo's own
kinematics places the rack so that the toe stands on the ground point.

Coordinates. MuJoCo's x-z plane is the paper's (x forward, z up); every hinge turns about +-y.
The bodies are defined in the straight pose (all segments vertical, qpos = 0) and the joint
angles relate to the elevation angles q = (phi1, phi2, phi3) by the constant linear map

    hip = phi1,  knee = phi1 + phi2,  ankle = phi2 + phi3,  crank = phi2,  coupler = phi1 + phi2

(the hip and ankle axes are -y because thigh and foot lean the other way to the shank). The
rack's slides carry the hip: hip_world = rack0 + (rack_x, rack_z). With the toe at rest on the
ground point G, the slides are functions of q: rack_x, rack_z = G - toe(q, slides = 0), and

    qvel = Jq(q) q',   qacc = Jq(q) q'' + Jq'(q, q') q',   Jq = d(qpos)/dq  (nv x 3),

whose slide rows are -J_toe (MuJoCo's site Jacobian) and whose hinge rows are the map above.
Generalized forces map back by Jq^T: Jq^T (M qacc + bias) are the torques on q (virtual work
with the toe fixed), so the pin, the loop closure and the GRF drop out of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from leglab.errors import ConfigError
from leglab.params import Params

MODEL_DIR = Path(__file__).resolve().parents[1] / "models"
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
    "hip": (1.0, 0.0, 0.0),
    "knee": (1.0, 1.0, 0.0),
    "ankle": (0.0, 1.0, 1.0),
    "crank": (0.0, 1.0, 0.0),
    "coupler": (1.0, 1.0, 0.0),
}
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
    for key in ("timestep", "kp", "kv", "crank_length", "toe_radius"):
        if not p.sim[key] > 0:
            raise ConfigError(f"sim.{key} = {p.sim[key]}: out of range; allowed: {key} > 0")
    if p.sim.crank_length >= p.leg.l2:
        raise ConfigError(f"sim.crank_length = {p.sim.crank_length}: allowed: 0 < crank_length < l2 = {p.leg.l2} m")
    return ground


def build_spec(p: Params, ground: str | None = None) -> mujoco.MjSpec:
    """models/scene.xml with every number of ``p`` written in (see models/README.md).

    ``ground``: "pinned" (toe pinned to the ground point by a connect equality), "contact"
    (toe sphere on the floor, friction plan.mu_s) or "free" (neither); default ``p.sim.ground``.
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
    spec.body("rack").pos = [0.0, 0.0, r_toe + leg.l1 + leg.l2 + leg.l3]
    spec.body("rack").mass = leg.m
    spec.site("ground").pos = [0.0, 0.0, r_toe]
    for i, name in enumerate(("thigh", "shank", "foot"), start=1):
        body = spec.body(name)
        body.mass = leg[f"m{i}"]
        body.ipos = [0.0, 0.0, -leg[f"ls{i}"]]
        body.inertia = [max(leg[f"J{i}"], _MIN_INERTIA)] * 3
    spec.body("shank").pos = [0.0, 0.0, -leg.l1]
    spec.body("foot").pos = [0.0, 0.0, -leg.l2]
    spec.geom("thigh").fromto = [0, 0, 0, 0, 0, -leg.l1]
    spec.geom("shank").fromto = [0, 0, 0, 0, 0, -leg.l2]
    spec.geom("foot").fromto = [0, 0, l30, 0, 0, -leg.l3]
    spec.site("toe").pos = [0.0, 0.0, -leg.l3]
    spec.site("T").pos = [0.0, 0.0, -(leg.l1 - l30)]
    spec.site("H").pos = [0.0, 0.0, l30]
    spec.site("D").pos = [0.0, 0.0, r_crank]

    toe = spec.geom("toe")
    toe.pos = [0.0, 0.0, -leg.l3]
    toe.size = [r_toe, 0.0, 0.0]
    for geom in (toe, spec.geom("floor")):
        geom.friction = [p.plan.mu_s, 0.0, 0.0]
        geom.solref = [sim.contact_solref, 1.0]
        geom.solimp = _solimp(sim.contact_solimp)
    for name in ("pin", "loop"):
        spec.equality(name).solref = [sim.eq_solref, 1.0]
        spec.equality(name).solimp = _solimp(sim.eq_solimp)
    toe.contype = 1 if ground == "contact" else 0  # the only geom that collides
    if ground != "pinned":
        spec.delete(spec.equality("pin"))

    for name in ("motor1", "motor2"):
        act = spec.actuator(name)
        act.gainprm[0] = sim.kp
        act.biasprm[:3] = [0.0, -sim.kp, -sim.kv]
    spring = spec.actuator("spring")
    if p.spring.law == "torsional":
        spring.target, spring.gainprm[:3] = "deflection", [0.0, -(l30**2), 0.0]
    else:
        spring.target, spring.gainprm[:3] = "linear_spring", [leg.l2, -1.0, 0.0]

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
    """Keyframe "stance": q = (phi10, phi2(0), phi10) (phi = 0) with the toe on the ground point."""
    model = spec.compile()
    q0 = np.array([np.deg2rad(p.plan.phi10_deg), np.deg2rad(p.plan.phi2_coeffs_deg[-1]), 0.0])
    q0[2] = q0[0]
    data = mujoco.MjData(model)
    set_state(model, data, q0, np.zeros(3))
    spec.key("stance").qpos = data.qpos.copy()


def build_model(p: Params, ground: str | None = None) -> mujoco.MjModel:
    """The compiled model of :func:`build_spec`."""
    return build_spec(p, ground).compile()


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
    pin: int  # equality id, -1 if absent
    loop: int
    fourbar: bool

    @classmethod
    def of(cls, model: mujoco.MjModel) -> "Index":
        names = [model.joint(i).name for i in range(model.njnt)]
        qpos = {n: int(model.jnt_qposadr[i]) for i, n in enumerate(names)}
        dof = {n: int(model.jnt_dofadr[i]) for i, n in enumerate(names)}
        eq = {model.equality(i).name: i for i in range(model.neq)}
        sites = {model.site(i).name: i for i in range(model.nsite)}
        return cls(
            qpos=qpos, dof=dof, hinges=tuple(n for n in _MAP if n in qpos),
            motor1=model.actuator("motor1").id, motor2=model.actuator("motor2").id,
            spring=model.actuator("spring").id, site=sites,
            pin=eq.get("pin", -1), loop=eq.get("loop", -1), fourbar="crank" in qpos,
        )

    def hinge_map(self) -> np.ndarray:
        """(n_hinges, 3): hinge angles = hinge_map @ q."""
        return np.array([_MAP[n] for n in self.hinges])


def q_of_qpos(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """(phi1, phi2, phi3) [rad] of a qpos (or of qpos rows, shape (N, nq) -> (3, N))."""
    idx = Index.of(model)
    qpos = np.asarray(qpos)
    hip, knee, ankle = (qpos[..., idx.qpos[n]] for n in ("hip", "knee", "ankle"))
    return np.array([hip, knee - hip, ankle - knee + hip])


def qd_of_qvel(model: mujoco.MjModel, qvel: np.ndarray) -> np.ndarray:
    """(phi1', phi2', phi3') of a qvel (or qacc: the map is linear and constant)."""
    idx = Index.of(model)
    qvel = np.asarray(qvel)
    hip, knee, ankle = (qvel[..., idx.dof[n]] for n in ("hip", "knee", "ankle"))
    return np.array([hip, knee - hip, ankle - knee + hip])


def hip_of_data(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
    """Hip position (x, z) relative to the ground point [m] and velocity (dx, dz) [m/s]."""
    idx = Index.of(model)
    pos = data.site_xpos[idx.site["hip"]] - data.site_xpos[idx.site["ground"]]
    vel = data.qvel[[idx.dof["rack_x"], idx.dof["rack_z"]]]
    return pos[[0, 2]], vel.copy()


def coordinate_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Jq = d(qpos)/dq, shape (nv, 3), at data.qpos (kinematics must be current).

    Hinge rows are the constant map; slide rows keep the toe site still: -J_toe(x, z) @ hinges.
    """
    idx = Index.of(model)
    jq = np.zeros((model.nv, 3))
    tmap = idx.hinge_map()
    for name, row in zip(idx.hinges, tmap):
        jq[idx.dof[name]] = row
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jac, None, idx.site["toe"])
    hinge_dofs = [idx.dof[n] for n in idx.hinges]
    slide = -jac[[0, 2]][:, hinge_dofs] @ tmap
    jq[idx.dof["rack_x"]], jq[idx.dof["rack_z"]] = slide
    return jq


def set_state(
    model: mujoco.MjModel, data: mujoco.MjData, q, qd, qdd=None
) -> np.ndarray:
    """Set qpos, qvel (and qacc if qdd is given) from q, q', q'' with the toe at rest on the ground
    point; returns Jq. Runs MuJoCo's kinematics (mj_kinematics, mj_comPos, mj_comVel)."""
    idx = Index.of(model)
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    tmap = idx.hinge_map()
    data.qpos[:] = 0.0
    for name, row in zip(idx.hinges, tmap):
        data.qpos[idx.qpos[name]] = row @ q
    mujoco.mj_kinematics(model, data)
    offset = data.site_xpos[idx.site["ground"]] - data.site_xpos[idx.site["toe"]]
    data.qpos[idx.qpos["rack_x"]], data.qpos[idx.qpos["rack_z"]] = offset[0], offset[2]
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    jq = coordinate_jacobian(model, data)
    data.qvel[:] = jq @ qd
    if qdd is not None:
        mujoco.mj_comVel(model, data)
        jdot = np.zeros((3, model.nv))
        mujoco.mj_jacDot(model, data, jdot, None, data.site_xpos[idx.site["toe"]], model.site_bodyid[idx.site["toe"]])
        acc = jq @ np.asarray(qdd, float)
        # The toe stays put: J_toe qacc + J_toe' qvel = 0; the slides' J_toe block is identity.
        bias = jdot[[0, 2]] @ data.qvel
        acc[idx.dof["rack_x"]] -= bias[0]
        acc[idx.dof["rack_z"]] -= bias[1]
        data.qacc[:] = acc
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


def _stiffness(solref: np.ndarray, solimp: np.ndarray, timestep: float) -> float:
    """MuJoCo's reference stiffness times impedance, k imp [1/s^2], for a residual near zero."""
    tc = max(solref[0], 2 * timestep)  # refsafe
    return solimp[0] / (solimp[1] ** 2 * tc**2 * solref[1] ** 2)


def preload_constraints(model: mujoco.MjModel, data: mujoco.MjData, n_iter: int = 6) -> np.ndarray:
    """Start the soft pin, loop and toe contact at their quasi-static deflection.

    MuJoCo's constraints impose J qacc = aref = -b J qvel - k imp r: they leave out J' qvel
    (the centripetal term) and leak (1 - d) of the unconstrained acceleration. Started at r = 0,
    a soft constraint therefore rings for a few time constants (and the servos with it) until
    k imp r = J qacc + J' qvel. This moves the rack slides (pin, contact: the toe's height) and
    the knee and coupler (loop) by that r (micrometres; ctrl must be set) so that the run starts
    settled, the toe velocity staying zero. Returns the final residuals [m] (x, z per equality,
    then the toe height change for contact).
    """
    idx = Index.of(model)
    eqs = [e for e in (idx.pin, idx.loop) if e >= 0]
    toe_geom = model.geom("toe").id
    contact = idx.pin < 0 and model.geom_contype[toe_geom] != 0
    if not eqs and not contact:
        return np.zeros(0)
    free = ["rack_x", "rack_z"] + (["knee", "coupler"] if idx.loop >= 0 else [])
    free_dof = [idx.dof[n] for n in free]
    hinge_dof = [i for i in range(model.nv) if i not in (idx.dof["rack_x"], idx.dof["rack_z"])]
    toe_site = idx.site["toe"]
    jac, jdot = np.zeros((2, 3, model.nv)), np.zeros((2, 3, model.nv))
    dz_total = 0.0
    for _ in range(n_iter):
        mujoco.mj_forward(model, data)
        rows, dr = [], []
        pairs = [(e, model.eq_obj1id[e], model.eq_obj2id[e]) for e in eqs]
        for e, s1, s2 in pairs:
            for j, site in enumerate((s1, s2)):
                mujoco.mj_jacSite(model, data, jac[j], None, site)
                mujoco.mj_jacDot(model, data, jdot[j], None, data.site_xpos[site], model.site_bodyid[site])
            jr, jd = (jac[0] - jac[1])[[0, 2]], (jdot[0] - jdot[1])[[0, 2]]
            k = _stiffness(model.eq_solref[e], model.eq_solimp[e], model.opt.timestep)
            rows.append(jr[:, free_dof])
            dr.append((jr @ data.qacc + jd @ data.qvel) / k)
        if contact:  # the sphere rolls on the plane: its centre's height is what is held
            mujoco.mj_jacSite(model, data, jac[0], None, toe_site)
            mujoco.mj_jacDot(model, data, jdot[0], None, data.site_xpos[toe_site], model.site_bodyid[toe_site])
            k = _stiffness(model.geom_solref[toe_geom], model.geom_solimp[toe_geom], model.opt.timestep)
            rows.append(jac[0][[2]][:, free_dof])
            dr.append(np.atleast_1d(jac[0][2] @ data.qacc + jdot[0][2] @ data.qvel) / k)
            if data.ncon == 0:
                dr[-1] = dr[-1] * 0 - 1e-7  # not yet touching: press in
        dq = np.linalg.lstsq(np.vstack(rows), np.concatenate(dr), rcond=None)[0]
        for name, d in zip(free, dq):
            data.qpos[idx.qpos[name]] += d
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jac[0], None, toe_site)
        toe_v = jac[0][[0, 2]][:, hinge_dof] @ data.qvel[hinge_dof]
        data.qvel[idx.dof["rack_x"]], data.qvel[idx.dof["rack_z"]] = -toe_v  # toe still at rest
    res = [(data.site_xpos[s1] - data.site_xpos[s2])[[0, 2]] for _, s1, s2 in pairs]
    if contact:
        res.append(np.atleast_1d(data.site_xpos[toe_site, 2] - data.site_xpos[idx.site["ground"], 2]))
    return np.concatenate(res)
