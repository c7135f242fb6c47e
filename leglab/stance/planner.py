"""The stance planner of Sec. 3 (Eq. 7-11), for either formulation.

1. phi2(t) is the cubic of Eq. 11 (degrees in the paper, radians here).
2. phi(t) is the forced-vibration deflection of Eq. 9 (:mod:`leglab.stance.deflection`), from the
   touch-down state phi(0) = phi0, phi'(0) = dphi0 (0, 0 in the paper; the free term matches it).
3. Row 3 of the equations of motion, R3(q, q', q'', k) = 0 (the ankle is passive), is expanded to
   first order in (phi, phi', phi'') about phi = phi' = phi'' = 0, with phi3 = phi1 + phi:

       R3 ~ Mv phi'' + Dv phi' + Kv phi + Cv,
       Cv = R3 |phi=0        (q3 = q1, q3' = q1', q3'' = q1'')
       Mv = dR3/dphi''       (exact: R3 is linear in q''; constant for both formulations)
       Kv = dR3/dphi |phi=0  (complex-step derivative, exact to rounding)
       Dv = dR3/dphi' |phi=0 (the ankle's damping alone: row 3 has no other phi3' term, the
                              printed GRF terms cancel; zero when spring.damping = 0, as in
                              the paper's Eq. 7; complex step in phi3')

   The damped forced vibration Mv phi'' + Dv phi' + Kv phi = F(t) keeps the planned deflection
   phi(t) of Eq. 9 when the leg's forcing also covers the damper, F = F0 sin(w t) + Dv phi'(t):
   Eq. 8's first line becomes Cv + phi_m (Kv - Mv w^2) sin(w t) + Dv phi'(t) = 0, linear in
   phi1'' (Dv does not depend on it), the ODE for phi1 from (phi10, dphi10), integrated with
   scipy's RK45 (like the paper's ode45). Its second line, Kv = pi^2 Mv / (Td^2 s^2), is linear
   in k and gives k(t), Kv's k-free part including the damper's (linear law: d/dphi of c v dv/dphi3').
   :func:`phi1_rhs` is that ODE and :func:`stance_state` the state it gives, for every caller (one
   stance or many, the grids, the contact reference's servo inputs).
4. The exact (non-linearized) R3 at the planned state is the passive-ankle residual; rows 1-2
   are the motor torques. (Ff, Fn) by the centroid theorem; x, z the hip (the rack mass m, the
   "body mass" of Eq. 10) relative to the toe.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from leglab.errors import PlanError
from leglab.model import consistent, kinematics
from leglab.model.formulation import damping_row3, generalized_forces, row3, spring_row3
from leglab.model.params import Params
from leglab.stance import deflection, feasibility, ode

CSV_COLUMNS = (
    "t", "phi1", "phi2", "phi3", "phi", "dphi1", "dphi2", "dphi3", "ddphi1", "ddphi2", "ddphi3",
    "k", "x", "z", "dx", "dz", "Ff", "Fn", "tau1", "tau2", "ankle_residual",
)
CSV_UNITS = (
    "s", "rad", "rad", "rad", "rad", "rad/s", "rad/s", "rad/s", "rad/s^2", "rad/s^2", "rad/s^2",
    "N/m", "m", "m", "m/s", "m/s", "N", "N", "N m", "N m", "N m",
)
_H = 1e-20  # complex-step size: exact first derivatives without subtractive cancellation
MAX_RHS_CALLS = 20_000  # per point: a normal stance needs ~600 at rtol 1e-10: 30x headroom
# Points per assemble() slice of a batch: the stacked ODE wants many points (its per-step overhead
# is shared), assemble's (points x samples) temporaries want to stay in cache (measured: 64
# points x 801 samples is ~1.5x faster per point than 256).
ASSEMBLE_SLICE = 64


@dataclass
class Stance:
    """A planned stance. Arrays have shape (..., N) over time (leading axes: grid points)."""

    t: np.ndarray
    q: np.ndarray  # (3, ..., N) phi1, phi2, phi3 [rad]
    qd: np.ndarray  # [rad/s]
    qdd: np.ndarray  # [rad/s^2]
    phi: np.ndarray  # ankle deflection phi3 - phi1 [rad]
    k: np.ndarray  # spring stiffness [N/m]
    x: np.ndarray  # hip position relative to the toe [m]
    z: np.ndarray
    dx: np.ndarray  # [m/s]
    dz: np.ndarray
    Ff: np.ndarray  # GRF on the leg at the toe, centroid theorem [N]
    Fn: np.ndarray
    tau1: np.ndarray  # motor torques [N m]
    tau2: np.ndarray
    ankle_residual: np.ndarray  # exact row 3 at the plan [N m]
    meta: dict[str, Any] = field(default_factory=dict)

    def columns(self) -> dict[str, np.ndarray]:
        """The plan.csv columns, in order, as arrays of the same shape."""
        t = np.broadcast_to(self.t, self.phi.shape)
        q, qd, qdd = self.q, self.qd, self.qdd
        vals = (t, q[0], q[1], q[2], self.phi, qd[0], qd[1], qd[2], qdd[0], qdd[1], qdd[2], self.k,
                self.x, self.z, self.dx, self.dz, self.Ff, self.Fn, self.tau1, self.tau2, self.ankle_residual)
        return dict(zip(CSV_COLUMNS, vals))


def concat(parts: list[Stance], t: np.ndarray | None = None, meta: dict[str, Any] | None = None) -> Stance:
    """Stances joined along the grid axis (the one before time); ``t`` the joined times (default
    the first part's, shared), ``meta`` default a copy of the first part's."""
    first = parts[0]
    fields: dict[str, Any] = {}
    for name in ("q", "qd", "qdd"):
        fields[name] = np.concatenate([getattr(s, name) for s in parts], axis=-2)
    for name in ("phi", "k", "x", "z", "dx", "dz", "Ff", "Fn", "tau1", "tau2", "ankle_residual"):
        fields[name] = np.concatenate([getattr(s, name) for s in parts], axis=0)
    return Stance(t=first.t if t is None else t, meta=dict(first.meta) if meta is None else meta, **fields)


def phi2_trajectory(coeffs_deg, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """phi2, phi2', phi2'' of Eq. 11 [rad, rad/s, rad/s^2]; coefficients in deg, highest power first.

    ``coeffs_deg`` is (D,) or (D, ...) with the trailing axes broadcasting against ``t`` (one
    polynomial per stance), evaluated by Horner's rule together with its two derivatives.
    """
    c = np.deg2rad(np.asarray(coeffs_deg, dtype=float))
    if c.ndim == 1:
        dc = np.polyder(c)
        return np.polyval(c, t), np.polyval(dc, t), np.polyval(np.polyder(dc), t)
    t = np.asarray(t, dtype=float)
    y = dy = ddy = np.zeros(np.broadcast_shapes(t.shape, c.shape[1:]))
    for ci in c:  # (y, y', y'') of c0 t^n + ... by Horner, derivatives carried along
        ddy = ddy * t + 2 * dy
        dy = dy * t + y
        y = y * t + ci
    return y, dy, ddy


def _row3(p: Params, q, qd, qdd, k) -> np.ndarray:
    return row3(p.plan.formulation, p, q, qd, qdd, k)


def zero_deflection_state(p1, p1d, p1dd, p2, p2d, p2dd):
    """(q, q', q'') with phi = phi' = phi'' = 0 (phi3 = phi1), broadcast to a common shape."""
    p1, p1d, p1dd, p2, p2d, p2dd = np.broadcast_arrays(p1, p1d, p1dd, p2, p2d, p2dd)
    return np.stack([p1, p2, p1]), np.stack([p1d, p2d, p1d]), np.stack([p1dd, p2dd, p1dd])


def generalized_mass(p: Params) -> float:
    """Mv = dR3/dphi'' [kg m^2] (R3 is linear in q'', and Mv does not depend on the state)."""
    q = np.array([0.5, 0.3, 0.5])
    zero = np.zeros(3)
    unit = np.array([0.0, 0.0, 1.0])
    return float(_row3(p, q, zero, unit, 0.0) - _row3(p, q, zero, zero, 0.0))


def damping_coefficient(p: Params, q, qd) -> np.ndarray:
    """Dv = dR3/dphi' [N m s/rad] at (q, q') (complex step in phi3'); 0 without damping."""
    if not p.spring.damping:
        return np.zeros(np.shape(q[0]))
    qdc = np.asarray(qd).astype(complex)
    qdc[2] = qdc[2] + 1j * _H
    return np.imag(damping_row3(p.plan.formulation, p, q, qdc)) / _H


def phi1_acceleration(p: Params, t, p1, p1d, forcing, coeffs_deg=None, dphi=0.0):
    """phi1'' [rad/s^2] from Eq. 8's first line, Cv(phi1, phi1', phi1'') = -(forcing + Dv dphi), Cv
    being linear in phi1''.

    ``t`` is a time or an array of times broadcasting against p1 (trailing axis = time);
    ``forcing``: F0 sin(w t) [N m]; ``coeffs_deg``: Eq. 11's coefficients (default the plan's; see
    :func:`phi2_trajectory`); ``dphi``: the planned phi'(t) [rad/s], whose damper force the forcing
    also covers.
    """
    coeffs = p.plan.phi2_coeffs_deg if coeffs_deg is None else coeffs_deg
    p2, p2d, p2dd = phi2_trajectory(coeffs, t)
    q, qd, qdd0 = zero_deflection_state(p1, p1d, 0.0, p2, p2d, p2dd)
    c0 = _row3(p, q, qd, qdd0, 0.0)
    _, _, qdd1 = zero_deflection_state(p1, p1d, 1.0, p2, p2d, p2dd)
    a = _row3(p, q, qd, qdd1, 0.0) - c0
    if p.spring.damping:
        forcing = forcing + damping_coefficient(p, q, qd) * dphi
    return (-forcing - c0) / a


def plan_values(p: Params) -> dict[str, Any]:
    """The stance's plan parameters in SI: Td, te [s], s [-], phi_m, phi0 [rad], dphi0 [rad/s],
    coeffs_deg (Eq. 11, deg). A batch of different stances passes the same keys as arrays
    shaped (G, 1) (coeffs_deg (D, G, 1)) to :func:`assemble`."""
    plan = p.plan
    return {"Td": plan.Td, "te": plan.te, "s": plan.s, "phi_m": np.deg2rad(plan.phi_m_deg),
            "phi0": np.deg2rad(plan.phi0_deg), "dphi0": plan.dphi0, "coeffs_deg": np.asarray(plan.phi2_coeffs_deg, float)}


def vibration(p: Params, values: dict[str, Any] | None = None) -> dict[str, Any]:
    """The forced vibration of Eq. 8-9: Mv [kg m^2], Kv = pi^2 Mv / (Td^2 s^2) [N m/rad], F0 [N m],
    w = pi / Td [rad/s] and phi_m [rad], for ``values`` (:func:`plan_values`' keys; default the plan's)."""
    v = plan_values(p) if values is None else values
    mv = generalized_mass(p)
    return {
        "Mv": mv,
        "Kv": deflection.generalized_stiffness(mv, v["Td"], v["s"]),
        "F0": deflection.forcing_amplitude(mv, v["Td"], v["s"], v["phi_m"]),
        "omega": np.pi / np.asarray(v["Td"], float),
        "phi_m": v["phi_m"],
    }


def phi1_rhs(p: Params, t, y, vib: dict[str, Any], v: dict[str, Any]) -> np.ndarray:
    """(phi1', phi1'') of Eq. 8's first line at times t, for y = (phi1, phi1'): the phi1 ODE.

    ``vib`` (:func:`vibration`: F0, omega, phi_m) and ``v`` (:func:`plan_values`: Td, s, phi0, dphi0,
    coeffs_deg) hold one stance's values or per-stance arrays broadcasting against t. With an
    ankle damper the forcing also covers Dv phi'(t) of the planned deflection.
    """
    p1, p1d = y
    forcing = vib["F0"] * np.sin(vib["omega"] * t)
    dphi = (deflection.deflection(t, vib["phi_m"], v["Td"], v["s"], order=1, phi0=v["phi0"], dphi0=v["dphi0"])
            if p.spring.damping else 0.0)
    return np.stack([p1d, phi1_acceleration(p, t, p1, p1d, forcing, v["coeffs_deg"], dphi)])


def spring_stiffness(p: Params, Kv, q0, qd0, qdd0) -> np.ndarray:
    """k(t) [N/m] from Eq. 8's second line at the zero-deflection state (q0, q0', q0''): R3's phi
    derivative is K0 + k K1 (R3 is linear in k; complex step in phi at phi = 0), set equal to Kv."""
    qc = q0.astype(complex)
    qc[2] = qc[2] + 1j * _H
    k0 = _row3(p, qc, qd0, qdd0, 0.0).imag / _H
    k1 = spring_row3(p.plan.formulation, p, qc, 1.0).imag / _H
    return (Kv - k0) / k1


@dataclass
class StanceState:
    """The planned state at times t: ``zero`` = (q, q', q'') with phi3 = phi1, ``deflection`` = (phi,
    phi', phi'') of Eq. 9 [rad, rad/s, rad/s^2], q, qd, qdd with it added to phi3, k(t) [N/m] (None
    when not asked for), and the :func:`vibration` and :func:`plan_values` they came from."""

    zero: tuple[np.ndarray, np.ndarray, np.ndarray]
    deflection: tuple[np.ndarray, np.ndarray, np.ndarray]
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    k: np.ndarray | None
    vib: dict[str, Any]
    values: dict[str, Any]


def stance_state(p: Params, t, p1, p1d, values: dict[str, Any] | None = None, with_k: bool = True) -> StanceState:
    """The stance state from phi1(t), phi1'(t): phi2 of Eq. 11, phi of Eq. 9, phi1'' from Eq. 8's
    first line and k(t) from its second (``with_k``).

    ``values``: per-stance plan parameters (:func:`plan_values`' keys, arrays (G, 1)), default the plan's.
    """
    v = plan_values(p) if values is None else values
    vib = vibration(p, v)
    p2, p2d, p2dd = phi2_trajectory(v["coeffs_deg"], t)
    forcing = vib["F0"] * np.sin(vib["omega"] * t)
    free = {"phi0": v["phi0"], "dphi0": v["dphi0"]}  # the touch-down state (0, 0 in the paper)
    phi = tuple(deflection.deflection(t, vib["phi_m"], v["Td"], v["s"], order=n, **free) for n in (0, 1, 2))
    p1dd = phi1_acceleration(p, t, p1, p1d, forcing, v["coeffs_deg"], phi[1])
    q0, qd0, qdd0 = zero_deflection_state(p1, p1d, p1dd, p2, p2d, p2dd)
    k = spring_stiffness(p, vib["Kv"], q0, qd0, qdd0) if with_k else None
    q, qd, qdd = q0.copy(), qd0.copy(), qdd0.copy()
    q[2] += phi[0]
    qd[2] += phi[1]
    qdd[2] += phi[2]
    return StanceState(zero=(q0, qd0, qdd0), deflection=phi, q=q, qd=qd, qdd=qdd, k=k, vib=vib, values=v)


def integrate_phi1(p: Params, phi10, dphi10, t_eval: np.ndarray, raise_on_failure: bool = True):
    """Integrate the phi1 ODE of Eq. 8 for one or many initial states at once.

    Every point has its own RK45 step sizes and error control (:mod:`leglab.stance.ode`), so its result does
    not depend on the other points of a batch.

    Args:
        phi10, dphi10: initial thigh angle [rad] and rate [rad/s], scalars or arrays of shape (G,).
        t_eval: output times [s] within [0, te].
        raise_on_failure: PlanError for a point that fails (budget, non-finite); else its rows are NaN
            from the failure on and the reason is in ``result.failed``.

    Returns:
        phi1, phi1' at t_eval, each of shape (G, N), and the :class:`leglab.stance.ode.Result`.
    """
    plan = p.plan
    v = plan_values(p)
    vib = vibration(p, v)
    phi10, dphi10 = np.broadcast_arrays(np.atleast_1d(np.asarray(phi10, float)), np.atleast_1d(np.asarray(dphi10, float)))

    def rhs(t: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(phi1', phi1'') at each point's own time t (G',), elementwise over points."""
        return phi1_rhs(p, t, y, vib, v)

    res = ode.solve(rhs, plan.te, np.stack([phi10, dphi10]), np.asarray(t_eval, float), plan.rtol, plan.atol,
                    MAX_RHS_CALLS)
    if raise_on_failure and (res.failed != "").any():
        why = str(res.failed[res.failed != ""][0])
        raise PlanError(f"phi1 ODE (RK45) failed: {why} (Td = {plan.Td} s, te = {plan.te} s, rtol = {plan.rtol}): "
                        "the input is too stiff or out of any physical range")
    return res.y[0], res.y[1], res


def time_grid(p: Params, t_eval) -> np.ndarray:
    """The output times [s]: ``t_eval`` checked to lie in [0, te], or ``n_samples`` evenly spaced."""
    te = p.plan.te
    if t_eval is None:
        return np.linspace(0.0, te, p.plan.n_samples)
    t = np.asarray(t_eval, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or t.min() < 0 or t.max() > te * (1 + 1e-12):
        raise PlanError(f"t_eval must be a non-empty 1-D array within [0, te = {te}] s")
    return np.minimum(t, te)


def assemble(p: Params, t: np.ndarray, p1, p1d, diagnostics: bool = True, values: dict[str, Any] | None = None) -> Stance:
    """Everything else of the stance from phi1(t), phi1'(t) (shape (..., N)), vectorized.

    ``diagnostics`` also evaluates Dv = dR3/dphi' (recorded, then dropped); grids skip it.
    ``values``: per-stance plan parameters (:func:`plan_values`' keys, arrays (G, 1)) for a
    batch of different stances, ``t`` then (G, N); default ``p.plan``'s.
    """
    plan = p.plan
    state = stance_state(p, t, p1, p1d, values)
    vib, (q0, qd0, qdd0), (q, qd, qdd) = state.vib, state.zero, (state.q, state.qd, state.qdd)
    damping = np.full(1, np.nan)
    if diagnostics:  # the whole row's phi3' derivative (not only the damper's): Dv as Eq. 7 has it
        qdc = qd0.astype(complex)
        qdc[2] = qdc[2] + 1j * _H
        damping = _row3(p, q0, qdc, qdd0, 0.0).imag / _H
    k = state.k
    phi = np.broadcast_to(state.deflection[0], np.shape(p1))

    tau = generalized_forces(plan.formulation, p, q, qd, qdd, k)
    hip_pos, hip_vel, _ = kinematics.point(kinematics.coefficients(p)["hip"], q, qd)
    ff, fn = consistent.grf(p, q, qd, qdd)
    meta = {
        "formulation": plan.formulation,
        "spring_law": p.spring.law,
        "Mv": vib["Mv"],
        "Kv": vib["Kv"] if np.ndim(vib["Kv"]) == 0 else np.asarray(vib["Kv"]).ravel(),
        "F0": vib["F0"] if np.ndim(vib["F0"]) == 0 else np.asarray(vib["F0"]).ravel(),
        "damping_coefficient_max_abs": float(np.max(np.abs(damping))),  # Dv [N m s/rad]; NaN: not evaluated
        "spring_damping": p.spring.damping,
        "expansion": "first order in (phi, phi', phi'') about 0; Mv exact, Kv and Dv by complex step",
    }
    return Stance(t=t, q=q, qd=qd, qdd=qdd, phi=phi, k=k, x=hip_pos[0], z=hip_pos[1], dx=hip_vel[0], dz=hip_vel[1],
                  Ff=ff, Fn=fn, tau1=tau[0], tau2=tau[1], ankle_residual=tau[2], meta=meta)


def plan_stance(p: Params, t_eval=None) -> Stance:
    """Plan one stance with ``p.plan`` (formulation, Td, te, s, phi_m, phi10, dphi10, Eq. 11).

    Args:
        p: the parameter set.
        t_eval: output times [s] in [0, te]; default ``n_samples`` evenly spaced.
    """
    plan = p.plan
    t = time_grid(p, t_eval)
    p1, p1d, sol = integrate_phi1(p, np.deg2rad(plan.phi10_deg), plan.dphi10, t)
    stance = assemble(p, t, p1[0], p1d[0])
    feasibility.check(p, stance)  # finite, k > 0, every joint above the ground
    stance.meta["solver"] = {"method": "RK45", "rtol": plan.rtol, "atol": plan.atol, "nfev": int(sol.nfev.sum()),
                             "library": "leglab.stance.ode (scipy's RK45, per-point step control)"}
    return stance


def drive(p: Params, t, p1, p1d) -> tuple[np.ndarray, ...]:
    """What a plan gives the servos and the spring at times t, from phi1(t), phi1'(t).

    Returns (phi1, phi2), their rates and accelerations (each shape (2, ...)) [rad, rad/s,
    rad/s^2], k(t) [N/m] and the planned deflection (phi, phi', phi'') [rad, rad/s, rad/s^2],
    computed as :func:`assemble` does (phi1'' from Eq. 8's first line, k from its second) but
    without the rest of the stance: the contact reference calls it at every solver step.
    """
    state = stance_state(p, t, p1, p1d)
    q0, qd0, qdd0 = state.zero
    return q0[:2], qd0[:2], qdd0[:2], state.k, np.array(state.deflection)
