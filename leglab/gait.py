"""A periodic gait: the fixed point of the touch-down-to-touch-down stride map, and its stability.

The map (:func:`leglab.stride.stride_map`) acts on x = (phase [s], phi [rad], phi' [rad/s]) at a
touch-down, after the impact: the touch-down time relative to the reference's period start, and
the ankle's deflection and rate (the motors' state is the reference's, so x is the whole state).
The design unknowns theta = (plan.phi0_deg, plan.dphi0, swing time) make the plan start from the
touch-down state it will meet: the fixed point solves

    F_theta((0, phi0, dphi0)) = (0, phi0, dphi0)

(three equations, three unknowns) with scipy.optimize.least_squares within :data:`RANGES`. Its
stability: the eigenvalues of dF_theta/dx at the fixed point (theta held), by central differences
of the map (6 strides on one reference: the plan is made once). A best residual above
:data:`RESIDUAL_TOL` means no periodic gait in the ranges: the result then names the bound that is
active and the constraints the best point breaks.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from leglab.errors import LeglabError
from leglab.params import Params
from leglab.stride import Reference, StrideRecord, stride, stride_map

# theta's names, ranges (the search's bounds) and scales (of the residuals as well).
NAMES = ("phi0_deg", "dphi0_radps", "swing_s")
RANGES = {"phi0_deg": (-20.0, 20.0), "dphi0_radps": (-20.0, 20.0), "swing_s": (0.05, 0.6)}
_SCALE = np.array([1.0, 1.0, 0.01])  # deg, rad/s, s
RESIDUAL_TOL = 1e-6  # scaled residual norm that counts as a fixed point
_PENALTY = 1e3  # scaled residual of a design whose stride fails (no lift-off, no touch-down)
_FD = np.array([1e-6, 1e-5, 1e-5])  # central-difference steps in x: s, rad, rad/s


@dataclass
class Gait:
    """The search's outcome (SI; angles in rad unless named _deg)."""

    theta: dict[str, float]
    residual: float  # scaled norm at theta
    periodic: bool
    eigenvalues: list[complex] = field(default_factory=list)
    stable: bool | None = None
    record: StrideRecord | None = None
    binding: list[str] = field(default_factory=list)
    nfev: int = 0
    message: str = ""

    def fixed_point(self) -> dict[str, float]:
        """The map's state at the fixed point, named in SI, with the stride's apex values."""
        out = {"phase_s": 0.0, "phi_rad": float(np.deg2rad(self.theta["phi0_deg"])),
               "dphi_radps": self.theta["dphi0_radps"], "swing_s": self.theta["swing_s"]}
        if self.record is not None:
            out.update(apex_z_m=self.record.apex_z_m, apex_dx_mps=self.record.apex_dx_mps)
        return out


def design_params(p: Params, theta) -> tuple[Params, float]:
    """The parameter set with plan.phi0_deg, plan.dphi0 from theta, and the swing time [s]."""
    return p.replace(plan={"phi0_deg": float(theta[0]), "dphi0": float(theta[1])}), float(theta[2])


def one_stride(p: Params, theta) -> tuple[StrideRecord, Reference]:
    """The stride from the planned touch-down (phase 0, phi0, dphi0) under theta's reference."""
    pd, swing = design_params(p, theta)
    ref = Reference(pd, swing)
    return stride(pd, ref, 0.0, np.deg2rad(theta[0]), float(theta[1])), ref


def residual(p: Params, theta) -> np.ndarray:
    """F_theta(x0) - x0 scaled by (0.01 s, 1 deg, 1 rad/s); a failed stride gives a large penalty."""
    try:
        rec, ref = one_stride(p, theta)
    except LeglabError:
        return np.full(3, _PENALTY)
    r = np.array([rec.touchdown_s - ref.period, np.rad2deg(rec.phi_td) - theta[0], rec.dphi_td - theta[1]])
    return r / _SCALE[[2, 0, 1]]


def jacobian(p: Params, theta) -> np.ndarray:
    """dF/dx at x0 = (0, phi0, dphi0) with theta held, central differences (6 strides) [3 x 3]."""
    pd, swing = design_params(p, theta)
    ref = Reference(pd, swing)
    x0 = np.array([0.0, np.deg2rad(theta[0]), theta[1]])
    cols = []
    for i, h in enumerate(_FD):
        e = np.zeros(3)
        e[i] = h
        cols.append((stride_map(pd, ref, x0 + e) - stride_map(pd, ref, x0 - e)) / (2 * h))
    return np.array(cols).T


def constraints(p: Params, rec: StrideRecord) -> list[str]:
    """The physical conditions a stride breaks (an empty list: none)."""
    out = []
    mu = p.plan.mu_s
    if rec.max_friction_ratio > mu:
        out.append(f"stance friction: max |Ff|/Fn = {rec.max_friction_ratio:.3g} > mu_s = {mu} (the pinned toe would slide)")
    if rec.impact.get("mode") == "slide":
        out.append(f"touch-down impulse outside the friction cone (P = {np.round(rec.impact['P_Ns'], 4).tolist()} N s): the toe slides")
    return out


def scan(p: Params, swing_s: float, n: int = 5) -> dict[str, Any]:
    """The residual over an n x n grid of (phi0_deg, dphi0) in RANGES at one swing time: the best
    point and why the others fail (error messages, counted by their first words)."""
    phis = np.linspace(*RANGES["phi0_deg"], n)
    rates = np.linspace(*RANGES["dphi0_radps"], n)
    best, best_r, failures = None, np.inf, {}
    for a in phis:
        for b in rates:
            try:
                rec, ref = one_stride(p, [a, b, swing_s])
            except LeglabError as exc:
                key = str(exc).split(":")[0]
                failures[key] = failures.get(key, 0) + 1
                continue
            r = np.array([rec.touchdown_s - ref.period, np.rad2deg(rec.phi_td) - a, rec.dphi_td - b]) / _SCALE[[2, 0, 1]]
            if np.linalg.norm(r) < best_r:
                best, best_r = np.array([a, b, swing_s]), float(np.linalg.norm(r))
    return {"best": best, "best_residual": best_r, "failures": failures, "points": n * n}


def find_gait(p: Params, theta0=None, max_nfev: int = 40) -> Gait:
    """The fixed point by least squares from theta0 (default: the best point of :func:`scan` at the
    swing time where the touch-down phase error of the plan's own start changes sign)."""
    lo = np.array([RANGES[n][0] for n in NAMES])
    hi = np.array([RANGES[n][1] for n in NAMES])
    grid = None
    if theta0 is None:
        swing = _swing_start(p, lo[2], hi[2])
        grid = scan(p, swing)
        theta0 = grid["best"] if grid["best"] is not None else np.array([0.0, 0.0, swing])
    sol = least_squares(lambda th: residual(p, th), np.asarray(theta0, float), bounds=(lo, hi), x_scale=_SCALE,
                        diff_step=1e-4, xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=max_nfev)
    theta = dict(zip(NAMES, map(float, sol.x)))
    res = float(np.linalg.norm(sol.fun))
    gait = Gait(theta=theta, residual=res, periodic=res < RESIDUAL_TOL, nfev=int(sol.nfev), message=str(sol.message))
    if grid is not None:
        fails = "; ".join(f"{v} x {k}" for k, v in grid["failures"].items())
        gait.binding.append(f"scan of {grid['points']} (phi0_deg, dphi0) points at swing {theta0[2]:.4g} s: best scaled "
                            f"residual {grid['best_residual']:.3g}" + (f"; failed: {fails}" if fails else ""))
    try:
        gait.record, _ = one_stride(p, sol.x)
    except LeglabError as exc:
        gait.binding.append(f"the best design's stride fails: {exc}")
        return gait
    gait.binding += constraints(p, gait.record)
    at_bound = [NAMES[i] for i in range(3) if np.isclose(sol.x[i], lo[i]) or np.isclose(sol.x[i], hi[i])]
    if not gait.periodic:
        gait.binding.insert(0, f"no fixed point within the ranges: best scaled residual {res:.3g} "
                               f"(phase, phi, phi' = {np.round(sol.fun * _SCALE[[2, 0, 1]], 6).tolist()} s, deg, rad/s)"
                               + (f"; at the bound of {', '.join(at_bound)}" if at_bound else ""))
        return gait
    eig = np.linalg.eigvals(jacobian(p, sol.x))
    gait.eigenvalues = [complex(e) for e in eig]
    gait.stable = bool(np.all(np.abs(eig) < 1))
    return gait


def _swing_start(p: Params, lo: float, hi: float, n: int = 8) -> float:
    """A start value for the swing time: where the phase error of the first stride changes sign."""
    grid = np.linspace(lo, hi, n)
    vals = []
    for ts in grid:
        r = residual(p, [0.0, 0.0, ts])
        vals.append(r[0] if r[0] != _PENALTY else np.nan)
    vals = np.array(vals)
    for a, b, va, vb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if np.isfinite(va) and np.isfinite(vb) and va * vb <= 0:
            return float(a - va * (b - a) / (vb - va))
    finite = np.isfinite(vals)
    return float(grid[finite][np.argmin(np.abs(vals[finite]))]) if finite.any() else 0.5 * (lo + hi)


def gait_summary(g: Gait) -> dict[str, Any]:
    """stride.json's fixed_point, residual, eigenvalues (as [re, im]) and the search's notes."""
    return {"fixed_point": g.fixed_point(), "residual": g.residual, "periodic": g.periodic,
            "eigenvalues": [[e.real, e.imag] for e in g.eigenvalues], "stable": g.stable,
            "binding": g.binding, "nfev": g.nfev, "ranges": RANGES, "message": g.message}
