"""``python -m validate.bench [--json FILE]``: the sweep's speed figures, measured in one run.

Keys (printed and written as JSON, default ``artifacts/bench.json``):

- ``planner_batch_vs_loop``: grid throughput (points/s) of :func:`leglab.stance.grid.plan_batch` (one
  vectorized RK45 (per-point step control) per chunk of 256 points, as the sweep runs it) over a loop of
  :func:`leglab.stance.planner.plan_stance`, on the same points and the same time grid (the MuJoCo step
  times). The loop is timed on an evenly spaced subsample of the grid and scaled. Goal >= 50.
- ``replay_vs_raw_step``: MuJoCo steps/s of the sweep's batch replay (controls, initial states
  with the constraint preload, rollout with the sensors, outputs, divergence checks), one rollout
  thread, over the raw reference: ``mujoco.rollout`` of the same plans on the same model
  without the added sensors, one thread, states and controls prepared beforehand (a Python-free
  ``mj_step`` loop). Both timed best of 3. Goal >= 0.7. On frictional ground (the slides model)
  the replay runs one ``mujoco.batch`` step per time step (Coulomb's bound written in between),
  the raw reference one rollout call of the same model with the bound held constant.
- ``sweep_points_per_s``: grid points per second of a whole ``python -m validate sweep`` of
  10,000 points (both formulations, plan + MuJoCo pinned + contact per point), default workers.
- ``peak_memory_mb``: peak resident memory of that 10,000-point sweep, summed over its process
  tree (sampled from /proc every 0.25 s), and the ru_maxrss bound. Goal < 2048 MB.
- ``design_points_per_s``: candidate stances per second of the design search's evaluation (the
  many-stance planner plus the Eq. 10 margins, :func:`leglab.design.search.evaluate_job`, chunks of 512)
  on 4,096 Sobol points of the default space, in this process.
- ``design_default_wall_s``: wall time of the default ``python -m validate design`` (>= 100,000
  candidates, the best 20 and the boundary sample verified in MuJoCo, maps, Table III), default
  workers, in a subprocess. Goal < 300 s.
- ``pd_vs_feedforward``: the sweep's PD-only replay vs validate.mujoco.replay.forward_replay with
  MuJoCo's inverse-dynamics feed-forward, on a few grid points: verdict agreement and the
  largest differences of the Eq. 10 values and GRF; and the cost of the feed-forward.
"""

from __future__ import annotations

import argparse
import errno
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

GOALS = {"planner_batch_vs_loop": ">= 50", "replay_vs_raw_step": ">= 0.7", "peak_memory_mb": "< 2048", "stride_s": "< 60",
         "design_default_wall_s": "< 300"}
MEMORY_GRID = ("plan.phi10_deg=37.5:46.5:1", "plan.dphi10=-1.5:1.497:0.003")  # 10 x 1000 = 10,000 points


def _grid(step_deg: float = 1.0, step_rate: float = 0.05):
    phi = np.arange(37.0, 47.0 + 1e-9, step_deg)
    d = np.round(np.arange(-1.5, 1.5 + 1e-9, step_rate), 6)
    P, D = np.meshgrid(phi, d, indexing="ij")
    return P.ravel(), D.ravel()


def bench_planner(n_loop: int = 24, chunk: int = 256) -> dict:
    from leglab.stance.grid import plan_batch
    from leglab.model.params import default_params
    from leglab.stance.planner import assemble, integrate_phi1, plan_stance
    from validate.mujoco.replay import sim_times

    out: dict = {}
    for f in ("consistent", "printed"):
        p = default_params().replace(plan={"formulation": f})
        for grid_name, t in (("sweep", sim_times(p)), ("planner_default", np.linspace(0.0, p.plan.te, p.plan.n_samples))):
            P, D = _grid()
            t0 = time.perf_counter()
            for i in range(0, P.size, chunk):
                plan_batch(p, np.deg2rad(P[i:i + chunk]), D[i:i + chunk], t)
            batch_s = time.perf_counter() - t0
            t0 = time.perf_counter()  # where the batch's time goes, on one chunk
            p1, p1d, _ = integrate_phi1(p, np.deg2rad(P[:chunk]), D[:chunk], t)
            t1 = time.perf_counter()
            assemble(p, t, p1, p1d)
            t2 = time.perf_counter()
            sub = np.linspace(0, P.size - 1, n_loop).astype(int)
            t0l = time.perf_counter()
            for j in sub:
                plan_stance(p.replace(plan={"phi10_deg": float(P[j]), "dphi10": float(D[j])}), t_eval=t)
            loop_s = time.perf_counter() - t0l
            batch_pps, loop_pps = P.size / batch_s, sub.size / loop_s
            out.setdefault(grid_name, {})[f] = {
                "grid_points": int(P.size), "time_samples": int(t.size), "chunk": chunk, "batch_s": batch_s,
                "batch_points_per_s": batch_pps, "loop_points_timed": int(sub.size), "loop_s": loop_s,
                "loop_points_per_s": loop_pps, "loop_s_scaled_to_grid": loop_s * P.size / sub.size, "ratio": batch_pps / loop_pps,
                "one_chunk_integrate_s": t1 - t0, "one_chunk_assemble_s": t2 - t1}
        for grid_name in out:
            out[grid_name]["ratio"] = float(np.mean([out[grid_name][g]["ratio"] for g in ("consistent", "printed") if g in out[grid_name]]))
    out["ratio"] = out["sweep"]["ratio"]
    out["note"] = ("plan_batch over an 11 x 61 grid in chunks of 256 (as the sweep) vs plan_stance per point on the same time "
                   "grid; the loop is timed on 24 evenly spaced points and scaled; ratio = mean over the two formulations. "
                   "Headline: the sweep's time grid (the 801 MuJoCo step times); also on the planner's default 401 samples. "
                   "The loop is dominated by the scalar solve_ivp (~85 ms/point, independent of the samples), the batch by "
                   "assemble() (numpy over points x samples, ~3 us per point and sample), so the ratio falls as the samples grow.")
    return out


def bench_replay(n_points: int = 128) -> dict:
    import mujoco
    from mujoco import rollout

    from leglab.stance.grid import plan_batch
    from leglab.model.params import default_params
    from validate.mujoco import model as mm
    from validate.mujoco.batch_replay import BatchReplay
    from validate.mujoco.replay import sim_times

    p = default_params()
    t = sim_times(p)
    P, D = _grid()
    sel = np.linspace(0, P.size - 1, n_points).astype(int)
    stance = plan_batch(p, np.deg2rad(P[sel]), D[sel], t)
    res: dict = {"points": n_points, "steps_per_rollout": int(t.size + 1)}
    sweep_steps = sweep_s = raw_steps = raw_s = 0.0
    for ground in ("pinned", "contact"):
        with BatchReplay(p, ground, threads=0) as br:
            br.run(_first(stance, 2))  # warm-up
            s_sweep = _best(lambda: br.run(stance))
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
        s_raw = _best(lambda: rollout.rollout(model, data, s0, ctrl))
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
            br2.run(_first(stance, 2))
            s_two = _best(lambda: br2.run(stance))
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


def _best(fn, repeat: int = 3) -> float:
    """Best of ``repeat`` wall times [s] (the machine is shared: the minimum is the least disturbed)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def _first(stance, n):
    from types import SimpleNamespace

    return SimpleNamespace(t=stance.t, q=stance.q[:, :n], qd=stance.qd[:, :n], qdd=stance.qdd[:, :n], k=stance.k[:n])


def _pick(stance, j):
    from types import SimpleNamespace

    return SimpleNamespace(t=stance.t, q=stance.q[:, j:j + 1], qd=stance.qd[:, j:j + 1], qdd=stance.qdd[:, j:j + 1],
                           k=stance.k[j:j + 1])


def _tree_rss_kb(root: int) -> int:
    """Resident memory [kB] of a process and all its descendants (from /proc)."""
    parent: dict[int, int] = {}
    rss: dict[int, int] = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = Path(f"/proc/{d}/stat").read_text()
            status = Path(f"/proc/{d}/status").read_text()
        except OSError:
            continue
        parent[int(d)] = int(stat.rsplit(")", 1)[1].split()[1])
        for line in status.splitlines():
            if line.startswith("VmRSS:"):
                rss[int(d)] = int(line.split()[1])
    total, todo = 0, [root]
    seen = set()
    while todo:
        pid = todo.pop()
        if pid in seen:
            continue
        seen.add(pid)
        total += rss.get(pid, 0)
        todo += [c for c, pp in parent.items() if pp == pid]
    return total


_MEMORY_SCRIPT = """
import json, resource, sys
from validate.__main__ import main
rc = main(sys.argv[1:])
print("BENCH " + json.dumps({"rc": rc, "self_maxrss_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                             "children_maxrss_kb": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))
"""


def bench_sweep_memory(grid=MEMORY_GRID, workers: int | None = None) -> dict:
    """A whole sweep in a subprocess: points/s and peak memory (process tree sampled, ru_maxrss)."""
    with tempfile.TemporaryDirectory(prefix="leglab-bench-") as tmp:
        out = Path(tmp) / "sweep"
        cmd = [sys.executable, "-c", _MEMORY_SCRIPT, "sweep", *sum([["--grid", g] for g in grid], []), "--out", str(out), "--quiet"]
        if workers is not None:
            cmd += ["--workers", str(workers)]
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                cwd=Path(__file__).resolve().parents[2])
        peak = 0
        while proc.poll() is None:
            peak = max(peak, _tree_rss_kb(proc.pid))
            time.sleep(0.25)
        wall = time.perf_counter() - t0
        stdout, stderr = proc.communicate()
        if proc.returncode != 0:
            raise RuntimeError(f"bench sweep failed ({proc.returncode}): {stderr[-2000:]}")
        info = json.loads(next(line for line in stdout.splitlines() if line.startswith("BENCH "))[6:])
        doc = json.loads((out / "sweep.json").read_text())
    n = doc["points"]
    workers_used = doc["settings"]["workers"]
    return {"points": n, "grid": list(grid), "workers": workers_used, "threads": doc["settings"]["threads"],
            "wall_s_command": wall, "wall_s_sweep": doc["timings"]["wall_s"], "points_per_s": n / doc["timings"]["wall_s"],
            "peak_tree_rss_mb": peak / 1024, "self_maxrss_mb": info["self_maxrss_kb"] / 1024,
            "largest_worker_maxrss_mb": info["children_maxrss_kb"] / 1024,
            "maxrss_bound_mb": (info["self_maxrss_kb"] + max(1, workers_used or 1) * info["children_maxrss_kb"]) / 1024,
            "timings": doc["timings"]}


FF_POINTS = {"Td0.14": ((37.0, -0.2), (41.0, -0.1), (45.0, -0.2), (47.0, 1.0)), "Td0.15": ((37.0, 0.2), (38.0, 0.1))}


def bench_feedforward() -> dict:
    """PD-only batch replay vs forward_replay with feed-forward, on a few grid points (mostly
    inside Table III's ranges, where the printed plans meet Eq. 10)."""
    from leglab.stance import eq10 as constraints
    from leglab.stance.grid import plan_batch
    from leglab.model.params import default_params
    from leglab.stance.planner import plan_stance
    from validate.mujoco import replay
    from validate.mujoco.batch_replay import BatchReplay, judge
    from validate.sweep.grid import default_blocks

    from leglab.errors import SimulationError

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
                    one = _pick(st, j)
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
                    r = constraints.evaluate(t, ref["dx"], ref["z"], ref["Ff"], ref["Fn"], p.plan.mu_s)
                    ok_ref = all(v["pass"] for v in r.values())
                    if ground == "contact":
                        ok_ref = ok_ref and ref["toe_drift"].max() < 5e-4 and bool((ref["contact"] > 0.5).all())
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


def bench_design() -> dict:
    """design_points_per_s (in process) and the default design command's wall time (subprocess)."""
    from scipy.stats import qmc

    from leglab.design.search import Budget, Evaluator
    from leglab.model.params import default_params
    from leglab.design.space import parse_space

    sp = parse_space(default_params(), [])
    lo, hi = np.array(sp.bounds).T
    x = qmc.scale(qmc.Sobol(d=len(lo), scramble=True, seed=1).random_base2(12), lo, hi)
    ev = Evaluator(sp, Budget())
    t0 = time.perf_counter()
    m = ev(x, "bench")
    eval_s = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "validate", "design", "--out", tmp, "--quiet"], capture_output=True,
                              text=True, env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
        wall = time.perf_counter() - t0
        doc = json.loads((Path(tmp) / "design.json").read_text()) if (Path(tmp) / "design.json").is_file() else {}
    return {"points": int(x.shape[0]), "eval_s": eval_s, "points_per_s": x.shape[0] / eval_s,
            "feasible_fraction_sample": float(np.mean(m["margin"] > 0)), "default_wall_s": wall,
            "default_returncode": proc.returncode, "default_n_evaluated": doc.get("n_evaluated"),
            "default_timings": doc.get("timings"), "default_verified": (doc.get("verification") or {}).get("n_verified")}


def bench_stride(n: int = 10) -> dict:
    """stride_s: the wall time of the default ``python -m validate stride`` (gait search, n strides in
    leglab, MuJoCo and Drake, outputs written to a temporary folder)."""
    import tempfile

    from leglab.model.params import default_params
    from validate.stride.cli import run

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        res = run(default_params(), n, Path(tmp) / "stride")
        wall = time.perf_counter() - start
    return {"stride_s": wall, "strides": n, "periodic": res["periodic"],
            "routes_strides": {k: len(v) for k, v in res["strides"].items()}, "engine_elapsed_s": res["engine_elapsed_s"]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m validate.bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", metavar="FILE", default="artifacts/bench.json", help="where to write the figures")
    parser.add_argument("--memory-points", choices=("10000",), default="10000", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    from leglab.cli import guarded

    return guarded(_run, args)


def _run(args: argparse.Namespace) -> int:
    import mujoco

    from leglab.outputs import prepare_out_dir, write_json
    from leglab.errors import ConfigError, OutputError

    if str(args.json) == "":
        raise ConfigError("--json '': an empty path; allowed: a file path")
    path = Path(args.json)
    if path.is_dir():  # checked before minutes of measuring
        raise ConfigError(f"--json '{path}': is a folder; allowed: a file path")
    prepare_out_dir(path.parent if str(path.parent) else ".")
    t_all = time.perf_counter()
    print("bench: planner (batched vs one at a time) ...", flush=True)
    planner = bench_planner()
    print(f"  planner_batch_vs_loop = {planner['ratio']:.1f} (goal >= 50)", flush=True)
    print("bench: batch replay vs raw rollout ...", flush=True)
    rep = bench_replay()
    print(f"  replay_vs_raw_step = {rep['ratio']:.3f} (goal >= 0.7)", flush=True)
    print("bench: PD-only vs feed-forward on a few points ...", flush=True)
    ff = bench_feedforward()
    print(f"  verdicts agree in {ff['verdicts_agree']}/{ff['cases']}; feed-forward {ff['feedforward_ms_per_plan']:.1f} ms/plan "
          f"vs replay {ff['replay_ms_per_plan_and_ground']:.1f} ms/plan/ground", flush=True)
    print("bench: a 10,000-point sweep in a subprocess (time, peak memory) ...", flush=True)
    mem = bench_sweep_memory()
    print(f"  sweep_points_per_s = {mem['points_per_s']:.1f}; peak memory {mem['peak_tree_rss_mb']:.0f} MB (goal < 2048)", flush=True)
    print("bench: design search (evaluation rate; the default python -m validate design) ...", flush=True)
    des = bench_design()
    print(f"  design_points_per_s = {des['points_per_s']:.0f}; design_default_wall_s = {des['default_wall_s']:.1f} "
          f"(goal < 300; {des['default_n_evaluated']} candidates)", flush=True)
    print("bench: the default 10-stride run (validate stride) ...", flush=True)
    strd = bench_stride()
    print(f"  stride_s = {strd['stride_s']:.1f} (goal < 60)", flush=True)
    doc = {
        "stride_s": strd["stride_s"],
        "planner_batch_vs_loop": planner["ratio"],
        "design_points_per_s": des["points_per_s"],
        "design_default_wall_s": des["default_wall_s"],
        "replay_vs_raw_step": rep["ratio"],
        "sweep_points_per_s": mem["points_per_s"],
        "peak_memory_mb": mem["peak_tree_rss_mb"],
        "goals": GOALS,
        "machine": {"cpus": os.cpu_count(), "python": sys.version.split()[0], "mujoco": mujoco.__version__,
                    "numpy": np.__version__},
        "details": {"planner": planner, "replay": rep, "sweep_10000": mem, "pd_vs_feedforward": ff, "stride": strd,
                    "design": des},
        "bench_wall_s": time.perf_counter() - t_all,
    }
    # The figures first: minutes of measuring are never lost to a file that cannot be written.
    print(json.dumps({k: doc[k] for k in ("planner_batch_vs_loop", "replay_vs_raw_step", "sweep_points_per_s", "peak_memory_mb",
                                          "stride_s", "design_points_per_s", "design_default_wall_s")}, indent=2), flush=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write_json(tmp, doc)
        os.replace(tmp, path)
    except OSError as exc:
        why = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else (exc.strerror or str(exc))
        raise OutputError(f"cannot write '{path}': {why}; the figures are printed above") from None
    finally:
        tmp.unlink(missing_ok=True)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
