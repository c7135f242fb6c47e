"""The planned ankle deflection (Eq. 9) and the generalized vibration parameters (Sec. 3.2).

With F0 = phi_m (Kv - Mv w^2) (Eq. 8) and s = w / w0, Eq. 9 from rest reads

    phi(t) = phi_m (sin(w t) - s sin(w t / s)),   w = pi / Td,

so phi(0) = phi'(0) = 0 and its amplitude is set by phi_m, Td and s alone.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from leglab.errors import ConfigError


def deflection(t, phi_m: float, Td: float, s: float, order: int = 0) -> np.ndarray:
    """phi(t) of Eq. 9 [rad] (order 0), or its first/second time derivative (order 1, 2)."""
    if s == 1:
        raise ConfigError("s = 1.0: resonance (Eq. 9 divides by 1 - s^2); allowed: s > 0 and s != 1")
    t = np.asarray(t, dtype=float)
    w = np.pi / Td
    w0 = w / s
    if order == 0:
        return phi_m * (np.sin(w * t) - s * np.sin(w0 * t))
    if order == 1:
        return phi_m * w * (np.cos(w * t) - np.cos(w0 * t))
    if order == 2:
        return phi_m * (-(w**2) * np.sin(w * t) + s * w0**2 * np.sin(w0 * t))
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
