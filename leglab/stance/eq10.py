"""Eq. 10, the conditions of a normal stance, as named predicates.

"The body mass" is the rack's point mass m at the hip, so x, z are the hip's coordinates.
Works on any source of (t, dx, z, Ff, Fn): a plan, or what MuJoCo produced. Arrays may carry
leading grid axes; the time axis is last.
"""

from __future__ import annotations

from typing import Any

import numpy as np

HEIGHT_LIMIT = 0.01  # m, |z(lift) - z(stand)| < 0.01 m (Eq. 10)


def _first_time(t: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """Time of the first True along the last axis, NaN where there is none."""
    idx = np.argmax(bad, axis=-1)
    return np.where(bad.any(axis=-1), t[idx], np.nan)


def friction_ratio(Ff, Fn) -> np.ndarray:
    """|Ff| / Fn, +inf where Fn <= 0 (no friction can hold a foot that is not pressed down)."""
    Ff, Fn = np.asarray(Ff, float), np.asarray(Fn, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(Fn > 0, np.abs(Ff) / np.where(Fn > 0, Fn, 1.0), np.inf)


def evaluate_arrays(t, dx, z, Ff, Fn, mu_s: float) -> dict[str, dict[str, np.ndarray]]:
    """Eq. 10 vectorized: per predicate value, limit, pass and first violation time [s]."""
    t, dx, z, Fn = (np.asarray(a, float) for a in (t, dx, z, Fn))
    ratio = friction_ratio(Ff, Fn)
    dz = np.abs(z[..., -1] - z[..., 0])
    out = {
        "forward_velocity": {"value": dx.min(axis=-1), "limit": 0.0, "rule": "min(dx) > 0",
                             "pass": dx.min(axis=-1) > 0, "first_violation_t": _first_time(t, dx <= 0)},
        "height_return": {"value": dz, "limit": HEIGHT_LIMIT, "rule": "|z(te) - z(0)| < 0.01 m",
                          "pass": dz < HEIGHT_LIMIT, "first_violation_t": np.where(dz < HEIGHT_LIMIT, np.nan, t[-1])},
        "normal_force": {"value": Fn.min(axis=-1), "limit": 0.0, "rule": "min(Fn) > 0",
                         "pass": Fn.min(axis=-1) > 0, "first_violation_t": _first_time(t, Fn <= 0)},
        "friction": {"value": ratio.max(axis=-1), "limit": mu_s, "rule": "max(|Ff|/Fn) < mu_s",
                     "pass": ratio.max(axis=-1) < mu_s, "first_violation_t": _first_time(t, ratio >= mu_s)},
    }
    return out


def all_pass(result: dict[str, dict[str, Any]]) -> np.ndarray:
    """True where every predicate of Eq. 10 holds."""
    return np.logical_and.reduce([r["pass"] for r in result.values()])


def binding(result: dict[str, dict[str, Any]]) -> np.ndarray:
    """Name of the first violated predicate in time ('' where all pass)."""
    names = list(result)
    times = np.stack([np.where(np.asarray(result[n]["pass"]), np.inf, np.nan_to_num(result[n]["first_violation_t"], nan=np.inf))
                      for n in names])
    first = np.argmin(times, axis=0)
    return np.where(np.isfinite(times.min(axis=0)), np.array(names)[first], "")


def evaluate(t, dx, z, Ff, Fn, mu_s: float) -> dict[str, Any]:
    """Eq. 10 for one stance, as JSON-ready plain values (plan.json's ``constraints``)."""
    res = evaluate_arrays(t, dx, z, Ff, Fn, mu_s)
    out: dict[str, Any] = {}
    for name, r in res.items():
        ft = float(r["first_violation_t"])
        out[name] = {"rule": r["rule"], "value": float(r["value"]), "limit": float(r["limit"]),
                     "pass": bool(r["pass"]), "first_violation_t": None if np.isnan(ft) else ft}
    return out


def evaluate_stance(stance, mu_s: float) -> dict[str, Any]:
    """Eq. 10 on a :class:`leglab.stance.planner.Stance`."""
    return evaluate(stance.t, stance.dx, stance.z, stance.Ff, stance.Fn, mu_s)
