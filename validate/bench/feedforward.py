"""``pd_vs_feedforward``: the sweep's PD-only batch replay vs :func:`validate.mujoco.replay.forward_replay` with
MuJoCo's inverse-dynamics feed-forward, on a few grid points (mostly inside Table III's ranges, where the
printed plans meet Eq. 10): verdict agreement, the largest differences of the Eq. 10 values and GRF, and the
cost of the feed-forward.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from leglab.errors import SimulationError
from leglab.model.params import default_params
from leglab.stance import eq10
from leglab.stance.grid import plan_batch
from leglab.stance.planner import plan_stance
from validate.bench.common import subset
from validate.judge.tolerances import TOE_SLIP_LIMIT
from validate.mujoco import replay
from validate.mujoco.batch_replay import BatchReplay, judge
from validate.sweep.grid import default_blocks

TITLE = "PD-only vs feed-forward on a few points"
FF_POINTS = {"Td0.14": ((37.0, -0.2), (41.0, -0.1), (45.0, -0.2), (47.0, 1.0)), "Td0.15": ((37.0, 0.2), (38.0, 0.1))}


def measure() -> dict[str, Any]:
    """Both formulations and grounds at :data:`FF_POINTS`: verdicts, differences, timings, one row per case."""
    rows, agree, total = [], 0, 0
    worst: dict[str, float] = {}
    grf_all = grf_late = grf_later = 0.0
    ff_s = roll_s = 0.0
    n_plans = n_roll = diverged = 0
    for block in default_blocks(default_params()):
        pb = block.groups()[0][0]
        P = np.array([a for a, _ in FF_POINTS[block.name]])
        D = np.array([b for _, b in FF_POINTS[block.name]])
        sel = np.arange(P.size)
        for f in ("consistent", "printed"):
            p = pb.replace(plan={"formulation": f})
            t = replay.sim_times(p)
            st = plan_batch(p, np.deg2rad(P[sel]), D[sel], t)
            bw = p.body_weight
            for ground in ("pinned", "contact"):
                for j, g in enumerate(sel):
                    one = subset(st, slice(j, j + 1))
                    pj = p.replace(plan={"phi10_deg": float(P[g]), "dphi10": float(D[g])})
                    row = {"block": block.name, "formulation": f, "ground": ground, "phi10_deg": float(P[g]), "dphi10": float(D[g])}
                    try:
                        with BatchReplay(p, ground) as br:
                            out = br.run(one)
                            roll_s += br.timing["rollout_s"] + br.timing["initial_states_s"]
                            n_roll += 1
                            t0 = time.perf_counter()
                            br.feedforward(one.q, one.qd, one.qdd, one.k)
                            ff_s += time.perf_counter() - t0
                            n_plans += 1
                        ref = replay.forward_replay(pj, plan_stance(pj, t_eval=t), ground, feedforward=True)
                    except SimulationError as exc:
                        rows.append({**row, "diverged": str(exc)})
                        diverged += 1
                        continue
                    pd = judge(p, out, ground)
                    r = eq10.evaluate(t, ref["dx"], ref["z"], ref["Ff"], ref["Fn"], p.plan.mu_s)
                    ok_ref = all(v["pass"] for v in r.values())
                    if ground == "contact":
                        ok_ref = ok_ref and ref["toe_drift"].max() < TOE_SLIP_LIMIT and bool((ref["contact"] > 0.5).all())
                    total += 1
                    agree += int(bool(pd["all_pass"][0]) == ok_ref)
                    for name, v in r.items():
                        a, b = pd[name]["value"][0], v["value"]
                        if np.isfinite(a) and np.isfinite(b):
                            worst[f"{ground}/{name}"] = max(worst.get(f"{ground}/{name}", 0.0), abs(a - b))
                    dF = np.maximum(np.abs(out["Ff"][0] - ref["Ff"]), np.abs(out["Fn"][0] - ref["Fn"])) / bw
                    if ground == "pinned":
                        grf_all, grf_late = max(grf_all, dF.max()), max(grf_late, dF[t >= 0.01].max())
                        grf_later = max(grf_later, dF[t >= 0.025].max())
                    rows.append({**row, "pd_pass": bool(pd["all_pass"][0]), "pd_binding": str(pd["binding"][0]),
                                 "feedforward_pass": ok_ref})
    return {"cases": total, "verdicts_agree": agree, "diverged_cases_skipped": diverged, "max_abs_diff_eq10_values": worst,
            "pinned_grf_max_diff_bw": grf_all, "pinned_grf_max_diff_bw_after_10ms": grf_late,
            "pinned_grf_max_diff_bw_after_25ms": grf_later,
            "feedforward_ms_per_plan": 1e3 * ff_s / n_plans, "replay_ms_per_plan_and_ground": 1e3 * roll_s / n_roll,
            "rows": rows,
            "note": "PD-only = the sweep's batch replay; reference = validate.mujoco.replay.forward_replay(feedforward=True); "
                    "contact verdicts include toe slip > 0.5 mm and lift-off"}


def summary(res: dict[str, Any]) -> str:
    return (f"verdicts agree in {res['verdicts_agree']}/{res['cases']}; feed-forward {res['feedforward_ms_per_plan']:.1f} "
            f"ms/plan vs replay {res['replay_ms_per_plan_and_ground']:.1f} ms/plan/ground")
