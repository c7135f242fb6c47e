"""The routes of ``python -m validate stride``: leglab's strides, per period as the engines', and how
the routes are compared (per-stride differences, the first stride where two routes part, leglab's
sensitivity to its own start).

A route is a list of per-period stride dicts (:func:`validate.stride.periods.per_period`: apex_z_m,
apex_dx_mps, liftoff_s, touchdown_s, max_Fn_N, slip_m) over n periods of the reference.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.errors import ConfigError, NoFlightError, PlanError
from leglab.model.params import Params
from leglab.stride.stride import Reference, StrideRecord, stride
from validate.stride.periods import concat, per_period

TAIL_PERIODS = 0.1  # every route runs this much past its last period (the last landing's impulse window)
MAX_TOUCHDOWNS_PER_PERIOD = 20  # a route bouncing more often than this has stopped making strides
NUDGE_RADPS = 1e-6  # [rad/s] the sensitivity check's change of the first touch-down's ankle rate
PARTED_PCT = 2.0  # [%] strides whose apex height or speed differ by more than this have parted
SPEED_FLOOR = 1.0  # [m/s] speeds are compared relative to at least this (the plan's touch-down speed is 1.27 m/s)


def analytic_strides(p: Params, ref: Reference, n: int, phi: float, dphi: float,
                     servo: tuple[float, float] | None = None) -> tuple[list[StrideRecord], str]:
    """Touch-down-to-touch-down strides of the open-loop reference until n periods are covered
    (ideal servos, or the engines' servo law); the note says why it stopped early."""
    out: list[StrideRecord] = []
    t0, toe_x, toe_dx, motors = 0.0, 0.0, 0.0, None
    while t0 < (n + TAIL_PERIODS) * ref.period and len(out) < MAX_TOUCHDOWNS_PER_PERIOD * n:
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
    return out, ""


def route_strides(recs: list[StrideRecord], ref: Reference, n: int) -> list[dict[str, float]]:
    """leglab's per-period stride entries, from its strides' series (as the engines') and impacts."""
    impulses = [(r.touchdown_s, r.impact["P_Ns"]) for r in recs]
    return per_period(concat([r.traj["series"] for r in recs]), ref.period, n, impulses)


def sensitivity(base: list[dict[str, float]], nudged: list[dict[str, float]]) -> dict[str, Any]:
    """How soon one route's strides part from themselves when the first touch-down's ankle rate
    changes by NUDGE_RADPS: per stride the apex height and speed differences [%], and the first
    stride that has parted (:func:`parts_at`; null: none within the run). No engine is involved."""
    rows = [{k: 100 * (y[k] - x[k]) / abs(x[k]) if x[k] else float("nan") for k in ("apex_z_m", "apex_dx_mps")}
            for x, y in zip(base, nudged)]
    return {"route": "analytic_servo", "perturbation": f"phi' + {NUDGE_RADPS} rad/s at the first touch-down",
            "difference_pct": rows, "parts_at": parts_at(base, nudged), "parted_threshold_pct": PARTED_PCT}


def parts_at(a: list[dict[str, float]], b: list[dict[str, float]]) -> dict[str, Any] | None:
    """The first stride (1-based) where b parts from a: its apex height differs by more than
    PARTED_PCT, its forward speed by more than PARTED_PCT of max(|a's|, SPEED_FLOOR), one has a
    flight and the other none, or one route has stopped. None: they agree over all of a's strides."""
    for i in range(len(a)):
        if i >= len(b):
            return {"stride": i + 1, "why": "stopped"}
        x, y = a[i], b[i]
        if np.isnan(x["apex_z_m"]) != np.isnan(y["apex_z_m"]):
            return {"stride": i + 1, "why": "flight in one route only"}
        if np.isnan(x["apex_z_m"]):
            continue
        if abs(y["apex_z_m"] - x["apex_z_m"]) > PARTED_PCT / 100 * abs(x["apex_z_m"]):
            return {"stride": i + 1, "why": "apex height"}
        if abs(y["apex_dx_mps"] - x["apex_dx_mps"]) > PARTED_PCT / 100 * max(abs(x["apex_dx_mps"]), SPEED_FLOOR):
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
