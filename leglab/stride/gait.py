"""A periodic gait: the fixed point of the touch-down-to-touch-down stride map, and its stability.

The map (:func:`leglab.stride.stride.stride_map`) acts on the state after a touch-down's impact,
x = (phase [s], phi [rad], phi' [rad/s], toe' [m/s]): the touch-down time relative to the
reference's period start, the ankle's deflection and rate, and the toe's sliding speed (0 when the
impact sticks). The motors' state is the reference's and the toe's x position does not matter,
so x is the whole state. A gait that runs the plan as designed starts each stance where the plan
starts, x0 = (0, phi0, dphi0, 0), with the plan's own touch-down deflection plan.phi0_deg and
rate plan.dphi0. Its fixed point solves

    F_theta(x0(theta)) = x0(theta),   theta = (plan.phi0_deg, plan.dphi0, swing time),

four equations (the toe' one holds by itself when the impact sticks). The solver is nested, as the
map is only piecewise smooth (contact modes switch, a swing can strike the ground): the swing time
by bracketing and brentq on the phase, then the touch-down deflection and rate the stride
returns are fed back (fixed-point iteration, which converges when the ankle mode contracts), and
a final scipy.optimize.least_squares polish. Stability: the eigenvalues of dF/dx at x0 (theta
held), by central differences of the map. A residual above :data:`RESIDUAL_TOL` means no
periodic gait from this design: the result says which condition binds and where.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq, least_squares

from leglab.errors import LeglabError
from leglab.model.params import Params
from leglab.stride.screen import screen
from leglab.stride.stride import Reference, StrideRecord, stride, stride_map

NAMES = ("phi0_deg", "dphi0_radps", "swing_s")
RANGES = {"phi0_deg": (-20.0, 20.0), "dphi0_radps": (-30.0, 30.0), "swing_s": (0.05, 0.6)}
STATE = ("phase_s", "phi_rad", "dphi_radps", "toe_dx_mps")
SCALE = np.array([0.01, np.deg2rad(1.0), 1.0, 0.01])  # residual scales: s, rad (1 deg), rad/s, m/s
RESIDUAL_TOL = 1e-6  # scaled residual norm that counts as a fixed point
PENALTY = 1e3  # scaled residual of a design whose stride fails
_FD = np.array([1e-6, 1e-5, 1e-5, 1e-5])  # central-difference steps in x
THETA_FD = np.array([1e-4, 1e-4, 1e-6])  # and in theta (deg, rad/s, s) for the polish
SWING_GRID = 12  # swing times bracketing the phase root
GUESS_BRACKET_S = 0.002  # [s] the bracket tried first around a known swing time
ITERATIONS = 6  # outer (phase, then deflection) iterations
EDGE_BISECTIONS = 6  # halvings of a scan interval that runs from a stride into a failure (50 ms / 64 ~ 0.8 ms)
START_PHI0_DEG = (-10.0, 0.0, 10.0)  # touch-down deflections a search tries for the parameter set's stance
START_DPHI0 = (-10.0, 0.0, 10.0)  # and rates [rad/s]


@dataclass
class Gait:
    """The search's outcome (SI; angles in rad unless named _deg)."""

    theta: dict[str, float]
    residual: float  # scaled norm at theta
    periodic: bool
    plan: dict[str, float] = field(default_factory=dict)  # the stance design ([plan] values)
    error: list[float] = field(default_factory=list)  # F(x0) - x0 in SI (s, rad, rad/s, m/s)
    eigenvalues: list[complex] = field(default_factory=list)
    stable: bool | None = None
    record: StrideRecord | None = None
    binding: list[str] = field(default_factory=list)
    nfev: int = 0
    message: str = ""

    def fixed_point(self) -> dict[str, float]:
        """The map's state at the fixed point, named in SI, with the stride's apex values (without a
        fixed point, ``is_fixed_point`` is False and these are the best design's planned start)."""
        out = {"is_fixed_point": self.periodic, "phase_s": 0.0, "phi_rad": float(np.deg2rad(self.theta["phi0_deg"])),
               "dphi_radps": self.theta["dphi0_radps"], "toe_dx_mps": 0.0, "swing_s": self.theta["swing_s"]}
        if self.record is not None:
            out.update(apex_z_m=self.record.apex_z_m, apex_dx_mps=self.record.apex_dx_mps,
                       liftoff_s=self.record.liftoff_s, touchdown_s=self.record.touchdown_s)
        return out


def design_params(p: Params, theta) -> tuple[Params, float]:
    """The parameter set with plan.phi0_deg, plan.dphi0 from theta, and the swing time [s]."""
    return p.replace(plan={"phi0_deg": float(theta[0]), "dphi0": float(theta[1])}), float(theta[2])


def one_stride(p: Params, theta) -> tuple[StrideRecord, Reference]:
    """The stride from the planned touch-down x0 = (0, phi0, dphi0, 0) under theta's reference."""
    pd, swing = design_params(p, theta)
    ref = Reference(pd, swing)
    return stride(pd, ref, 0.0, np.deg2rad(theta[0]), float(theta[1])), ref


def error(rec: StrideRecord, ref: Reference, theta) -> np.ndarray:
    """F(x0) - x0 [s, rad, rad/s, m/s]."""
    return np.array([rec.touchdown_s - ref.period, rec.phi_td - np.deg2rad(theta[0]), rec.dphi_td - theta[1],
                     rec.toe_dx_td])


def residual(p: Params, theta) -> np.ndarray:
    """F(x0) - x0 scaled by (0.01 s, 1 deg, 1 rad/s, 0.01 m/s); a failed stride gives a large penalty."""
    try:
        rec, ref = one_stride(p, theta)
    except LeglabError:
        return np.full(4, PENALTY)
    return error(rec, ref, theta) / SCALE


def phase_error(p: Params, phi0_deg: float, dphi0: float, swing_s: float) -> float:
    """Touch-down time minus the period [s] (nan when the stride fails)."""
    try:
        rec, ref = one_stride(p, [phi0_deg, dphi0, swing_s])
    except LeglabError:
        return float("nan")
    return rec.touchdown_s - ref.period


def solve_swing(p: Params, phi0_deg: float, dphi0: float, guess: float | None = None) -> tuple[float | None, dict[str, Any]]:
    """The swing time [s] whose touch-down comes at the period end (brentq on a bracketing scan of
    RANGES["swing_s"], or first on guess +- GUESS_BRACKET_S); None when the phase error never
    changes sign continuously."""
    if guess is not None:
        a, b = guess - GUESS_BRACKET_S, guess + GUESS_BRACKET_S
        ea, eb = phase_error(p, phi0_deg, dphi0, a), phase_error(p, phi0_deg, dphi0, b)
        if np.isfinite(ea) and np.isfinite(eb) and ea * eb <= 0:
            root = brentq(lambda s: phase_error(p, phi0_deg, dphi0, s), a, b, xtol=1e-10)
            if abs(phase_error(p, phi0_deg, dphi0, root)) < 1e-7:
                return float(root), {"swing_grid_s": [a, b], "phase_error_s": [ea, eb]}
    grid = np.linspace(*RANGES["swing_s"], SWING_GRID)
    errs = np.array([phase_error(p, phi0_deg, dphi0, s) for s in grid])
    grid, errs = _edges(p, phi0_deg, dphi0, grid, errs)
    info = {"swing_grid_s": grid.tolist(), "phase_error_s": errs.tolist()}
    for a, b, ea, eb in zip(grid[:-1], grid[1:], errs[:-1], errs[1:]):
        if np.isfinite(ea) and np.isfinite(eb) and ea * eb <= 0:
            def f(s: float, failed: float = float(np.sign(eb))) -> float:
                """The phase error, a failed stride counted on b's side (brentq needs a number)."""
                e = phase_error(p, phi0_deg, dphi0, s)
                return e if np.isfinite(e) else failed

            root = brentq(f, a, b, xtol=1e-10)
            if abs(phase_error(p, phi0_deg, dphi0, root)) < 1e-7:  # a root, not a jump of the map
                return float(root), info
    return None, info


def _edges(p: Params, phi0_deg: float, dphi0: float, grid: np.ndarray, errs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The scan with the edges of the swing times whose stride fails added: where a grid interval runs
    from a stride to a failure (a knee at its toggle, a toe that never lifts), bisection finds the last
    swing that still makes a stride (EDGE_BISECTIONS halvings), so a phase root next to the failure is
    bracketed too (measured: a design of the wide space whose only root lies 17 ms short of a failure)."""
    ts, es = list(grid), list(errs)
    for a, b, ea, eb in zip(grid[:-1], grid[1:], errs[:-1], errs[1:]):
        if np.isfinite(ea) == np.isfinite(eb):
            continue
        good, bad = (a, b) if np.isfinite(ea) else (b, a)
        e_good = ea if np.isfinite(ea) else eb
        for _ in range(EDGE_BISECTIONS):
            mid = 0.5 * (good + bad)
            e_mid = phase_error(p, phi0_deg, dphi0, mid)
            if np.isfinite(e_mid):
                good, e_good = mid, e_mid
            else:
                bad = mid
        ts.append(good)
        es.append(e_good)
    order = np.argsort(ts)
    return np.asarray(ts)[order], np.asarray(es)[order]


def solve(p: Params, theta0=None, iterations: int = ITERATIONS, polish_nfev: int = 8) -> Gait:
    """The nested fixed-point solve from theta0 (default: the plan's phi0, dphi0 and the swing of
    the phase root) for the stance design of ``p``."""
    phi0, dphi0 = (float(p.plan.phi0_deg), float(p.plan.dphi0)) if theta0 is None else map(float, theta0[:2])
    swing = None if theta0 is None else float(theta0[2])
    binding: list[str] = []
    nfev = 0
    theta = np.array([phi0, dphi0, swing if swing is not None else np.mean(RANGES["swing_s"])])
    for _ in range(iterations):
        swing, info = solve_swing(p, phi0, dphi0, swing)
        nfev += SWING_GRID
        if swing is None:
            errs = np.array(info["phase_error_s"])
            fin = errs[np.isfinite(errs)]
            if fin.size:  # this touch-down state, with the swing time that comes closest
                theta = np.array([phi0, dphi0, info["swing_grid_s"][int(np.nanargmin(np.abs(errs)))]])
            jump = [(a, b, ea, eb) for a, b, ea, eb in zip(info["swing_grid_s"][:-1], info["swing_grid_s"][1:], errs[:-1], errs[1:])
                    if np.isfinite(ea) and np.isfinite(eb) and ea * eb <= 0]
            if jump:
                a, b, ea, eb = jump[0]
                binding.append(f"phase: between swing times {a:.4g} and {b:.4g} s the touch-down jumps from {1e3 * ea:.4g} ms "
                               f"after the period end to {1e3 * -eb:.4g} ms before it (the toe strikes the ground mid-swing "
                               "instead of flying on): no swing lands at the period end")
            lo, hi = RANGES["swing_s"]
            spread = "all failed" if not fin.size else f"from {1e3 * fin.min():.4g} to {1e3 * fin.max():.4g}"
            binding.append(f"phase: no swing time in [{lo:g}, {hi:g}] s lands at the period end (touch-down minus period "
                           f"{spread} ms)")
            break
        theta = np.array([phi0, dphi0, swing])
        try:
            rec, ref = one_stride(p, theta)
        except LeglabError as exc:
            binding.append(f"the stride fails: {exc}")
            break
        nfev += 1
        if np.linalg.norm(error(rec, ref, theta) / SCALE) < RESIDUAL_TOL:  # already a fixed point
            break
        new = np.array([np.rad2deg(rec.phi_td), rec.dphi_td])
        inside = all(lo <= v <= hi for v, (lo, hi) in zip(new, (RANGES["phi0_deg"], RANGES["dphi0_radps"])))
        if np.linalg.norm((new - theta[:2]) / [1.0, 1.0]) < 1e-9 or not inside:
            if not inside:
                binding.append(f"the touch-down after the impact (phi {new[0]:.4g} deg, phi' {new[1]:.4g} rad/s) is "
                               f"outside the plan's ranges {RANGES['phi0_deg']} deg, {RANGES['dphi0_radps']} rad/s")
            break
        phi0, dphi0 = new
    lo = np.array([RANGES[n][0] for n in NAMES])
    hi = np.array([RANGES[n][1] for n in NAMES])
    theta = np.clip(theta, lo, hi)
    r0 = residual(p, theta)
    # the polish needs a phase root to start from (without one the map jumps across the period end)
    if swing is not None and RESIDUAL_TOL < np.linalg.norm(r0) < PENALTY:
        # absolute difference steps (the map's integration noise is ~1e-7 of the residual: relative
        # steps of least_squares' default size drown in it)
        def jac(th):
            return central_differences(lambda t: residual(p, t), th, THETA_FD)

        sol = least_squares(lambda th: residual(p, th), theta, jac=jac, bounds=(lo, hi), x_scale=[1.0, 1.0, 0.01],
                            xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=polish_nfev)
        nfev += int(sol.nfev)
        if np.linalg.norm(sol.fun) < np.linalg.norm(r0):
            theta, r0 = sol.x, sol.fun
    return _outcome(p, theta, r0, binding, nfev)


def jacobian(p: Params, theta) -> np.ndarray:
    """dF/dx at x0 = (0, phi0, dphi0, 0) with theta held, central differences [4 x 4].

    Only (phase, phi, phi') are perturbed: a touch-down with the toe already sliding has no
    consistent contact mode near a sticking fixed point (Painleve), and after a sticking impact
    toe' = 0 whatever x was, so the toe' row is 0 and its column does not change the eigenvalues
    (it is left 0)."""
    pd, swing = design_params(p, theta)
    ref = Reference(pd, swing)
    x0 = np.array([0.0, np.deg2rad(theta[0]), theta[1], 0.0])
    jac = np.zeros((4, 4))
    jac[:, :3] = central_differences(lambda x: stride_map(pd, ref, x), x0, _FD[:3])
    return jac


def central_differences(f, x, steps) -> np.ndarray:
    """df/dx by central differences with absolute steps (the map's integration noise, ~1e-7 of the
    residual, drowns relative ones): one column for each of the first len(steps) components of x."""
    x = np.asarray(x, float)
    cols = []
    for i, h in enumerate(steps):
        e = np.zeros(x.size)
        e[i] = h
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h))
    return np.array(cols).T


def constraints(p: Params, rec: StrideRecord) -> list[str]:
    """What the stride does that a plan-consistent gait cannot (an empty list: nothing)."""
    out = []
    if rec.impact.get("mode") != "stick":
        out.append(f"touch-down impulse outside the friction cone (P = {np.round(rec.impact['P_Ns'], 4).tolist()} N s, "
                   f"mu_s = {p.plan.mu_s}): the toe slides at {rec.toe_dx_td:.3g} m/s after it")
    if set(rec.modes) - {"stick"}:
        out.append(f"the stance's toe goes through {', '.join(rec.modes)} (slips {1e3 * rec.slip_m:.3g} mm): "
                   "the plan assumes it pinned")
    return out


def gait_summary(g: Gait) -> dict[str, Any]:
    """stride.json's fixed_point, residual, eigenvalues (as [re, im]) and the search's notes."""
    return {"fixed_point": g.fixed_point(), "residual": g.residual, "periodic": g.periodic, "design": g.plan,
            "error": dict(zip(STATE, g.error)), "eigenvalues": [[e.real, e.imag] for e in g.eigenvalues],
            "stable": g.stable, "binding": g.binding, "nfev": g.nfev, "ranges": RANGES, "message": g.message}


def evaluate(p: Params, theta) -> Gait:
    """The map's residual and the stride at a given theta (no solving)."""
    return _outcome(p, theta, residual(p, theta), [], 1)


def _outcome(p: Params, theta, r: np.ndarray, binding: list[str], nfev: int) -> Gait:
    """The Gait at theta with scaled residual r: its stride, what it breaks, and the map's
    eigenvalues when it is a fixed point (else a binding line with the residual's parts)."""
    plan = {k: p.plan[k] for k in ("phi10_deg", "dphi10", "Td", "te", "s", "phi_m_deg")}
    res = float(np.linalg.norm(r))
    g = Gait(theta=dict(zip(NAMES, map(float, theta))), residual=res, periodic=res < RESIDUAL_TOL, plan=plan,
             error=(r * SCALE).tolist(), binding=binding, nfev=nfev)
    try:
        g.record, _ = one_stride(p, theta)
    except LeglabError as exc:
        g.binding.append(f"the stride fails: {exc}")
        return g
    g.binding += constraints(p, g.record)
    if g.periodic:
        eig = np.linalg.eigvals(jacobian(p, theta))
        g.eigenvalues = [complex(e) for e in eig]
        g.stable = bool(np.all(np.abs(eig) < 1))
    else:
        e = g.error
        g.binding.insert(0, f"no fixed point from this design: best scaled residual {res:.3g} (touch-down minus period "
                            f"{1e3 * e[0]:.4g} ms, phi {np.rad2deg(e[1]):.4g} deg, phi' {e[2]:.4g} rad/s, toe' "
                            f"{e[3]:.4g} m/s)")
    return g


def find_gait(p: Params, search: bool = False, candidates: int = 3, designs: int = 4096,
              swing_guess: float | None = None) -> Gait:
    """The fixed point for the stance design of ``p``; with ``search``, also for the best
    ``candidates`` designs of :func:`leglab.stride.screen.screen` (``designs`` Sobol points) when
    p's own has none. Returns the best (lowest residual); its ``binding`` says what the screen found."""
    best = solve(p, None if swing_guess is None else (p.plan.phi0_deg, p.plan.dphi0, swing_guess))
    best.binding.insert(0, "design: the parameter set's own stance")
    if best.periodic or not search:
        return best
    # the same stance from other touch-down states (the plan's phi0, dphi0)
    starts = [(a, b) for a in START_PHI0_DEG for b in START_DPHI0 if (a, b) != (p.plan.phi0_deg, p.plan.dphi0)]
    rooted = 0
    for a, b in starts:
        g = solve(p.replace(plan={"phi0_deg": a, "dphi0": b}))
        rooted += not any(x.startswith("phase:") for x in g.binding)
        if g.residual < best.residual:
            best = g
        if g.periodic:
            return best
    starts_note = (f"the parameter set's stance from {len(starts)} other touch-down states (phi0 in {START_PHI0_DEG} deg, "
                   f"phi0' in {START_DPHI0} rad/s): {rooted} have a swing time landing at the period end, none a fixed point")

    sc = screen(p, designs)
    counts = sc.counts()
    order = sc.ranked()[:candidates]
    note = (f"screen of {counts['designs']} Sobol stance designs (batched planner, mu_s {sc.mu_s}): {counts['unload']} unload "
            f"within 0.35 s, {counts['reach']} of them reach the touch-down posture in flight, {counts['stick']} of those "
            f"with a touch-down impulse inside the friction cone, {counts['friction_within_mu_s']} with the push-off's "
            f"|Ff|/Fn <= mu_s, {counts['all']} with all")
    if order.size:
        fr = sc.friction[sc.ranked()]
        note += f"; push-off friction demand of the reaching designs: min {fr.min():.3g}, median {np.median(fr):.3g}"
    tried = []
    for i in order:
        g = solve(p.replace(plan=sc.plan_values(int(i))))
        design = ", ".join(f"{k} {v:.4g}" for k, v in sc.plan_values(int(i)).items())
        g.binding.insert(0, f"design: screen candidate {int(i)} ({design})")
        why = next((b for b in g.binding[1:] if not b.startswith("no fixed point")), "")
        tried.append(f"candidate {int(i)} ({design}): residual {g.residual:.3g}" + (f"; {why}" if why else ""))
        if g.residual < best.residual:
            best = g
        if g.periodic:
            break
    best.binding[:0] = [starts_note, note, *tried]
    best.message = f"screen counts: {counts}"
    return best
