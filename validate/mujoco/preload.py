"""The soft constraints' quasi-static preload, for many states at once (one ``mujoco.batch.Batch``).

MuJoCo's soft constraints impose J qacc = aref = -b J qvel - k imp r, and leak (1 - d) of the
unconstrained acceleration (large for the light crank and the rack's rotation). Started at
r = 0 they ring for a few time constants, and the servos with them, until k imp r = J qacc.
:func:`preload` moves the toe slides (pin, contact height), the knee and coupler (loop) and the
toe hinge (level) by that r (micrometres and microradians; velocities kept): a fixed-point
iteration r <- J qacc / (k imp), solved for the free coordinates by least squares (minimum norm)
each time. Every point is its own simulation of the batch and its own small system, so a point's
result does not depend on the others (:func:`preload_constraints`, for one MjData, runs this on a
batch of one).
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import batch as mj_batch

from leglab.errors import SimulationError
from validate.mujoco import model as mm


def _stiffness(solref: np.ndarray, solimp: np.ndarray, timestep: float) -> float:
    """MuJoCo's reference stiffness times impedance, k imp [1/s^2], for a residual near zero."""
    tc = max(solref[0], 2 * timestep)  # refsafe
    return solimp[0] / (solimp[1] ** 2 * tc**2 * solref[1] ** 2)


def _jacobian_rows(model: mujoco.MjModel, idx: mm.Index, name: str) -> np.ndarray:
    """(1, nv) Jacobian of a constraint linear in qpos (pin_x, pin_z on the toe slides; level)."""
    jr = np.zeros((1, model.nv))
    if name == "level":
        jr[0] = mm.fixed_tendon_row(model, model.tendon("rack_angle").id)
    else:
        jr[0, idx.dof["toe_" + name[-1]]] = 1.0
    return jr


def preload(model: mujoco.MjModel, b: mj_batch.Batch, n_iter: int = 6, ground: bool = True) -> np.ndarray:
    """Preload every simulation of ``b`` (its qpos moved, then mj_forward); returns the residuals
    (nsim, nres) of the last iteration: pin x, z [m]; level [rad]; loop x, z [m]; contact: the
    toe's height [m]. ``b`` holds the states with ctrl set. ``ground`` False: the toe is not on the
    ground (a start in flight or at a landing's first touch), so it is not pressed in; the loop and
    the level are preloaded as ever."""
    idx = mm.Index.of(model)
    eq = idx.equality
    toe_geom, toe_z = model.geom("toe").id, model.joint("toe_z").id
    slides = "pin_x" not in eq and bool(model.jnt_limited[toe_z])  # the toe_z limit is the floor
    contact = ground and (slides or ("pin_x" not in eq and model.geom_contype[toe_geom] != 0))
    if slides and (int(model.jnt_limited.sum()) != 1 or model.ntendon and model.tendon_limited.any()):
        # the batch reports the count of limit rows (nl), not which joint they belong to
        raise SimulationError("preload: the slides ground's toe_z limit must be the model's only joint or tendon limit")
    free = ["toe_x", "toe_z", "toe"] + (["knee", "coupler"] if "loop" in eq else [])
    free_dof = [idx.dof[n] for n in free]
    free_qpos = [idx.qpos[n] for n in free]
    qpos, qacc = b.bind("qpos"), b.bind("qacc")
    site_xpos = b.bind("site_xpos")
    ten_length = b.bind("ten_length") if model.ntendon else None
    touching_count = b.bind("nl" if slides else "ncon") if contact else None
    const = {name: (_jacobian_rows(model, idx, name),
                    _stiffness(model.eq_solref[eq[name]], model.eq_solimp[eq[name]], model.opt.timestep))
             for name in ("pin_x", "pin_z", "level") if name in eq}
    if "loop" in eq:
        e = eq["loop"]
        k_loop = _stiffness(model.eq_solref[e], model.eq_solimp[e], model.opt.timestep)
        loop_sites = (int(model.eq_obj1id[e]), int(model.eq_obj2id[e]))
    if contact:
        if slides:
            k_contact = _stiffness(model.jnt_solref[toe_z], model.jnt_solimp[toe_z], model.opt.timestep)
        else:
            k_contact = _stiffness(model.geom_solref[toe_geom], model.geom_solimp[toe_geom], model.opt.timestep)
        jr_contact = np.zeros((1, model.nv))
        jr_contact[0, idx.dof["toe_z"]] = 1.0
    n = b.nsim
    residual: list[np.ndarray] = []
    for _ in range(n_iter):
        b.forward()
        rows, dr, residual = [], [], []
        for name in ("pin_x", "pin_z", "level", "loop"):
            if name not in eq:
                continue
            if name == "loop":
                jac = [b.jac(int(model.site_bodyid[s]), site_xpos[:, s])[0] for s in loop_sites]
                jr = (jac[0] - jac[1])[:, [0, 2]]  # (n, 2, nv)
                residual.append((site_xpos[:, loop_sites[0]] - site_xpos[:, loop_sites[1]])[:, [0, 2]])
                k = k_loop
            else:  # linear in qpos: J constant, J' = 0
                jr1, k = const[name]
                jr = np.broadcast_to(jr1, (n, 1, model.nv))
                if name == "level":
                    residual.append(ten_length[:, [model.tendon("rack_angle").id]].copy())
                else:
                    residual.append(qpos[:, [idx.qpos["toe_" + name[-1]]]].copy())
            rows.append(jr[:, :, free_dof])
            dr.append((jr @ qacc[:, :, None])[:, :, 0] / k)
        if contact:
            touching = touching_count > 0
            jr = np.broadcast_to(jr_contact, (n, 1, model.nv))
            rows.append(jr[:, :, free_dof])
            # not yet touching: press in; else the quasi-static penetration
            dr.append(np.where(touching[:, None], (jr @ qacc[:, :, None])[:, :, 0] / k_contact, -1e-7))
            residual.append(qpos[:, [idx.qpos["toe_z"]]].copy())
        if not rows:
            break
        a, rhs = np.concatenate(rows, axis=1), np.concatenate(dr, axis=1)
        # minimum-norm least squares per point (np.linalg.lstsq's solution, batched through the SVD)
        dq = (np.linalg.pinv(a, rcond=np.finfo(float).eps * max(a.shape[1:])) @ rhs[:, :, None])[:, :, 0]
        qpos[:, free_qpos] += dq
    b.forward()
    return np.concatenate(residual, axis=1) if residual else np.zeros((n, 0))


def preload_constraints(model: mujoco.MjModel, data: mujoco.MjData, n_iter: int = 6, ground: bool = True) -> np.ndarray:
    """Start the soft constraints of one MjData at their quasi-static deflection; returns the residuals.

    :func:`preload` on this one state, through a batch of one so that it is the very computation
    the batch replay runs per point. Moves the toe slides, the knee and coupler and the toe hinge
    by micrometres and microradians (ctrl must be set), velocities kept; leaves ``data``
    forwarded. Residuals: pin x, z [m]; level [rad]; loop x, z [m]; contact: the toe's height
    change [m]. ``ground``: as :func:`preload`'s.
    """
    b = mj_batch.Batch(model, 1, nthread=1)
    mujoco.mj_getState(model, data, b.state[0], mujoco.mjtState.mjSTATE_INTEGRATION)
    residual = preload(model, b, n_iter, ground)[0]
    mujoco.mj_setState(model, data, b.state[0], mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(model, data)
    return residual
