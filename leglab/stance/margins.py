"""Eq. 10 as normalised slacks (margins), and the planner over many different stances at once.

Margins (positive = the predicate holds with room to spare; each dimensionless):

    friction          mu_s - max |Ff| / Fn
    height_return     (10 mm - |z(te) - z(0)|) / 10 mm
    normal_force      min Fn / (M_tot g)                  (body weight)
    forward_velocity  min dx / DX_SCALE
    margin            the smallest of the four; ``binding`` names it

A stance whose stiffness k(t) is not positive everywhere is realizable by no spring: its
margin is additionally capped by min k / max |k| (< 0) and ``k_positive`` binds. Where Fn <= 0
the friction ratio is infinite; margins are floored at MARGIN_FLOOR so that a search can still
rank such stances (the floor is a reporting convention, never a pass).

:func:`plan_many` plans G stances that differ in any of (phi10, dphi10, Td, te, s, phi_m, phi0,
dphi0, Eq. 11's coefficients) in one vectorized RK45 (:mod:`leglab.stance.ode`, each stance its own steps,
so a stance's plan does not depend on the batch it is in): the phi1 ODE of Eq. 8 is integrated in
the normalised time tau = t / te in [0, 1], then :func:`leglab.stance.planner.assemble` (per-stance plan
values) does the rest.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.errors import PlanError
from leglab.model.params import Params
from leglab.stance import eq10, ode, planner
from leglab.stance.planner import Stance

PREDICATES = ("friction", "height_return", "normal_force", "forward_velocity")
# m/s: forward-velocity scale, a tenth of the default plan's mean hip speed (0.97 m/s:
# x(te) - x(0) = 0.194 m over te = 0.2 s), so a margin of 1 means min dx = 0.1 m/s.
DX_SCALE = 0.1
MARGIN_FLOOR = -10.0
# N/m: Sec. 4.3's stiffness ranges (27.24-30.24 and 27.47-30.65 kN/m), their union: the VSA
# the paper discusses (objective stiffness_range).
VSA_RANGE = (27.24e3, 30.65e3)


def margins_arrays(t, dx, z, Ff, Fn, mu_s, weight: float) -> dict[str, np.ndarray]:
    """Per-predicate margins (...,) of Eq. 10 from signals (..., N), and ``{name}_t``: when each
    predicate is tightest [s] (t (N,) or (..., N)); mu_s a scalar or (...,)."""
    dx, z, Fn = (np.asarray(a, float) for a in (dx, z, Fn))
    t = np.broadcast_to(np.asarray(t, float), dx.shape)
    ratio = eq10.friction_ratio(Ff, Fn)
    with np.errstate(invalid="ignore"):
        out = {
            "friction": np.asarray(mu_s, float) - ratio.max(axis=-1),
            "height_return": (eq10.HEIGHT_LIMIT - np.abs(z[..., -1] - z[..., 0])) / eq10.HEIGHT_LIMIT,
            "normal_force": Fn.min(axis=-1) / weight,
            "forward_velocity": dx.min(axis=-1) / DX_SCALE,
        }
    out = {k: np.clip(np.nan_to_num(v, nan=MARGIN_FLOOR, neginf=MARGIN_FLOOR), MARGIN_FLOOR, None) for k, v in out.items()}
    at = lambda i: np.take_along_axis(t, np.asarray(i)[..., None], axis=-1)[..., 0]  # noqa: E731
    with np.errstate(invalid="ignore"):
        out.update({"friction_t": at(np.argmax(np.nan_to_num(ratio, nan=np.inf), axis=-1)), "height_return_t": t[..., -1],
                    "normal_force_t": at(np.argmin(Fn, axis=-1)), "forward_velocity_t": at(np.argmin(dx, axis=-1))})
    return out


def combine(margins: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(margin, binding, binding_t): the smallest margin, its predicate and when it is tightest."""
    stack = np.stack([np.asarray(margins[n], float) for n in PREDICATES])
    i = np.argmin(stack, axis=0)
    times = np.stack([np.asarray(margins[f"{n}_t"], float) for n in PREDICATES])
    return stack.min(axis=0), np.array(PREDICATES)[i], np.take_along_axis(times, i[None], axis=0)[0]


def stance_metrics(p: Params, stance: Stance, mu_s, k_scale=1.0) -> dict[str, np.ndarray]:
    """Margins, binding and the objectives' quantities of planned stances (arrays (G,) or ())."""
    weight = p.body_weight
    m = margins_arrays(stance.t, stance.dx, stance.z, stance.Ff, stance.Fn, mu_s, weight)
    margin, binding, binding_t = combine(m)
    k = np.asarray(stance.k) * np.asarray(k_scale, float)[..., None] if np.ndim(k_scale) else np.asarray(stance.k) * k_scale
    k_min, k_max = k.min(axis=-1), k.max(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        k_ok = np.isfinite(k).all(axis=-1) & (k_min > 0)
        k_margin = np.where(k_ok, np.inf, np.clip(np.nan_to_num(k_min / np.abs(k).max(axis=-1), nan=-1.0), -1.0, 0.0) - 1e-12)
    binding = np.where(k_margin < margin, "k_positive", binding)
    margin = np.minimum(margin, k_margin)
    t = np.broadcast_to(stance.t, np.shape(stance.phi))
    dt = np.diff(t, axis=-1)
    power = np.abs(stance.tau1 * stance.qd[0]) + np.abs(stance.tau2 * stance.qd[1])
    work = np.sum(0.5 * (power[..., 1:] + power[..., :-1]) * dt, axis=-1)  # trapezoid [J]
    lo, hi = VSA_RANGE
    excess = np.maximum(np.maximum(lo - k_min, k_max - hi), 0.0) / (hi - lo)
    return {**{f"margin_{n}": m[n] for n in PREDICATES}, "margin": margin, "binding": binding, "binding_t": binding_t,
            "k_positive": k_ok, "k_min": k_min, "k_max": k_max,
            "peak_torque": np.maximum(np.abs(stance.tau1).max(axis=-1), np.abs(stance.tau2).max(axis=-1)),
            "motor_work": work, "stiffness_excess": excess}


def _vector_values(values: dict[str, Any]) -> dict[str, Any]:
    """(G,) per-stance values -> the (G, 1) shapes assemble broadcasts over time."""
    out = {k: np.asarray(v, float)[:, None] for k, v in values.items() if k != "coeffs_deg"}
    out["coeffs_deg"] = np.asarray(values["coeffs_deg"], float)[:, :, None]
    return out


def _integrate(p: Params, phi10, dphi10, v: dict[str, Any], tau: np.ndarray, rtol: float, atol: float):
    """phi1, phi1' (G, N) at t = tau te: Eq. 8's phi1 ODE for G stances, in normalised time, each
    stance with its own RK45 steps (:mod:`leglab.stance.ode`: its result does not depend on the batch)."""
    vib = planner.vibration(p, {k: np.asarray(x, float) for k, x in v.items()})
    vib = {k: np.broadcast_to(np.asarray(vib[k], float), phi10.shape) for k in ("F0", "omega", "phi_m")}
    te, coeffs = np.asarray(v["te"], float), np.asarray(v["coeffs_deg"], float)
    per = {k: np.broadcast_to(np.asarray(v[k], float), phi10.shape) for k in ("Td", "s", "phi0", "dphi0")}

    def rhs(s: np.ndarray, y: np.ndarray, i: np.ndarray) -> np.ndarray:
        """d(phi1, phi1')/dtau = te (phi1', phi1'') for the active stances i, each at its own t = tau te."""
        vi = {k: x[i] for k, x in per.items()}
        vi["coeffs_deg"] = coeffs[:, i]
        return te[i] * planner.phi1_rhs(p, s * te[i], y, {k: x[i] for k, x in vib.items()}, vi)

    with np.errstate(all="ignore"):
        res = ode.solve(rhs, 1.0, np.stack([phi10, dphi10]), tau, rtol, atol, planner.MAX_RHS_CALLS, indexed=True)
    bad = res.failed != ""
    if bad.any():
        raise PlanError(f"phi1 ODE (RK45) failed for {int(bad.sum())} of {phi10.size} stances: {res.failed[bad][0]}")
    return res.y[0], res.y[1]


def plan_many(p: Params, values: dict[str, Any], n_t: int, rtol: float = 1e-9, atol: float = 1e-11) -> Stance:
    """Plan G different stances (formulation, leg, spring law from ``p``).

    Args:
        values: per-stance arrays (G,): phi10 [rad], dphi10 [rad/s] and the keys of
            :func:`leglab.stance.planner.plan_values` (coeffs_deg (D, G)).
        n_t: samples over each stance's own [0, te] (t is (G, n_t)).
    """
    tau = np.linspace(0.0, 1.0, n_t)
    phi10, dphi10 = np.asarray(values["phi10"], float), np.asarray(values["dphi10"], float)
    plan_keys = {k: values[k] for k in ("Td", "te", "s", "phi_m", "phi0", "dphi0", "coeffs_deg")}
    p1, p1d = _integrate(p, phi10, dphi10, plan_keys, tau, rtol, atol)
    parts = []
    for i in range(0, phi10.size, planner.ASSEMBLE_SLICE):
        sl = slice(i, i + planner.ASSEMBLE_SLICE)
        v = _vector_values({k: (x[:, sl] if k == "coeffs_deg" else np.asarray(x)[sl]) for k, x in plan_keys.items()})
        with np.errstate(all="ignore"):
            parts.append(planner.assemble(p, v["te"] * tau, p1[sl], p1d[sl], diagnostics=False, values=v))
    t = np.concatenate([s.t for s in parts], axis=0)  # each stance its own times
    return planner.concat(parts, t=t, meta={"formulation": parts[0].meta["formulation"]})
