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
    toe_z'+ = 0 and toe_x'+ = 0 if |P_x| <= mu_s P_z, else P_x = -sign(toe_x'-) mu_k P_z.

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

STICK, SLIDE_FWD, SLIDE_BACK, FLIGHT = 0, 1, -1, 2
MODES = {STICK: "stick", SLIDE_FWD: "slide+", SLIDE_BACK: "slide-", FLIGHT: "flight"}  # per-sample `mode` codes
EXTRA_COLUMNS = ("toe_x", "toe_z", "toe_dx", "toe_dz", "mode")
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
    """The plan's prescribed inputs at any t: phi1, phi2 (rates, accelerations), k, ankle torque."""

    def __init__(self, p: Params, residual: bool):
        plan = p.plan
        _, _, self.sol = planner.integrate_phi1(p, np.deg2rad(plan.phi10_deg), plan.dphi10, np.zeros(1))
        self.p, self.residual = p, residual

    def __call__(self, t: float):
        """((phi1, phi2), rates, accelerations, k [N/m], ankle torque [N m]) at t [s]."""
        p1, p1d = self.sol.sol(t)
        a, ad, add, k, phi = planner.drive(self.p, t, p1, p1d)
        tau = self.plan_residual(a, ad, add, k, phi) if self.residual else 0.0
        return a, ad, add, float(k), tau

    def plan_residual(self, a, ad, add, k, phi) -> float:
        """Row 3 of the consistent dynamics at the plan's own state (phi of Eq. 9) [N m]."""
        q = np.array([a[0], a[1], a[0] + phi[0]])
        qd = np.array([ad[0], ad[1], ad[0] + phi[1]])
        qdd = np.array([add[0], add[1], add[0] + phi[2]])
        return float(dynamics.row3(self.p, q, qd, qdd, k))

    def deflection0(self) -> tuple[float, float]:
        """The plan's touch-down deflection phi(0) [rad] and rate phi'(0) [rad/s]."""
        p1, p1d = self.sol.sol(0.0)
        phi = planner.drive(self.p, 0.0, p1, p1d)[4]
        return float(phi[0]), float(phi[1])


def solve_mode(p: Params, mode: int, toe_v: np.ndarray, q: np.ndarray, qd: np.ndarray, add12: np.ndarray,
               k: float, tau_ankle: float, mu_k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The constrained dynamics of one contact mode at one state.

    Args:
        mode: a :data:`MODES` code; toe_v: toe velocity (x, z) [m/s] (only its sign matters, in slide);
        q, qd: (phi1, phi2, phi3) and rates; add12: the prescribed phi1'', phi2'' [rad/s^2];
        k: spring stiffness [N/m]; tau_ankle: ankle torque besides the spring [N m].

    Returns:
        Q'' (5,) [m/s^2, rad/s^2], GRF (F_x, F_z) on the leg [N], servo torques (tau1, tau2) [N m].
    """
    a = np.zeros((9, 9))
    b = np.zeros(9)
    a[:5, :5] = freetoe.mass_matrix(p, q)
    b[:5] = -(freetoe.bias(p, q, qd) + freetoe.spring(p, q, k) + freetoe.damping(p, q, qd))
    b[4] += tau_ankle
    a[0, 5] = a[1, 6] = a[2, 7] = a[3, 8] = -1.0  # F_x, F_z, tau1, tau2 on their rows
    a[5, 2] = a[6, 3] = 1.0
    b[5:7] = add12
    if mode == STICK:
        a[7, 0] = a[8, 1] = 1.0
    elif mode in (SLIDE_FWD, SLIDE_BACK):
        a[7, 1] = 1.0
        a[8, 5], a[8, 6] = 1.0, mode * mu_k
    else:
        a[7, 5] = a[8, 6] = 1.0
    x = np.linalg.solve(a, b)
    return x[:5], x[5:7], x[7:9]


def impact(p: Params, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Plastic touch-down: the velocity after, the impulse (P_x, P_z) on the leg [N s], the mode after.

    ``v`` is Q' before (5,); the servo rates phi1', phi2' are kept, the ankle gets no impulse.
    """
    mu_s, mu_k = p.plan.mu_s, p.plan.mu_k
    mass = freetoe.mass_matrix(p, q)

    def solve(sliding: int) -> np.ndarray:
        a = np.zeros((9, 9))
        b = np.zeros(9)
        a[:5, :5] = mass
        a[0, 5] = a[1, 6] = a[2, 7] = a[3, 8] = -1.0
        a[5, 2] = a[6, 3] = 1.0
        a[7, 1], b[7] = 1.0, -v[1]
        if sliding:
            a[8, 5], a[8, 6] = 1.0, sliding * mu_k
        else:
            a[8, 0], b[8] = 1.0, -v[0]
        return np.linalg.solve(a, b)

    x = solve(0)
    mode = STICK
    if abs(x[5]) > mu_s * x[6]:
        mode = SLIDE_FWD if v[0] > 0 else SLIDE_BACK
        x = solve(mode)
    return v + x[:5], x[5:7], mode


class _Hybrid:
    """The mode-wise right-hand side, events and mode logic, with a one-entry cache per call."""

    def __init__(self, p: Params, drive: _Drive):
        self.p, self.drive = p, drive
        self.mu_s, self.mu_k = p.plan.mu_s, p.plan.mu_k
        self.nfev = 0
        self._key: tuple | None = None
        self._val: tuple | None = None

    def evaluate(self, t: float, y: np.ndarray, mode: int):
        """(Q'', GRF, tau, drive inputs) at (t, y) in ``mode``; y = (toe_x, toe_z, phi3, rates)."""
        key = (t, y.tobytes(), mode)
        if key == self._key:
            return self._val
        self.nfev += 1
        a, ad, add, k, tau_ankle = self.drive(t)
        q = np.array([a[0], a[1], y[2]])
        qd = np.array([ad[0], ad[1], y[5]])
        qdd, force, tau = solve_mode(self.p, mode, y[3:5], q, qd, add, k, tau_ankle, self.mu_k)
        self._key, self._val = key, (qdd, force, tau, (a, ad, add, k, tau_ankle))
        return self._val

    def rhs(self, mode: int) -> Callable:
        def f(t, y):
            qdd = self.evaluate(t, y, mode)[0]
            out = np.array([y[3], y[4], y[5], qdd[0], qdd[1], qdd[4]])
            # the constrained toe coordinates stay exactly where the constraint holds them
            if mode == STICK:
                out[[0, 1, 3, 4]] = 0.0
            elif mode != FLIGHT:
                out[[1, 4]] = 0.0
            return out
        return f

    def events(self, mode: int) -> list[tuple[Callable, int]]:
        """(event function, mode it leads to; None = decide at the event) for ``mode``."""
        force = lambda t, y: self.evaluate(t, y, mode)[1]  # noqa: E731
        if mode == STICK:
            return [(lambda t, y: self.mu_s * force(t, y)[1] - force(t, y)[0], SLIDE_BACK),
                    (lambda t, y: self.mu_s * force(t, y)[1] + force(t, y)[0], SLIDE_FWD),
                    (lambda t, y: force(t, y)[1], FLIGHT)]  # the mode it leads to is checked for consistency
        if mode in (SLIDE_FWD, SLIDE_BACK):
            return [(lambda t, y: mode * y[3], None), (lambda t, y: force(t, y)[1], FLIGHT)]
        return [(lambda t, y: y[1], None)]

    def settle(self, t: float, y: np.ndarray) -> int:
        """The mode of a toe on the ground at rest in x: stick if friction can hold it, else a consistent slide."""
        _, (fx, fz), _, _ = self.evaluate(t, y, STICK)
        if fz > 0 and abs(fx) <= self.mu_s * fz:
            return STICK
        if fz <= 0:
            return self.leave(t, y)
        return self.slide(t, y, SLIDE_BACK if fx > 0 else SLIDE_FWD)  # against the friction it needed

    def slide(self, t: float, y: np.ndarray, direction: int) -> int:
        """Slide ``direction`` if that is consistent (F_z > 0 and the toe accelerates that way), else lift off.

        With friction coupling the toe's tangential and normal accelerations, a slide from rest can
        be inconsistent (Painleve's case: F_z > 0 only with the toe accelerating backwards).
        """
        acc, (_, fz), _, _ = self.evaluate(t, y, direction)
        if fz > 0 and direction * acc[0] >= -_ACC_ROUNDING:
            return direction
        return self.leave(t, y)

    def leave(self, t: float, y: np.ndarray) -> int:
        """Flight, if the free toe does not accelerate into the ground; else no consistent mode."""
        acc = self.evaluate(t, y, FLIGHT)[0]
        if acc[1] >= -_ACC_ROUNDING:
            return FLIGHT
        raise PlanError(f"contact reference: no consistent contact mode at t = {t:.6g} s (stick needs |Ff| > mu_s Fn, "
                        f"slide and flight are inconsistent: Painleve's case, mu_s = {self.mu_s}, mu_k = {self.mu_k}); "
                        "allowed: a plan whose contact has a consistent mode (e.g. a lower mu_k)")


def _initial_state(drive: _Drive) -> np.ndarray:
    """Toe at the origin at rest; phi3 = phi1 + phi with the plan's touch-down phi(0), phi'(0)."""
    a, ad, _, _, _ = drive(0.0)
    phi0, dphi0 = drive.deflection0()
    return np.array([0.0, 0.0, a[0] + phi0, 0.0, 0.0, ad[0] + dphi0])


def simulate(p: Params, stance: Any = None, t_eval=None, residual: bool = False) -> ContactResult:
    """The plan of ``p`` (its formulation, Td, s, ..., k(t)) on frictional ground (mu_s, mu_k).

    Args:
        p: the parameter set; the plan is re-derived from it (phi1's dense output is needed).
        stance: optional, the :class:`~leglab.planner.Stance` of ``p``; only its times are used
            when ``t_eval`` is None.
        t_eval: output times [s] in [0, te]; default the stance's, else ``n_samples`` over [0, te].
        residual: apply the plan's consistent row-3 residual at the ankle (reproduces the plan
            when the toe sticks).
    """
    plan = p.plan
    if t_eval is None:
        t_eval = stance.t if stance is not None else None
    t_out = planner._time_grid(p, t_eval)
    drive = _Drive(p, residual)
    hy = _Hybrid(p, drive)
    y = _initial_state(drive)
    mode = hy.settle(0.0, y)
    t0, te = 0.0, plan.te
    segments: list[tuple[float, float, int, Any]] = []
    transitions: list[tuple[float, str, str]] = []
    stalls = 0
    while True:
        evs = hy.events(mode)
        funcs = []
        for fn, _ in evs:
            fn.terminal, fn.direction = True, -1
            funcs.append(fn)
        sol = solve_ivp(hy.rhs(mode), (t0, te), y, method="DOP853", rtol=plan.rtol, atol=plan.atol,
                        events=funcs, dense_output=True)
        if not sol.success:
            raise PlanError(f"contact reference ({MODES[mode]}) failed at t = {sol.t[-1]:.6g} s: {sol.message}")
        t1 = float(sol.t[-1])
        segments.append((t0, t1, mode, sol.sol))
        if sol.status == 0 or t1 >= te:
            break
        fired = next(i for i, te_i in enumerate(sol.t_events) if len(te_i))
        y = sol.y_events[fired][0].copy()
        new = evs[fired][1]
        if mode in (SLIDE_FWD, SLIDE_BACK) and new is None:  # the toe's velocity crossed zero
            y[3] = 0.0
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
            a, ad, _, _, _ = drive(t1)
            v = np.array([y[3], y[4], ad[0], ad[1], y[5]])
            v_after, _, new = impact(p, np.array([a[0], a[1], y[2]]), v)
            y[3], y[4], y[5] = v_after[0], v_after[1], v_after[4]
            new = hy.settle(t1, y) if new == STICK else hy.slide(t1, y, new)
        elif new == FLIGHT:
            new = hy.leave(t1, y)
        else:  # stick -> slide at the friction cone
            new = hy.slide(t1, y, new)
        transitions.append((t1, MODES[mode], MODES[new]))
        stalls = stalls + 1 if t1 - t0 < _STALL else 0
        if stalls > 5 or len(transitions) > MAX_TRANSITIONS:
            raise PlanError(f"contact reference chatters near t = {t1:.6g} s ({len(transitions)} transitions, "
                            f"last {MODES[mode]} -> {MODES[new]}); allowed: a stance with at most "
                            f"{MAX_TRANSITIONS} contact transitions")
        t0, mode = t1, new
    return _sample(p, hy, segments, t_out, transitions)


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
        acc, force, tau, (a, ad, add, k, tau_ankle) = hy.evaluate(float(t), y, mode)
        q[:, i] = a[0], a[1], y[2]
        qd[:, i] = ad[0], ad[1], y[5]
        qdd[:, i] = add[0], add[1], acc[4]
        toe[:, i] = y[0], y[1], y[3], y[4]
        cols["k"][i], cols["Ff"][i], cols["Fn"][i] = k, force[0], force[1]
        cols["tau1"][i], cols["tau2"][i], cols["res"][i], cols["mode"][i] = tau[0], tau[1], tau_ankle, mode
    hip_c = kinematics.coefficients(p)["hip"]
    hip, hip_v, _ = kinematics.point(hip_c, q, qd)
    meta = {"physics": "consistent", "plan_formulation": p.plan.formulation, "spring_law": p.spring.law,
            "mu_s": p.plan.mu_s, "mu_k": p.plan.mu_k, "residual": hy.drive.residual, "modes": MODES,
            "solver": {"method": "DOP853", "rtol": p.plan.rtol, "atol": p.plan.atol, "nfev": hy.nfev,
                       "library": "scipy.integrate.solve_ivp (terminal events per transition)"},
            "segments": [(float(a), float(b), MODES[m]) for a, b, m, _ in segments]}
    return ContactResult(
        t=np.asarray(t_out), q=q, qd=qd, qdd=qdd, phi=q[2] - q[0], k=cols["k"],
        x=toe[0] + hip[0], z=toe[1] + hip[1], dx=toe[2] + hip_v[0], dz=toe[3] + hip_v[1],
        Ff=cols["Ff"], Fn=cols["Fn"], tau1=cols["tau1"], tau2=cols["tau2"], ankle_residual=cols["res"],
        toe_x=toe[0], toe_z=toe[1], toe_dx=toe[2], toe_dz=toe[3], mode=cols["mode"].astype(int),
        transitions=transitions, meta=meta)
