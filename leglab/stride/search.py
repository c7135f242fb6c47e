"""The gait search: a screen of designs in leglab's contact physics over a stated space, then the
nested fixed-point solve and polish (:func:`leglab.stride.gait.solve`, scipy.optimize) of the best.

A design is the stance (plan.phi10_deg, dphi10, Td, te, s, phi_m_deg), Eq. 11's four coefficients
(each a scale of the base's, ``eq11.c0`` the highest power), the ankle damper (spring.damping), the
touch-down deflection and rate (plan.phi0_deg, plan.dphi0), the swing's knee bump (stride.retract_deg)
and the swing time (``swing_s``). The
space is :data:`WIDE_SPACE` (fixed ranges) or +-5 % around a named gait (:func:`default_space`).
Sobol designs (scrambled with ``seed``: the same seed gives the same designs) are drawn in blocks and
pre-screened against the leg's limits on their planned stances (:mod:`leglab.stride.prescreen`) until
``budget`` pass (or :func:`leglab.stride.prescreen.draw_cap` are drawn); each of those is judged, in
this order (the first that fails is what bound it):

1. ``input``: the parameter set refuses it (a ConfigError: a knee at its toggle, a bad plan);
2. ``k_min`` / ``k_max``: the reference's stiffness leaves the device's range (spring.k_min, k_max);
3. ``torque``: the planned stance's consistent motor torques exceed leg.motor_torque_max;
4. ``stride``: one stride from the planned touch-down fails in the physics (no flight, a swing
   that strikes the ground, a solver failure);
5. ``speed``: (with a target) its flight's forward speed or apex height is more than
   :data:`TARGET_TOL` from the target;

and the rest are ranked by the map's scaled residual |F(x0) - x0| (:func:`leglab.stride.gait.residual`).
The best :data:`CANDIDATES` are solved (in parallel with ``workers``); the gait is the best of them:
a stable fixed point before an unstable one, a fixed point before none, then the lower residual.
"""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np
from scipy.stats import qmc

from leglab.contact import limits
from leglab.errors import ConfigError, LeglabError
from leglab.model import consistent
from leglab.model.params import Params, load_params
from leglab.stride import gait, prescreen
from leglab.stride.stride import Reference, stride

STANCE_KEYS = ("plan.phi10_deg", "plan.dphi10", "plan.Td", "plan.te", "plan.s", "plan.phi_m_deg")
EQ11_KEYS = ("eq11.c0", "eq11.c1", "eq11.c2", "eq11.c3")
AXES = STANCE_KEYS + EQ11_KEYS + ("spring.damping", "plan.phi0_deg", "plan.dphi0", "stride.retract_deg", "swing_s")
STANCE_REL = 0.05  # the default space: the stance axes +-5 % of the base's value
EQ11_SCALE = (0.95, 1.05)  # Eq. 11's coefficients x 0.95-1.05
DAMPING_ABS = 0.01  # spring.damping base +- 0.01 N m s/rad (not below 0)
PHI0_ABS_DEG, DPHI0_ABS = 0.5, 0.5  # the touch-down deflection +- 0.5 deg, its rate +- 0.5 rad/s
SWING_REL = 0.05  # the swing +-5 %
CANDIDATES = 3  # the screen's best designs solved
TARGET_TOL = 0.10  # a design's speed (or apex height) within 10 % of a target counts as reaching it
REASONS = ("input", "k_min", "k_max", "torque", "stride", "speed")
# The space searched when no named gait centres it: wide enough to hold stances whose k(t) the
# spring realizes (k ~ 1 / (Td s)^2, Table II) and the flights of a hopping leg, and narrowed where the
# knee straightens (measured over 8192 designs of phi10 8-30 deg, te 0.10-0.25 s: 86 % of those with
# phi10 < 13 deg and 76 % of those with te > 0.21 s reach the four-bar's toggle); the touch-down
# deflection and rate and the swing are the fixed-point solve's unknowns, so only their start is drawn.
# The knee bump of the swing is an axis: without it the toe of most designs strikes the ground mid-swing.
# The damper is held at the named gait's 0.03 N m s/rad (an axis with --space: the pre-screen is exact
# only for one damper, leglab.stride.prescreen).
WIDE_SPACE: dict[str, tuple[float, float]] = {
    "plan.phi10_deg": (12.0, 35.0), "plan.dphi10": (-1.0, 3.0), "plan.Td": (0.08, 0.30), "plan.te": (0.10, 0.20),
    "plan.s": (0.5, 0.99), "plan.phi_m_deg": (5.0, 30.0), **{k: EQ11_SCALE for k in EQ11_KEYS},
    "spring.damping": (0.03, 0.03), "plan.phi0_deg": (-0.5, 0.5), "plan.dphi0": (0.0, 3.0),
    "stride.retract_deg": (0.0, 20.0), "swing_s": (0.15, 0.30)}


def default_space(p: Params, swing_s: float) -> dict[str, tuple[float, float]]:
    """The stated space around the base design p (and its swing [s]): see the module constants."""
    space: dict[str, tuple[float, float]] = {}
    for key in STANCE_KEYS:
        v = float(p.plan[key.split(".")[1]])
        d = abs(v) * STANCE_REL if v else STANCE_REL
        space[key] = (v - d, v + d)
    for key in EQ11_KEYS:
        space[key] = EQ11_SCALE
    c = float(p.spring.damping)
    space["spring.damping"] = (max(c - DAMPING_ABS, 0.0), c + DAMPING_ABS)
    space["plan.phi0_deg"] = (p.plan.phi0_deg - PHI0_ABS_DEG, p.plan.phi0_deg + PHI0_ABS_DEG)
    space["plan.dphi0"] = (p.plan.dphi0 - DPHI0_ABS, p.plan.dphi0 + DPHI0_ABS)
    space["stride.retract_deg"] = (p.stride.retract_deg, p.stride.retract_deg)  # the base's knee bump
    space["swing_s"] = (swing_s * (1 - SWING_REL), swing_s * (1 + SWING_REL))
    return space


def parse_space(specs: list[str], space: dict[str, tuple[float, float]]) -> dict[str, tuple[float, float]]:
    """``KEY=LO:HI`` (or ``KEY=V``, a fixed value) over the default space; ConfigError naming a bad one."""
    out = dict(space)
    for spec in specs:
        key, sep, rng = spec.partition("=")
        if not sep or key not in AXES:
            raise ConfigError(f"--space {spec!r}: out of range; allowed: KEY=LO:HI with KEY one of {', '.join(AXES)}")
        try:
            parts = [float(v) for v in rng.split(":")]
        except ValueError:
            raise ConfigError(f"--space {spec!r}: out of range; allowed: numbers LO:HI (or one number)") from None
        lo, hi = (parts[0], parts[0]) if len(parts) == 1 else parts[:2] if len(parts) == 2 else (np.nan, np.nan)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise ConfigError(f"--space {spec!r}: out of range; allowed: finite LO <= HI")
        out[key] = (lo, hi)
    return out


def _bounds(space: dict[str, tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    return np.array([space[k][0] for k in AXES]), np.array([space[k][1] for k in AXES])


def draw(p: Params, space: dict[str, tuple[float, float]], budget: int, seed: int) -> tuple[np.ndarray, dict[str, int]]:
    """The first ``budget`` designs of the Sobol sequence (scrambled by seed) that pass the limits'
    pre-screen (:mod:`leglab.stride.prescreen`), planned in blocks; and the counts up to the last one
    kept (or the cap): drawn, refused by each reason. A design's verdict does not depend on its block."""
    if budget < 1:
        raise ConfigError(f"--budget = {budget}: out of range; allowed: an integer >= 1 (designs screened)")
    lo, hi = _bounds(space)
    sobol = qmc.Sobol(len(AXES), seed=seed)
    kept: list[np.ndarray] = []
    counts = {"drawn": 0, **{f"prescreen_{r}": 0 for r in prescreen.REASONS}}
    cap, have = prescreen.draw_cap(budget), 0
    while have < budget and counts["drawn"] < cap:
        x = lo + sobol.random(prescreen.block_size(budget - have, counts["drawn"], cap)) * (hi - lo)
        why, _ = prescreen.refusals(p, dict(zip(AXES, x.T)), space["spring.damping"])
        passing = np.flatnonzero(why == "")
        if have + len(passing) >= budget:  # the designs after the last one needed were not drawn for it
            used = int(passing[budget - have - 1]) + 1
            x, why, passing = x[:used], why[:used], passing[:budget - have]
        counts["drawn"] += len(x)
        for r in prescreen.REASONS:
            counts[f"prescreen_{r}"] += int(np.sum(why == r))
        kept.append(x[passing])
        have += len(passing)
    return np.concatenate(kept), counts


def design_params(p: Params, x: np.ndarray) -> tuple[Params, float]:
    """The parameter set of design x (AXES order) over the base p, and its swing time [s]."""
    v = dict(zip(AXES, map(float, x)))
    plan = {k.split(".")[1]: v[k] for k in STANCE_KEYS + ("plan.phi0_deg", "plan.dphi0")}
    plan["phi2_coeffs_deg"] = [c * v[k] for c, k in zip(p.plan.phi2_coeffs_deg, EQ11_KEYS)]
    return (p.replace(plan=plan, spring={"damping": v["spring.damping"]}, stride={"retract_deg": v["stride.retract_deg"]}),
            v["swing_s"])


def judge(p: Params, x: np.ndarray, target: tuple[str, float] | None = None) -> dict[str, Any]:
    """One design: the reason it is rejected (REASONS) or its residual, and its stride's numbers (screen.csv's
    columns): apex height [m] and speed [m/s], k's range [N/m], the planned stance's peak motor torque [N m] and
    the larger motor impulse of the stride's rigid landing [N m s] (what ideal servos give to hold their rates)."""
    row: dict[str, Any] = {"rejected": "", "why": "", "residual": float("nan"), "apex_z_m": float("nan"),
                           "apex_dx_mps": float("nan"), "k_lo": float("nan"), "k_hi": float("nan"),
                           "torque_Nm": float("nan"), "landing_impulse_Nms": float("nan")}
    try:
        pd, swing = design_params(p, x)
        ref = Reference(pd, swing)
    except ConfigError as exc:
        return {**row, "rejected": "input", "why": str(exc)}
    except LeglabError as exc:
        return {**row, "rejected": "input", "why": str(exc)}
    st = ref.stance
    tau = consistent.generalized_forces(pd, st.q, st.qd, st.qdd, st.k)[:2]
    k = ref.arrays(np.linspace(0.0, ref.period, 400))["k"]
    m = limits.margins(pd, k, tau)
    row.update(k_lo=float(k.min()), k_hi=float(k.max()), torque_Nm=float(np.abs(tau).max()))
    tk = np.linspace(0.0, ref.period, 400)
    for key in ("k_min", "k_max", "torque"):
        if m[key]["margin"] < 0:
            where = ""
            if key != "torque":  # the stance's k is the plan's; the swing's is the reference's minimum-jerk return
                j = int(np.argmin(k) if key == "k_min" else np.argmax(k))
                where = " (in the stance)" if tk[j] <= ref.te else " (in the swing's return of k)"
            return {**row, "rejected": key, "why": limits.binding({key: m[key]})[0] + where}
    try:
        rec = stride(pd, ref, 0.0, np.deg2rad(pd.plan.phi0_deg), float(pd.plan.dphi0))
    except LeglabError as exc:
        return {**row, "rejected": "stride", "why": str(exc)}
    theta = (pd.plan.phi0_deg, pd.plan.dphi0, swing)
    row.update(residual=float(np.linalg.norm(gait.error(rec, ref, theta) / gait.SCALE)), apex_z_m=rec.apex_z_m,
               apex_dx_mps=rec.apex_dx_mps, landing_impulse_Nms=float(np.abs(rec.impact["motor_impulse_Nms"]).max()))
    if target is not None:
        name, value = target
        got = rec.apex_dx_mps if name == "speed" else rec.apex_z_m
        if abs(got - value) > TARGET_TOL * abs(value):
            return {**row, "rejected": "speed", "why": f"{name} {got:.4g} against the target {value:.4g}"}
    return row


def _judge_star(args):
    """A worker's judge: Params travels as its dict (a Section does not pickle)."""
    raw, xi, target = args
    return judge(load_params(None, [], base=raw), xi, target)


def screen(p: Params, x: np.ndarray, target=None, workers: int = 1) -> list[dict[str, Any]]:
    """Every design judged (in order; ``workers`` processes, 0 or 1: this one)."""
    if workers <= 1:
        return [judge(p, xi, target) for xi in x]
    jobs = [(p.to_dict(), xi, target) for xi in x]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(_judge_star, jobs, chunksize=max(1, len(jobs) // (4 * workers))))


def counts(rows: list[dict[str, Any]]) -> dict[str, int]:
    """The screen's counts: designs, each rejection reason, and those ranked."""
    out = {"designs": len(rows), **{r: sum(row["rejected"] == r for row in rows) for r in REASONS}}
    out["ranked"] = sum(not row["rejected"] for row in rows)
    return out


def _solve_star(args) -> gait.Gait:
    """A worker's solve: Params travels as its dict (a Section does not pickle)."""
    raw, theta = args
    return gait.solve(load_params(None, [], base=raw), theta)


def _rank(g: gait.Gait) -> tuple[int, float]:
    """The order of solved candidates: a stable fixed point, then an unstable one (fixed points alike: the
    first in the screen's order), then none by its residual."""
    return (0 if g.periodic and g.stable else 1 if g.periodic else 2, 0.0 if g.periodic else g.residual)


def search(p: Params, swing_s: float, space: dict[str, tuple[float, float]], budget: int, seed: int,
           target: tuple[str, float] | None = None, workers: int = 1,
           candidates: int = CANDIDATES) -> dict[str, Any]:
    """The pre-screen, the screen and the solve of its best designs: the best gait (:func:`_rank`), the
    screen's rows and counts. No ranked design: ``gait`` is None and ``binding`` names what rejected them."""
    x, drawn = draw(p, space, budget, seed)
    rows = screen(p, x, target, workers)
    cnt = {**drawn, **counts(rows)}
    ranked = sorted((i for i, r in enumerate(rows) if not r["rejected"]), key=lambda i: rows[i]["residual"])
    out: dict[str, Any] = {"x": x, "rows": rows, "counts": cnt, "gait": None, "params": None, "design_index": None,
                           "binding": []}
    if not ranked:
        refused = {r: cnt[f"prescreen_{r}"] + cnt.get(r, 0) for r in prescreen.REASONS} | {r: cnt[r] for r in REASONS[4:]}
        worst = max(refused, key=lambda r: refused[r])
        example = next((r["why"] for r in rows if r["rejected"] == worst), "")
        if not example:  # refused by the pre-screen: its planned stance names the bound
            example = f"{worst} left by the planned stance (leglab.stride.prescreen)"
        why = ", ".join(f"{n} {r}" for r, n in refused.items() if n)
        out["binding"] = [f"no design of {cnt['drawn']} drawn passes: {why}; most rejected by {worst}, e.g. {example}"]
        return out
    chosen = ranked[:candidates]
    params = [design_params(p, x[i]) for i in chosen]
    jobs = [(pd.to_dict(), (pd.plan.phi0_deg, pd.plan.dphi0, swing)) for pd, swing in params]
    if workers <= 1 or len(jobs) == 1:
        solved = [_solve_star(j) for j in jobs]
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
            solved = list(pool.map(_solve_star, jobs))
    j = min(range(len(solved)), key=lambda n: _rank(solved[n]))  # the first of equals: the lower screen residual
    g, pd, i = solved[j], params[j][0], chosen[j]
    out.update(gait=g, params=pd.replace(plan={"phi0_deg": g.theta["phi0_deg"], "dphi0": g.theta["dphi0_radps"]}),
               design_index=int(i), binding=list(g.binding),
               candidates=[{"screen_index": int(c), "residual": s.residual, "periodic": s.periodic, "stable": s.stable}
                           for c, s in zip(chosen, solved)])
    return out
