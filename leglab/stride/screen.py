"""A screen of stance designs for a periodic gait, by the batched planner (no hybrid simulation).

A periodic gait that runs the plan as designed touches down at the period's end in the plan's
start posture, after a flight from the plan's own lift-off. Three necessary conditions can be
judged from the pinned plan alone, for many designs in one vectorized call
(:func:`leglab.stance.margins.plan_many`):

- unloading: the plan's Fn reaches 0 at some t* <= :data:`HORIZON_S` (the stance's natural end;
  te only sets the plan's horizon, the motion on [0, t] does not depend on it), with k > 0 and the
  knee angle inside :data:`leglab.stride.stride.KNEE_RANGE_DEG` (the four-bar short of its toggle) up to it;
- reach: the ballistic COM from t* rises at least to the touch-down posture's COM height,
  z(t*) + max(vz, 0)^2 / (2 g) >= z(0) (else the leg lands before it is back in that posture);
- impact: the COM's velocity jump at a touch-down after that flight, dV = V(0) - V_flight, is
  inside the friction cone, mu_s dV_z >= |dV_x| (the impulse on the COM is M dV; a sticking
  touch-down needs it in the cone);

and the friction the plan needs before it unloads, max |Ff| / Fn over [0, t* - 10 ms] (above
mu_s the toe slides: not excluded, the hybrid physics then decides). The flight time to the
touch-down height is the swing time such a gait needs (a start value for the root finder).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from leglab.design import search as design
from leglab.design.space import DEFAULT_SPACE, base_value
from leglab.model import kinematics
from leglab.model.params import Params
from leglab.stance import margins
from leglab.stride.stride import KNEE_RANGE_DEG

# The stance axes screened: the design search's default space without te (which becomes t*).
AXES: tuple[tuple[str, float, float], ...] = tuple(ax for ax in DEFAULT_SPACE if ax[0] != "plan.te")
HORIZON_S = 0.35  # [s] the longest stance screened (the design space's te bound)
SAMPLES = 351  # samples of each planned stance (1 ms at the horizon)
FRICTION_GUARD_S = 0.01  # [s] the friction demand is judged up to this long before unloading


@dataclass
class Screen:
    """Per-design columns (N,) and the counts of each condition."""

    x: np.ndarray  # (N, len(AXES)) the designs, in the axes' units
    unload_s: np.ndarray  # t* [s] (nan: no unloading within the horizon)
    reach_m: np.ndarray  # ballistic COM rise above the touch-down posture's COM [m]
    flight_s: np.ndarray  # flight time to the touch-down height [s] (nan: out of reach)
    stick_margin_mps: np.ndarray  # mu_s dV_z - |dV_x| [m/s] (>= 0: the impulse is in the cone)
    friction: np.ndarray  # max |Ff| / Fn before unloading [-]
    mu_s: float

    def counts(self) -> dict[str, int]:
        unl = np.isfinite(self.unload_s)
        reach = unl & (self.reach_m >= 0)
        stick = reach & (self.stick_margin_mps >= 0)
        return {"designs": int(self.x.shape[0]), "unload": int(unl.sum()), "reach": int(reach.sum()),
                "stick": int(stick.sum()), "friction_within_mu_s": int((reach & (self.friction <= self.mu_s)).sum()),
                "all": int((stick & (self.friction <= self.mu_s)).sum())}

    def ranked(self) -> np.ndarray:
        """Indices of the designs that reach, best first: by the smaller of the stick margin [m/s]
        and the friction margin mu_s - demand [-] (numerically: a m/s of velocity jump counts as a
        unit of friction coefficient; both near 0 at the boundary, where the ranking matters)."""
        ok = np.flatnonzero(np.isfinite(self.unload_s) & (self.reach_m >= 0))
        score = np.minimum(self.stick_margin_mps[ok], self.mu_s - self.friction[ok])
        return ok[np.argsort(-score, kind="stable")]

    def plan_values(self, i: int) -> dict[str, float]:
        """The [plan] overrides of design i (te = its unloading time)."""
        out = {key.split(".", 1)[1]: float(v) for (key, _, _), v in zip(AXES, self.x[i])}
        out["te"] = float(self.unload_s[i])
        return out


def screen(p: Params, n: int = 4096, seed: int = 0) -> Screen:
    """Plan n Sobol designs over :data:`AXES` (p's other values) and judge the three conditions."""
    lo = np.array([a for _, a, _ in AXES])
    hi = np.array([b for _, _, b in AXES])
    x = qmc.scale(qmc.Sobol(len(AXES), seed=seed).random(n), lo, hi)
    cols = {key: x[:, i] for i, (key, _, _) in enumerate(AXES)}

    def value(key: str) -> np.ndarray:
        if key in cols:
            return cols[key]
        return np.full(n, HORIZON_S if key == "plan.te" else base_value(p, key))

    vals, _, _ = design.stance_values(p, value)
    st = margins.plan_many(p, vals, SAMPLES)
    pos, vel, _ = kinematics.total_com(p, st.q, st.qd)
    g, mu = p.leg.g, float(p.plan.mu_s)
    knee_lo, knee_hi = np.deg2rad(KNEE_RANGE_DEG)
    unload = np.full(n, np.nan)
    reach, flight, stick, friction = (np.full(n, np.nan) for _ in range(4))
    with np.errstate(all="ignore"):
        for i in range(n):
            fn, t = st.Fn[i], st.t[i]
            if not (np.all(np.isfinite(fn)) and fn[0] > 0):
                continue
            neg = np.flatnonzero(fn <= 0)
            if not neg.size:
                continue
            j = int(neg[0])
            if not np.all(st.k[i, :j + 1] > 0):  # no spring realizes the stance before it unloads
                continue
            knee = np.pi - st.q[0, i, :j + 1] - st.q[1, i, :j + 1]  # theta1 (Sec. 2.2): the four-bar's toggle at pi
            if not np.all((knee > knee_lo) & (knee < knee_hi)):
                continue
            unload[i] = t[j - 1] + fn[j - 1] / (fn[j - 1] - fn[j]) * (t[j] - t[j - 1])
            before = t <= unload[i] - FRICTION_GUARD_S
            friction[i] = np.max(np.abs(st.Ff[i, before]) / fn[before]) if before.any() else np.inf
            z, vz, vx = pos[1, i, j - 1], vel[1, i, j - 1], vel[0, i, j - 1]
            z0 = pos[1, i, 0]
            reach[i] = z + max(vz, 0.0) ** 2 / (2 * g) - z0
            disc = vz**2 - 2 * g * (z0 - z)
            if disc < 0:
                continue
            flight[i] = (vz + np.sqrt(disc)) / g
            dv = vel[:, i, 0] - np.array([vx, vz - g * flight[i]])
            stick[i] = mu * dv[1] - abs(dv[0])
    return Screen(x=x, unload_s=unload, reach_m=reach, flight_s=flight, stick_margin_mps=stick, friction=friction,
                  mu_s=mu)
