"""--out rules, runtime failures, stale staging folders, full disks, exit statuses, ignored settings."""

from __future__ import annotations

import errno
import subprocess
import sys
from pathlib import Path

from leglab import outputs
from leglab.__main__ import main as leglab_main
from leglab.outputs import MANIFEST
from validate.__main__ import main as validate_main

FAST = ["--set", "plan.n_samples=61"]


def test_empty_out_is_refused(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert leglab_main(["plan", "--out", "", *FAST]) == 2
    assert "--out '': an empty path" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_non_empty_out_is_refused_unless_overwrite(tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert leglab_main(["plan", "--out", str(out), *FAST]) == 2
    assert "the folder is not empty (notes.txt)" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    assert leglab_main(["plan", "--out", str(out), "--overwrite", *FAST]) == 0
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "plan.csv", "plan.json"]  # the stale file is gone


def test_a_previous_output_of_the_same_command_is_replaced(tmp_path: Path) -> None:
    """README "Output folders": a folder holding only a previous output of the same command is replaced (those
    names rewritten, stale names of its manifest removed); another command's folder is refused and left as is.
    Expected: the second run's own setting (81 samples: 81 rows + a header in plan.csv), not the first's 61."""
    import json

    out = tmp_path / "out"
    assert leglab_main(["plan", "--out", str(out), *FAST]) == 0
    manifest = json.loads((out / MANIFEST).read_text())
    assert manifest["command"] == "leglab plan" and sorted(manifest["files"]) == ["plan.csv", "plan.json"]
    assert len((out / "plan.csv").read_text().splitlines()) == 1 + 61
    # an output of an earlier version of the command: listed in its manifest, not written any more
    (out / "plan_old.csv").write_text("stale")
    (out / MANIFEST).write_text(json.dumps({**manifest, "files": manifest["files"] + ["plan_old.csv"]}))
    assert leglab_main(["plan", "--out", str(out), "--set", "plan.n_samples=81"]) == 0  # e.g. `make plan` twice
    assert len((out / "plan.csv").read_text().splitlines()) == 1 + 81  # the new plan, not the old one
    assert json.loads((out / "plan.json").read_text())["parameters"]["plan"]["n_samples"] == 81
    assert sorted(p.name for p in out.iterdir()) == sorted([MANIFEST, "plan.csv", "plan.json"])  # the stale name is gone
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert validate_main(["--out", str(out), "--quiet"]) == 2  # another command's folder
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_runtime_failure_leaves_no_folder(tmp_path: Path, capsys) -> None:
    out = tmp_path / "new" / "out"
    # A stance of 5 s at the default excitation: the phi1 ODE exceeds its budget (a PlanError, exit 3).
    assert leglab_main(["plan", "--set", "plan.te=5", "--set", "sim.timestep=1e-3", "--out", str(out)]) == 3
    assert "phi1 ODE" in capsys.readouterr().err
    assert not (tmp_path / "new").exists()


def test_impossible_geometry_exits_3(tmp_path: Path, capsys) -> None:
    assert leglab_main(["plan", "--set", "plan.phi10_deg=130", "--out", str(tmp_path / "o"), *FAST]) == 3
    assert "the hip below the ground" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_full_disk_names_the_file_and_writes_nothing(tmp_path: Path, capsys, monkeypatch) -> None:
    real = outputs.write_csv

    def full(path, columns):
        real(path, columns)  # a partial file exists in the stage when the disk fills
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(outputs, "write_csv", full)
    import leglab.stance.plan_io as plan_io

    monkeypatch.setattr(plan_io, "write_csv", full, raising=False)
    out = tmp_path / "out"
    assert leglab_main(["plan", "--out", str(out), *FAST]) == 4
    err = capsys.readouterr().err
    assert f"cannot write '{out / 'plan.csv'}': the disk is full" in err
    assert not out.exists()


def _hold_lock(stage: Path) -> subprocess.Popen:
    code = ("import fcntl, os, sys, time; fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT); "
            "fcntl.flock(fd, fcntl.LOCK_EX); print('held', flush=True); time.sleep(60)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(stage / ".lock")], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_only_stale_staging_folders_are_removed(tmp_path: Path) -> None:
    out = tmp_path / "out"
    dead, live = out / ".staging-dead", out / ".staging-live"
    dead.mkdir(parents=True)
    live.mkdir()
    (dead / ".lock").write_text("")
    (dead / "plan.csv").write_text("partial")
    holder = _hold_lock(live)  # a run still writing
    try:
        assert outputs.clean_stale_stages(out) == [dead]
        assert live.is_dir() and not dead.exists()
    finally:
        holder.kill()
        holder.wait()
    assert outputs.clean_stale_stages(out) == [live]  # its owner died: stale now


def test_validate_refuses_settings_it_would_ignore(tmp_path: Path, capsys) -> None:
    for item in ("plan.formulation=printed", "sim.ground=contact"):
        assert validate_main(["--set", item, "--out", str(tmp_path / "v"), "--quiet"]) == 2
        assert f"{item.split('=')[0]} is given but" in capsys.readouterr().err
    assert not (tmp_path / "v").exists()


def test_sweep_honours_mu_s_and_refuses_what_the_default_grid_fixes(tmp_path: Path, capsys) -> None:
    from leglab.model.params import load_params
    from validate.sweep.grid import default_blocks

    blocks = default_blocks(load_params(sets=["plan.mu_s=1.0"]))
    assert all(b.base.plan.mu_s == 1.0 for b in blocks)
    assert validate_main(["sweep", "--set", "plan.Td=0.2", "--out", str(tmp_path / "s"), "--quiet"]) == 2
    assert "plan.Td is given but the default grid" in capsys.readouterr().err
    assert validate_main(["sweep", "--set", "leg.m=3", "--grid", "leg.m=2,3", "--out", str(tmp_path / "s"), "--quiet"]) == 2
    assert "leg.m is given but --grid 'leg.m=2,3' sets it" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_a_diverged_case_is_recorded_and_the_run_goes_on(monkeypatch) -> None:
    from leglab.errors import SimulationError
    from validate import run

    def diverging(*args, **kwargs):
        raise SimulationError("t = 0.270000 s: diverged, qvel[knee] = 1140.62", quantity="qvel[knee]", value=1140.62,
                              unit="rad/s", time_s=0.27)

    import numpy as np

    record: list = []
    out = run._guard(diverging, np.linspace(0, 0.2, 5), record)()
    assert np.isnan(out["Fn"]).all() and out["xz_hip"].shape == (5, 2)
    assert record == [{"message": "t = 0.270000 s: diverged, qvel[knee] = 1140.62", "t_s": 0.27, "quantity": "qvel[knee] = 1140.62"}]


def test_bench_prints_its_figures_before_a_full_disk(tmp_path: Path, capsys, monkeypatch) -> None:
    from validate.bench import __main__ as bench
    from validate.bench import control, design, feedforward, gait_search, planner, replay, stride, sweep_memory

    stub = {"ratio": 1.0, "verdicts_agree": 1, "cases": 1, "feedforward_ms_per_plan": 1.0,
            "replay_ms_per_plan_and_ground": 1.0, "points_per_s": 2.0, "peak_tree_rss_mb": 3.0, "default_wall_s": 4.0,
            "default_n_evaluated": 5, "stride_s": 6.0, "gait_search_s": 7.0, "control_s": 8.0}
    for module in (planner, replay, feedforward, sweep_memory, design, stride, gait_search, control):
        monkeypatch.setattr(module, "measure", lambda: dict(stub))

    def full(path, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr("leglab.outputs.write_json", full)
    target = tmp_path / "bench.json"
    assert bench.main(["--json", str(target)]) == 4
    out, err = capsys.readouterr()
    assert '"planner_batch_vs_loop": 1.0' in out and '"stride_s": 6.0' in out  # the figures survive
    assert f"cannot write '{target}': the disk is full" in err
    assert list(tmp_path.iterdir()) == []
