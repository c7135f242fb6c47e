"""The analytic contact reference: a plan's motion on frictional ground, by the consistent physics.

The servos are ideal: phi1(t), phi2(t) are the plan's (its phi1 ODE's dense output and Eq. 11),
and tau1, tau2 are whatever keeps them so. The spring gets the plan's k(t) (and its damper ``spring.damping``); the ankle is passive
(optionally it also gets the plan's own row-3 residual, ``residual=True``: then a pinned toe
follows the plan exactly). The toe is a point on the ground line z = 0 with Coulomb friction,
in one of four modes (:data:`MODES`), each a set of constraints on the free-toe equations
M Q'' + h + s = (F_x, F_z, tau1, tau2, tau_ankle) of :mod:`leglab.freetoe`:

    stick   toe_x'' = toe_z'' = 0                        (GRF from the constraint)
    slide+- toe_z'' = 0,  F_x = -sign(v) mu_k F_z         (v = toe_x', +1 forward, -1 backward)
    flight  F_x = F_z = 0                                (toe free in x and z)

with phi1'' and phi2'' prescribed: 9 linear equations in (Q'', F_x, F_z, tau1, tau2), solved
at every evaluation. Transitions are terminal ``solve_ivp`` events, located on the dense output
to rounding (brentq): stick -> slide when |F_x| reaches mu_s F_z (the toe then moves against
the friction it needed), slide -> stick when v crosses 0 and |F_x| <= mu_s F_z holds with the
toe held (else it slides back), lift-off when F_z reaches 0, touch-down when toe_z returns to 0.
Touch-down is a plastic impact with the servo velocities kept (they are prescribed):

    M (Q'+ - Q'-) = (P_x, P_z, I1, I2, 0),  phi1'+ = phi1'-, phi2'+ = phi2'-,
    toe_z'+ = 0 and toe_x'+ = 0 if |P_x| <= mu_s P_z, else P_x = -sign(toe_x'+) mu_k P_z (the toe
    slides the way the sticking impulse would have held it back from).

Pure numpy/scipy (no engine). A printed plan runs with the consistent physics on its own
phi1(t), phi2(t) and k(t): the physics of the printed motion.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy.integrate import solve_ivp

from leglab import dynamics, freetoe, kinematics, planner
from leglab.errors import PlanError
from leglab.params import Params

STICK, SLIDE_FWD, SLIDE_BACK, FLIGHT, JAM = 0, 1, -1, 2, 3
# per-sample `mode` codes; "jam": held beyond the cone where no mode is consistent (Painleve)
MODES = {STICK: "stick", SLIDE_FWD: "slide+", SLIDE_BACK: "slide-", FLIGHT: "flight", JAM: "jam"}
EXTRA_COLUMNS = ("toe_x", "toe_z", "toe_dx", "toe_dz", "mode")
METHOD = {"ideal": "DOP853", "servo": "BDF"}  # finite servos make the system stiff (BDF: 3x fewer evaluations)
MAX_TRANSITIONS = 200  # a stance has a handful; more is chatter, reported as an error
_STALL = 1e-12  # s: a mode that ends this soon after it began made no progress
_ACC_ROUNDING = 1e-9  # m/s^2: a toe acceleration this small is zero (rounding of the 9x9 solve)


@dataclass
class ContactResult:
    """A plan's motion on frictional ground. Arrays have shape (N,) (q-like ones (3, N)).

    Hip position x, z and velocity dx, dz relative to the toe's touch-down point [m, m/s];
    Ff, Fn the GRF on the leg at the toe [N]; tau1, tau2 the servo torques [N m];
    ankle_residual the torque applied at the ankle besides the spring [N m] (zero: passive);
    toe_x, toe_z, toe_dx, toe_dz the toe [m, m/s]; mode per sample (:data:`MODES`);
    transitions: (time [s], from, to) in order.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    phi: np.ndarray
    k: np.ndarray
    x: np.ndarray
    z: np.ndarray
    dx: np.ndarray
    dz: np.ndarray
    Ff: np.ndarray
    Fn: np.ndarray
    tau1: np.ndarray
    tau2: np.ndarray
    ankle_residual: np.ndarray
    toe_x: np.ndarray
    toe_z: np.ndarray
    toe_dx: np.ndarray
    toe_dz: np.ndarray
    mode: np.ndarray
    transitions: list[tuple[float, str, str]] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)

    def columns(self) -> dict[str, np.ndarray]:
        """The plan.csv columns followed by toe_x, toe_z, toe_dx, toe_dz and mode."""
        q, qd, qdd = self.q, self.qd, self.qdd
        vals = (self.t, q[0], q[1], q[2], self.phi, qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2], self.k,
                self.x, self.z, self.dx, self.dz, self.Ff, self.Fn, self.tau1, self.tau2, self.ankle_residual,
                self.toe_x, self.toe_z, self.toe_dx, self.toe_dz, self.mode)
        return dict(zip(planner.CSV_COLUMNS + EXTRA_COLUMNS, vals))


class _Drive:
    """The plan's inputs at any t: phi1, phi2 (rates, accelerations), k, and what it implies at the ankle
    and for the servos' feed-forward (the consistent inverse dynamics at the planned state)."""

    def __init__(self, p: Params, residual: bool, servo: tuple[float, float] | None):
        plan = p.plan
        self.p, self.residual, self.servo = p, residual, servo
        # the plan's phi1 ODE (Eq. 8, phi1'' from planner.drive), integrated as the planner does
        # (RK45, the plan's tolerances) but with a dense output: the servos are asked at any t
        self.sol = solve_ivp(lambda t, y: [y[1], float(planner.drive(p, t, y[0], y[1])[2][0])], (0.0, plan.te),
                             [np.deg2rad(plan.phi10_deg), plan.dphi10], method="RK45", rtol=plan.rtol, atol=plan.atol,
                             dense_output=True)
        if not self.sol.success:
            raise PlanError(f"contact reference: the plan's phi1 ODE failed: {self.sol.message}")
        self._t, self._val = None, None

    def __call__(self, t: float):
        """((phi1, phi2), rates, accelerations, k [N/m], ankle torque [N m], feed-forward (2,) [N m]) at t [s]."""
        if t == self._t:
            return self._val
        self._t, self._val = t, self._inputs(t)
        return self._val

    def _inputs(self, t: float):
        p1, p1d = self.sol.sol(t)
        a, ad, add, k, phi = planner.drive(self.p, t, p1, p1d)
        tau_ankle, ff = 0.0, None
        if self.residual or self.servo is not None:
            full = self.plan_forces(a, ad, add, k, phi)
            tau_ankle = float(full[2]) if self.residual else 0.0
            ff = full[:2]
        return a, ad, add, float(k), tau_ankle, ff

    def plan_forces(self, a, ad, add, k, phi) -> np.ndarray:
        """(tau1, tau2, ankle residual) of the consistent dynamics at the plan's own state [N m]."""
        q = np.array([a[0], a[1], a[0] + phi[0]])
        qd = np.array([ad[0], ad[1], ad[0] + phi[1]])
        qdd = np.array([add[0], add[1], add[0] + phi[2]])
        return dynamics.generalized_forces(self.p, q, qd, qdd, k)

    def deflection0(self) -> tuple[float, float]:
        """The plan's touch-down deflection phi(0) [rad] and rate phi'(0) [rad/s]."""
        p1, p1d = self.sol.sol(0.0)
        phi = planner.drive(self.p, 0.0, p1, p1d)[4]
        return float(phi[0]), float(phi[1])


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
        torques [N m] (exactly one of the two); moments: :func:`leglab.freetoe.mass_moments` (cached).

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
        if x[6] <= 0 or mode * (v[0] + x[0]) < -_ACC_ROUNDING:
            raise PlanError(f"touch-down impact has no consistent solution: the sticking impulse is outside the "
                            f"friction cone (mu_s = {mu_s}) and sliding gives P_z = {x[6]:.3g} N s, toe_x' = "
                            f"{v[0] + x[0]:.3g} m/s")
    return v + x[:5], x[5:7], mode


class _Hybrid:
    """The mode-wise right-hand side, events and mode logic, with a one-entry cache per call.

    The state y = (Q, Q') (10,), Q = (toe_x, toe_z, phi1, phi2, phi3). With ideal servos the
    phi1, phi2 entries are overridden by the plan's (their derivatives follow it too).
    """

    def __init__(self, p: Params, drive: _Drive):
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


def _initial_state(drive: _Drive) -> np.ndarray:
    """Toe at the origin at rest; the plan's phi1, phi2 and phi3 = phi1 + phi with its touch-down phi(0), phi'(0)."""
    a, ad = drive(0.0)[:2]
    phi0, dphi0 = drive.deflection0()
    return np.array([0.0, 0.0, a[0], a[1], a[0] + phi0, 0.0, 0.0, ad[0], ad[1], ad[0] + dphi0])


def simulate(p: Params, stance: Any = None, t_eval=None, residual: bool = False,
             servo: tuple[float, float] | None = None) -> ContactResult:
    """The plan of ``p`` (its formulation, Td, s, ..., k(t)) on frictional ground (mu_s, mu_k).

    Args:
        p: the parameter set; the plan is re-derived from it (phi1's dense output is needed).
        stance: optional, the :class:`~leglab.planner.Stance` of ``p``; only its times are used
            when ``t_eval`` is None.
        t_eval: output times [s] in [0, te]; default the stance's, else ``n_samples`` over [0, te].
        residual: apply the plan's consistent row-3 residual at the ankle (reproduces the plan
            when the toe sticks).
        servo: None for ideal servos (phi1, phi2 exactly the plan's); or (kp [N m/rad],
            kv [N m s/rad]): each motor gives kp (phi_ref - phi) + kv (phi_ref' - phi') + tau_ff,
            tau_ff the consistent inverse dynamics of the plan (the engines' servo law, continuous).
    """
    plan = p.plan
    if t_eval is None:
        t_eval = stance.t if stance is not None else None
    t_out = planner._time_grid(p, t_eval)
    hy = _Hybrid(p, _Drive(p, residual, servo))
    y = _initial_state(hy.drive)
    run = integrate(hy, 0.0, plan.te, y, hy.settle(0.0, y))
    return _sample(p, hy, run.segments, t_out, run.transitions)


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


def integrate(hy: _Hybrid, t0: float, t_end: float, y: np.ndarray, mode: int,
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


def _sample(p: Params, hy: _Hybrid, segments, t_out: np.ndarray, transitions) -> ContactResult:
    """Every output signal at t_out from the segments' dense outputs."""
    n = len(t_out)
    cols = {name: np.zeros(n) for name in ("k", "Ff", "Fn", "tau1", "tau2", "res", "mode")}
    q, qd, qdd = np.zeros((3, n)), np.zeros((3, n)), np.zeros((3, n))
    toe = np.zeros((4, n))
    starts = np.array([s[0] for s in segments])
    for i, t in enumerate(t_out):
        j = int(np.searchsorted(starts, t, side="right") - 1)
        while j > 0 and segments[j][1] <= segments[j][0]:  # skip zero-length segments
            j -= 1
        _, _, mode, dense = segments[j]
        y = dense(t)
        acc, force, tau, (qa, qda), inputs = hy.evaluate(float(t), y, mode)
        q[:, i], qd[:, i] = qa, qda
        qdd[:, i] = acc[2:]
        toe[:, i] = y[0], y[1], y[5], y[6]
        cols["k"][i], cols["Ff"][i], cols["Fn"][i] = inputs[3], force[0], force[1]
        cols["tau1"][i], cols["tau2"][i], cols["res"][i], cols["mode"][i] = tau[0], tau[1], inputs[4], mode
    hip_c = kinematics.coefficients(p)["hip"]
    hip, hip_v, _ = kinematics.point(hip_c, q, qd)
    meta = {"physics": "consistent", "plan_formulation": p.plan.formulation, "spring_law": p.spring.law,
            "mu_s": p.plan.mu_s, "mu_k": p.plan.mu_k, "residual": hy.drive.residual, "modes": MODES,
            "servo": "ideal" if hy.ideal else {"kp": hy.drive.servo[0], "kv": hy.drive.servo[1], "feedforward": True},
            "solver": {"method": METHOD["ideal" if hy.ideal else "servo"], "rtol": p.plan.rtol, "atol": p.plan.atol, "nfev": hy.nfev,
                       "library": "scipy.integrate.solve_ivp (terminal events per transition)"},
            "segments": [(float(a), float(b), MODES[m]) for a, b, m, _ in segments], "jams": hy.jams}
    return ContactResult(
        t=np.asarray(t_out), q=q, qd=qd, qdd=qdd, phi=q[2] - q[0], k=cols["k"],
        x=toe[0] + hip[0], z=toe[1] + hip[1], dx=toe[2] + hip_v[0], dz=toe[3] + hip_v[1],
        Ff=cols["Ff"], Fn=cols["Fn"], tau1=cols["tau1"], tau2=cols["tau2"], ankle_residual=cols["res"],
        toe_x=toe[0], toe_z=toe[1], toe_dx=toe[2], toe_dz=toe[3], mode=cols["mode"].astype(int),
        transitions=transitions, meta=meta)
