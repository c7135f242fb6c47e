"""The planned ankle deflection (Eq. 9) and the generalized vibration parameters (Sec. 3.2).

With F0 = phi_m (Kv - Mv w^2) (Eq. 8) and s = w / w0, Eq. 9 from rest reads

    phi(t) = phi_m (sin(w t) - s sin(w t / s)),   w = pi / Td,

so phi(0) = phi'(0) = 0 and its amplitude is set by phi_m, Td and s alone. A touch-down state
phi(0) = phi0, phi'(0) = dphi0 (the paper fixes both at 0) adds the free solution of
Mv phi'' + Kv phi = F0 sin(w t) that matches it, w0 = w / s:

    phi(t) = phi_m (sin(w t) - s sin(w0 t)) + phi0 cos(w0 t) + (dphi0 / w0) sin(w0 t).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from leglab.errors import ConfigError


def deflection(t, phi_m, Td, s, order: int = 0, phi0=0.0, dphi0=0.0) -> np.ndarray:
    """phi(t) of Eq. 9 [rad] (order 0), or its first/second time derivative (order 1, 2).

    ``phi0`` [rad], ``dphi0`` [rad/s]: the deflection and its rate at touch-down (t = 0).
    Every parameter may be an array broadcasting against ``t`` (one stance per row).
    """
    if np.any(np.asarray(s) == 1):
        raise ConfigError("s = 1.0: resonance (Eq. 9 divides by 1 - s^2); allowed: s > 0 and s != 1")
    t = np.asarray(t, dtype=float)
    w = np.pi / np.asarray(Td, float)
    w0 = w / s
    c, d = np.cos(w0 * t), np.sin(w0 * t)
    if order == 0:
        return phi_m * (np.sin(w * t) - s * d) + phi0 * c + dphi0 / w0 * d
    if order == 1:
        return phi_m * w * (np.cos(w * t) - c) - phi0 * w0 * d + dphi0 * c
    if order == 2:
        return phi_m * (-(w**2) * np.sin(w * t) + s * w0**2 * d) - w0**2 * (phi0 * c + dphi0 / w0 * d)
    raise ValueError(f"order = {order}; allowed: 0, 1, 2")


def generalized_stiffness(Mv: float, Td: float, s: float) -> float:
    """Kv = pi^2 Mv / (Td^2 s^2) (Eq. 8, second line) [N m/rad]."""
    return np.pi**2 * Mv / (Td**2 * s**2)


def forcing_amplitude(Mv: float, Td: float, s: float, phi_m: float) -> float:
    """F0 = phi_m (Kv - Mv w^2) (Eq. 8, first line) [N m]."""
    w = np.pi / Td
    return phi_m * (generalized_stiffness(Mv, Td, s) - Mv * w**2)


def s_for_zero_return(Td: float, te: float, s_lo: float = 0.3, s_hi: float = 0.9999, n: int = 4000) -> list[float]:
    """Every s in (s_lo, s_hi) with phi(te) = 0 (the rule stated in Sec. 3.1), ascending."""
    f = lambda s: np.sin(np.pi * te / Td) - s * np.sin(np.pi * te / (Td * s))  # noqa: E731
    grid = np.linspace(s_lo, s_hi, n)
    vals = f(grid)
    return [brentq(f, a, b, xtol=1e-14) for a, b, va, vb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]) if va * vb < 0]
