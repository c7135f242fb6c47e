"""Tests for the command line ``python -m leglab plan`` (leglab.__main__, plan_io, artifacts).

The file names, the CSV header and the JSON keys are the interface later tools read; they are typed
in here from their specification (README "Output files and units"), not taken from the code.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import leglab.stance.plan_io
import leglab.stance.planner
from leglab.__main__ import main
from leglab.errors import PlanError
from leglab.model.params import load_params
from leglab.outputs import MANIFEST
from leglab.stance.planner import plan_stance
from tests import REPO

HEADER = ("t,phi1,phi2,phi3,phi,dphi1,dphi2,dphi3,ddphi1,ddphi2,ddphi3,k,x,z,dx,dz,Ff,Fn,tau1,tau2,"
          "ankle_residual")
JSON_KEYS = {"parameters", "solver", "Mv", "Kv", "constraints", "all_pass", "k_range"}


def _files(folder: Path) -> list[str]:
    """Every file and folder below ``folder`` (hidden ones too, but the outputs manifest); [] if it does not exist."""
    return sorted(str(f.relative_to(folder)) for f in folder.rglob("*") if f.name != MANIFEST) if folder.exists() else []


def _read(out: Path):
    lines = (out / "plan.csv").read_text().splitlines()
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return lines[0], data, json.loads((out / "plan.json").read_text())


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan")
    assert main(["plan", "--out", str(out)]) == 0
    return out


def test_plan_writes_csv_with_the_exact_header(default_run):
    header, data, _ = _read(default_run)
    assert header == HEADER
    assert data.shape == (401, 21)  # n_samples default, one column per header field
    assert np.all(np.isfinite(data))
    assert _files(default_run) == ["plan.csv", "plan.json"]  # no staging folder left behind


def test_plan_json_has_the_interface_keys(default_run):
    _, data, summary = _read(default_run)
    assert JSON_KEYS <= set(summary)
    assert set(summary["parameters"]) == {"leg", "spring", "plan", "sim", "stride", "control", "drake"}
    assert summary["parameters"]["plan"]["formulation"] == "consistent"
    assert summary["solver"]["method"] == "RK45"
    assert summary["solver"]["rtol"] == 1e-10 and summary["solver"]["atol"] == 1e-12
    assert set(summary["constraints"]) == {"forward_velocity", "height_return", "normal_force", "friction"}
    assert summary["all_pass"] == all(c["pass"] for c in summary["constraints"].values())
    k = data[:, HEADER.split(",").index("k")]
    assert summary["k_range"] == [k.min(), k.max()]
    # Kv = pi^2 Mv / (Td^2 s^2) (Eq. 8) with the defaults Td = 0.14, s = 0.947
    assert summary["Kv"] == pytest.approx(np.pi**2 * summary["Mv"] / (0.14**2 * 0.947**2), rel=1e-12)


def test_csv_holds_the_plan_at_full_precision(default_run):
    _, data, _ = _read(default_run)
    stance = plan_stance(load_params())
    for i, (name, col) in enumerate(stance.columns().items()):
        np.testing.assert_array_equal(data[:, i], col, err_msg=name)


def test_config_and_set_reach_the_plan(tmp_path):
    cfg = tmp_path / "p.toml"
    cfg.write_text('[plan]\nformulation = "printed"\nn_samples = 61\nphi10_deg = 40.0\n')
    out = tmp_path / "out"
    assert main(["plan", "--config", str(cfg), "--set", "plan.phi10_deg=41", "--set", "spring.law=linear",
                 "--out", str(out)]) == 0
    _, data, summary = _read(out)
    assert data.shape == (61, 21)
    assert summary["parameters"]["plan"]["formulation"] == "printed"
    assert summary["parameters"]["plan"]["phi10_deg"] == 41.0
    assert summary["parameters"]["spring"]["law"] == "linear"
    assert data[0, 1] == pytest.approx(np.deg2rad(41.0), abs=1e-15)


def test_bad_input_exits_nonzero_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["plan", "--out", str(out), "--set", "leg.m=-1"]) != 0
    err = capsys.readouterr().err
    assert "leg.m = -1.0: out of range; allowed: 0.0001 <= m <= 1000 kg" in err
    assert _files(out) == []


def test_bad_input_into_existing_folder_leaves_it_empty(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    assert main(["plan", "--out", str(out), "--config", str(tmp_path / "missing.toml")]) != 0
    assert f"config file '{tmp_path / 'missing.toml'}' not found" in capsys.readouterr().err
    assert _files(out) == []


def test_out_under_a_regular_file_fails(tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    assert main(["plan", "--out", str(blocker / "sub"), "--set", "plan.n_samples=61"]) != 0
    assert f"--out '{blocker / 'sub'}'" in capsys.readouterr().err
    assert blocker.read_text() == "x"


def test_out_that_is_a_regular_file_fails(tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    assert main(["plan", "--out", str(blocker), "--set", "plan.n_samples=61"]) != 0
    assert f"--out '{blocker}'" in capsys.readouterr().err
    assert blocker.read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write into read-only folders")
def test_out_read_only_folder_fails(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert main(["plan", "--out", str(ro), "--set", "plan.n_samples=61"]) != 0
        assert f"--out '{ro}'" in capsys.readouterr().err
    finally:
        ro.chmod(0o700)


def test_failure_during_planning_writes_nothing(tmp_path, monkeypatch, capsys):
    def fail(*_a, **_k):
        raise PlanError("phi1 ODE (RK45) failed at t = 0.1 s: test")

    monkeypatch.setattr(leglab.stance.planner, "plan_stance", fail)
    out = tmp_path / "out"
    assert main(["plan", "--out", str(out)]) != 0
    assert "error: phi1 ODE (RK45) failed at t = 0.1 s: test" in capsys.readouterr().err
    assert _files(out) == []


def test_failure_after_a_partial_write_leaves_no_partial_files(tmp_path, monkeypatch):
    real = leglab.stance.plan_io.write_plan

    def half(out, p, stance):
        real(out, p, stance)  # both files written into the staging folder ...
        raise PlanError("disk full (simulated)")  # ... then the run fails

    monkeypatch.setattr(leglab.stance.plan_io, "write_plan", half)
    out = tmp_path / "out"
    assert main(["plan", "--out", str(out), "--set", "plan.n_samples=61"]) != 0
    assert _files(out) == []


def test_argument_errors_exit_with_usage():
    with pytest.raises(SystemExit) as info:
        main(["plan", "--bogus"])
    assert info.value.code == 2
    with pytest.raises(SystemExit):
        main([])


def test_module_entry_point_in_a_subprocess(tmp_path):
    """``python -m leglab``: exit status and stderr as a shell sees them."""
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    ok = subprocess.run([sys.executable, "-m", "leglab", "plan", "--out", str(tmp_path / "ok"), "--set",
                         "plan.n_samples=61"], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=60)
    assert ok.returncode == 0, ok.stderr
    assert _files(tmp_path / "ok") == ["plan.csv", "plan.json"]
    bad = subprocess.run([sys.executable, "-m", "leglab", "plan", "--out", str(tmp_path / "bad"), "--set",
                          "plan.formulation=paper"], capture_output=True, text=True, cwd=tmp_path, env=env, timeout=60)
    assert bad.returncode != 0
    assert "plan.formulation = 'paper': unknown option; allowed: consistent, printed" in bad.stderr
    assert _files(tmp_path / "bad") == []
