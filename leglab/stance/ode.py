"""Dormand-Prince 5(4) (scipy's ``RK45``) for many independent initial-value problems at once, each with
its own step sizes and error control.

A stacked ``solve_ivp`` shares one step-size sequence over all its points, so a point's result
depends on its neighbours (to ~rtol). Here every point takes the step sequence it would take alone:
the arithmetic is elementwise over points (stage sums are explicit loops over stages, never a
reduction over points), so a point's trajectory is the same in any batch, of any size, in any order.

The algorithm is scipy's ``RK45`` step by step (Dormand & Prince 1980; Hairer, Norsett & Wanner,
Solving ODEs I, Sec. II.4-5): the same tableau, the initial step of ``select_initial_step``, the
error norm (RMS over a point's components of err / (atol + rtol max(|y|, |y_new|))), the step
factors (safety 0.9, 0.2..10, exponent -1/5, no growth right after a rejection) and the quartic
dense output, evaluated at the requested times.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import RK45

# scipy's own Dormand-Prince tableau (class attributes of scipy.integrate.RK45), as lists per stage
C = RK45.C
A = [[float(a) for a in RK45.A[s, :s]] for s in range(RK45.n_stages)]
B = [float(b) for b in RK45.B]
E = [float(e) for e in RK45.E]
P = RK45.P
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
EXPONENT = -1 / 5  # -1 / (error estimator order + 1)


@dataclass
class Result:
    """``y``: (n_components, G, N) at the requested times; per point: rhs calls and a failure ("" = none)."""

    y: np.ndarray
    nfev: np.ndarray
    failed: np.ndarray


def _rms(x: np.ndarray) -> np.ndarray:
    """RMS over the component axis (0), elementwise over points."""
    acc = x[0] * x[0]
    for row in x[1:]:
        acc = acc + row * row
    return np.sqrt(acc / x.shape[0])


def _stage_sum(coeffs, ks: list[np.ndarray]) -> np.ndarray:
    acc = np.zeros_like(ks[0])
    for c, k in zip(coeffs, ks):
        if c:
            acc = acc + c * k
    return acc


def solve(fun: Callable[..., np.ndarray], t_end: float, y0: np.ndarray, t_eval: np.ndarray,
          rtol: float, atol: float, max_calls: int, indexed: bool = False) -> Result:
    """Integrate y' = fun(t, y) from 0 to ``t_end`` for every point (column of ``y0``).

    ``fun(t, y)``: t (G',), y (n, G') for the active points -> (n, G'), elementwise over points;
    with ``indexed``, ``fun(t, y, idx)`` also gets the active points' indices (G',) (for
    per-point parameters). A point exceeding ``max_calls`` evaluations or reaching a non-finite
    state stops with a failure message and NaN from there on.
    """
    y0 = np.asarray(y0, float)
    n, g = y0.shape
    if not indexed:
        plain = fun
        fun = lambda t, y, idx: plain(t, y)  # noqa: E731
    t_eval = np.asarray(t_eval, float)
    out = np.full((n, g, t_eval.size), np.nan)
    out[:, :, t_eval <= 0.0] = y0[:, :, None]
    t = np.zeros(g)
    y = y0.copy()
    everyone = np.arange(g)
    f = fun(t, y, everyone)
    nfev = np.ones(g, int)
    failed = np.full(g, "", dtype=object)
    # scipy's select_initial_step, per point
    scale = atol + np.abs(y) * rtol
    d0, d1 = _rms(y / scale), _rms(f / scale)
    h0 = np.where((d0 < 1e-5) | (d1 < 1e-5), 1e-6, 0.01 * d0 / np.where(d1 > 0, d1, 1.0))
    h0 = np.minimum(h0, t_end)
    f1 = fun(h0, y + h0 * f, everyone)
    nfev += 1
    d2 = _rms((f1 - f) / scale) / h0
    big = np.maximum(d1, d2)
    h1 = np.where((d1 <= 1e-15) & (d2 <= 1e-15), np.maximum(1e-6, h0 * 1e-3),
                  (0.01 / np.where(big > 0, big, 1.0)) ** (1 / 5))
    h_abs = np.minimum(np.minimum(100 * h0, h1), t_end)
    rejected = np.zeros(g, bool)
    active = np.arange(g)
    while active.size:
        ta, ya, fa, ha = t[active], y[:, active], f[:, active], h_abs[active]
        min_step = 10 * np.abs(np.nextafter(ta, np.inf) - ta)
        ha = np.maximum(ha, min_step)
        t_new = np.minimum(ta + ha, t_end)
        h = t_new - ta
        ks = [fa]
        for s in range(1, 6):
            ks.append(fun(ta + C[s] * h, ya + h * _stage_sum(A[s], ks), active))
        y_new = ya + h * _stage_sum(B, ks)
        f_new = fun(t_new, y_new, active)
        ks.append(f_new)
        nfev[active] += 6
        scale = atol + np.maximum(np.abs(ya), np.abs(y_new)) * rtol
        err = _rms(h * _stage_sum(E, ks) / scale)
        ok = err < 1
        with np.errstate(divide="ignore"):  # err == 0: grow by MAX_FACTOR; shrink is unused (ok)
            factor = SAFETY * err ** EXPONENT
        grow = np.where(err == 0, MAX_FACTOR, np.minimum(MAX_FACTOR, factor))
        grow = np.where(rejected[active], np.minimum(1.0, grow), grow)
        shrink = np.maximum(MIN_FACTOR, factor)
        bad = ~np.isfinite(err) | ~np.all(np.isfinite(y_new), axis=0)
        h_abs[active] = np.where(ok, ha * grow, ha * shrink)
        rejected[active] = ~ok
        acc = np.flatnonzero(ok & ~bad)
        if acc.size:
            _dense(out, active[acc], ta[acc], h[acc], ya[:, acc], [k[:, acc] for k in ks], t_eval)
            t[active[acc]] = t_new[acc]
            y[:, active[acc]] = y_new[:, acc]
            f[:, active[acc]] = f_new[:, acc]
        too_small = ~ok & (h_abs[active] < 10 * np.abs(np.nextafter(ta, np.inf) - ta))
        over = nfev[active] > max_calls
        for j in np.flatnonzero(bad | too_small | over):
            pt = active[j]
            failed[pt] = ("non-finite state" if bad[j] else "step size too small" if too_small[j] else
                          f"more than {max_calls} evaluations") + f" at t = {t[pt]:.6g} s"
        done = (t[active] >= t_end) | (failed[active] != "")
        active = active[~done]
    return Result(out, nfev, failed.astype(str))


def _dense(out: np.ndarray, pts: np.ndarray, t_old: np.ndarray, h: np.ndarray, y_old: np.ndarray,
           ks: list[np.ndarray], t_eval: np.ndarray) -> None:
    """Fill ``out`` at the t_eval in (t_old, t_old + h] of each accepted step (scipy's RkDenseOutput)."""
    lo = np.searchsorted(t_eval, t_old, side="right")
    hi = np.searchsorted(t_eval, t_old + h, side="right")
    counts = hi - lo
    width = int(counts.max()) if counts.size else 0
    if width == 0:
        return
    q = [_stage_sum(P[:, k], ks) for k in range(4)]  # each (n, G'): Q = K^T P, summed over stages
    cols = np.arange(width)
    for c in range(width):  # one sample column at a time: elementwise over points
        sel = np.flatnonzero(counts > c)
        j = lo[sel] + cols[c]
        x = (t_eval[j] - t_old[sel]) / h[sel]
        acc = q[3][:, sel] * x
        for k in (2, 1, 0):
            acc = (acc + q[k][:, sel]) * x
        out[:, pts[sel], j] = y_old[:, sel] + h[sel] * acc
