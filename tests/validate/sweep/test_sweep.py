"""``python -m validate sweep`` end to end on tiny grids; chunks, resume, Dask, bad specs; batched planner."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from leglab.model.params import default_params
from leglab.stance.eq10 import evaluate, evaluate_stance
from leglab.stance.grid import plan_batch
from leglab.stance.planner import plan_stance
from tests.validate.mujoco.test_batch_replay import FORCE_TOL
from validate.__main__ import main as cli
from validate.mujoco import replay
from validate.sweep import cli as sweep

TINY = ["--grid", "plan.phi10_deg=40,41", "--grid", "plan.dphi10=-0.4:0.2:0.3", "--quiet", "--chunk", "4"]
FILES = ("sweep.csv", "table3.md", "heatmap_consistent.png", "heatmap_printed.png", "sweep.json")


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "sweep.csv").open() as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "out"
    assert cli(["sweep", *TINY, "--workers", "0", "--out", str(out)]) == 0
    return out


def test_tiny_sweep_writes_every_file(tiny: Path) -> None:
    for name in FILES:
        assert (tiny / name).is_file() and (tiny / name).stat().st_size > 0, name
    rows = _rows(tiny)
    assert len(rows) == 2 * 3 * 2  # points x formulations
    assert {r["formulation"] for r in rows} == set(sweep.FORMULATIONS)
    cols = rows[0].keys()
    for src in ("plan", "pinned", "contact"):
        for name in sweep.PREDICATES:
            assert f"{src}_{name}_value" in cols and f"{src}_{name}_pass" in cols
        assert f"{src}_pass" in cols and f"{src}_binding" in cols
    assert "contact_toe_slip_value" in cols and "contact_toe_contact_pass" in cols
    for r in rows:  # a failing verdict names its binding constraint
        for src in ("plan", "pinned", "contact"):
            assert (r[f"{src}_pass"] == "1") == (r[f"{src}_binding"] == ""), (src, r)
    doc = json.loads((tiny / "sweep.json").read_text())
    assert doc["points"] == 6 and doc["settings"]["chunks"] == 2
    assert {"grid", "parameters", "settings", "timings"} <= set(doc)
    assert doc["settings"]["threads"] == 1 and doc["settings"]["workers"] == 0
    text = (tiny / "table3.md").read_text()
    assert "| 40 | -0.62..0.36 |" in text and "survives" in text
    assert not list(tiny.glob(".staging-*"))
    assert len(list((tiny / ".chunks").glob("*.npz"))) == 2


# Plan verdicts: the sweep plans with leglab.stance.grid (one stacked solve_ivp), the check below with
# plan_stance; they must agree to 1e-6 (rad), and Eq. 10's values are O(1)
# functions of the plan (measured differences ~1e-12).
PLAN_VALUE_TOL = 1e-6


@pytest.mark.parametrize("formulation, phi10, dphi10", [("consistent", 40.0, -0.4), ("printed", 40.0, -0.4)])
def test_sweep_row_values_are_the_single_plan_and_replay(tiny: Path, formulation: str, phi10: float, dphi10: float) -> None:
    """One CSV row against independent recomputations: the plan's Eq. 10 by plan_stance +
    evaluate_stance, MuJoCo's (pinned) by the per-step forward replay with feed-forward (the
    sweep's default), judged by evaluate. Tolerance for the MuJoCo friction ratio |Ff|/Fn: the
    batch replay's GRF equals forward_replay's within FORCE_TOL["pinned"] (measured 1e-12 N,
    tests/test_batch_replay.py), so the ratio within (1 + ratio) FORCE_TOL / min(Fn)."""
    (row,) = [r for r in _rows(tiny) if r["formulation"] == formulation
              and float(r["phi10_deg"]) == phi10 and float(r["dphi10"]) == dphi10]
    p = default_params().replace(plan={"formulation": formulation, "phi10_deg": phi10, "dphi10": dphi10})
    assert (float(row["Td"]), float(row["te"]), float(row["s"]), float(row["mu_s"])) == (
        p.plan.Td, p.plan.te, p.plan.s, p.plan.mu_s)
    stance = plan_stance(p, t_eval=replay.sim_times(p))
    plan = evaluate_stance(stance, p.plan.mu_s)
    for name in sweep.PREDICATES:
        assert float(row[f"plan_{name}_value"]) == pytest.approx(plan[name]["value"], abs=PLAN_VALUE_TOL), name
        assert row[f"plan_{name}_pass"] == str(int(plan[name]["pass"])), name
    assert row["plan_pass"] == str(int(all(r["pass"] for r in plan.values())))
    mj = replay.forward_replay(p, stance, "pinned", feedforward=True)
    assert mj["Fn"].min() > 0  # the ratio is finite
    ratio = evaluate(mj["t"], mj["dx"], mj["z"], mj["Ff"], mj["Fn"], p.plan.mu_s)["friction"]
    tol = (1 + ratio["value"]) * FORCE_TOL["pinned"] / mj["Fn"].min()
    assert float(row["pinned_friction_value"]) == pytest.approx(ratio["value"], abs=tol)
    if abs(ratio["value"] - p.plan.mu_s) > tol:
        assert row["pinned_friction_pass"] == str(int(ratio["pass"]))


def test_resume_reuses_the_chunks(tiny: Path, tmp_path: Path, monkeypatch) -> None:
    out = tmp_path / "out"
    calls = []
    real = sweep.run_chunk

    def counting(job):
        calls.append(job.key)
        return real(job)

    monkeypatch.setattr(sweep, "run_chunk", counting)
    assert cli(["sweep", *TINY, "--workers", "0", "--out", str(out)]) == 0
    assert len(calls) == 2
    first = _rows(out)
    (out / "sweep.csv").unlink()
    next(iter((out / ".chunks").glob("*c0001*.npz"))).unlink()  # as if interrupted before the 2nd chunk
    assert cli(["sweep", *TINY, "--workers", "0", "--out", str(out), "--resume"]) == 0
    assert len(calls) == 3  # only the missing chunk was computed
    assert cli(["sweep", *TINY, "--workers", "0", "--out", str(out), "--resume"]) == 0
    assert len(calls) == 3  # nothing recomputed
    assert _rows(out) == first == _rows(tiny)
    assert json.loads((out / "sweep.json").read_text())["timings"]["chunks_resumed"] == 2


def test_dask_local_cluster_gives_the_local_results(tiny: Path, tmp_path: Path) -> None:
    from dask import distributed  # a pinned test dependency: its absence fails, never skips

    out = tmp_path / "dask"
    with distributed.LocalCluster(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None) as cluster:
        assert cli(["sweep", *TINY, "--scheduler", cluster.scheduler_address, "--out", str(out)]) == 0
    assert _rows(out) == _rows(tiny)
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["settings"]["engine"] == "dask.distributed" and doc["settings"]["scheduler"] == cluster.scheduler_address


@pytest.mark.parametrize("spec, message", [
    ("plan.dphi10=1:0:0.1", "empty range"),
    ("plan.dphi10=0:1:0", "step"),
    ("plan.dphi10=0:1:-0.1", "step"),
    ("plan.nonsense=1,2", "unknown key"),
    ("leg.m=", "empty list"),
    ("plan.s=0.9,1.0", "resonance"),
])
def test_bad_grid_specs_fail_before_any_work(spec: str, message: str, tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.setattr(sweep, "run_chunk", lambda job: pytest.fail("work started"))
    out = tmp_path / "never"
    assert cli(["sweep", "--grid", spec, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert message in err and ("--grid" in err or "plan.s" in err), err
    assert not out.exists()


@pytest.mark.parametrize("flag", [["--threads", "-1"], ["--workers", "-2"], ["--chunk", "0"]])
def test_bad_settings_fail_before_any_work(flag: list[str], tmp_path: Path) -> None:
    assert cli(["sweep", *TINY, *flag, "--out", str(tmp_path / "never")]) == 2
    assert not (tmp_path / "never").exists()


@pytest.mark.parametrize("formulation", ["consistent", "printed"])
def test_batched_planner_equals_one_at_a_time(formulation: str) -> None:
    p = default_params().replace(plan={"formulation": formulation})
    t = np.linspace(0.0, p.plan.te, 201)
    phi = np.array([37.0, 41.0, 44.0, 47.0])
    dphi = np.array([-1.2, -0.3, 0.4, 1.1])
    batch = plan_batch(p, np.deg2rad(phi), dphi, t)
    for j in range(phi.size):
        one = plan_stance(p.replace(plan={"phi10_deg": float(phi[j]), "dphi10": float(dphi[j])}), t_eval=t)
        assert np.abs(batch.q[0, j] - one.q[0]).max() < 1e-6  # rad: the batched planner's accuracy requirement
        assert np.abs(batch.q[:, j] - one.q).max() < 1e-6
        # The level the solver supports: two RK45 solutions at rtol 1e-10 each within ~100 rtol
        # of the truth (|q| ~ 1 rad), so < 1e-8 rad apart (tests/test_planner.py, same bound).
        assert np.abs(batch.q[:, j] - one.q).max() < 100 * p.plan.rtol * np.abs(one.q).max()


def test_process_pool_gives_the_in_process_results(tiny: Path, tmp_path: Path) -> None:
    out = tmp_path / "pool"
    assert cli(["sweep", *TINY, "--workers", "2", "--out", str(out)]) == 0
    assert _rows(out) == _rows(tiny)
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["settings"]["engine"] == "concurrent.futures.ProcessPoolExecutor"
    assert doc["timings"]["worker_processes_seen"] in (1, 2)  # two chunks, two workers (one may take both)
