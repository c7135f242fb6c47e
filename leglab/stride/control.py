"""Stride-to-stride control of a gait with the inputs the leg has, designed on leglab's stride map.

Inputs u, one value a stride, chosen at its touch-down from the measured touch-down state:

- ``k_scale``: the stance's k(t) times 1 + (k_scale - 1) w(t / te), w = 64 tau^3 (1 - tau)^3
  (:func:`leglab.stride.stride.knee_bump`'s shape): zero value, rate and curvature at both ends of
  the stance, so k(t) stays continuous from stride to stride whatever the scale;
- ``swing_s``: the swing time [s] (it sets the clock of the next touch-down);
- ``retract_deg``: the swing's knee retraction [deg] (``stride.retract_deg``): the toe lands while it
  is still coming down, so it sets the leg's angles at touch-down.

State x = (phase [s], phi [rad], phi' [rad/s]) after the touch-down (:mod:`leglab.stride.gait`'s
map without toe', which is 0 when the impacts stick). Linearisation about the gait (x*, u*):
x+ - x* = A (x - x*) + B (u - u*), central differences of the map
(:func:`leglab.stride.gait.central_differences`). Gain: discrete LQR,
K = (R + B^T P B)^-1 B^T P A with P from scipy.linalg.solve_discrete_are, Q = diag(1 / SCALE^2)
(gait.SCALE: 0.01 s, 1 deg, 1 rad/s) and R = diag(1 / u_scale^2) (Bryson's rule: each input's allowed half-range,
the ``[control]`` section's ranges: :func:`input_bounds`); u = clip(u* - K (x - x*)).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.linalg import solve_discrete_are

from leglab.contact import limits
from leglab.errors import ConfigError, LeglabError
from leglab.model.params import Params
from leglab.stance.planner import Stance
from leglab.stride import gait
from leglab.stride.disturbances import Disturbance, kick_state
from leglab.stride.stride import Reference, StrideRecord, ground_series, knee_bump, stride

INPUTS = ("k_scale", "swing_s", "retract_deg")
MODES = {"open": (), "variable": INPUTS, "fixed": ("swing_s", "retract_deg")}  # fixed: the stiffness held
U_FD = np.array([1e-3, 1e-5, 1e-2])  # central-difference steps of the inputs
X_FD = np.array([1e-6, 1e-5, 1e-5])  # and of the state [s, rad, rad/s] (the steps of the gait's eigenvalues)
# a landing this soon (x the period) after the stride's touch-down is a bounce of it, in every route
MIN_STRIDE_FRACTION = 0.5


def input_bounds(p: Params, u_star: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each input's allowed (low, high): k_scale in [control.k_scale_min, k_scale_max], the swing time [s] and
    the retraction [deg] within +- control.swing_range_s, retract_range_deg of the gait's u*."""
    c = p.control
    lo = np.array([c.k_scale_min, u_star[1] - c.swing_range_s, u_star[2] - c.retract_range_deg])
    hi = np.array([c.k_scale_max, u_star[1] + c.swing_range_s, u_star[2] + c.retract_range_deg])
    return lo, hi


def bumped_stance(stance: Stance, k_scale: float) -> Stance:
    """The planned stance with k(t) scaled by 1 + (k_scale - 1) w(t / te) (the module docstring)."""
    t = np.asarray(stance.t, float)
    w = knee_bump(t - t[0], t[-1] - t[0], 1.0)[0]
    return dataclasses.replace(stance, k=np.asarray(stance.k, float) * (1.0 + (k_scale - 1.0) * w))


def input_params(p: Params, u: np.ndarray) -> Params:
    """The parameter set a stride under inputs u runs with (its retraction)."""
    return p.replace(stride={"retract_deg": float(u[2])})


def reference(p: Params, stance: Stance, u: np.ndarray) -> Reference:
    """The stride's reference under inputs u = (k_scale, swing_s, retract_deg)."""
    return Reference(input_params(p, u), float(u[1]), bumped_stance(stance, float(u[0])))


def controlled_stride(p: Params, stance: Stance, x: np.ndarray, u: np.ndarray, kick=None, servo=None,
                      motors=None) -> tuple[StrideRecord, Reference]:
    """One stride of leglab's map from the touch-down state x = (phase, phi, phi'[, toe']) under inputs
    u; ``kick``, ``servo`` (None: ideal servos; (kp, kv): the engines' servo law) and ``motors`` (the
    finite servos' phi1, phi2 and rates at the touch-down) as :func:`leglab.stride.stride.stride`'s."""
    ref = reference(p, stance, u)
    toe_dx = float(x[3]) if len(x) > 3 else 0.0
    rec = stride(input_params(p, u), ref, float(x[0]), float(x[1]), float(x[2]), 0.0, toe_dx, kick=kick, servo=servo,
                 motors=motors, min_duration=MIN_STRIDE_FRACTION * ref.period)
    return rec, ref


def wrap_phase(phase: float, period: float) -> tuple[float, int]:
    """(phase - n period, n): a touch-down's phase [s] against the planned touch-down nearest it, in
    [-period / 2, period / 2). The reference is re-planned at each touch-down, so a stride that lands
    more than half a period late (or early) starts the reference's next (or previous) period."""
    n = int(np.floor(phase / period + 0.5))
    return phase - n * period, n


def next_state(rec: StrideRecord, ref: Reference) -> np.ndarray:
    """The touch-down state after a stride: (phase, phi, phi', toe'), the phase wrapped (:func:`wrap_phase`)."""
    phase, _ = wrap_phase(rec.touchdown_s - ref.period, ref.period)
    return np.array([phase, rec.phi_td, rec.dphi_td, rec.toe_dx_td])


READING = ("phase_s", "phi_rad", "dphi_radps", "phi1_rad", "phi2_rad", "dphi1_radps", "dphi2_radps")


def reading(phase: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """READING from the phase [s] and the joints' angles q [rad] and rates qd [rad/s] (phi1, phi2, phi3): phi is
    phi3 - phi1, the motors are phi1, phi2."""
    return np.array([float(phase), q[2] - q[0], qd[2] - qd[0], q[0], q[1], qd[0], qd[1]], float)


def reference_motors(ref: Reference, t: float) -> np.ndarray:
    """The motors' (phi1, phi2 [rad], phi1', phi2' [rad/s]) on the reference ``ref`` at t [s] of its clock."""
    r = ref.arrays(np.array([t]))
    return np.concatenate([r["q12"][:, 0], r["qd12"][:, 0]])


def measure(p: Params, ref: Reference, x: np.ndarray, delay: float, servo=None, motors=None) -> np.ndarray:
    """The touch-down state as the controller reads it (READING): phase [s], then phi [rad], phi' [rad/s] and
    the motors' phi1, phi2 [rad] and rates [rad/s], ``delay`` [s] after the touch-down, from its post-impact state
    x = (phase, phi, phi'[, toe']) under the reference ``ref`` of the stride that landed (``servo``, ``motors`` as
    :func:`controlled_stride`'s; no ``motors``: on the reference). The engines read theirs so (their impact lasts a
    few steps); with finite servos the motors ring after a landing, so this is not x."""
    x = np.asarray(x, float)
    if delay == 0.0:  # the post-impact instant
        m = np.asarray(motors, float) if motors is not None else reference_motors(ref, float(x[0]))
        return np.concatenate([x[:3], m])
    toe_dx = float(x[3]) if len(x) > 3 else 0.0
    s = ground_series(p, ref, float(x[0]), float(x[1]), float(x[2]), 0.0, toe_dx, delay, servo, motors)
    return reading(float(x[0]), s["q"][-1], s["qd"][-1])


def servo_reading(p: Params, ref: Reference, x_star: np.ndarray, delay: float, servo: tuple[float, float]) -> np.ndarray:
    """The gait's touch-down state as a leg with finite servos reads it (:func:`measure`): the gait's post-impact
    ankle state x* with the motors as one stride of the servo law from x* lands them (they get no impulse, so
    they leave their reference and ring). What the finite-servo routes regulate with control.reference_reading = 'servo'."""
    landed = stride(p, ref, float(x_star[0]), float(x_star[1]), float(x_star[2]), servo=servo)
    return measure(p, ref, x_star, delay, servo, landed.motors_td)


def linearise(p: Params, stance: Stance, x_star: np.ndarray, u_star: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A (3, 3), B (3, 3)): the map's Jacobians in the state and in every input at (x*, u*)."""
    def f_x(x):
        return next_state(*controlled_stride(p, stance, np.append(x, 0.0), u_star))[:3]

    def f_u(u):
        return next_state(*controlled_stride(p, stance, np.append(x_star, 0.0), u))[:3]

    return gait.central_differences(f_x, x_star, X_FD), gait.central_differences(f_u, u_star, U_FD)


def lqr(a: np.ndarray, b: np.ndarray, u_scale: np.ndarray, x_scale: np.ndarray | None = None) -> np.ndarray:
    """The discrete LQR gain K (m, n) for x+ = A x + B u, Q = diag(1 / x_scale^2) (None: gait.SCALE, the
    first n), R = diag(1 / u_scale^2)."""
    x_scale = gait.SCALE[:a.shape[0]] if x_scale is None else np.asarray(x_scale, float)
    q = np.diag(1.0 / x_scale ** 2)
    r = np.diag(1.0 / np.asarray(u_scale, float) ** 2)
    s = solve_discrete_are(a, b, q, r)
    return np.linalg.solve(r + b.T @ s @ b, b.T @ s @ a)


@dataclass
class Controller:
    """u = clip(u* - K (y - y*) - Ki xi, lo, hi) on the inputs it uses (the others held at u*): y the touch-down
    state as read (:func:`measure`; the first d = K's columns of it), y* the one regulated, xi the integral of the
    apex's relative errors (:meth:`accumulate`; only with an integral gain Ki), x* the gait's post-impact state
    (where a run starts; with ``start``, a post-impact state z of the servo law's, the motors too)."""

    mode: str
    x_star: np.ndarray  # (3,)
    u_star: np.ndarray  # (3,) k_scale, swing_s, retract_deg
    gain: np.ndarray  # (len(used), d): d = 3 (phase, phi, phi') designed on ideal servos, 7 (READING) on the servo law
    lo: np.ndarray  # (3,) each input's allowed low and high (:func:`input_bounds`)
    hi: np.ndarray
    used: tuple[str, ...] = ()
    a: np.ndarray | None = None
    b: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)
    y_star: np.ndarray | None = None  # the reading regulated (READING; its first d parts are used; None given: x*)
    integral_gain: np.ndarray | None = None  # (len(used), 2) on xi, the summed relative apex errors (None: none)
    apex_star: np.ndarray | None = None  # (2,) the apex height [m] and speed [m/s] xi sums the errors from
    # (7,) the post-impact state z a finite-servo run starts at: phase [s], phi [rad], phi' [rad/s], phi1, phi2 [rad],
    # phi1', phi2' [rad/s] (None: x* with the motors on the reference)
    start: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.y_star is None:
            self.y_star = self.x_star

    def __call__(self, y: np.ndarray, xi: np.ndarray | None = None) -> np.ndarray:
        """The inputs for the reading y and the integral xi (:meth:`accumulate`; None: zero)."""
        u = self.u_star.copy()
        if self.used:
            cols, d = [INPUTS.index(n) for n in self.used], self.gain.shape[1]  # d: the reading's part the gain weighs
            u[cols] = self.u_star[cols] - self.gain @ (np.asarray(y, float)[:d] - self.y_star[:d])
            if self.integral_gain is not None and xi is not None:
                u[cols] -= self.integral_gain @ xi
        return np.clip(u, self.lo, self.hi)

    def accumulate(self, xi: np.ndarray, apex: tuple[float, float], u: np.ndarray) -> np.ndarray:
        """xi after a stride of apex (height [m], speed [m/s]) under inputs u: xi + apex / apex* - 1, held (the
        anti-windup) while a used input sits on its bound or the stride had no flight (NaN apex)."""
        if self.integral_gain is None:
            return xi
        cols = [INPUTS.index(n) for n in self.used]
        e = np.asarray(apex, float) / self.apex_star - 1.0
        if not np.all(np.isfinite(e)) or np.any(np.isclose(u[cols], self.lo[cols]) | np.isclose(u[cols], self.hi[cols])):
            return xi
        return xi + e

    def to_dict(self) -> dict[str, Any]:
        extra = {} if self.integral_gain is None else {"integral_gain": self.integral_gain.tolist(),
                                                         "apex_star": self.apex_star.tolist()}
        if self.start is not None:
            extra["start"] = self.start.tolist()
        return {"mode": self.mode, "inputs": list(self.used), "x_star": self.x_star.tolist(), "u_star": self.u_star.tolist(),
                "y_star": self.y_star.tolist(), "gain": self.gain.tolist(), **extra,
                "bounds": [self.lo.tolist(), self.hi.tolist()], **self.info}


def design(mode: str, x_star: np.ndarray, u_star: np.ndarray, a: np.ndarray, b: np.ndarray,
           bounds: tuple[np.ndarray, np.ndarray], y_star: np.ndarray | None = None, x_scale: np.ndarray | None = None,
           info: dict[str, Any] | None = None) -> Controller:
    """The controller of ``mode`` (MODES: open, variable, fixed) from the map's Jacobians A (n, n), B (n, 3: all
    inputs) in the reading's coordinates, the inputs' (low, high) ``bounds`` (:func:`input_bounds`), whose half-ranges
    weigh them, and the state's ``x_scale`` (:func:`lqr`); ``y_star`` the reading regulated (:func:`measure`;
    None: x*), ``info`` what the design adds to control.json. Designed on ideal servos (n = 3) the gain is the
    post-impact state's: the reading differs from it by 0.03 % in phi' on the gait (1 ms;
    tests/leglab/stride/test_control.py checks under 1 %)."""
    if mode not in MODES:
        raise ConfigError(f"control mode = {mode!r}: unknown; allowed: {', '.join(MODES)}")
    used, info = MODES[mode], dict(info or {})
    lo, hi = (np.asarray(v, float) for v in bounds)
    if not used:
        return Controller(mode, x_star, u_star, np.zeros((0, a.shape[0])), lo, hi, used, a, b,
                          {**info, "closed_loop_eigenvalues": eigenvalues(a)}, y_star)
    cols = [INPUTS.index(n) for n in used]
    bu = b[:, cols]
    k = lqr(a, bu, 0.5 * (hi - lo)[cols], x_scale)
    return Controller(mode, x_star, u_star, k, lo, hi, used, a, bu, {**info, "closed_loop_eigenvalues": eigenvalues(a - bu @ k)},
                      y_star)


def eigenvalues(m: np.ndarray) -> list[list[float]]:
    """Eigenvalues as [re, im], largest modulus first."""
    ev = sorted(np.linalg.eigvals(m), key=lambda z: -abs(z))
    return [[float(z.real), float(z.imag)] for z in ev]


def row(i: int, x: np.ndarray, u: np.ndarray, apex_z: float, apex_dx: float, duration: float,
        margins: dict[str, Any], **extra: float | bool) -> dict[str, Any]:
    """One stride's entry of control.json, any route: its touch-down state x, inputs u, the flight's
    apex height [m] and speed [m/s], the stride's duration [s], the limits' margins and ``extra``
    (a route's own: whether the disturbance's kick acted, ``kicked``; an engine's touch-down time t_td_s
    and apex position apex_x_m)."""
    return {"stride": i, "phase_s": float(x[0]), "phi_rad": float(x[1]), "dphi_radps": float(x[2]),
            **{name: float(v) for name, v in zip(INPUTS, u)}, "apex_z_m": apex_z, "apex_dx_mps": apex_dx,
            "duration_s": float(duration), "limits": margins, **extra}


def run_map(p: Params, stance: Stance, ctl: Controller, case: Disturbance, n: int, t_kick: float,
            servo: tuple[float, float] | None = None) -> dict[str, Any]:
    """n controlled strides of leglab's map under ``case``: per-stride rows (the touch-down state as read,
    :func:`measure`, control.read_delay_s after it) and the fall (None: none). Stride i runs
    case.params_at(p, i); its flight gets the kick at t_kick [s] of its clock when case.kicks(i). ``servo``:
    None for ideal servos, (kp, kv) for the engines' servo law (the motors start at ctl.start's, or on the
    reference, and carry their state from stride to stride)."""
    rows: list[dict[str, Any]] = []
    fall = None
    motors = ctl.start[3:] if servo is not None and ctl.start is not None else None
    x = np.append(ctl.x_star, 0.0)
    y, xi = ctl.y_star, np.zeros(2)
    for i in range(1, n + 1):
        u = ctl(y, xi)
        pi = case.params_at(p, i)
        kick = (t_kick, lambda y, m=pi.total_mass: kick_state(case, y, m)) if case.kicks(i) else None
        try:
            rec, ref = controlled_stride(pi, stance, x, u, kick, servo, motors)
        except LeglabError as exc:
            fall = {"stride": i, "why": str(exc)}
            break
        k = ref.arrays(np.linspace(x[0], rec.touchdown_s, 200))["k"]
        rows.append(row(i, y, u, rec.apex_z_m, rec.apex_dx_mps, rec.touchdown_s - x[0], limits.margins(pi, k),
                        kicked=bool(rec.kicked)))
        x = next_state(rec, ref)
        xi = ctl.accumulate(xi, (rec.apex_z_m, rec.apex_dx_mps), u)
        motors = rec.motors_td if servo is not None else None
        if i == n:  # the last stride's reading would feed no decision
            break
        try:
            y = measure(pi, ref, x, p.control.read_delay_s, servo, motors)
        except LeglabError as exc:
            fall = {"stride": i + 1, "why": str(exc)}
            break
    return {"strides": rows, "fall": fall}
