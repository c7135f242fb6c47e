"""The complete stride: a periodic open-loop reference and the leg's hybrid motion under it.

Reference (what the motors and the spring are told, the same for leglab and the engines): over
one period T = te + Ts, the planned stance's phi1(t), phi2(t), k(t) on [0, te]
(:func:`leglab.stance.planner.plan_stance`), then a minimum-jerk swing (:func:`leglab.stride.flight.minimum_jerk`)
of phi1, phi2 and k over Ts from the stance's end (position, rate, acceleration) back to its start,
so the reference is C2 in phi1, phi2 and repeats each stride.

Motion: the analytic contact reference's hybrid physics (:mod:`leglab.contact.reference`: the free-toe
consistent equations, ideal position servos, a passive ankle under k(t) and its damper, Coulomb
friction mu_s / mu_k): the toe sticks, slides, lifts off and lands as the physics says. A stride
runs from one touch-down (after its plastic impact) to the impact that ends the next flight in
which the toe rose at least :data:`MIN_CLEARANCE` (shorter hops belong to the stance). In flight
the whole leg's COM is ballistic (the rig holds the rack level), so the apex is exact.
"""

from __future__ import annotations

import bisect
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from leglab.contact import modes as hybrid
from leglab.errors import ConfigError, NoFlightError
from leglab.model import consistent, freetoe, kinematics
from leglab.model.params import Params
from leglab.stance.planner import Stance, plan_stance
from leglab.stride import flight

REFERENCE_SAMPLES = 2001  # samples of the planned stance the reference splines interpolate
# solve_ivp's (rtol, atol) for a stride: the default stride's lift-off, touch-down, apex and speed are
# the same to 5 digits as at the plan's 1e-10 (ideal servos 2.7x, the engines' servo law 10x faster)
TOLERANCE = (1e-8, 1e-10)
MIN_CLEARANCE = 1e-4  # m: a flight whose toe never rises this far has not left the ground
FF_TAPER_S = 0.02  # s: a finite servo's stance feed-forward fades out over this much of the swing
KNEE_RANGE_DEG = (0.0, 180.0)  # theta1 = pi - phi1 - phi2 strictly inside: folded flat / straight (four-bar toggle)
SERIES_DT = 2.5e-4  # s: a stride's uniform time series (the engines' stance step), for the per-period figures


def knee_bump(t, T: float, height: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The swing's knee retraction: height 64 tau^3 (1 - tau)^3, tau = t / T, and its rate and
    acceleration (zero rate and acceleration at both ends; peak ``height`` [rad] at mid-swing)."""
    tau = np.clip(np.asarray(t, float) / T, 0.0, 1.0)
    u = tau * (1 - tau)
    y = 64 * height * u**3
    v = 64 * height * 3 * u**2 * (1 - 2 * tau) / T
    a = 64 * height * (6 * u * (1 - 2 * tau) ** 2 - 6 * u**2) / T**2
    return y, v, a


def _check_knee(t: np.ndarray, theta1: np.ndarray) -> None:
    """ConfigError when the reference's knee angle theta1 = pi - phi1 - phi2 (Sec. 2.2) leaves
    KNEE_RANGE_DEG: at 180 deg the knee is straight and the four-bar driving the shank is at its
    toggle (no torque reaches the shank; MuJoCo and Drake diverge there); at 0 it folds flat."""
    lo, hi = np.deg2rad(KNEE_RANGE_DEG)
    bad = (theta1 <= lo) | (theta1 >= hi)
    if bad.any():
        i = int(np.argmax(bad))
        raise ConfigError(f"the reference's knee angle theta1 = {np.rad2deg(theta1[i]):.4g} deg at t = {t[i]:.4g} s: out "
                          f"of range; allowed: {KNEE_RANGE_DEG[0]:g} < theta1 < {KNEE_RANGE_DEG[1]:g} deg over the whole "
                          "stride (a straight knee is the four-bar's toggle)")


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
        sw[1] = tuple(a + b for a, b in zip(sw[1], knee_bump(ts, swing_s, np.deg2rad(p.stride.retract_deg))))
        kend, kstart = (k[-1], kd[-1], kdd[-1]), (k[0], kd[0], kdd[0])
        lo, hi = p.spring.k_min, p.spring.k_max
        ksw = flight.minimum_jerk(ts, swing_s, kend, kstart)
        leaves = ksw[0].min() < lo or ksw[0].max() > hi
        if leaves and lo < min(k[0], k[-1]) and max(k[0], k[-1]) < hi:
            # the quintic overshoots the spring's range: the bounded form instead, kept at least halfway from
            # the ends to each bound (the device is never driven onto its stop). A stance ending outside the
            # range is refused on its own k and keeps the plain quintic.
            guard = (0.5 * (lo + min(k[0], k[-1])), 0.5 * (hi + max(k[0], k[-1])))
            ksw = flight.bounded_minimum_jerk(ts, swing_s, kend, kstart, *guard)
        tt = np.concatenate([t, te + ts])
        y = np.array([np.concatenate([st.q[0], sw[0][0]]), np.concatenate([st.q[1], sw[1][0]]),
                      np.concatenate([st.qd[0], sw[0][1]]), np.concatenate([st.qd[1], sw[1][1]]),
                      np.concatenate([k, ksw[0]])])
        dy = np.array([y[2], y[3], np.concatenate([st.qdd[0], sw[0][2]]), np.concatenate([st.qdd[1], sw[1][2]]),
                       np.concatenate([kd, ksw[1]])])
        self._spline = CubicHermiteSpline(tt, y, dy, axis=1)
        _check_knee(tt, np.pi - y[0] - y[1])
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
    apex_z_m: float  # highest COM height in flight, before touch-down [m]
    apex_dx_mps: float  # COM forward velocity in flight [m/s]
    max_Fn_N: float
    slip_m: float  # the toe's displacement from touch-down to lift-off [m]
    max_friction_ratio: float  # max |Ff|/Fn in stance (<= mu_s: the toe slides rather than exceed it)
    # the closing touch-down: mode, ground impulse P_Ns (x, z) [N s], toe_velocity_before_mps, the motors'
    # impulses motor_impulse_Nms [N m s], the angles q_td_rad and Q' = (toe x', z', phi1', phi2', phi3')
    # before and after it (qdot_before, qdot_after) [m/s, rad/s], and Q'' before it (qddot_before) [m/s^2, rad/s^2]
    impact: dict[str, Any] = field(default_factory=dict)
    phi_td: float = 0.0  # ankle deflection at the closing touch-down [rad]
    dphi_td: float = 0.0  # and its rate after the impact [rad/s]
    toe_x_td: float = 0.0  # [m]
    toe_dx_td: float = 0.0  # the toe's velocity after the impact [m/s] (0: it sticks)
    modes: list[str] = field(default_factory=list)  # the contact modes the stance went through
    transitions: list[tuple[float, str, str]] = field(default_factory=list)
    motors_td: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # phi1, phi2, rates after the impact
    kicked: bool = False  # a kick (stride's ``kick``) acted in this stride's flight
    traj: dict[str, np.ndarray] = field(default_factory=dict)

    def summary(self) -> dict[str, float]:
        """The per-stride dict of stride.json."""
        return {"apex_z_m": self.apex_z_m, "apex_dx_mps": self.apex_dx_mps, "liftoff_s": self.liftoff_s,
                "touchdown_s": self.touchdown_s, "max_Fn_N": self.max_Fn_N, "slip_m": self.slip_m}


@dataclass(frozen=True)
class PreImpact:
    """The state at a touch-down before its impact, at reference time t0 [s]: q (phi1, phi2, phi3) [rad] and
    Q' = (toe x', z', phi1', phi2', phi3') [m/s, rad/s], Q'' [m/s^2, rad/s^2] (5,)."""

    t0: float
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray

    @classmethod
    def closing(cls, rec: StrideRecord, ref: Reference) -> PreImpact:
        """The state before the impact that closes leglab's stride ``rec`` (its record's ``impact``)."""
        imp = rec.impact
        return cls(rec.touchdown_s - ref.period, np.array(imp["q_td_rad"]), np.array(imp["qdot_before"]),
                   np.array(imp["qddot_before"]))


class _ReferenceDrive:
    """The reference as :mod:`leglab.contact.reference`'s drive; no ankle torque but the spring's and damper's.

    servo None: ideal servos. Or (kp, kv): the engines' servo law, kp (phi_ref - phi) + kv
    (phi_ref' - phi') + tau_ff, tau_ff the planned stance's consistent torques (tau1, tau2) faded
    to 0 over the first :data:`FF_TAPER_S` of the swing (the engines take theirs from their own
    inverse dynamics of the same planned stance).
    """

    residual = False
    motor_limits = True  # a finite servo saturates at leg.motor_torque_max (leglab.contact.limits)

    def __init__(self, p: Params, ref: Reference, servo: tuple[float, float] | None = None):
        self.ref, self.servo = ref, servo
        st = ref.stance
        # the consistent inverse dynamics of the planned stance (whatever formulation planned it)
        self._t, self._tau = np.asarray(st.t, float), consistent.generalized_forces(p, st.q, st.qd, st.qdd, st.k)[:2]

    def __call__(self, t: float):
        q12, qd12, qdd12, k = self.ref(t)
        ff = None
        if self.servo is not None:
            s = float(t) % self.ref.period
            fade = min(max(1.0 - (s - self.ref.te) / FF_TAPER_S, 0.0), 1.0)
            ff = fade * np.array([np.interp(min(s, self.ref.te), self._t, tau) for tau in self._tau])
        return q12, qd12, qdd12, k, 0.0, ff


def _start(hy: hybrid.Hybrid, t0: float, phi: float, dphi: float, toe_x: float, toe_dx: float, motors=None):
    """The state y (10,) and mode at a touch-down: the toe on the ground at toe_x moving at toe_dx;
    the motors on the reference, or at ``motors`` = (phi1, phi2, phi1', phi2') (finite servos)."""
    q12, qd12 = hy.drive.ref(t0)[:2]
    if motors is not None:
        q12, qd12 = np.asarray(motors[:2], float), np.asarray(motors[2:], float)
    y = np.array([toe_x, 0.0, q12[0], q12[1], q12[0] + phi, toe_dx, 0.0, qd12[0], qd12[1], qd12[0] + dphi])
    if toe_dx == 0.0:
        return y, hy.settle(t0, y)
    return y, hy.slide(t0, y, hybrid.SLIDE_FWD if toe_dx > 0 else hybrid.SLIDE_BACK)


Kick = tuple[float, Callable[[np.ndarray], np.ndarray]]  # (time [s], flight state y -> y after it)


def stride(p: Params, ref: Reference, t0: float, phi: float, dphi: float, toe_x: float = 0.0,
           toe_dx: float = 0.0, samples: int = 200, servo: tuple[float, float] | None = None,
           motors=None, with_series: bool = False, kick: Kick | None = None, min_duration: float = 0.0) -> StrideRecord:
    """One stride from a touch-down at time t0 [s]: toe at (toe_x, 0) moving at toe_dx [m/s], ankle
    deflection phi = phi3 - phi1 [rad] and rate phi' [rad/s], all after the impact. ``servo``:
    None for ideal servos, or (kp, kv) for the engines' servo law (:class:`_ReferenceDrive`; the
    motors start on the reference at t0 unless ``motors`` gives their (phi1, phi2, phi1', phi2')).
    ``with_series``: also sample the whole stride every SERIES_DT (traj["series"]: t, Ff, Fn, toe, com,
    tau, speed). ``kick``: at its time, if the toe is then in flight, the state y (10,) is replaced
    by what the function returns (a disturbance: the toe's height for a step in the ground, its
    velocity for a push); the apex and speed are then the flight's after it. ``min_duration`` [s]: a
    landing sooner than this after t0 is a bounce of the stance (the stride goes on through it, within the
    same two periods, and its stance numbers (slip, max Fn, friction ratio, modes) span the bounce), as the
    engines' stride runs count one (:data:`leglab.stride.control.MIN_STRIDE_FRACTION`); 0: every landing
    after a flight ends the stride."""
    hy = hybrid.Hybrid(p, _ReferenceDrive(p, ref, servo))
    y, mode = _start(hy, t0, phi, dphi, toe_x, toe_dx, motors)
    run, split = _integrate(hy, t0, t0 + 2 * ref.period, y, mode, kick)
    while run.touchdown is not None and run.t - t0 < min_duration:  # a bounce: the stride goes on from its impact
        more, more_split = _integrate(hy, run.t, t0 + 2 * ref.period, run.y, run.mode, None if split is not None else kick)
        split = split if more_split is None else len(run.segments) + more_split
        run = hybrid.Run(run.segments + more.segments, run.transitions + more.transitions, more.t, more.y, more.mode,
                         more.touchdown)
    if run.touchdown is None:
        raise NoFlightError(f"no stride from t = {t0:.4g} s: the toe does not leave the ground (rising "
                        f">= {1e3 * MIN_CLEARANCE} mm) and land again within two periods")
    # the flight: the last segment, or the two a kick split it into (when the flight after the kick is the
    # stride's last; a toe left below MIN_CLEARANCE lands into the stance and the last flight is a later one)
    kicked = split is not None
    first_flight = split - 1 if kicked and split == len(run.segments) - 1 else len(run.segments) - 1
    t_lo, t_td = run.segments[first_flight][0], run.t
    # a toe that leaves at once (Fn <= 0 right after the impact) has a stance of zero length
    ts = np.linspace(t0, t_lo, samples if t_lo > t0 else 1)
    st = _sample(hy, run.segments[:first_flight] or run.segments[-1:], ts)
    fn_pos = st["Fn"] > 1e-9
    ratio = float(np.max(np.abs(st["Ff"][fn_pos]) / st["Fn"][fn_pos])) if fn_pos.any() else 0.0
    tf = np.linspace(run.segments[-1][0], t_td, samples)
    fl = _sample(hy, run.segments[-1:], tf)
    # the COM in flight is ballistic: its highest point before touch-down, exactly, from the lift-off state
    com, vcom = flight.com_state(p, fl["toe"][:2, 0], fl["toe"][2:, 0], fl["q"][:, 0], fl["qd"][:, 0])
    rise = min(max(vcom[1] / p.leg.g, 0.0), t_td - tf[0])
    apex_z = float(com[1] + vcom[1] * rise - 0.5 * p.leg.g * rise**2)
    com_z = _com(p, fl)[1]
    series = None
    if with_series:
        grid = np.append(np.arange(t0, t_td, SERIES_DT), t_td)  # ending on the ground, before the impact
        whole = _sample(hy, run.segments, grid)
        series = _series(p, grid, whole)
    y_td = run.y
    q1, qd1 = (y_td[2], y_td[7]) if servo is not None else (ref(t_td)[0][0], ref(t_td)[1][0])
    v_after = np.concatenate([y_td[5:7], y_td[7:10] if servo is not None else [*ref(t_td)[1], y_td[9]]])
    v_before = np.concatenate([fl["toe"][2:, -1], fl["qd"][:, -1]])
    a_before = hy.evaluate(float(t_td), run.segments[-1][3](t_td), hybrid.FLIGHT)[0]
    impulse, td_mode = run.touchdown
    modes = [m for _, _, m, _ in run.segments[:first_flight]]
    traj = {"t_stance": ts, "phi3_stance": st["q"][2], "Ff": st["Ff"], "Fn": st["Fn"], "toe_x_stance": st["toe"][0],
            "mode_stance": st["mode"], "t_flight": tf, "toe_xz": fl["toe"][:2], "phi3_flight": fl["q"][2],
            "com_z_flight": com_z, "series": series}
    return StrideRecord(
        t0=t0, liftoff_s=float(t_lo), touchdown_s=float(t_td), apex_z_m=apex_z, apex_dx_mps=float(vcom[0]),
        max_Fn_N=float(st["Fn"].max()), slip_m=float(st["toe"][0, -1] - toe_x), max_friction_ratio=ratio,
        impact={"mode": hybrid.MODES[td_mode], "P_Ns": np.asarray(impulse).tolist(),
                "toe_velocity_before_mps": fl["toe"][2:, -1].tolist(),
                "motor_impulse_Nms": motor_impulse(p, fl["q"][:, -1], v_before, v_after).tolist(),
                "q_td_rad": fl["q"][:, -1].tolist(), "qdot_before": v_before.tolist(), "qdot_after": v_after.tolist(),
                "qddot_before": np.asarray(a_before, float).tolist()},
        phi_td=float(y_td[4] - q1), dphi_td=float(y_td[9] - qd1), toe_x_td=float(y_td[0]), toe_dx_td=float(y_td[5]),
        motors_td=(float(y_td[2]), float(y_td[3]), float(y_td[7]), float(y_td[8])),
        modes=sorted({hybrid.MODES[m] for m in modes}), transitions=run.transitions, kicked=kicked, traj=traj)


def motor_impulse(p: Params, q: np.ndarray, v_before: np.ndarray, v_after: np.ndarray) -> np.ndarray:
    """The motors' angular impulses (2,) [N m s] in a plastic touch-down at angles q (phi1, phi2, phi3):
    the phi1, phi2 rows of M(q) (v+ - v-), v = Q' = (toe x', z', phi1', phi2', phi3') before and after.
    The ground's impulse acts on the toe's rows only and the ankle's spring and damper give none, so
    these rows are what the motors gave (ideal servos hold their rates through it; finite ones give 0)."""
    return (freetoe.mass_matrix(p, np.asarray(q, float)) @ (np.asarray(v_after, float) - np.asarray(v_before, float)))[2:4]


def _integrate(hy: hybrid.Hybrid, t0: float, t_end: float, y: np.ndarray, mode: int,
               kick: Kick | None) -> tuple[hybrid.Run, int | None]:
    """One stride's hybrid run (to its touch-down) and where a kick split it (the index of the first
    segment after it; None: no kick acted). The run is split at the kick's time when that falls inside
    it with the toe in flight (a disturbance acts in flight only)."""
    whole = (hy, t0, t_end, y, mode)
    if kick is None or not t0 < kick[0] < t_end:
        return hybrid.integrate(*whole, stop_clearance=MIN_CLEARANCE, tol=TOLERANCE), None
    head = hybrid.integrate(hy, t0, kick[0], y, mode, stop_clearance=MIN_CLEARANCE, tol=TOLERANCE)
    if head.touchdown is not None:
        return head, None
    if head.mode != hybrid.FLIGHT:
        return hybrid.integrate(*whole, stop_clearance=MIN_CLEARANCE, tol=TOLERANCE), None
    tail = hybrid.integrate(hy, kick[0], t_end, kick[1](head.y.copy()), hybrid.FLIGHT, stop_clearance=MIN_CLEARANCE,
                            tol=TOLERANCE)
    return hybrid.Run(head.segments + tail.segments, head.transitions + tail.transitions, tail.t, tail.y, tail.mode,
                      tail.touchdown), len(head.segments)


def ground_series(p: Params, ref: Reference, t0: float, phi: float, dphi: float, toe_x: float = 0.0,
                  toe_dx: float = 0.0, duration: float = 1e-3, servo: tuple[float, float] | None = None,
                  motors=None) -> dict[str, np.ndarray]:
    """The motion for ``duration`` [s] after a touch-down at t0 (the start of :func:`stride`'s next
    stride, cut short): series t, Ff, Fn, toe, com every SERIES_DT, ending at t0 + duration (the
    landing window of a route's last landing)."""
    hy = hybrid.Hybrid(p, _ReferenceDrive(p, ref, servo))
    y, mode = _start(hy, t0, phi, dphi, toe_x, toe_dx, motors)
    run = hybrid.integrate(hy, t0, t0 + duration, y, mode, tol=TOLERANCE)
    grid = np.append(np.arange(t0, run.t, SERIES_DT), run.t)
    whole = _sample(hy, run.segments, grid)
    return _series(p, grid, whole)


def _series(p: Params, t: np.ndarray, s: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A route's series from sampled motion: t, Ff, Fn [N], toe, com (N, 2) [m], the motors' torque
    tau [N m] and speed [rad/s] (N, 2) (the limits' margins), and q, qd (N, 3) [rad, rad/s]."""
    return {"t": t, "Ff": s["Ff"], "Fn": s["Fn"], "toe": s["toe"][:2].T, "com": _com(p, s).T, "tau": s["tau"].T,
            "speed": s["qd"][:2].T, "q": s["q"].T, "qd": s["qd"].T}


def _com(p: Params, s: dict[str, np.ndarray]) -> np.ndarray:
    """The whole leg's COM (x, z) in the world [m], (2, N), from sampled q and the toe."""
    return s["toe"][:2] + kinematics.total_com(p, s["q"], s["qd"])[0]


def _sample(hy: hybrid.Hybrid, segments, t: np.ndarray) -> dict[str, np.ndarray]:
    """q, q' (3, N), toe (x, z, x', z') (4, N), Ff, Fn, mode (N,), the motors' torques tau (2, N) [N m]
    at times t within ``segments``."""
    starts = np.array([s[0] for s in segments])
    n = len(t)
    out = {"q": np.zeros((3, n)), "qd": np.zeros((3, n)), "toe": np.zeros((4, n)), "Ff": np.zeros(n), "Fn": np.zeros(n),
           "mode": np.zeros(n, int), "tau": np.zeros((2, n))}
    for i, ti in enumerate(t):
        j = int(np.clip(np.searchsorted(starts, ti, side="right") - 1, 0, len(segments) - 1))
        while j > 0 and segments[j][1] <= segments[j][0]:  # skip zero-length segments
            j -= 1
        mode, dense = segments[j][2], segments[j][3]
        y = dense(ti)
        _, force, tau, (q, qd), _ = hy.evaluate(float(ti), y, mode)
        out["q"][:, i], out["qd"][:, i], out["toe"][:, i] = q, qd, (y[0], y[1], y[5], y[6])
        out["tau"][:, i] = tau[:2]
        out["Ff"][i], out["Fn"][i], out["mode"][i] = force[0], force[1], mode
    return out


def stride_map(p: Params, ref: Reference, x) -> np.ndarray:
    """The touch-down-to-touch-down map, after the impacts: x = (phase [s], phi [rad], phi' [rad/s],
    toe' [m/s]) -> the next x. phase = touch-down time minus the reference's period start (0 at the
    planned touch-down); toe' = 0 when the impact sticks.
    """
    rec = stride(p, ref, float(x[0]), float(x[1]), float(x[2]), 0.0, float(x[3]))
    return np.array([rec.touchdown_s - ref.period, rec.phi_td, rec.dphi_td, rec.toe_dx_td])
