"""Frictional ground on the toe's own root slides (ground = "contact", sim.contact_model = "slides").

The tree is rooted at the toe (world -> slides toe_x, toe_z -> hinge toe -> foot ...), so the
toe's displacement from its stance point is exactly (toe_x, toe_z). The ground is put there:

- normal: the toe_z slide's lower joint limit at 0, MuJoCo's one-sided limit constraint
  (force >= 0, released when the toe rises: lift-off), solref (sim.contact_solref,
  sim.contact_dampratio), solimp sim.contact_solimp. Its force is Fn.
- tangential: the toe_x slide's frictionloss, MuJoCo's dry-friction constraint
  |Ff| <= frictionloss, which sticks below the bound and slides at it, opposing the velocity.
  Coulomb's bound mu Fn is written into ``dof_frictionloss`` before every step from the
  previous step's Fn (one step lagged, as Drake's "Lagged" contact approximation does), with
  mu = plan.mu_k while the toe slides (|toe_x'| > SLIDING_SPEED) and plan.mu_s while it sticks.
  With sim.friction_bound = "solved" the prediction is only the first guess: within the step the
  bound b is then solved for b = mu Fn(b) (:func:`solve_bounds`, bracketed steps on mj_forward), so
  Coulomb's law holds at the step itself. The predicted bound can oscillate: where the toe starts
  to slide late in a stance the extrapolation feeds a two-step mode of Fn and Ff that grows (measured
  on the free-flying leg's lift-off, |Ff| / Fn reaching 10; the README's "MuJoCo's friction").

Why not MuJoCo's geom contact: its friction cone is convex, so in sliding its solution keeps the
residual in the dual cone, a_n - aref_n = mu |a_t - aref_t| ~ mu (1/dt) |v_t|: a sliding toe is
pushed off the floor every step (the convex "gliding" of Anitescu's relaxation), lands again and
chatters; no cone, impratio, noslip, solref or geometry setting removes it (validate.studies.contact).
The limit and the frictionloss are separate constraints, so the normal sees no tangential
velocity. The model stays fixed within a step; only the one number ``dof_frictionloss[toe_x]``
changes between steps. Many points at once (:func:`rollout_lagged`): a ``mujoco.batch.Batch``
with that number expanded per point, one vectorized write of the bounds and one batch step per
time step (the solved bound's forwards before it); each point is stepped alone, so its states are
forward_replay's to the last bit.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import batch as mj_batch

from leglab.errors import SimulationError
from leglab.model.params import Params

LIFT_RANGE = 1.0  # [m] the toe_z slide's upper limit: never reached by a stance
SLIDING_SPEED = 1e-4  # [m/s] |toe_x'| above this: kinetic friction mu_k; below: static mu_s
START_ITERATIONS = 8  # fixed-point iterations for the first step's bound (converges to ~1e-6 N)
PREDICT = True  # predict Fn one step ahead (validate.studies.contact turns it off to measure the lag)
SOLVE_ITERATIONS = 100  # steps of the solved bound before the step counts as diverged (doubling from 1e-3 N passes 1e6 N
# in 30; secant and bisection steps alternating then reach 1e-9 of the bracket in about 60 more)
SOLVE_RTOL = 1e-9  # the solved bound b meets |mu Fn(b) - b| <= SOLVE_RTOL max(b, mu Fn(b)) (or its bracket's width, of its upper end)


def mu_pair(p: Params) -> tuple[float, float]:
    """(mu_s, mu_k): static and kinetic friction coefficients (mu_k defaults to mu_s)."""
    mu_s = float(p.plan.mu_s)
    mu_k = p.plan.get("mu_k")
    return mu_s, mu_s if mu_k is None else float(mu_k)


def uses_slides(p: Params, ground: str) -> bool:
    """True when the frictional ground of ``p`` is the slides model."""
    return ground == "contact" and p.sim.contact_model == "slides"


def apply(spec: mujoco.MjSpec, p: Params) -> None:
    """Put the ground on the toe's slides of ``spec`` (see the module docstring)."""
    sim = p.sim
    solimp = [sim.contact_solimp, sim.contact_solimp, 0.001, 0.5, 2.0]
    jz, jx = spec.joint("toe_z"), spec.joint("toe_x")
    jz.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    jz.range = [0.0, LIFT_RANGE]
    jz.solref_limit = [sim.contact_solref, sim.contact_dampratio]
    jz.solimp_limit = solimp
    # A placeholder bound (mu_s x body weight, what a saved XML runs with); the replays overwrite
    # it every step with mu Fn.
    jx.frictionloss = mu_pair(p)[0] * p.body_weight
    jx.solref_friction = [sim.contact_solref, 1.0]
    jx.solimp_friction = solimp


def friction_coefficient(vx, mu_s: float, mu_k: float):
    """mu_k where the toe slides (|vx| > SLIDING_SPEED [m/s]), else mu_s."""
    return mu_s if mu_s == mu_k else np.where(np.abs(vx) > SLIDING_SPEED, mu_k, mu_s)


def next_bound(fn, fn_prev, vx, mu_s: float, mu_k: float, ahead: float = 1.0) -> np.ndarray:
    """Coulomb's bound [N] for the next step: mu times Fn extrapolated one step ahead.

    Fn of step i+1 is predicted linearly, 2 Fn_i - Fn_{i-1} (clipped at 0): a bound lagging a
    rising Fn by one step costs 1-4 % of the friction while the default plan slides (its toe then
    slides 7 % too far); the prediction removes it. mu = mu_k where |vx| > SLIDING_SPEED [m/s]
    (vx: the toe's velocity after the step), else mu_s. ``ahead``: steps to predict over (the
    middle of the next held interval, (k + 1) / 2 for sim.friction_update_steps = k).
    """
    mu = friction_coefficient(vx, mu_s, mu_k)
    fn = np.asarray(fn, float)
    return mu * np.maximum(fn + ahead * (fn - np.asarray(fn_prev)) if PREDICT else fn, 0.0)


def solve_bounds(evaluate, bound: np.ndarray, fn: np.ndarray, mu,
                 points: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Coulomb's bound solved within a step: the root of r(b) = mu Fn(b) - b [N] for each point, from ``bound``.

    ``evaluate(b, active)`` writes the bounds b of the points ``active`` (bool mask) into the model, runs
    the step's forward for those points and returns every point's Fn [N]; ``fn`` is Fn at ``bound``. A
    root is bracketed: r(0) >= 0 (Fn >= 0), and r < 0 once b exceeds what sticking needs (Fn then no
    longer depends on b), so a sticking point converges in one step (b = mu Fn). Where friction loads the
    toe (at a landing Fn can grow faster than b / mu) b climbs to that regime (a secant step through the
    last two where it points up, else the fixed point's step b <- mu Fn(b), at least doubling b); once
    the sign changed, secant steps inside the bracket, the fixed point's where they leave it, and
    bisection whenever the last step did not halve the bracket (where mu Fn(b) rises about as fast as
    b, the fixed point's steps crawl). Converged: |r| <= SOLVE_RTOL max(b, mu Fn), or a bracket
    narrower than SOLVE_RTOL times its upper end (Fn jumps there: b is then the bracket's lower end,
    inside the cone). ``points``: the points to solve (a mask; default all). Returns the bounds last
    evaluated (the model holds them) and a mask of the points that did not converge in
    SOLVE_ITERATIONS steps (none, normally).
    """
    b = np.asarray(bound, float).copy()
    f = mu * np.asarray(fn, float)
    lo, hi = np.zeros_like(b), np.full_like(b, np.inf)  # r(lo) >= 0 > r(hi)
    prev_b, prev_r = np.full_like(b, np.nan), np.full_like(b, np.nan)
    width = np.full_like(b, np.inf)  # the bracket's width before the last step
    todo = np.ones(b.shape, bool) if points is None else np.asarray(points, bool).copy()
    for _ in range(SOLVE_ITERATIONS):
        r = f - b
        lo, hi = np.where(todo & (r >= 0), b, lo), np.where(todo & (r < 0), b, hi)
        slow = np.isfinite(hi) & (hi - lo > 0.5 * width)
        width = np.where(todo, hi - lo, width)
        done = np.abs(r) <= SOLVE_RTOL * np.maximum(b, f)
        jump = ~done & np.isfinite(hi) & (hi - lo <= SOLVE_RTOL * hi)
        lower = todo & jump & (b != lo)
        if lower.any():  # the bracket's lower end, computed
            b = np.where(lower, lo, b)
            f = np.where(lower, mu * evaluate(b, lower), f)
        todo &= ~(done | jump)
        if not todo.any():
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            secant = b - r * (b - prev_b) / (r - prev_r)
        inside = (lo < secant) & (secant < hi)
        fixed = np.maximum(f, 0.0)  # b + r
        # no sign change yet (friction loads the toe): at least double b, to reach sticking's regime in few steps
        climb = np.maximum(fixed, 2.0 * b)
        inner = np.where(inside, secant, np.where((lo <= fixed) & (fixed < hi), fixed, 0.5 * (lo + hi)))
        step = np.where(np.isinf(hi), np.where(inside, secant, climb), np.where(slow, 0.5 * (lo + hi), inner))
        prev_b, prev_r = np.where(todo, b, prev_b), np.where(todo, r, prev_r)
        b = np.where(todo, step, b)
        f = np.where(todo, mu * evaluate(b, todo), f)
    else:  # the last step's evaluation, judged
        todo &= ~(np.abs(f - b) <= SOLVE_RTOL * np.maximum(b, f))
    return b, todo


class LaggedFriction:
    """The friction bound of one stepped model, from each step's normal force and toe velocity."""

    def __init__(self, model: mujoco.MjModel, p: Params):
        self.joint = model.joint("toe_z").id
        self.dof_x = int(model.jnt_dofadr[model.joint("toe_x").id])
        self.mu_s, self.mu_k = mu_pair(p)
        self.every = int(p.sim.friction_update_steps)
        self.solved = p.sim.friction_bound == "solved"
        self._prev: float | None = None
        self._steps = 0

    def normal_force(self, data: mujoco.MjData) -> float:
        """Fn [N]: the toe_z limit's constraint force (0 when the limit is inactive)."""
        sel = (data.efc_type == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT) & (data.efc_id == self.joint)
        return float(data.efc_force[sel].sum())

    def friction_force(self, data: mujoco.MjData) -> float:
        """Ff [N] on the leg: the toe_x frictionloss constraint's force (its Jacobian is +1)."""
        sel = (data.efc_type == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF) & (data.efc_id == self.dof_x)
        return float(data.efc_force[sel].sum())

    def start(self, model: mujoco.MjModel, data: mujoco.MjData, n_iter: int = START_ITERATIONS) -> None:
        """The first step's bound: mu Fn of the starting state, where Fn itself depends on the bound
        (fixed-point iteration with mj_forward; the starting bound is the placeholder)."""
        for _ in range(n_iter):
            mujoco.mj_forward(model, data)
            fn = self.normal_force(data)
            model.dof_frictionloss[self.dof_x] = float(next_bound(fn, fn, data.qvel[self.dof_x], self.mu_s, self.mu_k))
        mujoco.mj_forward(model, data)
        self._prev = self.normal_force(data)

    def solve(self, model: mujoco.MjModel, data: mujoco.MjData) -> bool:
        """With the solved bound, after this step's mj_forward: the bound b = mu Fn(b) written in and ``data``
        computed with it (:func:`solve_bounds`); True when it converged (always, with the predicted bound)."""
        if not self.solved:
            return True
        d = self.dof_x

        def evaluate(b: np.ndarray, active: np.ndarray) -> np.ndarray:
            model.dof_frictionloss[d] = float(b[0])
            mujoco.mj_forward(model, data)
            return np.array([self.normal_force(data)])

        mu = np.array([friction_coefficient(data.qvel[d], self.mu_s, self.mu_k)], float)
        bound = np.array([model.dof_frictionloss[d]])
        return not solve_bounds(evaluate, bound, np.array([self.normal_force(data)]), mu)[1][0]

    def update(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Write the bound for the next step into ``model.dof_frictionloss`` (after mj_forward or
        mj_step: data's constraint forces are those of the step just computed)."""
        fn = self.normal_force(data)
        prev = fn if self._prev is None else self._prev
        self._prev = fn
        self._steps += 1
        if self._steps % self.every == 0:  # held for sim.friction_update_steps steps
            model.dof_frictionloss[self.dof_x] = float(next_bound(fn, prev, data.qvel[self.dof_x], self.mu_s, self.mu_k,
                                                                  0.5 * (self.every + 1)))


def state_columns(model: mujoco.MjModel, spec: int) -> np.ndarray:
    """Indices of the components of ``spec`` within an mjSTATE_INTEGRATION state vector
    (mj_getState lays the components out in the order of their mjtState bits)."""
    full = int(mujoco.mjtState.mjSTATE_INTEGRATION)
    cols, at, bit = [], 0, 1
    while bit <= full:
        if full & bit:
            size = mujoco.mj_stateSize(model, bit)
            if spec & bit:
                cols.extend(range(at, at + size))
            at += size
        bit <<= 1
    return np.asarray(cols, dtype=np.intp)


def rollout_lagged(model: mujoco.MjModel, p: Params, state0: np.ndarray, ctrl: np.ndarray, fn_adr: int, spec: int,
                   nthread: int = 1) -> tuple[np.ndarray, np.ndarray, dict[int, str]]:
    """The slides ground stepped as ``mujoco.rollout`` would, with Coulomb's bound rewritten every step.

    One ``mujoco.batch.Batch`` holds every point's integration state (qacc_warmstart included) and
    its own ``dof_frictionloss`` (an expanded model field): a step is one vectorized write of the
    bounds (:func:`next_bound` from the step before, as forward_replay), one batch step of all
    points in MuJoCo's C loop, and one read of the states and sensors; with sim.friction_bound =
    "solved" the step's forwards of :func:`solve_bounds` come first. The points do not interact
    (each is stepped alone on an MjData, MuJoCo documents the results bit-identical at any thread
    count), so the numbers do not depend on the batch's composition.

    ``state0`` (G, nstate) in ``spec``; ``ctrl`` (G, N, nu); ``fn_adr``: sensordata address of the
    toe_z limit force. Returns (state (G, N, nstate), sensordata (G, N, nsensordata)) as one
    rollout's: row i is the state after step i and the sensors of step i's mj_forward, and the points
    that stopped for another reason than a warning, with why ({point: message}). A point whose MuJoCo
    warning counters rise stops there and repeats its last state, as in rollout; so does one whose
    solved bound does not converge (it is not stepped again).
    """
    g, n = ctrl.shape[0], ctrl.shape[1]
    fric = LaggedFriction(model, p)
    dof_x, every = fric.dof_x, fric.every
    b = mj_batch.Batch(model, g, nthread=max(1, int(nthread)))
    rows = b.state  # (G, nstate of mjSTATE_INTEGRATION), live
    d = mujoco.MjData(model)
    for j in range(g):  # spec + the first controls, the rest (warmstart, applied forces) zero
        mujoco.mj_resetData(model, d)
        mujoco.mj_setState(model, d, state0[j], spec)
        d.ctrl[:] = ctrl[j, 0]
        mujoco.mj_getState(model, d, rows[j], mujoco.mjtState.mjSTATE_INTEGRATION)
    cols = state_columns(model, spec)
    if cols.size and np.array_equal(cols, np.arange(cols[0], cols[0] + cols.size)):
        cols = slice(int(cols[0]), int(cols[0]) + cols.size)  # a view, not a gather (FULLPHYSICS here)
    qvel_x = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME | mujoco.mjtState.mjSTATE_QPOS) + dof_x
    bound = b.expand("dof_frictionloss")[:, dof_x]
    sd, u, warn = b.bind("sensordata"), b.bind("ctrl"), b.warning[:, :, 1]
    fn = sd[:, fn_adr]  # a live view of every point's Fn after each call
    _call(b.forward)
    for _ in range(START_ITERATIONS):  # the first bound, as LaggedFriction.start (Fn depends on it)
        bound[:] = next_bound(fn, fn, rows[:, qvel_x], fric.mu_s, fric.mu_k)
        _call(b.forward)
    prev = fn.copy()
    nstate = mujoco.mj_stateSize(model, spec)
    # Recorded component-major, (..., N, G) in memory: each step writes one contiguous row of G
    # values per component, and the outputs then work on contiguous planes (about half the cost
    # of (G, N, ...) rows); returned as (G, N, ...) views.
    state, sens = np.empty((nstate, n, g)).T, np.empty((model.nsensordata, n, g)).T
    alive, ids = np.ones(g, bool), None  # every point, until one warns
    warned = warn.sum(axis=1)  # each point's warning count before the steps
    total = int(warned.sum())
    ahead = 0.5 * (every + 1)
    stopped: dict[int, str] = {}
    for i in range(n):
        u[:] = ctrl[:, i]
        if fric.solved:  # as servo.steps: the step's forward, then its bound solved (each point alone)
            failed = _solve_batch(b, fric, bound, fn, rows[:, qvel_x], alive, ids)
            if failed.any():  # those points stop before this step, repeating the state they reached
                last = rows[:, cols] if i == 0 else state[:, i - 1]
                state[failed, i:], sens[failed, i:] = last[failed][:, None], sd[failed][:, None]
                stopped.update({int(j): f"t = {rows[j, 0]:.6f} s: the slides ground's solved Coulomb bound did not "
                                        f"converge in {SOLVE_ITERATIONS} steps" for j in np.flatnonzero(failed)})
                alive &= ~failed
                ids = np.flatnonzero(alive)
                if not alive.any():
                    break
        _call(b.step, ids)
        state[:, i], sens[:, i] = rows[:, cols], sd
        if warn.sum() > total:  # rollout's rule: a point whose warnings rise stops, repeating its last row
            stop = alive & (warn.sum(axis=1) > warned)
            state[stop, i + 1:], sens[stop, i + 1:] = state[stop, i][:, None], sens[stop, i][:, None]
            alive &= ~stop
            ids, total = np.flatnonzero(alive), int(warn.sum())
            if not alive.any():
                break
        if (i + 1) % every == 0:  # held for sim.friction_update_steps steps
            bound[:] = next_bound(fn, prev, rows[:, qvel_x], fric.mu_s, fric.mu_k, ahead)
        prev[:] = fn
    return state, sens, stopped


def _solve_batch(b: mj_batch.Batch, fric: LaggedFriction, bound: np.ndarray, fn: np.ndarray, vx: np.ndarray,
                 alive: np.ndarray, ids) -> np.ndarray:
    """The solved bound of every live point of a batch step (:func:`solve_bounds`); returns the mask of the
    points whose bound did not converge."""
    _call(b.forward, ids)

    def evaluate(bnd: np.ndarray, active: np.ndarray) -> np.ndarray:
        bound[active] = bnd[active]
        _call(b.forward, np.flatnonzero(active))
        return fn.copy()

    return solve_bounds(evaluate, bound.copy(), fn.copy(), friction_coefficient(vx, fric.mu_s, fric.mu_k), alive)[1]


def _call(fn, ids=None) -> None:
    """A batch call; MuJoCo's errors in a simulation become SimulationError naming them."""
    try:
        fn(ids)
    except mj_batch.SimulationError as exc:
        raise SimulationError(f"slides ground: MuJoCo error in point(s) {list(exc.ids)}: {exc}") from exc
