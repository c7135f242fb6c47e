"""Forward replays of many plans at once through ``mujoco.rollout``.

The same physics as :func:`validate.mujoco.replay.forward_replay` (position servos on phi1, phi2, the
spring's control k(t), the ankle passive, the toe pinned or in frictional contact), but every
step runs in MuJoCo's C loop: ``mujoco.rollout`` with one ``MjData`` per thread. Python only
prepares the initial states (qpos = Jq q as :func:`validate.mujoco.model.set_state`, then
:func:`validate.mujoco.preload.preload` of all points in one ``mujoco.batch.Batch``, read as
``mjSTATE_FULLPHYSICS``) and the per-step controls, and reads back what rollout returns: the
state and the sensordata, nothing else.

Sensors (:mod:`validate.mujoco.batch_sensors`): the GRF by momentum balance from every moving
body's acceleration, the hip and toe positions and the hip's velocity, and the toe's contact;
sensordata row i is computed in step i's ``mj_forward``, i.e. at t_i, so the outputs are on
:func:`validate.mujoco.replay.sim_times` exactly like forward_replay's.

Feed-forward. Without it (``feedforward=False``, the sweep's ``--no-feedforward``) the servos
run PD-only (ctrl = phi_ref + kv dphi_ref / kp): the stiff servos (kp = 2e4 N m/rad) track
within tau / kp, after a start-up transient of a few milliseconds (at t = 0 the servo error,
hence the torque, is zero). The servo law and the starting velocity are forward_replay's
(:mod:`validate.mujoco.servo`). ``feedforward=True`` (the sweep's default) adds MuJoCo's own
inverse dynamics of the plan (:meth:`BatchReplay.feedforward`, ``mj_inverse``
per step in Python, as :func:`validate.mujoco.replay.inverse_replay`); its cost and how the verdicts
differ are measured by ``python -m validate.bench`` (README "Speed").

A diverged rollout raises :class:`~leglab.errors.SimulationError` naming the point, the time
and the quantity: a non-finite or huge state, a solved friction bound that did not converge (the
slides ground stops that point), or a MuJoCo warning (rollout stops a rollout
whose warning counters rise and repeats its last state, so time stops increasing; the warning
is then named from the thread MjData's ``warning`` after re-running that point alone;
autoreset is disabled in build_spec). The exception carries the diverged points and the other
points' outputs.
"""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np
from mujoco import batch as mj_batch
from mujoco import rollout as mj_rollout

from leglab.errors import ConfigError, SimulationError
from leglab.model.params import Params
from leglab.stance import eq10
from validate.judge.tolerances import TOE_SLIP_LIMIT
from validate.mujoco import batch_sensors, servo, slides_ground
from validate.mujoco import log as mjlog
from validate.mujoco import model as mm
from validate.mujoco import preload as preload_mod
from validate.mujoco.replay import sim_times

STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


class BatchReplay:
    """One compiled model (with sensors) and a rollout thread pool for one parameter set and ground.

    Args:
        p: the parameter set (timestep, integrator, gains, contact settings from p.sim).
        ground: "pinned" or "contact".
        threads: rollout threads (one MjData each); 0 or 1 runs on the calling thread.
    """

    def __init__(self, p: Params, ground: str, threads: int = 1):
        ground = mm.check_sim(p, ground)
        if ground == "free":
            raise ConfigError("ground = 'free': allowed for the forward replay: pinned, contact")
        if threads < 0:
            raise ConfigError(f"threads = {threads}: allowed: an integer >= 0")
        self.p, self.ground, self.threads = p, ground, int(threads)
        mjlog.install()  # a diverging point's warning to stderr, not MUJOCO_LOG.TXT
        self.model = batch_sensors.sensor_spec(p, ground).compile()
        self.idx = mm.Index.of(self.model)
        self.datas = [mujoco.MjData(self.model) for _ in range(max(1, self.threads))]
        self._pool = mj_rollout.Rollout(nthread=self.threads if self.threads > 1 else 0)
        m = self.model
        self._adr = {}
        self.bodies = batch_sensors.moving_bodies(m)
        self.slides = slides_ground.uses_slides(p, ground)
        names = [f"acc_{b}" for b in self.bodies] + [s[0] for s in batch_sensors.SENSORS]
        if ground == "contact":
            names.append("toe_fn" if self.slides else "toe_contact")
        for name in names:
            sid = m.sensor(name).id
            self._adr[name] = slice(int(m.sensor_adr[sid]), int(m.sensor_adr[sid] + m.sensor_dim[sid]))
        self.body_mass = np.array([m.body_mass[m.body(b).id] for b in self.bodies])
        self.mass = float(self.body_mass.sum())
        self.nstate = mujoco.mj_stateSize(m, STATE_SPEC)
        self.timing: dict[str, float] = {"initial_states_s": 0.0, "rollout_s": 0.0, "feedforward_s": 0.0, "steps": 0}

    def close(self) -> None:
        self._pool.close()

    def __enter__(self) -> "BatchReplay":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- inputs ---------------------------------------------------------------------------
    def half_step(self) -> float:
        """Where qvel lives relative to t_i [s], as in forward_replay (:func:`validate.mujoco.servo.half_step`)."""
        return servo.half_step(self.p)

    def controls(self, q, qd, qdd, k, ff=None) -> np.ndarray:
        """(G, N, nu) controls of the servo law (:func:`validate.mujoco.servo.controls`), as forward_replay's."""
        return servo.controls(self.p, self.idx, self.model.nu, q, qd, qdd, k, ff)

    def initial_states(self, q0: np.ndarray, qd0: np.ndarray, ctrl0: np.ndarray, preload: bool = True) -> np.ndarray:
        """(G, nstate) FULLPHYSICS states: toe at rest on the ground point, constraints preloaded.

        :func:`validate.mujoco.model.set_state` (qpos = Jq q, qvel = Jq q') and
        :func:`validate.mujoco.preload.preload` for all points at once, in one ``mujoco.batch.Batch``.
        """
        m, g = self.model, q0.shape[1]
        b = mj_batch.Batch(m, g, nthread=max(1, self.threads))
        jq = mm.coordinate_jacobian(m)
        b.bind("qpos")[:] = (jq @ np.asarray(q0, float)).T
        b.bind("qvel")[:] = (jq @ np.asarray(qd0, float)).T
        b.bind("ctrl")[:] = ctrl0
        if preload:
            preload_mod.preload(m, b)
        return np.ascontiguousarray(b.state[:, slides_ground.state_columns(m, STATE_SPEC)])

    def feedforward(self, q, qd, qdd, k) -> np.ndarray:
        """(2, G, N) motor torques [N m] from MuJoCo's mj_inverse of each plan.

        The computation of :func:`validate.mujoco.replay.inverse_replay` (model without pin and
        contact, constraints off, ctrl = k for the spring; tau = Jq^T (qfrc_inverse - spring)),
        in a lean loop: the toe-rooted model's coordinate map Jq is constant, so qpos, qvel,
        qacc of every step are one matrix product (tests/test_batch_replay.py checks it equals
        inverse_replay). Still one mj_inverse per step in Python: it costs about as much as the
        two rollouts of the plan (README "Speed").
        """
        if not hasattr(self, "_inv"):
            model = mm.build_model(self.p, "free")
            model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
            idx = mm.Index.of(model)
            # Motors silenced in this copy: qfrc_actuator is then the spring's force alone.
            for act in (idx.motor1, idx.motor2):
                model.actuator_gainprm[act] = 0.0
                model.actuator_biasprm[act] = 0.0
            self._inv = (model, mujoco.MjData(model), idx, mm.coordinate_jacobian(model))
        model, d, idx, jq = self._inv
        g, n = q.shape[1], q.shape[2]
        out = np.zeros((2, g, n))
        qfrc = np.zeros((n, model.nv))
        spring = np.zeros((n, model.nv))
        for j in range(g):
            qp, qv, qa = (jq @ a[:, j] for a in (q, qd, qdd))  # (nv, N)
            for i in range(n):
                d.qpos[:], d.qvel[:], d.qacc[:] = qp[:, i], qv[:, i], qa[:, i]
                d.ctrl[idx.spring] = k[j, i]
                mujoco.mj_inverse(model, d)
                mujoco.mj_fwdActuation(model, d)
                qfrc[i] = d.qfrc_inverse
                spring[i] = d.qfrc_actuator
            tau = (qfrc - spring) @ jq  # (N, 3)
            out[0, j], out[1, j] = tau[:, 0], tau[:, 1]
        if not np.all(np.isfinite(out)):
            raise SimulationError("batch replay feed-forward: mj_inverse gave non-finite torques")
        return out

    # --- the replay -------------------------------------------------------------------------
    def run(self, stance: Any, feedforward: bool = False, preload: bool = True, ff: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Replay every plan of ``stance`` (t (N,) = sim_times(p); q, qd, qdd (3, G, N); k (G, N)).

        Returns arrays (G, N) on t: x, z, dx (hip relative to the ground point, rack slide
        velocity), Ff, Fn (GRF on the leg by momentum balance), phi1, phi2, phi3, phi (from the
        state's qpos), toe_drift (|toe - ground point|), toe_dx, toe_dz, contact (1 where the toe
        presses on the floor; all ones when pinned), and t (N,). ``ff``: feed-forward torques
        (2, G, N) already computed by :meth:`feedforward` (e.g. for the other ground).
        """
        p, m = self.p, self.model
        t = np.asarray(stance.t, float)
        ts = sim_times(p)
        if len(t) != len(ts) or not np.allclose(t, ts, rtol=0, atol=1e-12):
            raise ConfigError("batch replay: the plan must be sampled on validate.mujoco.replay.sim_times(p)")
        q, qd, qdd = (np.asarray(a, float) for a in (stance.q, stance.qd, stance.qdd))
        if q.ndim == 2:
            q, qd, qdd = q[:, None], qd[:, None], qdd[:, None]
        g, n = q.shape[1], q.shape[2]
        k = np.broadcast_to(np.asarray(stance.k, float), (g, n))
        if ff is None and feedforward:
            t0 = time.perf_counter()
            ff = self.feedforward(q, qd, qdd, k)
            self.timing["feedforward_s"] += time.perf_counter() - t0
        ctrl = self.controls(q, qd, qdd, k, ff)
        t0 = time.perf_counter()
        qd0 = servo.start_velocity(p, qd[:, :, 0], qdd[:, :, 0])  # the velocity at t_0 - dt/2
        state0 = self.initial_states(q[:, :, 0], qd0, ctrl[:, 0], preload)
        t1 = time.perf_counter()
        # One extra step (control held) gives the hip position at t_N for the last velocity sample.
        ctrl = np.concatenate([ctrl, ctrl[:, -1:]], axis=1)
        if self.slides:
            state, sens, stopped = slides_ground.rollout_lagged(m, self.p, state0, ctrl, self._adr["toe_fn"].start,
                                                                STATE_SPEC, self.threads)
        else:
            state, sens = self._pool.rollout(m, self.datas, state0, ctrl, control_spec=mujoco.mjtState.mjSTATE_CTRL)
            stopped = {}
        self.timing["initial_states_s"] += t1 - t0
        self.timing["rollout_s"] += time.perf_counter() - t1
        self.timing["steps"] += g * (n + 1)
        with np.errstate(all="ignore"):  # a diverged point's outputs may overflow; _check reports it
            outputs = self._outputs(t, state, sens, state0)
        self._check(state, state0, ctrl, outputs, stopped)
        return outputs

    def _outputs(self, t, state, sens, state0) -> dict[str, np.ndarray]:
        m, p, n = self.model, self.p, len(t)
        a = self._adr
        # Momentum balance: GRF = sum_b m_b (a_b + g); framelinacc already includes -g (it is
        # MuJoCo's cacc, whose world entry is -gravity), so it is sum_b m_b framelinacc_b.
        force, term = np.zeros((sens.shape[0], n, 3)), np.empty((sens.shape[0], n, 3))
        for body, mass in zip(self.bodies, self.body_mass):
            force += np.multiply(mass, sens[:, :n, a[f"acc_{body}"]], out=term)
        hip = sens[:, :n, a["hip_pos"]]
        dx = batch_sensors.velocity_at_steps(sens[:, :, a["hip_pos"]][..., 0], sens[:, :, a["hip_vel"]][..., 0],
                                             p.sim.timestep, self.half_step() > 0)
        toe = sens[:, :n, a["toe_pos"]]
        # qpos at t_0 .. t_{N-1}: the initial state, then the post-step states.
        qpos_adr = slice(1, 1 + m.nq)  # FULLPHYSICS: time, qpos, qvel, ...
        qpos = np.concatenate([state0[:, None, qpos_adr], state[:, : n - 1, qpos_adr]], axis=1)
        qq = mm.q_of_qpos(m, qpos)
        if self.slides:
            contact = (sens[:, :n, a["toe_fn"]][..., 0] > 0).astype(float)
        elif self.ground == "contact":
            c = sens[:, :n, a["toe_contact"]]
            contact = ((c[..., 0] > 0) & (c[..., 1] > 0)).astype(float)
        else:
            contact = np.ones(hip.shape[:2])
        return {
            "t": t, "x": hip[..., 0], "z": hip[..., 2], "dx": dx,
            "Ff": force[..., 0], "Fn": force[..., 2],
            "phi1": qq[0], "phi2": qq[1], "phi3": qq[2], "phi": qq[2] - qq[0],
            "toe_dx": toe[..., 0], "toe_dz": toe[..., 2], "toe_drift": np.linalg.norm(toe, axis=-1),
            "contact": contact,
        }

    def _check(self, state: np.ndarray, state0: np.ndarray, ctrl: np.ndarray, outputs: dict | None = None,
               stopped: dict[int, str] | None = None) -> None:
        """Raise SimulationError on a diverged, warned or stopped rollout, naming point, time and quantity
        (``stopped``: the points the slides ground stopped, with why: their time stalls as a warned one's).

        The exception carries ``diverged`` (indices of the points that diverged), ``messages``
        (one per such point) and ``partial`` (the outputs of the whole batch, valid for the
        other points), so a caller can keep the good points without replaying them again.
        """
        m, dt = self.model, self.p.sim.timestep
        expect = state0[:, :1] + dt * np.arange(1, state.shape[1] + 1)
        # rollout skips every step after one that raised a warning: time stalls from the next row
        stalled = np.abs(state[:, :, 0] - expect) > 0.5 * dt
        qpos, qvel = state[:, :, 1:1 + m.nq], state[:, :, 1 + m.nq:1 + m.nq + m.nv]
        bad_q = ~(np.abs(qpos) <= servo.VEL_LIMIT)  # NaN compares False: non-finite or huge, in one pass
        bad_v = ~(np.abs(qvel) <= servo.VEL_LIMIT)
        # Row i (the state at t_{i+1}) is used by the outputs for i < N (the extra step's end
        # state, row N, is not); it is bad if non-finite or huge, or if the step that produced
        # it warned (row i+1 stalls). A warning in the extra step itself affects no output.
        bad = bad_q[:, :-1].any(-1) | bad_v[:, :-1].any(-1) | stalled[:, 1:]
        bad[:, 0] |= stalled[:, 0]
        bad_q, bad_v = bad_q[:, :-1], bad_v[:, :-1]
        if not bad.any():
            return
        points = np.flatnonzero(bad.any(axis=1))
        messages, first = [], {}  # per diverged point its message; what the first one names (SimulationError's fields)
        for gi in points:
            si = int(np.argmax(bad[gi]))
            when = float(state0[gi, 0] + dt * (si + 1))
            what, fields = "", {"time_s": when}
            for arr, label, adr in ((bad_q, "qpos", m.jnt_qposadr), (bad_v, "qvel", m.jnt_dofadr)):
                if arr[gi, si].any():
                    j = int(np.argmax(arr[gi, si]))
                    n = next((i for i in range(m.njnt) if adr[i] == j), None)
                    jname = str(j) if n is None else m.joint(n).name
                    val = (qpos if label == "qpos" else qvel)[gi, si, j]
                    what = f"diverged, {label}[{jname}] = {val:.6g}"
                    fields.update(quantity=f"{label}[{jname}]", value=val,
                                  unit=None if n is None else servo.joint_unit(m, n, label == "qvel"))
                    break
            if not what and stopped and int(gi) in stopped:
                messages.append(stopped[int(gi)])
                first = first or fields
                continue
            if not what:
                what = self._warning_of(state0[gi], ctrl[gi])
            messages.append(f"t = {when:.6f} s: {what}")
            first = first or fields
        more = f" (and {len(points) - 1} more of {bad.shape[0]} points)" if len(points) > 1 else ""
        exc = SimulationError(f"batch replay ({self.ground}), point {points[0]}: {messages[0]}{more}; "
                              f"try a smaller sim.timestep or softer sim.eq_solref", **first)
        exc.diverged, exc.messages, exc.partial = points, messages, outputs
        raise exc

    def _warning_of(self, state0: np.ndarray, ctrl: np.ndarray) -> str:
        """The MuJoCo warning a stalled rollout raised (that point re-run alone on one MjData)."""
        d = mujoco.MjData(self.model)
        mj_rollout.rollout(self.model, d, state0[None], ctrl[None], control_spec=mujoco.mjtState.mjSTATE_CTRL)
        for w in range(int(mujoco.mjtWarning.mjNWARNING)):
            if d.warning[w].number > 0:
                return f"MuJoCo warning {mujoco.mjtWarning(w).name} (info {d.warning[w].lastinfo})"
        return "MuJoCo warning (rollout stopped: time stopped increasing)"


def _first_time(t: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """Time of the first True along the last axis, NaN where there is none."""
    return np.where(bad.any(axis=-1), t[np.argmax(bad, axis=-1)], np.nan)


def judge(p: Params, out: dict[str, np.ndarray], ground: str) -> dict[str, Any]:
    """Eq. 10 on MuJoCo's output per point; on contact ground also toe slip and lift-off.

    Returns ``{name: {"value", "pass", "first_violation_t"}}`` per predicate ((G,) arrays),
    plus ``all_pass`` and ``binding`` (the predicate violated first in time, '' if none).
    """
    t = out["t"]
    res = eq10.evaluate_arrays(t, out["dx"], out["z"], out["Ff"], out["Fn"], p.plan.mu_s)
    if ground == "contact":
        drift = out["toe_drift"]
        slipped = drift >= TOE_SLIP_LIMIT
        res["toe_slip"] = {"value": drift.max(axis=-1), "limit": TOE_SLIP_LIMIT, "pass": ~slipped.any(axis=-1),
                           "first_violation_t": _first_time(t, slipped),
                           "rule": f"max toe displacement < {TOE_SLIP_LIMIT} m"}
        lifted = out["contact"] < 0.5
        res["toe_contact"] = {"value": lifted.mean(axis=-1), "limit": 0.0, "pass": ~lifted.any(axis=-1),
                              "first_violation_t": _first_time(t, lifted),
                              "rule": "the toe presses on the floor throughout"}
    out_res: dict[str, Any] = {name: r for name, r in res.items()}
    out_res["all_pass"] = eq10.all_pass(res)
    out_res["binding"] = eq10.binding(res)
    return out_res


def replay_batch(p: Params, stance: Any, ground: str, threads: int = 1, feedforward: bool = False) -> dict[str, np.ndarray]:
    """One-shot :class:`BatchReplay` run (builds the model, replays, closes the pool)."""
    with BatchReplay(p, ground, threads) as br:
        return br.run(stance, feedforward=feedforward)
