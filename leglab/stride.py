"""The complete stride: a periodic open-loop reference and the leg's hybrid motion under it.

Reference (what the motors and the spring are told, the same for leglab and the engines): over
one period T = te + Ts, the planned stance's phi1(t), phi2(t), k(t) on [0, te]
(:func:`leglab.planner.plan_stance`), then a minimum-jerk swing (:func:`leglab.flight.minimum_jerk`)
of phi1, phi2 and k over Ts from the stance's end (position, rate, acceleration) back to its start,
so the reference is C2 in phi1, phi2 and repeats each stride.

Motion (consistent equations, :mod:`leglab.flight`): the motors are ideal position sources, the
ankle is passive. Stance: the toe pinned, until the normal force reaches zero (lift-off, an
event; if the planned stance ends loaded the toe stays down, pinned, while the swing starts, until
Fn = 0). Flight: the COM ballistic, the toe free, until the toe reaches the ground (touch-down, an
event), then the impact (:mod:`leglab.impact`) and the next stance. The analytic toe never slides
(its friction demand |Ff|/Fn is recorded; the sliding reference is the contact module's job).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicHermiteSpline

from leglab import flight, kinematics
from leglab.errors import ConfigError, PlanError
from leglab.impact import impact
from leglab.params import Params
from leglab.planner import Stance, plan_stance

REFERENCE_SAMPLES = 2001  # samples of the planned stance the reference splines interpolate
_RTOL, _ATOL = 1e-9, 1e-11
MIN_CLEARANCE = 1e-4  # m: a flight whose toe never rises this far has not left the ground


class Reference:
    """The periodic motor and spring reference: t -> (phi1, phi2), rates, accelerations [rad...], k [N/m]."""

    def __init__(self, p: Params, swing_s: float, stance: Stance | None = None):
        if not swing_s > 0:
            raise ConfigError(f"swing time = {swing_s}: out of range; allowed: > 0 s")
        te = p.plan.te
        st = stance if stance is not None else plan_stance(p, t_eval=np.linspace(0.0, te, REFERENCE_SAMPLES))
        self.stance, self.te, self.swing_s, self.period = st, te, float(swing_s), te + float(swing_s)
        t = np.asarray(st.t, float)
        k = np.asarray(st.k, float)
        kd = np.gradient(k, t)
        kdd = np.gradient(kd, t)
        # Swing samples: from the stance's end state back to its start.
        ts = np.linspace(0.0, swing_s, 401)[1:]
        start = [np.array([st.q[i][-1], st.qd[i][-1], st.qdd[i][-1]]) for i in (0, 1)]
        end = [np.array([st.q[i][0], st.qd[i][0], st.qdd[i][0]]) for i in (0, 1)]
        sw = [flight.minimum_jerk(ts, swing_s, start[i], end[i]) for i in (0, 1)]
        ksw = flight.minimum_jerk(ts, swing_s, (k[-1], kd[-1], kdd[-1]), (k[0], kd[0], kdd[0]))
        tt = np.concatenate([t, te + ts])
        y = np.array([np.concatenate([st.q[0], sw[0][0]]), np.concatenate([st.q[1], sw[1][0]]),
                      np.concatenate([st.qd[0], sw[0][1]]), np.concatenate([st.qd[1], sw[1][1]]),
                      np.concatenate([k, ksw[0]])])
        dy = np.array([y[2], y[3], np.concatenate([st.qdd[0], sw[0][2]]), np.concatenate([st.qdd[1], sw[1][2]]),
                       np.concatenate([kd, ksw[1]])])
        self._spline = CubicHermiteSpline(tt, y, dy, axis=1)
        self._dspline = self._spline.derivative()
        # For the ODE's one-point calls: breakpoints as a list (bisect) and per-interval cubics.
        self._x = self._spline.x.tolist()
        self._c = np.ascontiguousarray(np.moveaxis(self._spline.c, 1, 0))  # (intervals, 4, 5)

    def __call__(self, t: float):
        s = float(t) % self.period
        i = min(max(bisect.bisect_right(self._x, s) - 1, 0), len(self._x) - 2)
        h = s - self._x[i]
        c = self._c[i]
        y = ((c[0] * h + c[1]) * h + c[2]) * h + c[3]
        dy = (3 * c[0] * h + 2 * c[1]) * h + c[2]
        return y[:2], y[2:4], dy[2:4], float(y[4])

    def arrays(self, t) -> dict[str, np.ndarray]:
        """phi1, phi2 [rad], their rates and accelerations, k [N/m] at times t (the engines' input)."""
        s = np.asarray(t, float) % self.period
        y, dy = self._spline(s), self._dspline(s)
        return {"q12": y[:2], "qd12": y[2:4], "qdd12": dy[2:4], "k": y[4], "kd": dy[4]}


@dataclass
class StrideRecord:
    """One stride: from a touch-down (t0) to the next (touchdown_s). SI units."""

    t0: float
    liftoff_s: float
    touchdown_s: float
    apex_z_m: float  # highest COM height in flight [m]
    apex_dx_mps: float  # COM forward velocity in flight [m/s]
    max_Fn_N: float
    slip_m: float  # 0: the analytic toe is pinned in stance
    max_friction_ratio: float  # max |Ff|/Fn in stance
    impact: dict[str, Any] = field(default_factory=dict)
    phi_td: float = 0.0  # ankle deflection at the closing touch-down [rad]
    dphi_td: float = 0.0  # and its rate after the impact [rad/s]
    toe_x_td: float = 0.0  # [m]
    traj: dict[str, np.ndarray] = field(default_factory=dict)

    def summary(self) -> dict[str, float]:
        """The per-stride dict of stride.json."""
        return {"apex_z_m": self.apex_z_m, "apex_dx_mps": self.apex_dx_mps, "liftoff_s": self.liftoff_s,
                "touchdown_s": self.touchdown_s, "max_Fn_N": self.max_Fn_N, "slip_m": self.slip_m}


def _state(ref: Reference, t: float, phi3: float, dphi3: float):
    q12, qd12, qdd12, k = ref(t)
    return np.array([q12[0], q12[1], phi3]), np.array([qd12[0], qd12[1], dphi3]), qdd12, k


def _pinned_grf(ankle: flight.Ankle, ref: Reference, t: float, y) -> np.ndarray:
    q, qd, qdd12, k = _state(ref, t, y[0], y[1])
    return np.array(ankle.solve(q, qd, qdd12, k, False)[1:])


def stride(p: Params, ref: Reference, t0: float, phi: float, dphi: float, toe_x: float = 0.0,
           samples: int = 200) -> StrideRecord:
    """One stride from a touch-down at time t0 [s] (toe at rest at (toe_x, 0)), ankle deflection
    phi = phi3 - phi1 [rad] and rate phi' [rad/s] after the impact."""
    mu = p.plan.mu_s
    ankle = flight.Ankle(p)
    q12 = ref(t0)[0]
    y0 = np.array([q12[0] + phi, ref(t0)[1][0] + dphi])
    if _pinned_grf(ankle, ref, t0, y0)[1] <= 0:
        raise PlanError(f"no stance at t = {t0:.4g} s: the normal force is not positive at touch-down")

    def lift(t, y):
        return _pinned_grf(ankle, ref, t, y)[1]

    lift.terminal, lift.direction = True, -1
    horizon = t0 + ref.period
    sol = solve_ivp(flight.pinned_rhs(p, ref), (t0, horizon), y0, rtol=_RTOL, atol=_ATOL, events=lift, dense_output=True)
    if not sol.t_events[0].size:
        raise PlanError(f"the toe stays loaded for a whole period from t = {t0:.4g} s (Fn > 0 throughout): no lift-off")
    t_lo = float(sol.t_events[0][0])
    ts = np.linspace(t0, t_lo, samples)
    ys = sol.sol(ts)
    grf = np.array([_pinned_grf(ankle, ref, t, y) for t, y in zip(ts, ys.T)]).T
    fn_pos = grf[1] > 1e-9
    ratio = float(np.max(np.abs(grf[0][fn_pos]) / grf[1][fn_pos])) if fn_pos.any() else 0.0

    # Flight from rest at the toe, velocities continuous (Fn = 0: no impulse).
    y_lo = sol.sol(t_lo)
    yf0 = np.array([toe_x, 0.0, y_lo[0], 0.0, 0.0, y_lo[1]])
    rhs = flight.flight_rhs(p, ref)

    def land(t, y):
        return y[1]

    land.terminal, land.direction = True, -1

    b3, b1, b2, mt = ankle.b[2], ankle.b[0], ankle.b[1], ankle.mt

    def com_vz(t, y):  # the COM's vertical velocity: Z' + sum_i (b_i / M_tot) (-sin phi_i) phi_i'
        q12, qd12, _, _ = ref(t)
        return y[4] - (b1 * np.sin(q12[0]) * qd12[0] + b2 * np.sin(q12[1]) * qd12[1] + b3 * np.sin(y[2]) * y[5]) / mt

    fsol = solve_ivp(rhs, (t_lo, t_lo + 2 * ref.period), yf0, rtol=_RTOL, atol=_ATOL, events=(land, com_vz),
                     dense_output=True)
    if not fsol.t_events[0].size:
        raise PlanError(f"no touch-down within two periods after lift-off at t = {t_lo:.4g} s")
    t_td = float(fsol.t_events[0][0])
    tf = np.linspace(t_lo, t_td, samples)
    yf = fsol.sol(tf)
    if yf[1].max() < MIN_CLEARANCE:
        raise PlanError(f"the swing hits the ground: after lift-off at t = {t_lo:.4g} s the toe rises only "
                        f"{1e3 * yf[1].max():.3g} mm (< {1e3 * MIN_CLEARANCE} mm) before touching down at {t_td:.4g} s")
    com = [flight.com_state(p, yy[:2], yy[3:5], *_state(ref, t, yy[2], yy[5])[:2]) for t, yy in zip(tf, yf.T)]
    com_z = np.array([c[0][1] for c in com])
    apex_t = [t for t in fsol.t_events[1] if t_lo < t < t_td]
    apex_z = max([float(com_z.max())] + [float(flight.com_state(p, fsol.sol(t)[:2], fsol.sol(t)[3:5],
                                                                *_state(ref, t, fsol.sol(t)[2], fsol.sol(t)[5])[:2])[0][1])
                                         for t in apex_t])
    y_td = fsol.sol(t_td)
    q, qd, _, _ = _state(ref, t_td, y_td[2], y_td[5])
    imp = impact(p, q, qd, y_td[3:5], mu)
    traj = {"t_stance": ts, "phi3_stance": ys[0], "Ff": grf[0], "Fn": grf[1], "t_flight": tf, "toe_xz": yf[:2],
            "phi3_flight": yf[2], "com_z_flight": com_z}
    return StrideRecord(
        t0=t0, liftoff_s=t_lo, touchdown_s=t_td, apex_z_m=apex_z, apex_dx_mps=float(com[0][1][0]),
        max_Fn_N=float(grf[1].max()), slip_m=0.0, max_friction_ratio=ratio,
        impact={"mode": imp.mode, "P_Ns": imp.P.tolist(), "motor_impulse_Nms": imp.motor_impulse.tolist(),
                "kinetic_loss_J": imp.kinetic_before - imp.kinetic_after, "toe_velocity_before_mps": y_td[3:5].tolist()},
        phi_td=float(q[2] - q[0]), dphi_td=float(imp.qd[2] - imp.qd[0]), toe_x_td=float(y_td[0]), traj=traj)


def run_strides(p: Params, ref: Reference, n: int, phi: float, dphi: float, t0: float = 0.0) -> list[StrideRecord]:
    """n strides, each starting where the previous touched down (the same open-loop reference)."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ConfigError(f"strides = {n!r}: out of range; allowed: an integer >= 1")
    out, toe_x = [], 0.0
    for _ in range(n):
        rec = stride(p, ref, t0, phi, dphi, toe_x)
        out.append(rec)
        t0, phi, dphi, toe_x = rec.touchdown_s, rec.phi_td, rec.dphi_td, rec.toe_x_td
    return out


def stride_map(p: Params, ref: Reference, x) -> np.ndarray:
    """The touch-down-to-touch-down map: x = (phase [s], phi [rad], phi' [rad/s]) -> the next x.

    phase = touch-down time minus the reference's period start (0 at the planned touch-down).
    """
    rec = stride(p, ref, float(x[0]), float(x[1]), float(x[2]))
    return np.array([rec.touchdown_s - ref.period, rec.phi_td, rec.dphi_td])


def com_apex_estimate(p: Params, stance: Stance) -> float:
    """A ballistic flight time [s] from the planned stance's end COM velocity (a swing-time start value)."""
    _, v, _ = kinematics.total_com(p, stance.q[:, -1], stance.qd[:, -1])
    return max(2.0 * float(v[1]) / p.leg.g, 0.05)
