"""The leg's limits (spring.k_min, spring.k_max, leg.motor_torque_max, leg.motor_speed_max) and a
stride's margins against them.

The torque bound is enforced where a motor is a finite servo: leglab's servo law
(:class:`leglab.contact.modes.Hybrid`, saturated), MuJoCo (the motors' forcerange) and Drake (the
servo loop's torque clipped, as an effort limit). The stiffness range and the speed bound are
not things an engine can saturate (k(t) is the reference the device is told; a motor's speed
bound is its torque-speed curve): a stride reports their margins and names them as binding.

Margin of a limit: (bound - peak) / bound for an upper bound, (value - bound) / bound for a lower
one; zero or negative when the limit is reached (a saturated torque) or exceeded: binding.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from leglab.errors import ConfigError
from leglab.model.params import Params


def check(p: Params) -> None:
    """ConfigError when the limits contradict each other (k_min >= k_max)."""
    if not p.spring.k_min < p.spring.k_max:
        raise ConfigError(f"spring.k_min = {p.spring.k_min:g}: out of range; allowed: below spring.k_max = "
                          f"{p.spring.k_max:g} N/m (the device's stiffness range)")


def saturate(p: Params, tau: np.ndarray) -> np.ndarray:
    """Motor torques (2, ...) [N m] clipped to +-leg.motor_torque_max (the servos' saturation)."""
    lim = p.leg.motor_torque_max
    return np.clip(tau, -lim, lim)


def margins(p: Params, k: np.ndarray | None = None, tau: np.ndarray | None = None,
            speed: np.ndarray | None = None) -> dict[str, dict[str, Any]]:
    """Each limit's margin over the samples given: k [N/m] (N,), tau [N m] (2, N) and speed
    [rad/s] (2, N) of motors 1, 2. Keys k_min, k_max, torque, speed; each {bound, value, margin,
    binding}; ``value`` the extreme reached (per motor for torque and speed)."""
    check(p)
    out: dict[str, dict[str, Any]] = {}
    if k is not None and np.size(k):
        lo, hi = float(np.min(k)), float(np.max(k))
        out["k_min"] = _entry(p.spring.k_min, lo, (lo - p.spring.k_min) / p.spring.k_min)
        out["k_max"] = _entry(p.spring.k_max, hi, (p.spring.k_max - hi) / p.spring.k_max)
    for name, arr, bound in (("torque", tau, p.leg.motor_torque_max), ("speed", speed, p.leg.motor_speed_max)):
        if arr is not None and np.size(arr):
            peak = np.max(np.abs(np.asarray(arr, float).reshape(2, -1)), axis=1)
            out[name] = _entry(bound, peak.tolist(), float((bound - peak.max()) / bound))
    return out


def _entry(bound: float, value: Any, margin: float) -> dict[str, Any]:
    return {"bound": float(bound), "value": value, "margin": float(margin), "binding": bool(margin <= 0)}  # at a bound: saturated


def binding(m: dict[str, dict[str, Any]]) -> list[str]:
    """Sentences naming each limit a margins dict (:func:`margins`) exceeds."""
    units = {"k_min": "N/m", "k_max": "N/m", "torque": "N m", "speed": "rad/s"}
    what = {"k_min": "spring stiffness below spring.k_min", "k_max": "spring stiffness above spring.k_max",
            "torque": "motor torque beyond leg.motor_torque_max (saturated in the servos)",
            "speed": "motor speed beyond leg.motor_speed_max (not enforced: reported)"}
    out = []
    for key, e in m.items():
        if e["binding"]:
            val = e["value"] if np.isscalar(e["value"]) else max(e["value"])
            out.append(f"{what[key]}: {val:.4g} {units[key]} against {e['bound']:.4g} {units[key]} "
                       f"(margin {100 * e['margin']:.1f} %)")
    return out
