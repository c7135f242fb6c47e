"""The contact modes' mechanics behind :mod:`leglab.contact.reference`: the constrained free-toe equations
of each mode, the plastic touch-down impact, the mode logic and the hybrid integration.

Modes (stick, slide+, slide-, flight, jam) and their equations are stated in
:mod:`leglab.contact.reference`'s docstring. :class:`Hybrid` evaluates them for a drive (the servos' inputs
at any t: ideal position sources or a finite servo law) and :func:`integrate` runs solve_ivp mode
by mode with terminal events, each transition resolved by the rules there.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from scipy.integrate import solve_ivp

from leglab.contact import limits
from leglab.errors import PlanError
from leglab.model import freetoe
from leglab.model.params import Params

STICK, SLIDE_FWD, SLIDE_BACK, FLIGHT, JAM = 0, 1, -1, 2, 3
# per-sample `mode` codes; "jam": held beyond the cone where no mode is consistent (Painleve)
MODES = {STICK: "stick", SLIDE_FWD: "slide+", SLIDE_BACK: "slide-", FLIGHT: "flight", JAM: "jam"}
METHOD = {"ideal": "DOP853", "servo": "BDF"}  # finite servos make the system stiff (BDF: 3x fewer evaluations)
MAX_TRANSITIONS = 200  # a stance has a handful; more is chatter, reported as an error
_STALL = 1e-12  # s: a mode that ends this soon after it began made no progress
_ACC_ROUNDING = 1e-9  # m/s^2: a toe acceleration this small is zero (rounding of the 9x9 solve)
_VEL_ROUNDING = 1e-12  # m/s: a toe velocity this small after an impact is zero (rounding of the 9x9 solve)


def _system(mass: np.ndarray, mode: int, mu_k: float, ideal: bool) -> np.ndarray:
    """The 9x9 matrix of the unknowns (Q'' or a velocity jump, F_x, F_z, tau1, tau2) for one mode.

    Rows 0-4: the equations of motion (GRF and servo torques moved to the left); rows 5-6: the
    servos (ideal: phi1, phi2 prescribed; else their torques given); rows 7-8: the contact mode.
    """
    a = np.zeros((9, 9))
    a[:5, :5] = mass
    a[0, 5] = a[1, 6] = a[2, 7] = a[3, 8] = -1.0
    if ideal:
        a[5, 2] = a[6, 3] = 1.0
    else:
        a[5, 7] = a[6, 8] = 1.0
    if mode == STICK:
        a[7, 0] = a[8, 1] = 1.0
    elif mode in (SLIDE_FWD, SLIDE_BACK):
        a[7, 1] = 1.0
        a[8, 5], a[8, 6] = 1.0, mode * mu_k
    else:
        a[7, 5] = a[8, 6] = 1.0
    return a


def solve_mode(p: Params, mode: int, q: np.ndarray, qd: np.ndarray, k: float, tau_ankle: float, mu_k: float,
               accel12: np.ndarray | None = None, torque12: np.ndarray | None = None, moments=None):
    """The constrained dynamics of one contact mode at one state.

    Args:
        mode: a :data:`MODES` code; q, qd: (phi1, phi2, phi3) [rad] and rates [rad/s];
        k: spring stiffness [N/m]; tau_ankle: ankle torque besides spring and damper [N m];
        accel12: ideal servos, the prescribed phi1'', phi2'' [rad/s^2]; or torque12: the servo
        torques [N m] (exactly one of the two); moments: :func:`leglab.model.freetoe.mass_moments` (cached).

    Returns:
        Q'' (5,) [m/s^2, rad/s^2], GRF (F_x, F_z) on the leg [N], servo torques (tau1, tau2) [N m].
    """
    ideal = accel12 is not None
    b = np.zeros(9)
    mass, h = freetoe.equations(p, q, qd, moments)
    b[:5] = -(h + freetoe.spring(p, q, k) + freetoe.damping(p, q, qd))
    b[4] += tau_ankle
    b[5:7] = accel12 if ideal else torque12
    x = np.linalg.solve(_system(mass, mode, mu_k, ideal), b)
    return x[:5], x[5:7], x[7:9]


def impact(p: Params, q: np.ndarray, v: np.ndarray, ideal: bool = True) -> tuple[np.ndarray, np.ndarray, int]:
    """Plastic touch-down: the velocity after, the impulse (P_x, P_z) on the leg [N s], the mode after.

    ``v`` is Q' before (5,). Ideal servos keep phi1', phi2' (their impulses are unknowns); finite
    servos give no impulse. The ankle gets none (spring and damper are finite).
    """
    mu_s, mu_k = p.plan.mu_s, p.plan.mu_k
    mass = freetoe.mass_matrix(p, q)

    def solve(mode: int) -> np.ndarray:
        a = _system(mass, mode, mu_k, ideal)
        b = np.zeros(9)
        if mode == STICK:
            b[7:9] = -v[:2]  # the toe stops
        else:
            b[7] = -v[1]  # it stops sinking; rows 8: P_x = -sign(v_x) mu_k P_z
        return np.linalg.solve(a, b)

    x = solve(STICK)
    mode = STICK
    if abs(x[5]) > mu_s * x[6]:
        # the toe slides the way the sticking impulse had to hold it back from, if that is consistent
        mode = SLIDE_BACK if x[5] > 0 else SLIDE_FWD
        x = solve(mode)
        if x[6] <= 0 or mode * (v[0] + x[0]) < -_VEL_ROUNDING:
            raise PlanError(f"touch-down impact has no consistent solution: the sticking impulse is outside the "
                            f"friction cone (mu_s = {mu_s}) and sliding gives P_z = {x[6]:.3g} N s, toe_x' = "
                            f"{v[0] + x[0]:.3g} m/s")
    after = v + x[:5]
    after[1] = 0.0  # the constraint's own zeros, not rounding residue (a next mode test compares with 0)
    if mode == STICK:
        after[0] = 0.0
    return after, x[5:7], mode


class Hybrid:
    """The mode-wise right-hand side, events and mode logic, with a one-entry cache per call.

    The state y = (Q, Q') (10,), Q = (toe_x, toe_z, phi1, phi2, phi3). With ideal servos the
    phi1, phi2 entries are overridden by the plan's (their derivatives follow it too).
    """

    def __init__(self, p: Params, drive: Any):
        self.p, self.drive = p, drive
        self.mu_s, self.mu_k = p.plan.mu_s, p.plan.mu_k
        self.ideal = drive.servo is None
        self.moments = freetoe.mass_moments(p)
        self.jams: list[float] = []  # times the toe jammed (no consistent mode; it sticks)
        self.nfev = 0
        self._key: tuple | None = None
        self._val: tuple | None = None

    def state(self, t: float, y: np.ndarray):
        """(q, q') of the angles at (t, y) and the drive's inputs."""
        inputs = self.drive(t)
        a, ad = inputs[0], inputs[1]
        if self.ideal:
            return np.array([a[0], a[1], y[4]]), np.array([ad[0], ad[1], y[9]]), inputs
        return y[2:5].copy(), y[7:10].copy(), inputs

    def evaluate(self, t: float, y: np.ndarray, mode: int):
        """(Q'', GRF, tau, (q, q'), drive inputs) at (t, y) in ``mode``."""
        key = (t, y.tobytes(), mode)
        if key == self._key:
            return self._val
        self.nfev += 1
        q, qd, inputs = self.state(t, y)
        a, ad, add, k, tau_ankle, ff = inputs
        held = STICK if mode == JAM else mode
        if self.ideal:
            qdd, force, tau = solve_mode(self.p, held, q, qd, k, tau_ankle, self.mu_k, accel12=add, moments=self.moments)
        else:
            kp, kv = self.drive.servo
            servo = kp * (a - q[:2]) + kv * (ad - qd[:2]) + ff
            if getattr(self.drive, "motor_limits", False):  # the motors' torque bound (the stride's leg)
                servo = limits.saturate(self.p, servo)
            qdd, force, tau = solve_mode(self.p, held, q, qd, k, tau_ankle, self.mu_k, torque12=servo, moments=self.moments)
        self._key, self._val = key, (qdd, force, tau, (q, qd), inputs)
        return self._val

    def rhs(self, mode: int) -> Callable:
        def f(t, y):
            qdd, _, _, (_, qd), _ = self.evaluate(t, y, mode)
            out = np.concatenate([y[5:7], qd, qdd])
            # the constrained toe coordinates stay exactly where the constraint holds them
            if mode in (STICK, JAM):
                out[[0, 1, 5, 6]] = 0.0
            elif mode != FLIGHT:
                out[[1, 6]] = 0.0
            return out
        return f

    def events(self, mode: int) -> list[tuple[Callable, int | None]]:
        """(event function, mode it leads to; None = decide at the event) for ``mode``."""
        force = lambda t, y: self.evaluate(t, y, mode)[1]  # noqa: E731
        if mode == STICK:
            return [(lambda t, y: self.mu_s * force(t, y)[1] - force(t, y)[0], SLIDE_BACK),
                    (lambda t, y: self.mu_s * force(t, y)[1] + force(t, y)[0], SLIDE_FWD),
                    (lambda t, y: force(t, y)[1], FLIGHT)]  # the mode it leads to is checked for consistency
        if mode == JAM:  # until friction is back inside the cone (then an ordinary stick), or lift-off
            return [(lambda t, y: abs(force(t, y)[0]) - self.mu_s * force(t, y)[1], STICK),
                    (lambda t, y: force(t, y)[1], FLIGHT)]
        if mode in (SLIDE_FWD, SLIDE_BACK):
            return [(lambda t, y: mode * y[5], None), (lambda t, y: force(t, y)[1], FLIGHT)]
        return [(lambda t, y: y[1], None)]

    def settle(self, t: float, y: np.ndarray) -> int:
        """The mode of a toe on the ground at rest in x: stick if friction can hold it, else a consistent slide."""
        fx, fz = self.evaluate(t, y, STICK)[1]
        if fz > 0 and abs(fx) <= self.mu_s * fz:
            return STICK
        if fz <= 0:
            return self.leave(t, y)
        return self.slide(t, y, SLIDE_BACK if fx > 0 else SLIDE_FWD)  # against the friction it needed

    def slide(self, t: float, y: np.ndarray, direction: int) -> int:
        """Slide ``direction`` if that is consistent (F_z > 0 and, from rest, the toe accelerates that way), else lift off.

        With friction coupling the toe's tangential and normal accelerations, a slide from rest can
        be inconsistent (Painleve's case: F_z > 0 only with the toe accelerating backwards).
        """
        acc, (_, fz) = self.evaluate(t, y, direction)[:2]
        from_rest = y[5] == 0.0  # a moving toe may decelerate; one at rest must start the slide's way
        if fz > 0 and (not from_rest or direction * acc[0] >= -_ACC_ROUNDING):
            return direction
        return self.leave(t, y)

    def leave(self, t: float, y: np.ndarray) -> int:
        """Flight, if the free toe does not accelerate into the ground; else, with the toe at rest, stick
        (jammed); else no consistent mode (PlanError)."""
        acc = self.evaluate(t, y, FLIGHT)[0]
        if acc[1] >= -_ACC_ROUNDING:
            return FLIGHT
        if y[5] == 0.0:
            # Painleve's inconsistent case with the toe at rest: an impulsive friction force keeps
            # it there (Lecornu's "dynamic jamming"), so it sticks beyond the cone for a while
            self.jams.append(float(t))
            return JAM
        raise PlanError(f"contact reference: no consistent contact mode at t = {t:.6g} s (stick needs |Ff| > mu_s Fn, "
                        f"slide and flight are inconsistent: Painleve's case, mu_s = {self.mu_s}, mu_k = {self.mu_k}); "
                        "allowed: a plan whose contact has a consistent mode (e.g. a lower mu_k)")


@dataclass
class Run:
    """What :func:`integrate` did: the segments (t0, t1, mode, dense output), the transitions
    (time [s], from, to), and where it stopped (time, state, mode; ``touchdown`` the impact's
    impulse (P_x, P_z) [N s] and mode when it stopped at a touch-down, else None)."""

    segments: list[tuple[float, float, int, Any]]
    transitions: list[tuple[float, str, str]]
    t: float
    y: np.ndarray
    mode: int
    touchdown: tuple[np.ndarray, int] | None = None


def integrate(hy: Hybrid, t0: float, t_end: float, y: np.ndarray, mode: int,
              stop_clearance: float | None = None, tol: tuple[float, float] | None = None) -> Run:
    """The hybrid motion from (t0, y) in ``mode`` until t_end [s]: each mode a solve_ivp run with
    terminal events, each transition resolved as the module docstring says.

    stop_clearance: stop after the impact that ends a flight in which the toe rose at least this
    high [m] (a stride's touch-down); shorter hops are part of the stance.
    tol: solve_ivp's (rtol, atol); default the plan's.
    """
    p = hy.p
    rtol, atol = tol if tol is not None else (p.plan.rtol, p.plan.atol)
    segments: list[tuple[float, float, int, Any]] = []
    transitions: list[tuple[float, str, str]] = []
    stalls = 0
    y = np.array(y, float)
    while True:
        evs = hy.events(mode)
        funcs = []
        for fn, _ in evs:
            fn.terminal, fn.direction = True, -1
            funcs.append(fn)
        sol = solve_ivp(hy.rhs(mode), (t0, t_end), y, method=METHOD["ideal" if hy.ideal else "servo"], rtol=rtol,
                        atol=atol, events=funcs, dense_output=True)
        if not sol.success:
            raise PlanError(f"contact reference ({MODES[mode]}) failed at t = {sol.t[-1]:.6g} s: {sol.message}")
        t1 = float(sol.t[-1])
        segments.append((t0, t1, mode, sol.sol))
        if sol.status == 0 or t1 >= t_end:
            return Run(segments, transitions, t1, sol.y[:, -1].copy(), mode)
        fired = next(i for i, te_i in enumerate(sol.t_events) if len(te_i))
        y = sol.y_events[fired][0].copy()
        new = evs[fired][1]
        touchdown = None
        if mode in (SLIDE_FWD, SLIDE_BACK) and new is None:  # the toe's velocity crossed zero
            y[5] = 0.0
            if t1 - t0 < _STALL and transitions and transitions[-1][1] == "stick":
                # it stopped as soon as it started: at the cone with mu_k = mu_s the slide's initial
                # acceleration is zero to rounding and then turns back, so the slide was not
                # consistent after all (Painleve's case); the toe leaves the ground if it can
                new = hy.leave(t1, y)
            else:
                new = hy.settle(t1, y)
            if new == mode:  # it cannot keep sliding the way it stopped: hold it
                new = STICK
        elif mode == FLIGHT:  # touch-down
            y[1] = 0.0
            q, qd, _ = hy.state(t1, y)
            v = np.concatenate([y[5:7], qd])
            v_after, impulse, new = impact(p, q, v, hy.ideal)
            y[5:] = v_after
            touchdown = (impulse, new)
            new = hy.settle(t1, y) if new == STICK else hy.slide(t1, y, new)
        elif new == FLIGHT:
            new = hy.leave(t1, y)
        elif mode == JAM:  # back inside the cone
            new = hy.settle(t1, y)
        else:  # stick -> slide at the friction cone
            new = hy.slide(t1, y, new)
        transitions.append((t1, MODES[mode], MODES[new]))
        if touchdown is not None and stop_clearance is not None:
            rise = float(np.max(sol.sol(np.linspace(t0, t1, 64))[1]))
            if rise >= stop_clearance:
                return Run(segments, transitions, t1, y, new, touchdown)
        stalls = stalls + 1 if t1 - t0 < _STALL else 0
        if stalls > 5 or len(transitions) > MAX_TRANSITIONS:
            raise PlanError(f"contact reference chatters near t = {t1:.6g} s ({len(transitions)} transitions, "
                            f"last {MODES[mode]} -> {MODES[new]}); allowed: a stance with at most "
                            f"{MAX_TRANSITIONS} contact transitions")
        t0, mode = t1, new
