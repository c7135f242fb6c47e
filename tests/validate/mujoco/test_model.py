"""The MJCF leg: it compiles, steps without warnings, and carries every number of the parameter set."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from leglab.errors import ConfigError
from leglab.model.params import default_params, load_params
from validate.mujoco import model as mm

SCENES = sorted(mm.MODEL_DIR.glob("scene*.xml"))


def _step(model: mujoco.MjModel, data: mujoco.MjData, seconds: float) -> None:
    for _ in range(int(round(seconds / model.opt.timestep))):
        mujoco.mj_step(model, data)
    assert [w.number for w in data.warning] == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos))


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.name)
def test_scene_files_step_one_second_without_warnings(path: Path) -> None:
    model = mujoco.MjModel.from_xml_path(str(path))
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stance").id)
    data.ctrl[model.actuator("motor1").id] = data.qpos[model.joint("hip").qposadr[0]]
    data.ctrl[model.actuator("motor2").id] = data.qpos[model.joint("crank").qposadr[0]]
    data.ctrl[model.actuator("spring").id] = 2e4
    _step(model, data, 1.0)


@pytest.mark.parametrize("ground", mm.BUILD_GROUNDS)
@pytest.mark.parametrize("sets", [(), ("spring.law=linear",), ("sim.link_mass=0",)], ids=str)
def test_built_variants_step_one_second_without_warnings(ground: str, sets: tuple[str, ...]) -> None:
    model = mm.build_model(load_params(sets=sets), ground)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stance").id)
    idx = mm.Index.of(model)
    q = mm.q_of_qpos(model, data.qpos)
    data.ctrl[[idx.motor1, idx.motor2, idx.spring]] = q[0], q[1], 2e4
    _step(model, data, 1.0)


def test_scene_xml_documents_the_default_parameter_set() -> None:
    static = mujoco.MjModel.from_xml_path(str(mm.SCENE_XML))
    built = mm.build_model(default_params(), "pinned")
    for field in ("body_mass", "body_pos", "body_ipos", "body_inertia", "site_pos", "jnt_axis",
                  "dof_armature", "actuator_gainprm", "actuator_biasprm", "eq_solref", "eq_solimp",
                  "geom_size", "geom_friction"):
        np.testing.assert_allclose(getattr(static, field), getattr(built, field), rtol=1e-6, atol=1e-9,
                                   err_msg=field)
    np.testing.assert_allclose(static.key("stance").qpos, built.key("stance").qpos, atol=1e-6)
    assert static.opt.timestep == built.opt.timestep and static.opt.integrator == built.opt.integrator


def test_compiled_model_carries_every_parameter() -> None:
    sets = ["leg.m=3.1", "leg.m1=0.2", "leg.m2=0.45", "leg.m3=0.09", "leg.l1=0.15", "leg.l2=0.18",
            "leg.l3=0.11", "leg.ls1=0.05", "leg.ls2=0.08", "leg.ls3=0.04", "leg.J1=1e-4", "leg.J2=2e-3",
            "leg.J3=3e-5", "leg.g=9.7", "spring.l30=0.04", "plan.mu_s=0.8", "sim.kp=1e4", "sim.kv=15",
            "sim.timestep=2e-4", "sim.crank_length=0.04", "sim.link_mass=2e-3", "sim.toe_radius=2e-3"]
    p = load_params(sets=sets)
    leg = p.leg
    model = mm.build_model(p, "contact")
    body = {n: model.body(n) for n in ("rack", "thigh", "shank", "foot", "crank", "coupler")}
    for i, name in enumerate(("thigh", "shank", "foot"), start=1):
        assert body[name].mass[0] == pytest.approx(leg[f"m{i}"])
        assert body[name].inertia[1] == pytest.approx(leg[f"J{i}"])
    assert body["rack"].mass[0] == pytest.approx(leg.m)
    # Lengths and COMs where they act: in the world, at a bent pose.
    data = mujoco.MjData(model)
    mm.set_state(model, data, np.array([0.6, 0.3, 0.5]), np.zeros(3))
    mujoco.mj_forward(model, data)
    x = {n: data.site(n).xpos for n in ("hip", "knee", "ankle", "toe", "T", "H", "D", "C", "ground")}
    dist = lambda a, b: float(np.linalg.norm(a - b))  # noqa: E731
    upper = {"thigh": x["hip"], "shank": x["knee"], "foot": x["ankle"]}
    lower = {"thigh": x["knee"], "shank": x["ankle"], "foot": x["toe"]}
    for i, name in enumerate(("thigh", "shank", "foot"), start=1):
        assert dist(upper[name], lower[name]) == pytest.approx(leg[f"l{i}"])
        com = data.body(name).xipos
        assert dist(com, upper[name]) == pytest.approx(leg[f"ls{i}"])
        assert dist(com, lower[name]) == pytest.approx(leg[f"l{i}"] - leg[f"ls{i}"])  # on the segment
    assert dist(data.body("rack").xipos, x["hip"]) == pytest.approx(0, abs=1e-15)
    assert dist(x["T"], x["knee"]) == pytest.approx(p.spring.l30)
    assert dist(x["T"], x["hip"]) == pytest.approx(leg.l1 - p.spring.l30)
    assert dist(x["H"], x["ankle"]) == pytest.approx(p.spring.l30)
    assert dist(x["H"], x["toe"]) == pytest.approx(leg.l3 + p.spring.l30)
    assert dist(x["D"], x["knee"]) == pytest.approx(p.sim.crank_length)
    assert dist(data.body("coupler").xpos, x["hip"]) == pytest.approx(p.sim.crank_length)
    assert dist(x["C"], x["D"]) == pytest.approx(0, abs=1e-15)
    assert x["ground"][2] == pytest.approx(2e-3) and x["toe"][2] == pytest.approx(2e-3)
    assert body["crank"].mass[0] == body["coupler"].mass[0] == pytest.approx(2e-3)
    np.testing.assert_allclose(model.opt.gravity, [0, 0, -9.7])
    assert model.opt.timestep == pytest.approx(2e-4)
    assert model.geom("toe").friction[0] == pytest.approx(0.8)
    assert model.geom("toe").size[0] == pytest.approx(2e-3)
    # contact (slides model, the default): the pins are gone, the toe geom does not collide, the
    # floor is the toe_z slide's lower limit and mu bounds the toe_x slide's friction
    assert model.geom("toe").contype[0] == 0 and model.neq == 2
    assert model.jnt_limited[model.joint("toe_z").id] and model.jnt_range[model.joint("toe_z").id][0] == 0.0
    assert model.dof_frictionloss[model.joint("toe_x").id] == pytest.approx(0.8 * p.total_mass * 9.7)
    geom = mm.build_model(p.replace(sim={"contact_model": "geom"}), "contact")
    assert geom.geom("toe").contype[0] == 1 and geom.neq == 2 and not geom.jnt_limited.any()
    motor = model.actuator("motor1")
    np.testing.assert_allclose(motor.gainprm[0], 1e4)
    np.testing.assert_allclose(motor.biasprm[:3], [0, -1e4, -15])
    np.testing.assert_allclose(model.actuator("spring").gainprm[:3], [0, -0.04**2, 0])
    # Total mass: Table I plus the two links.
    assert mujoco.mj_getTotalmass(model) == pytest.approx(p.total_mass + 4e-3)


def test_variants_topology() -> None:
    p = default_params()
    pinned, free = mm.build_model(p, "pinned"), mm.build_model(p, "free")
    assert {pinned.equality(i).name for i in range(pinned.neq)} == {"pin_x", "pin_z", "level", "loop"}
    assert {free.equality(i).name for i in range(free.neq)} == {"level", "loop"}
    assert [pinned.joint(i).name for i in range(pinned.njnt)] == [
        "toe_x", "toe_z", "toe", "ankle", "knee", "hip", "crank", "coupler"]
    bare = mm.build_model(p.replace(sim={"link_mass": 0.0}), "pinned")
    assert bare.nq == 6 and bare.neq == 3
    assert bare.actuator("motor2").trntype[0] == mujoco.mjtTrn.mjTRN_TENDON
    linear = mm.build_model(p.replace(spring={"law": "linear"}))
    assert linear.tendon(linear.actuator("spring").trnid[0]).name == "linear_spring"
    np.testing.assert_allclose(linear.actuator("spring").gainprm[:3], [p.leg.l2, -1, 0])


def test_only_the_toe_collides() -> None:
    model = mm.build_model(default_params().replace(sim={"contact_model": "geom"}), "contact")
    colliding = [model.geom(i).name for i in range(model.ngeom) if model.geom_contype[i] or model.geom_conaffinity[i]]
    assert sorted(colliding) == ["floor", "toe"]
    assert model.geom("floor").contype[0] == 0  # floor-floor and floor-leg pairs impossible


def test_bad_settings_are_rejected_before_building() -> None:
    p = default_params()
    with pytest.raises(ConfigError, match="allowed: pinned, contact, free"):
        mm.build_model(p, "bogus")
    for item in ("sim.timestep=0", "sim.kp=-1", "sim.kv=0", "sim.ground=sand", "spring.law=cubic",
                 "sim.integrator=leapfrog"):
        with pytest.raises(ConfigError):
            load_params(sets=[item])
    with pytest.raises(ConfigError, match="crank_length"):
        mm.build_model(p.replace(sim={"crank_length": 0.5}))


def test_saved_xml_round_trips(tmp_path: Path) -> None:
    p = load_params(sets=["leg.m=2.7"])
    path = mm.save_xml(p, tmp_path / "leg_compiled.xml")
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.body("rack").mass[0] == pytest.approx(2.7)
    np.testing.assert_allclose(model.body_mass, mm.build_model(p).body_mass)


@pytest.mark.parametrize("link_mass", [0.0, 1e-3])
def test_state_map_round_trips_with_the_toe_at_rest(link_mass: float) -> None:
    model = mm.build_model(default_params().replace(sim={"link_mass": link_mass}), "free")
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q, qd = rng.uniform([0.2, 0.0, 0.2], [1.0, 1.2, 1.0]), rng.normal(size=3) * 4
        mm.set_state(model, data, q, qd)
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(mm.q_of_qpos(model, data.qpos), q, atol=1e-14)
        np.testing.assert_allclose(mm.qd_of_qvel(model, data.qvel), qd, atol=1e-13)
        np.testing.assert_allclose(data.site("toe").xpos, data.site("ground").xpos, atol=1e-15)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, model.site("toe").id, vel, 0)
        np.testing.assert_allclose(vel[3:], 0, atol=1e-13)  # toe at rest
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, model.body("rack").id, vel, 0)
        np.testing.assert_allclose(vel[:3], 0, atol=1e-13)  # rack does not rotate
        np.testing.assert_allclose(data.xquat[model.body("rack").id], [1, 0, 0, 0], atol=1e-15)
        if link_mass:
            np.testing.assert_allclose(data.site("C").xpos, data.site("D").xpos, atol=1e-15)  # loop closed
            assert data.qpos[model.joint("crank").qposadr[0]] == pytest.approx(q[1])  # crank = phi2


def test_stiffness_is_a_control_inside_rollout() -> None:
    """k is the spring actuator's ctrl, so mujoco.rollout runs a time-varying stiffness."""
    from mujoco import rollout

    p = default_params()
    model = mm.build_model(p, "pinned")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stance").id)
    idx = mm.Index.of(model)
    q = mm.q_of_qpos(model, data.qpos)
    nstep = 200
    ctrl = np.zeros((nstep, model.nu))
    ctrl[:, idx.motor1], ctrl[:, idx.motor2] = q[0], q[1]
    ctrl[:, idx.spring] = np.linspace(1e4, 4e4, nstep)  # k(t) [N/m]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    states, _ = rollout.rollout(model, data, state0, ctrl[None])
    mujoco.mj_setState(model, data, state0, spec)  # rollout used data as scratch
    for i in range(nstep):  # the same run stepped in Python
        data.ctrl[:] = ctrl[i]
        mujoco.mj_step(model, data)
    final = np.zeros_like(state0)
    mujoco.mj_getState(model, data, final, spec)
    np.testing.assert_allclose(states[0, -1], final, rtol=1e-9, atol=1e-9)
    ctrl[:, idx.spring] = 1e4
    softer, _ = rollout.rollout(model, data, state0, ctrl[None])
    assert np.abs(softer[0, -1] - states[0, -1]).max() > 1e-6  # k(t) changed the motion


def test_stance_keyframe_stands_for_two_seconds_from_its_own_controls() -> None:
    """The scene as a user opens it (keyframe "stance", nothing else set) stands for 2 s.

    Expected from the design: the servo targets are the keyframe's phi1, phi2 (docs/design.md sec. 2)
    and the ankle spring's k is the default plan's k(0) (leglab's planner, an independent route
    from the XML's number), so the hip stays up and no MuJoCo warning fires.
    """
    from leglab.stance.planner import plan_stance

    model = mujoco.MjModel.from_xml_path(str(mm.SCENE_XML))
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    data = mujoco.MjData(model)
    key = model.key("stance")
    mujoco.mj_resetDataKeyframe(model, data, key.id)
    q = mm.q_of_qpos(model, data.qpos)
    np.testing.assert_allclose(key.ctrl[[model.actuator("motor1").id, model.actuator("motor2").id]], q[:2], atol=1e-6)
    k0 = float(plan_stance(default_params()).k[0])
    assert key.ctrl[model.actuator("spring").id] == pytest.approx(k0, rel=1e-5)
    mujoco.mj_forward(model, data)
    hip_z0 = data.site("hip").xpos[2]
    _step(model, data, 2.0)
    assert data.site("hip").xpos[2] > 0.9 * hip_z0  # standing, not collapsed
    assert abs(mm.q_of_qpos(model, data.qpos)[2] - q[2]) < np.deg2rad(20)  # the ankle holds


def test_scene_has_a_side_camera_and_room_for_720p_renders() -> None:
    model = mujoco.MjModel.from_xml_path(str(mm.SCENE_XML))
    cam = model.camera("side")
    np.testing.assert_allclose(cam.mat0.reshape(3, 3)[:, 2], [0, -1, 0], atol=1e-9)  # looks along +y
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (1280, 720)
    colours = {tuple(np.round(model.mat_rgba[model.geom(g).matid[0]], 3)) for g in ("thigh", "shank", "foot", "crank")}
    assert len(colours) == 4  # every segment its own colour
