"""What several benchmarks share: the sweep's default grid, best-of-n timing, a subset of a batch of stances."""

from __future__ import annotations

import time
from types import SimpleNamespace
from typing import Any, Callable

import numpy as np


def grid(step_deg: float = 1.0, step_rate: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """phi10 [deg] x dphi10 [rad/s] over 37..47 deg x -1.5..1.5 rad/s (11 x 61 points), flattened."""
    phi = np.arange(37.0, 47.0 + 1e-9, step_deg)
    d = np.round(np.arange(-1.5, 1.5 + 1e-9, step_rate), 6)
    P, D = np.meshgrid(phi, d, indexing="ij")
    return P.ravel(), D.ravel()


def best(fn: Callable[[], Any], repeat: int = 3) -> float:
    """Best of ``repeat`` wall times [s] (the machine is shared: the minimum is the least disturbed)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def subset(stance: Any, points: slice) -> SimpleNamespace:
    """The stances ``points`` of a batch (:func:`leglab.stance.grid.plan_batch`'s q, qd, qdd (3, n, N), k (n, N))."""
    return SimpleNamespace(t=stance.t, q=stance.q[:, points], qd=stance.qd[:, points], qdd=stance.qdd[:, points],
                           k=stance.k[points])
