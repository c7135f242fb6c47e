"""The analytic contact reference: a plan's motion on frictional ground, by the consistent physics.

The servos are ideal: phi1(t), phi2(t) are the plan's (its phi1 ODE's dense output and Eq. 11),
and tau1, tau2 are whatever keeps them so. The spring gets the plan's k(t) (and its damper ``spring.damping``); the ankle is passive
(optionally it also gets the plan's own row-3 residual, ``residual=True``: then a pinned toe
follows the plan exactly). The toe is a point on the ground line z = 0 with Coulomb friction,
in one of four modes (:data:`MODES`), each a set of constraints on the free-toe equations
M Q'' + h + s = (F_x, F_z, tau1, tau2, tau_ankle) of :mod:`leglab.model.freetoe`:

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
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from leglab.contact.modes import (  # noqa: F401
    FLIGHT,
    JAM,
    METHOD,
    MODES,
    SLIDE_BACK,
    SLIDE_FWD,
    STICK,
    Hybrid,
    Run,
    impact,
    integrate,
    solve_mode,
)
from leglab.errors import PlanError
from leglab.model import consistent, kinematics
from leglab.model.params import Params
from leglab.stance import planner

EXTRA_COLUMNS = ("toe_x", "toe_z", "toe_dx", "toe_dz", "mode")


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
        return consistent.generalized_forces(self.p, q, qd, qdd, k)

    def deflection0(self) -> tuple[float, float]:
        """The plan's touch-down deflection phi(0) [rad] and rate phi'(0) [rad/s]."""
        p1, p1d = self.sol.sol(0.0)
        phi = planner.drive(self.p, 0.0, p1, p1d)[4]
        return float(phi[0]), float(phi[1])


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
        stance: optional, the :class:`~leglab.stance.planner.Stance` of ``p``; only its times are used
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
    t_out = planner.time_grid(p, t_eval)
    hy = Hybrid(p, _Drive(p, residual, servo))
    y = _initial_state(hy.drive)
    run = integrate(hy, 0.0, plan.te, y, hy.settle(0.0, y))
    return _sample(p, hy, run.segments, t_out, run.transitions)


def _sample(p: Params, hy: Hybrid, segments, t_out: np.ndarray, transitions) -> ContactResult:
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
