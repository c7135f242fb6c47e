"""Gaits at stated forward speeds: natural-parameter continuation of a fixed point of the stride map.

From a fixed point (:mod:`leglab.stride.gait`: theta = (plan.phi0_deg, plan.dphi0, swing time)) one
stance axis ``along`` (default plan.Td: k ~ 1 / (Td s)^2 and the push-off's speed both follow it) is
freed and the flight's forward speed v is held to a target, so each point solves five equations in
four unknowns z = (phi0_deg, dphi0, swing_s, along):

    F_theta(x0(theta)) - x0(theta) = 0  (4, scaled by leglab.stride.gait.SCALE),
    (v(z) - v_target) / (SPEED_SCALE_REL v_target) = 0,

by scipy.optimize.least_squares with central differences (absolute steps: the map's integration noise
drowns relative ones). The targets are reached in steps of at most :data:`STEP_MPS` from the start's
speed, each step's guess extrapolated through the two points before it (a secant predictor; from the
start, the curve's tangent dz/dv from the equations' Jacobian, by least squares); a step that
does not converge is halved, down to :data:`MIN_STEP_MPS`, and then the branch stops, naming the speed
it reached and why. Each gait's stability (the eigenvalues of dF/dx) and cost of transport follow.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import trapezoid
from scipy.optimize import least_squares

from leglab.errors import ConfigError, LeglabError
from leglab.model.params import Params
from leglab.stride import gait
from leglab.stride.stride import Reference, StrideRecord, stride

ALONG = "plan.Td"  # the stance axis freed by default
ALONG_KEYS = ("plan.phi10_deg", "plan.dphi10", "plan.Td", "plan.te", "plan.s", "plan.phi_m_deg")
STEP_MPS = 0.05  # [m/s] the largest speed step between continuation points
HALVINGS = 3  # a step that fails is halved this often before the branch stops
MIN_STEP_MPS = STEP_MPS / 2**HALVINGS  # [m/s] no step is shorter (but the last to a target): the branch cannot creep
SPEED_SCALE_REL = 0.01  # the speed equation's scale: 1 % of the target
ALONG_FD_REL = 1e-6  # the along-axis' difference step, relative to its value
MAX_NFEV = 12  # least_squares evaluations per continuation point
NEAR_TOL = 100.0  # a solve ending within this factor of the fixed-point tolerance gets MAX_NFEV more
SPEED_RANGE_MPS = (0.01, 5.0)  # targets outside this are refused before any work
MAX_STEPS = 20  # full steps a branch may take: a target farther than MAX_STEPS * STEP_MPS from the start is refused


@dataclass
class Point:
    """One gait of the family (SI; angles in rad unless named _deg)."""

    target_mps: float
    z: list[float]  # phi0_deg, dphi0 [rad/s], swing_s [s], the along-axis' value
    residual: float  # the scaled norm of all five equations
    periodic: bool
    speed_mps: float = float("nan")
    apex_z_m: float = float("nan")
    eigenvalues: list[complex] = field(default_factory=list)
    stable: bool | None = None
    cost_of_transport: float = float("nan")
    positive_work_J: float = float("nan")
    distance_m: float = float("nan")
    binding: list[str] = field(default_factory=list)


def params_at(p: Params, along: str, z) -> Params:
    """The parameter set at z: the along-axis at z[3], the touch-down state plan.phi0_deg, plan.dphi0 at
    z[0], z[1] (the swing, z[2], is the reference's)."""
    section, key = along.split(".")
    return gait.design_params(p.replace(**{section: {key: float(z[3])}}), z[:3])[0]


def planned_stride(p: Params, z) -> tuple[StrideRecord, Reference]:
    """The stride of the design z under its own planned reference (the family's default)."""
    return gait.one_stride(p, z[:3])


def residual(p: Params, along: str, z, target: float, stride_of=planned_stride) -> np.ndarray:
    """The five scaled equations at z; a stride that fails gives leglab.stride.gait's penalty.
    ``stride_of(params, z)``: the stride and reference of a design (another reference, e.g. a fixed spring)."""
    try:
        rec, ref = stride_of(params_at(p, along, z), z)
    except LeglabError:
        return np.full(5, gait.PENALTY)
    return equations(rec, ref, z, target)


def equations(rec: StrideRecord, ref: Reference, z, target: float) -> np.ndarray:
    """The five scaled equations of the stride ``rec`` run from z under ``ref``."""
    r = gait.error(rec, ref, z[:3]) / gait.SCALE
    return np.append(r, (rec.apex_dx_mps - target) / (SPEED_SCALE_REL * target))


def _jacobian(p: Params, along: str, z: np.ndarray, target: float, stride_of=planned_stride) -> np.ndarray:
    steps = np.append(gait.THETA_FD, ALONG_FD_REL * abs(z[3]))
    return gait.central_differences(lambda x: residual(p, along, x, target, stride_of), z, steps)


def tangent(jac: np.ndarray, target: float) -> np.ndarray:
    """dz/dv [per m/s] along the curve of gaits, from the equations' Jacobian (5 x 4) at a gait of
    speed ``target``: only the speed equation depends on the target, by -1 / (SPEED_SCALE_REL v)."""
    rhs = np.zeros(5)
    rhs[4] = 1.0 / (SPEED_SCALE_REL * target)
    return np.linalg.lstsq(jac, rhs, rcond=None)[0]


def solve_point(p: Params, along: str, z0, target: float, stride_of=planned_stride) -> tuple[np.ndarray, float]:
    """least_squares from z0 for the gait at ``target`` [m/s]: (z, scaled residual norm); ``stride_of``
    as :func:`residual`'s."""
    lo = [gait.RANGES["phi0_deg"][0], gait.RANGES["dphi0_radps"][0], gait.RANGES["swing_s"][0], 0.5 * z0[3]]
    hi = [gait.RANGES["phi0_deg"][1], gait.RANGES["dphi0_radps"][1], gait.RANGES["swing_s"][1], 1.5 * z0[3]]
    z0 = np.clip(np.asarray(z0, float), lo, hi)
    for _ in range(2):
        sol = least_squares(lambda z: residual(p, along, z, target, stride_of), z0,
                            jac=lambda z: _jacobian(p, along, z, target, stride_of),
                            bounds=(lo, hi), x_scale=[1.0, 1.0, 0.01, 0.01 * abs(z0[3])], xtol=1e-12, ftol=1e-12,
                            gtol=1e-12, max_nfev=MAX_NFEV)
        res = float(np.linalg.norm(sol.fun))
        # a solve that ran out of evaluations within NEAR_TOL of the tolerance goes on once (measured: the
        # named gait's family at 0.207 m/s stopped at 1.22e-6 against 1e-6 after 12 evaluations)
        if not gait.RESIDUAL_TOL <= res < NEAR_TOL * gait.RESIDUAL_TOL:
            break
        z0 = sol.x
    return sol.x, res


def branch(p: Params, along: str, z_start, v_start: float, targets: list[float],
           progress=None, path: list | None = None) -> list[Point]:
    """The gaits at ``targets`` (all on one side of v_start, nearest first), continued from the
    fixed point z_start whose speed is v_start [m/s]. A target the branch cannot reach, and those
    past it, get a Point with periodic False and the reason. ``path``: a list that gets every
    converged step's (speed, z)."""
    done: list[Point] = []
    z_prev = np.asarray(z_start, float)
    # measured on the named gait's family, two branches side by side: with the tangent at every point
    # the rising branch had reached 0.425 m/s after 293 s; with the secant it reached 0.6 m/s in 477 s
    slope = tangent(_jacobian(p, along, z_prev, v_start), v_start)
    v = v_start
    for target in targets:
        while v != target:
            step = float(np.clip(target - v, -STEP_MPS, STEP_MPS))
            while True:
                v_try = v + step
                z, res = solve_point(p, along, z_prev + slope * step, v_try)
                if res < gait.RESIDUAL_TOL or abs(step) <= MIN_STEP_MPS:
                    break
                step = float(np.sign(step) * max(abs(step) / 2, MIN_STEP_MPS))
            if res >= gait.RESIDUAL_TOL:
                why = (f"the continuation in {along} stopped at {v:.4g} m/s: the step to {v_try:.4g} m/s left a scaled "
                       f"residual {res:.3g}, halved down to {MIN_STEP_MPS:g} m/s ({_failure(p, along, z, v_try)})")
                done += [Point(target_mps=t, z=z.tolist(), residual=res, periodic=False, binding=[why])
                         for t in targets[len(done):]]
                return done
            v_new = v_try if abs(target - v_try) > 1e-12 else target
            slope = (z - z_prev) / (v_new - v)
            z_prev, v = z, v_new
            if path is not None:
                path.append((v, z.tolist()))
            if progress is not None:
                progress(v)
        done.append(describe(p, along, z_prev, target))
    return done


def _failure(p: Params, along: str, z, target: float) -> str:
    """Why the last try had no fixed point: its stride's failure, or the equation left largest."""
    try:
        gait.one_stride(params_at(p, along, z), z[:3])
    except LeglabError as exc:
        return f"the stride fails: {exc}"
    r = residual(p, along, z, target)
    names = gait.STATE + ("speed",)
    i = int(np.argmax(np.abs(r)))
    return f"no fixed point there in this axis; the largest scaled error is {names[i]}'s, {r[i]:.3g}"


def check_reach(v_start: float, speeds: list[float]) -> None:
    """ConfigError for a target farther than MAX_STEPS * STEP_MPS from the start's speed [m/s]."""
    reach = MAX_STEPS * STEP_MPS
    far = [v for v in speeds if abs(v - v_start) > reach]
    if far:
        raise ConfigError(f"--speeds: {far[0]:g} m/s: out of reach; allowed: within {reach:g} m/s of the start gait's "
                          f"{v_start:.4g} m/s ({MAX_STEPS} continuation steps of {STEP_MPS:g} m/s, about a minute each)")


def describe(p: Params, along: str, z, target: float) -> Point:
    """The fixed point at z: its residual, flight, stability and cost of transport."""
    z = np.asarray(z, float)
    q = params_at(p, along, z)
    cot = cost_of_transport(q, z[:3])
    r = equations(cot["record"], cot["reference"], z, target)
    pt = Point(target_mps=target, z=z.tolist(), residual=float(np.linalg.norm(r)),
               periodic=bool(np.linalg.norm(r) < gait.RESIDUAL_TOL))
    eig = np.linalg.eigvals(gait.jacobian(q, z[:3]))
    pt.eigenvalues = [complex(e) for e in eig]
    pt.stable = bool(np.all(np.abs(eig) < 1))
    pt.speed_mps, pt.apex_z_m = cot["speed_mps"], cot["apex_z_m"]
    pt.cost_of_transport, pt.positive_work_J, pt.distance_m = cot["cost_of_transport"], cot["positive_work_J"], cot["distance_m"]
    pt.binding = gait.constraints(q, cot["record"])
    return pt


def cost_of_transport(p: Params, theta) -> dict[str, Any]:
    """The motors' positive mechanical work over one stride, W+ = int sum_i max(tau_i phi_i', 0) dt
    [J], over m_tot g times the COM's forward travel from touch-down to touch-down [m] (the
    stiffness device's own work is not in the model and not counted)."""
    pd, swing = gait.design_params(p, theta)
    ref = Reference(pd, swing)
    rec = stride(pd, ref, 0.0, np.deg2rad(theta[0]), float(theta[1]), with_series=True)
    s = rec.traj["series"]
    power = np.sum(np.maximum(s["tau"] * s["speed"], 0.0), axis=1)
    work = float(trapezoid(power, s["t"]))
    distance = float(s["com"][-1, 0] - s["com"][0, 0])
    return {"positive_work_J": work, "distance_m": distance, "cost_of_transport": work / (p.body_weight * distance),
            "speed_mps": rec.apex_dx_mps, "apex_z_m": rec.apex_z_m, "record": rec, "reference": ref}


def check_targets(speeds: list[float]) -> None:
    """ConfigError for a target speed outside SPEED_RANGE_MPS (or not a number)."""
    lo, hi = SPEED_RANGE_MPS
    for v in speeds:
        if not (np.isfinite(v) and lo <= v <= hi):
            raise ConfigError(f"--speeds: {v:g} m/s: out of range; allowed: {lo:g} .. {hi:g} m/s")
    if len(set(speeds)) != len(speeds):
        raise ConfigError(f"--speeds = {speeds}: a speed given twice; allowed: distinct speeds")
