"""Per-stride numbers of any route from its time series, one definition for leglab, MuJoCo and Drake.

A stride is one period of the open-loop reference, [k T, (k + 1) T). Its flight is the longest
spell that starts in the period with the toe above :data:`leglab.stride.stride.MIN_CLEARANCE` (shorter
hops and mid-swing strikes are counted in ``flights``). From that flight: ``liftoff_s`` and
``touchdown_s`` (the toe crossing the clearance), ``apex_z_m`` (the highest COM height sampled in
it) and ``apex_dx_mps`` (the COM's mean forward speed over it; ballistic, so constant). Over the
period: ``max_Fn_N`` leaving out :data:`IMPACT_S` after each landing (leglab's impact is an
impulse, an engine's a force spike of a few steps; neither is a stance force) and ``slip_m``, the
toe's signed displacement while on the ground; ``max_friction_ratio``, the largest |Ff| / Fn where the
ground pushes (the same samples; Coulomb allows mu); ``landing_impulse_Ns`` (Ff, Fn) integrated over
:data:`LANDING_WINDOW_S` after the flight's landing plus leglab's impulse there (NaN when the series
stops before that window ends). A period without a flight has NaN flight values.

Every route runs until the last period's flight has landed (:class:`LandingWatch`: from the end
of the last period on, the toe on the ground for LANDING_WINDOW_S), not for a fixed time: a
route whose landings come later than the reference's would otherwise have its last stride cut
in mid-air, and that stride counted as one without a flight.

Series: t [s] (N,), Fn, Ff [N] (N,), toe (N, 2) and com (N, 2) [m] (x, z) in the world.
"""

from __future__ import annotations

from itertools import pairwise
from typing import Any

import numpy as np

from leglab.contact import limits
from leglab.model.params import Params
from leglab.stride.stride import MIN_CLEARANCE, Reference
from validate.judge.tolerances import CONTACT_REFERENCE_SETTLE

LANDING_WINDOW_S = 1e-3  # [s] after a landing: the ground's momentum counted as the landing's (an engine's spike lasts a few steps)
IMPACT_S = CONTACT_REFERENCE_SETTLE  # [s] after a landing: the impact transient, left out of max_Fn_N
KEYS = ("apex_z_m", "apex_dx_mps", "liftoff_s", "touchdown_s", "max_Fn_N", "slip_m", "max_friction_ratio")


class LandingWatch:
    """When a route may stop: at t >= ``t_from`` [s] (the end of the last period) with the toe at or
    below MIN_CLEARANCE for the last LANDING_WINDOW_S, i.e. every flight that left the ground
    before t_from has landed and its landing window is covered. One rule for every route."""

    def __init__(self, t_from: float):
        self.t_from, self.down_since = float(t_from), None

    def done(self, t: float, toe_z: float) -> bool:
        """Feed one sample (t [s], the toe's height [m]); True once the route may stop."""
        if toe_z > MIN_CLEARANCE:
            self.down_since = None
            return False
        if self.down_since is None:
            self.down_since = float(t)
        return t >= self.t_from and t - self.down_since >= LANDING_WINDOW_S


def spells(flag: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [a, b) of consecutive True."""
    d = np.diff(np.concatenate([[0], flag.astype(int), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def flights(series: dict[str, Any]) -> list[dict[str, float]]:
    """Every completed flight of the series: liftoff_s, touchdown_s, apex_z_m, apex_dx_mps."""
    t = np.asarray(series["t"], float)
    toe, com = np.asarray(series["toe"], float), np.asarray(series["com"], float)
    out = []
    for a, b in spells(toe[:, 1] > MIN_CLEARANCE):
        if b >= t.size or b - 1 <= a:
            continue
        out.append({"liftoff_s": float(t[a]), "touchdown_s": float(t[b]), "apex_z_m": float(com[a:b, 1].max()),
                    "apex_dx_mps": float((com[b - 1, 0] - com[a, 0]) / (t[b - 1] - t[a]))})
    return out


def landing_impulse(series: dict[str, Any], t_td: float, impulses=()) -> list[float]:
    """(Ff, Fn) integrated over [t_td, t_td + LANDING_WINDOW_S) [N s], plus any impulse (t, (Px, Pz))
    the route applies at t_td (leglab's plastic impact): the momentum the ground gives on landing,
    one definition for an impulsive and a compliant contact."""
    t = np.asarray(series["t"], float)
    if t.size < 2 or t[-1] < t_td + LANDING_WINDOW_S - (t[1] - t[0]):
        return [float("nan"), float("nan")]  # the series stops inside the window: not a landing's momentum
    sel = (t >= t_td) & (t < t_td + LANDING_WINDOW_S)
    out = np.array([np.trapezoid(np.asarray(series[k], float)[sel], t[sel]) if sel.sum() > 1 else 0.0 for k in ("Ff", "Fn")])
    for ti, imp in impulses:
        if abs(ti - t_td) <= 2 * (t[1] - t[0]):
            out = out + np.asarray(imp, float)
    return out.tolist()


def per_period(series: dict[str, Any], period: float, n: int, impulses=(), p: Params | None = None,
               ref: Reference | None = None) -> list[dict[str, float]]:
    """The stride.json entries for the first n periods the series covers (a period it does not
    reach is left out: the route stopped). ``impulses``: (t, (Px, Pz)) of an impulsive contact.
    With ``p`` and ``ref`` and a series with tau and speed: each entry's ``limits``, the period's
    margins (:func:`leglab.contact.limits.margins`: the reference's k, the applied torques, the
    motors' speeds)."""
    t = np.asarray(series["t"], float)
    if t.size < 2:
        return []
    fn, ff = np.asarray(series["Fn"], float), np.asarray(series["Ff"], float)
    toe, com = np.asarray(series["toe"], float), np.asarray(series["com"], float)
    air = toe[:, 1] > MIN_CLEARANCE
    flights = spells(air)
    impact = np.zeros(t.size, bool)
    for _, b in flights:
        impact |= (t >= t[min(b, t.size - 1)]) & (t < t[min(b, t.size - 1)] + IMPACT_S)
    out = []
    for k in range(n):
        lo, hi = k * period, (k + 1) * period
        if t[-1] < hi - 0.5 * (t[1] - t[0]):
            break
        inside = [(a, b) for a, b in flights if lo <= t[a] < hi and b < t.size]
        row = dict.fromkeys(KEYS, float("nan"))
        row["flights"] = len(inside)
        sel = (t >= lo) & (t < hi)
        loaded = sel & ~impact
        row["max_Fn_N"] = float(fn[loaded].max()) if loaded.any() else float("nan")
        pressed = loaded & (fn > 0.0)  # Coulomb: |Ff| / Fn <= mu wherever the ground pushes
        row["max_friction_ratio"] = float(np.max(np.abs(ff[pressed]) / fn[pressed])) if pressed.any() else float("nan")
        ground = spells(sel & ~air)
        row["slip_m"] = float(sum(toe[b - 1, 0] - toe[a, 0] for a, b in ground if b - a > 1))
        if p is not None and ref is not None and "tau" in series:
            row["limits"] = limits.margins(p, ref.arrays(t[sel])["k"], np.asarray(series["tau"])[sel].T,
                                           np.asarray(series["speed"])[sel].T)
        if inside:
            a, b = max(inside, key=lambda ab: ab[1] - ab[0])
            row.update(liftoff_s=float(t[a]), touchdown_s=float(t[b]), apex_z_m=float(com[a:b, 1].max()),
                       apex_dx_mps=float((com[b - 1, 0] - com[a, 0]) / (t[b - 1] - t[a])) if b - 1 > a else float("nan"),
                       landing_impulse_Ns=landing_impulse(series, float(t[b]), impulses))
        out.append(row)
    return out


def concat(parts: list[dict[str, Any]]) -> dict[str, np.ndarray]:
    """Join consecutive strides' series into one (tau and speed too when every part has them)."""
    if not parts:
        return {"t": np.zeros(0), "Ff": np.zeros(0), "Fn": np.zeros(0), "toe": np.zeros((0, 2)), "com": np.zeros((0, 2))}
    keep = [np.ones(len(parts[0]["t"]), bool)]
    for prev, cur in pairwise(parts):  # a stride starts where the previous one landed: one sample
        keep.append(np.asarray(cur["t"]) > prev["t"][-1])
    keys = ("t", "Ff", "Fn", "toe", "com") + (("tau", "speed") if all("tau" in s for s in parts) else ())
    return {k: np.concatenate([np.asarray(s[k])[m] for s, m in zip(parts, keep)]) for k in keys}
