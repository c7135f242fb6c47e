"""The routes of ``python -m validate stride``: leglab's strides, per period as the engines', and how
the routes are compared (per-stride differences, the first stride where two routes part, leglab's
sensitivity to its own start).

A route is a list of per-period stride dicts (:func:`validate.stride.periods.per_period`: apex_z_m,
apex_dx_mps, liftoff_s, touchdown_s, max_Fn_N, slip_m, max_friction_ratio) over n periods of the reference.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.contact import limits
from leglab.errors import ConfigError, NoFlightError, PlanError
from leglab.model.params import Params
from leglab.stride.stride import Reference, StrideRecord, ground_series, stride
from validate.stride.periods import LANDING_WINDOW_S, concat, per_period

MAX_TOUCHDOWNS_PER_PERIOD = 20  # a route bouncing more often than this has stopped making strides
NUDGE_RADPS = 1e-6  # [rad/s] the sensitivity check's change of the first touch-down's ankle rate
PARTED_PCT = 2.0  # [%] strides whose apex height or speed differ by more than this have parted


def analytic_strides(p: Params, ref: Reference, n: int, phi: float, dphi: float,
                     servo: tuple[float, float] | None = None) -> tuple[list[StrideRecord], str]:
    """Touch-down-to-touch-down strides of the open-loop reference until the last period's flight
    has landed (a touch-down at or after n periods; the rule of
    :class:`validate.stride.periods.LandingWatch`), ideal servos or the engines' servo law; the last
    record's traj["tail"] is the series over LANDING_WINDOW_S after that landing. The note says why
    it stopped early."""
    out: list[StrideRecord] = []
    t0, toe_x, toe_dx, motors = 0.0, 0.0, 0.0, None
    while t0 < n * ref.period and len(out) < MAX_TOUCHDOWNS_PER_PERIOD * n:
        try:
            rec = stride(p, ref, t0, phi, dphi, toe_x, toe_dx, servo=servo, motors=motors, with_series=True)
        except NoFlightError as exc:
            if not out and servo is None:
                raise ConfigError(f"the design's swing hits the ground: {exc}") from None
            return out, f"stopped at t = {t0:.4g} s: {exc}"
        except PlanError as exc:
            return out, f"stopped at t = {t0:.4g} s: {exc}"
        out.append(rec)
        t0, phi, dphi, toe_x, toe_dx = rec.touchdown_s, rec.phi_td, rec.dphi_td, rec.toe_x_td, rec.toe_dx_td
        motors = rec.motors_td if servo is not None else None
    if out:
        try:
            out[-1].traj["tail"] = ground_series(p, ref, t0, phi, dphi, toe_x, toe_dx, LANDING_WINDOW_S, servo, motors)
        except PlanError as exc:
            return out, f"the last landing's window not covered: {exc}"
    return out, ""


def route_series(recs: list[StrideRecord]) -> dict[str, np.ndarray]:
    """leglab's strides as one series (t, Ff, Fn, toe, com), the last landing's window included."""
    parts = [r.traj["series"] for r in recs]
    if recs and recs[-1].traj.get("tail") is not None:
        parts.append(recs[-1].traj["tail"])
    return concat(parts)


def route_strides(recs: list[StrideRecord], ref: Reference, n: int, p: Params | None = None) -> list[dict[str, float]]:
    """leglab's per-period stride entries, from its strides' series (as the engines') and impacts;
    with ``p`` each entry's limits' margins."""
    impulses = [(r.touchdown_s, r.impact["P_Ns"]) for r in recs]
    return per_period(route_series(recs), ref.period, n, impulses, p, ref)


def run_limits(p: Params, ref: Reference, routes: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """Each route's margins over all its strides (the worst period's) and the sentences naming
    what binds: the reference's stiffness range (the same for every route), the torques and
    speeds each route's motors reached."""
    out: dict[str, Any] = {"margins": {}, "binding": []}
    for name, rows in routes.items():
        worst: dict[str, Any] = {}
        for row in rows:
            for key, e in row.get("limits", {}).items():
                if key not in worst or e["margin"] < worst[key]["margin"]:
                    worst[key] = e
        out["margins"][name] = worst
        out["binding"] += [f"{name}: {b}" for b in limits.binding(worst)]
    return out


def sensitivity(base: list[dict[str, float]], nudged: list[dict[str, float]]) -> dict[str, Any]:
    """How soon one route's strides part from themselves when the first touch-down's ankle rate
    changes by NUDGE_RADPS: per stride the apex height and speed differences [%], and the first
    stride that has parted (:func:`parts_at`; null: none within the run). No engine is involved."""
    rows = [{k: 100 * (y[k] - x[k]) / abs(x[k]) if x[k] else float("nan") for k in ("apex_z_m", "apex_dx_mps")}
            for x, y in zip(base, nudged)]
    return {"route": "analytic_servo", "perturbation": f"phi' + {NUDGE_RADPS} rad/s at the first touch-down",
            "difference_pct": rows, "parts_at": parts_at(base, nudged), "parted_threshold_pct": PARTED_PCT}


def parts_at(a: list[dict[str, float]], b: list[dict[str, float]]) -> dict[str, Any] | None:
    """The first stride (1-based) where b parts from a: its apex height or its forward speed differs
    by more than PARTED_PCT of a's own value (relative to the quantity, no floor: a slow gait's
    speed is held to the same percentage as a fast one's), one has a flight and the other none, or
    one route has stopped before the other. None: they agree over all their strides (as many in each)."""
    for i in range(max(len(a), len(b))):
        if i >= len(a) or i >= len(b):
            return {"stride": i + 1, "why": "stopped" if i >= len(b) else "the first route stopped"}
        x, y = a[i], b[i]
        if np.isnan(x["apex_z_m"]) != np.isnan(y["apex_z_m"]):
            return {"stride": i + 1, "why": "flight in one route only"}
        if np.isnan(x["apex_z_m"]):
            continue
        if abs(y["apex_z_m"] - x["apex_z_m"]) > PARTED_PCT / 100 * abs(x["apex_z_m"]):
            return {"stride": i + 1, "why": "apex height"}
        if abs(y["apex_dx_mps"] - x["apex_dx_mps"]) > PARTED_PCT / 100 * abs(x["apex_dx_mps"]):
            return {"stride": i + 1, "why": "forward speed"}
    return None


def compare(routes: dict[str, list[dict[str, float]]], base: str = "analytic") -> dict[str, Any]:
    """Per stride, each engine's apex height and forward speed relative to the ``base`` route's [%]."""
    out: dict[str, Any] = {}
    ana = routes[base]
    for eng in ("mujoco", "drake"):
        rows = []
        for a, e in zip(ana, routes[eng]):
            rows.append({k: 100 * (e[k] - a[k]) / abs(a[k]) if a[k] else float("nan") for k in ("apex_z_m", "apex_dx_mps")})
        out[eng] = rows
    return out
