"""``replay_vs_raw_step``: MuJoCo steps/s of the sweep's batch replay over the raw reference, pinned and on
frictional ground.

The batch replay (:class:`validate.mujoco.batch_replay.BatchReplay`: controls, initial states with the
constraint preload, rollout with the sensors, outputs, divergence checks) runs one rollout thread; the raw
reference is ``mujoco.rollout`` of the same plans on the same model without the added sensors, one thread,
states and controls prepared beforehand (a Python-free ``mj_step`` loop). Both timed best of 3. On frictional
ground (the slides model) the replay runs one ``mujoco.batch`` step per time step (Coulomb's bound written in
between), the raw reference one rollout call of the same model with the bound held constant.
"""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout

from leglab.model.params import default_params
from leglab.stance.grid import plan_batch
from validate.bench.common import best, grid, subset
from validate.bench.goals import goal
from validate.mujoco import model as mm
from validate.mujoco.batch_replay import BatchReplay
from validate.mujoco.replay import sim_times

TITLE = "batch replay vs raw rollout"


def measure(n_points: int = 128) -> dict[str, Any]:
    """Per ground: the sweep's and the raw steps/s, their ratio, a Python mj_step loop and 2 threads, for information."""
    p = default_params()
    t = sim_times(p)
    P, D = grid()
    sel = np.linspace(0, P.size - 1, n_points).astype(int)
    stance = plan_batch(p, np.deg2rad(P[sel]), D[sel], t)
    res: dict = {"points": n_points, "steps_per_rollout": int(t.size + 1)}
    sweep_steps = sweep_s = raw_steps = raw_s = 0.0
    for ground in ("pinned", "contact"):
        with BatchReplay(p, ground, threads=0) as br:
            br.run(subset(stance, slice(None, 2)))  # warm-up
            s_sweep = best(lambda: br.run(stance))
            steps = n_points * (t.size + 1)
            # raw: the same plans' controls and initial states, the model without added sensors
            q, qd, qdd = stance.q, stance.qd, stance.qdd
            ctrl = br.controls(q, qd, qdd, stance.k)
            ctrl = np.concatenate([ctrl, ctrl[:, -1:]], axis=1)
            s0 = br.initial_states(q[:, :, 0], qd[:, :, 0] - br.half_step() * qdd[:, :, 0], ctrl[:, 0])
        model = mm.build_model(p, ground)
        data = mujoco.MjData(model)
        s0 = s0[:, :mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)]
        rollout.rollout(model, data, s0[:2], ctrl[:2])  # warm-up
        s_raw = best(lambda: rollout.rollout(model, data, s0, ctrl))
        # for information: a tight Python loop of mj_step (Python overhead per call)
        mujoco.mj_setState(model, data, s0[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        data.ctrl[:] = ctrl[0, 0]
        m_py = 4000
        t0 = time.perf_counter()
        for _ in range(m_py):
            mujoco.mj_step(model, data)
        s_py = time.perf_counter() - t0
        # and the sweep's replay with 2 threads
        with BatchReplay(p, ground, threads=2) as br2:
            br2.run(subset(stance, slice(None, 2)))
            s_two = best(lambda: br2.run(stance))
        res[ground] = {"sweep_steps_per_s": steps / s_sweep, "raw_rollout_steps_per_s": steps / s_raw,
                       "python_mj_step_loop_steps_per_s": m_py / s_py, "ratio": s_raw / s_sweep,
                       "sweep_steps_per_s_2_threads": steps / s_two, "sweep_s": s_sweep, "raw_s": s_raw,
                       "us_per_step_sweep": 1e6 * s_sweep / steps, "us_per_step_raw": 1e6 * s_raw / steps}
        sweep_steps += steps
        raw_steps += steps
        sweep_s += s_sweep
        raw_s += s_raw
    res["ratio"] = (sweep_steps / sweep_s) / (raw_steps / raw_s)
    res["raw_reference"] = ("mujoco.rollout, one thread, the same plans' initial states and controls prepared beforehand, "
                            "on build_model(p, ground) without the replay's sensors; both timed best of 3")
    return res


def summary(res: dict[str, Any]) -> str:
    return f"replay_vs_raw_step = {res['ratio']:.3f} ({goal('replay_vs_raw_step')})"
