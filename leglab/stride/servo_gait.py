"""The gait of the engines' physics: a periodic orbit of leglab's stride map with the engines' servo law.

MuJoCo and Drake land as leglab's rigid plastic impact does with their servo law (the motors get no impulse;
validate.studies.landing), so the map a gait of theirs must be a fixed point of is
:func:`leglab.stride.servo_plant.step`'s: the touch-down state after the impact z = (phase [s], phi [rad],
phi' [rad/s], phi1, phi2 [rad], phi1', phi2' [rad/s]) to the next one, under a named gait's reference. Its
periodic orbit near the gait is looked for with the reference's swing time freed and the phase held at 0 (the
landing at the period's end, as the gait's): seven equations F(z) = z in seven unknowns (z without its phase,
and the swing), scaled by servo_plant.STATE_SCALE, by scipy.optimize.least_squares from the state one landing
from the gait gives (:func:`leglab.stride.servo_plant.one_landing`), its Jacobian by central differences at
servo_plant.Z_FD's absolute steps (and SWING_FD): the map is only piecewise smooth (the toe's stick-slip
switches, the motors' torque bound, ~1e-4 of a rate apart), and smaller steps measure those switches, not its
slope. Stability, two measures of the same map: the eigenvalues of dF/dz at the fixed point (the same steps),
and the deviation when the map is iterated stride by stride (:func:`iterate`) from the fixed point and from it
moved PERTURBATION along the leading eigenvector (:func:`perturbed`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from leglab.errors import ConfigError, LeglabError
from leglab.model.params import Params
from leglab.stance.planner import Stance
from leglab.stride import control, gait, servo_plant
from leglab.stride.stride import PreImpact

DEFAULT_BUDGET = 80  # least_squares' function evaluations (a stride each, ~1.5 s; the Jacobians' come on top)
SWING_SCALE = 0.01  # [s] the swing time's scale in the solve (as the phase's)
SWING_FD = 1e-5  # [s] the swing time's central-difference step (as Z_FD's phase step, a tenth of it)
ORBIT_TOL = 1e-5  # max |F(z) - z| / STATE_SCALE of a stored orbit that counts as closing (it was solved to 7.2e-7)
FAILED = 1e3  # the scaled residual of a stride that fails (no flight, no consistent contact)
# a start this far from the orbit along dF/dz's leading eigenvector (max |dz| / STATE_SCALE): less than the engines'
# difference from leglab's map in one stride (their landing 1.4-2.4 ms off its, 0.14-0.24 of the phase's scale;
# validate.studies.landing)
PERTURBATION = 1e-3


@dataclass
class ServoGait:
    """The solve's outcome (SI): the touch-down state z (7,), the swing time, max |F(z) - z| / STATE_SCALE,
    the stride's apex (height [m], speed [m/s]), the eigenvalues of dF/dz (largest |.| first), the solve's
    evaluations and message."""

    z: np.ndarray
    swing_s: float
    residual: float
    apex: np.ndarray
    eigenvalues: list[complex]
    nfev: int
    message: str
    jacobian: np.ndarray | None = None  # dF/dz (7, 7) at z

    @property
    def stable(self) -> bool:
        return bool(max(abs(e) for e in self.eigenvalues) < 1.0)


def inputs(u_star: np.ndarray, swing_s: float) -> np.ndarray:
    """The gait's inputs (k_scale, swing_s, retract_deg) with the swing time swing_s [s]."""
    u = np.array(u_star, float)
    u[1] = swing_s
    return u


def _residual(p: Params, stance: Stance, w: np.ndarray, u_star: np.ndarray, servo: tuple[float, float]) -> np.ndarray:
    """(F(z) - z) / STATE_SCALE at z = (0, w[:6]) under the swing w[6] [s]."""
    z = np.concatenate([[0.0], w[:6]])
    try:
        out = servo_plant.step(p, stance, z, inputs(u_star, float(w[6])), servo)
    except LeglabError:  # a design the stride cannot run: far from any orbit
        return np.full(7, FAILED)
    return (out[:7] - z) / servo_plant.STATE_SCALE


def solve(p: Params, stance: Stance, x_star: np.ndarray, u_star: np.ndarray, servo: tuple[float, float],
          budget: int = DEFAULT_BUDGET) -> ServoGait:
    """The servo law's periodic orbit near the gait (x_star: its touch-down (phase, phi, phi'), u_star: its
    inputs), from the operating point, within ``budget`` evaluations (the module docstring)."""
    if budget < 1:
        raise ConfigError(f"budget = {budget}: out of range; allowed: an integer >= 1 (least_squares' evaluations)")
    z_s = servo_plant.one_landing(p, stance, x_star, u_star, servo).z
    w0 = np.concatenate([z_s[1:], [u_star[1]]])
    scale = np.concatenate([servo_plant.STATE_SCALE[1:], [SWING_SCALE]])

    def fun(w):
        return _residual(p, stance, w, u_star, servo)

    steps = np.concatenate([servo_plant.Z_FD[1:], [SWING_FD]])
    sol = least_squares(fun, w0, jac=lambda w: gait.central_differences(fun, w, steps), x_scale=scale, max_nfev=budget)
    z, swing = np.concatenate([[0.0], sol.x[:6]]), float(sol.x[6])
    u = inputs(u_star, swing)
    out = servo_plant.step(p, stance, z, u, servo)
    jac = servo_plant.jacobian_z(p, stance, z, u, servo)[:7]
    eig = sorted((complex(e) for e in np.linalg.eigvals(jac)), key=abs, reverse=True)
    return ServoGait(z, swing, float(np.max(np.abs((out[:7] - z) / servo_plant.STATE_SCALE))), out[7:], eig,
                     int(sol.nfev), str(sol.message), jac)


def orbit(p: Params, stance: Stance, u_star: np.ndarray, z: np.ndarray, swing_s: float,
          servo: tuple[float, float]) -> servo_plant.OperatingPoint:
    """A stored orbit (a named gait's SERVO_GAITS entry: its post-impact state z (7,), swing time [s]) as the servo
    design's operating point, checked to close on this map within ORBIT_TOL; ConfigError naming
    control.operating_point when it does not (other parameters move the orbit)."""
    op = servo_plant.point(p, stance, "orbit", np.asarray(z, float), inputs(u_star, swing_s), servo)
    if op.residual > ORBIT_TOL:
        raise ConfigError(f"control.operating_point = 'orbit': the named gait's stored orbit (SERVO_GAITS) does not close "
                          f"on this map (max |F(z) - z| / scale = {op.residual:.3g} > {ORBIT_TOL:g}: the parameters moved "
                          "it); allowed: parameters under which it closes, or control.operating_point = 'one_landing' "
                          "(re-find the orbit with `python -m validate.studies.servo_gait`)")
    return op


def landing(p: Params, stance: Stance, z: np.ndarray, u: np.ndarray, servo: tuple[float, float]) -> PreImpact:
    """The state before the impact that closes the servo law's stride from the post-impact state z (7,) under
    inputs u: on an orbit, the landing that gives z back (where the engines start)."""
    rec, ref = control.controlled_stride(p, stance, np.append(z[:3], 0.0), u, servo=servo, motors=z[3:])
    return PreImpact.closing(rec, ref)


def perturbed(g: ServoGait, size: float = PERTURBATION) -> np.ndarray:
    """The orbit's z moved along dF/dz's leading eigenvector (its real part) by ``size`` in STATE_SCALE's units
    (the largest component's)."""
    scale = servo_plant.STATE_SCALE
    values, vectors = np.linalg.eig(g.jacobian / scale[:, None] * scale[None, :])  # in scaled coordinates
    v = np.real(vectors[:, int(np.argmax(np.abs(values)))])
    return g.z + size * scale * v / np.max(np.abs(v))


def iterate(p: Params, stance: Stance, g: ServoGait, u_star: np.ndarray, servo: tuple[float, float],
            n: int, start: np.ndarray | None = None) -> tuple[list[dict[str, float]], str]:
    """The map iterated n strides from ``start`` (None: the orbit's z): per stride the deviation from the orbit,
    max |z_k - z| / STATE_SCALE, and the apex (height [m], speed [m/s]); the note says why it stopped early."""
    u = inputs(u_star, g.swing_s)
    z, rows = (g.z if start is None else np.asarray(start, float)).copy(), []
    for k in range(n):
        try:
            out = servo_plant.step(p, stance, z, u, servo)
        except LeglabError as exc:
            return rows, f"stopped at stride {k + 1}: {exc}"
        z = out[:7]
        rows.append({"stride": k + 1, "deviation": float(np.max(np.abs((z - g.z) / servo_plant.STATE_SCALE))),
                     "apex_z_m": float(out[7]), "apex_dx_mps": float(out[8])})
    return rows, ""
