"""Nothing lost: the output-folder reproducers of the second input campaign (an empty or protected --out,
an interrupted publish, two commands into one folder, damaged manifests, outputs checked before the work).

Every command that takes --out is run in-process from a scratch working folder; what must hold is typed
from the rules (README "Output folders"): exit 2, a message naming --out and why, and no file changed.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from leglab import outputs
from leglab.__main__ import main as leglab_main
from leglab.outputs import MANIFEST
from tests import REPO
from validate.__main__ import main as validate_main
from validate.studies.contact import main as contact_main

FAST = ["--set", "plan.n_samples=61"]
TINY = ["--sobol-log2", "7", "--de-popsize", "5", "--de-maxiter", "2", "--local-maxfev", "5"]
ENV = {**os.environ, "PYTHONPATH": str(REPO)}

# Every command that takes --out, with arguments that keep it short if it ever ran.
COMMANDS = {
    "leglab plan": (leglab_main, ["plan", *FAST]),
    "leglab design": (leglab_main, ["design", *TINY, "--quiet"]),
    "leglab reproduce": (leglab_main, ["reproduce"]),
    "validate": (validate_main, ["--quiet"]),
    "validate stride": (validate_main, ["stride", "--strides", "1"]),
    "validate sweep": (validate_main, ["sweep", "--grid", "plan.phi10_deg=37", "--grid", "plan.dphi10=0", "--workers",
                                       "0", "--quiet"]),
    "validate design": (validate_main, ["design", *TINY, "--workers", "0", "--quiet"]),
    "validate.studies.contact": (contact_main, ["--quick"]),
    "validate control": (validate_main, ["control", "--routes", "leglab", "--strides", "6", "--workers", "0", "--quiet"]),
    "validate spring": (validate_main, ["spring", "--k", "14000", "--workers", "0"]),
}


def _snapshot(folder: Path) -> dict[str, float]:
    """Every path below ``folder`` with its modification time (a deleted or rewritten file shows)."""
    return {str(p.relative_to(folder)): p.lstat().st_mtime_ns for p in folder.rglob("*")}


@pytest.fixture
def scratch(tmp_path: Path, monkeypatch) -> Path:
    """A working folder holding a user's files (the ones an --out "" sweep once deleted)."""
    work = tmp_path / "work"
    (work / "src").mkdir(parents=True)
    (work / "notes.txt").write_text("mine")
    (work / "src" / "model.py").write_text("x = 1\n")
    monkeypatch.chdir(work)
    return work


def _refused(cmd: str, out: str, capsys, overwrite: bool) -> str:
    func, args = COMMANDS[cmd]
    rc = func([*args, "--out", out, *(["--overwrite"] if overwrite else [])])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "--out" in err and "Traceback" not in err
    return err


@pytest.mark.parametrize("overwrite", [False, True])
@pytest.mark.parametrize("cmd", COMMANDS)
def test_empty_out_and_the_working_folder_are_refused(cmd, overwrite, scratch, capsys) -> None:
    before = _snapshot(scratch)
    assert "an empty path" in _refused(cmd, "", capsys, overwrite)
    assert "the working folder" in _refused(cmd, ".", capsys, overwrite)
    assert "the working folder" in _refused(cmd, str(scratch), capsys, overwrite)
    assert _snapshot(scratch) == before


@pytest.mark.parametrize("cmd", COMMANDS)
def test_a_repository_root_a_home_and_a_parent_are_refused(cmd, scratch, tmp_path, capsys, monkeypatch) -> None:
    repo = tmp_path / "repo"
    (repo / ".git").mkdir(parents=True)
    (repo / "README.md").write_text("readme")
    home = tmp_path / "home"
    home.mkdir()
    (home / ".bashrc").write_text("rc")
    monkeypatch.setenv("HOME", str(home))
    before = {p: _snapshot(p) for p in (repo, home, scratch)}
    assert "a repository's root" in _refused(cmd, str(repo), capsys, True)
    assert "a home folder" in _refused(cmd, str(home), capsys, True)
    assert "a folder that holds the working folder" in _refused(cmd, str(scratch.parent), capsys, True)
    # "/" is never run with --overwrite here (a broken check would empty the machine); without it the
    # reason given must still be the protection, not "not empty".
    assert "the file system's root" in _refused(cmd, "/", capsys, False)
    assert {p: _snapshot(p) for p in before} == before


def test_the_protections_themselves(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert outputs.protected_reason(Path("/")) == "the file system's root"
    assert outputs.protected_reason(Path("")) == "the working folder"
    assert outputs.protected_reason(tmp_path / "new") is None


@pytest.mark.parametrize("cmd", ["leglab plan", "leglab design", "validate", "validate sweep", "validate stride"])
def test_over_long_out_paths_are_refused_by_name(cmd, scratch, capsys) -> None:
    func, args = COMMANDS[cmd]
    for out, says in (("a" * 256, "has 256 bytes; allowed: at most 255 bytes a name"),
                      ("/".join(["b" * 200] * 21), "bytes; allowed: under 4096 bytes")):
        assert func([*args, "--out", out]) == 2
        err = capsys.readouterr().err
        assert says in err and "Traceback" not in err
    assert sorted(os.listdir(scratch)) == ["notes.txt", "src"]


# --- an interrupted publish ---------------------------------------------------------------------
def test_sigterm_during_the_moves_leaves_the_complete_outputs_and_says_so(tmp_path, capsys, monkeypatch) -> None:
    out = tmp_path / "out"
    assert leglab_main(["plan", "--out", str(out), *FAST]) == 0
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    real = os.replace
    sent = []

    def replace_and_terminate(src, dst):  # the signal arrives in the middle of the publish's moves
        if not sent and ".staging-" in str(src) and Path(dst).parent == out:
            os.kill(os.getpid(), signal.SIGTERM)
            sent.append(signal.SIGTERM in signal.pthread_sigmask(signal.SIG_BLOCK, []))
        real(src, dst)

    monkeypatch.setattr(outputs.os, "replace", replace_and_terminate)
    assert leglab_main(["plan", "--out", str(out), "--set", "plan.n_samples=71"]) == 130
    err = capsys.readouterr().err
    assert sent == [True]  # the signal was held during the moves
    assert f"written completely to {out}/" in err and "nothing was written" not in err
    man = json.loads((out / MANIFEST).read_text())
    assert man == {"command": "leglab plan", "files": ["plan.csv", "plan.json"]}
    assert len((out / "plan.csv").read_text().splitlines()) == 72  # the new run's 71 samples and the header
    assert old["plan.csv"] != (out / "plan.csv").read_bytes()
    assert sorted(p.name for p in out.iterdir()) == sorted(old)  # no staging folder left


def test_sigterm_before_the_publish_keeps_the_old_outputs(tmp_path, capsys, monkeypatch) -> None:
    out = tmp_path / "out"
    assert leglab_main(["plan", "--out", str(out), *FAST]) == 0
    old = {p.name: p.read_bytes() for p in out.iterdir()}
    import leglab.stance.plan_io as plan_io

    def interrupted(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(1)  # the handler raises here
        raise AssertionError("SIGTERM was not delivered")

    monkeypatch.setattr(plan_io, "write_plan", interrupted)
    assert leglab_main(["plan", "--out", str(out), *FAST]) == 130
    assert "interrupted: nothing was written" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == old


# --- two commands into one folder ---------------------------------------------------------------
def test_plan_written_while_design_runs_is_not_deleted(tmp_path, capsys, monkeypatch) -> None:
    from leglab.design import cli as design_cli

    out = tmp_path / "shared"
    real = design_cli.search.search

    def search_while_plan_writes(*args, **kwargs):
        assert leglab_main(["plan", "--out", str(out), *FAST]) == 0  # another command, meanwhile
        return real(*args, **kwargs)

    monkeypatch.setattr(design_cli.search, "search", search_while_plan_writes)
    assert leglab_main(["design", *TINY, "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "while this run worked, the folder changed" in err and "'leglab plan'" in err
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "plan.csv", "plan.json"]
    assert json.loads((out / MANIFEST).read_text())["command"] == "leglab plan"


# --- damaged manifests ------------------------------------------------------------------------
@pytest.mark.parametrize("damage", ["[1, 2]", '{"command": "leglab plan", "files": 5}', "folder",
                                    '{"command": "leglab plan", "files": "u"}',
                                    '{"command": "leglab plan", "files": ["../outside"]}', "{not json"])
def test_a_damaged_manifest_is_refused_and_nothing_is_deleted(damage, tmp_path, capsys) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "u").write_text("the user's file")
    (tmp_path / "outside").write_text("beside the folder")
    if damage == "folder":
        (out / MANIFEST).mkdir()
    else:
        (out / MANIFEST).write_text(damage)
    before = _snapshot(tmp_path)
    assert leglab_main(["plan", "--out", str(out), *FAST]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "--out" in err
    assert "not a leglab manifest" in err or "not empty" in err
    assert _snapshot(tmp_path) == before
    assert outputs.read_manifest(out) is None


def test_a_manifest_of_the_right_shape_removes_exactly_its_names(tmp_path) -> None:
    out = tmp_path / "out"
    assert leglab_main(["plan", "--out", str(out), *FAST]) == 0
    man = json.loads((out / MANIFEST).read_text())
    (out / MANIFEST).write_text(json.dumps({**man, "files": man["files"] + ["stale.txt"]}))
    (out / "stale.txt").write_text("old output")
    assert leglab_main(["plan", "--out", str(out), *FAST]) == 0
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "plan.csv", "plan.json"]


# --- outputs checked before the work ------------------------------------------------------------
def _run(args: list[str], cwd: Path, timeout: float = 60) -> tuple[subprocess.CompletedProcess, float]:
    t0 = time.perf_counter()
    run = subprocess.run([sys.executable, *args], cwd=cwd, env=ENV, capture_output=True, text=True, timeout=timeout)
    return run, time.perf_counter() - t0


def test_bench_and_the_contact_study_refuse_a_bad_output_at_once(tmp_path) -> None:
    (tmp_path / "a_file").write_text("x")
    for args, says in ((["-m", "validate.bench", "--json", "/proc/version"], "--json '/proc/version': cannot write"),
                       (["-m", "validate.studies.contact", "--out", "a_file"], "not a writable folder (it is a file)")):
        run, wall = _run(args, tmp_path)
        assert run.returncode == 2 and says in run.stderr, run.stderr[-2000:]
        assert wall < 20  # the work (45 s and more) never started
    assert sorted(os.listdir(tmp_path)) == ["a_file"]


def test_an_interrupted_bench_leaves_no_new_folder(tmp_path) -> None:
    proc = subprocess.Popen([sys.executable, "-m", "validate.bench", "--json", "NEWDIR/b.json"], cwd=tmp_path, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().startswith("bench: ")  # measuring has begun
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err[-2000:]
    assert not (tmp_path / "NEWDIR").exists()


def test_a_sigterm_as_design_ends_does_not_kill_it(tmp_path) -> None:
    """The status stands once the work is done: 0/1 (its own) or 130, never death by the signal (-15)."""
    proc = subprocess.Popen([sys.executable, "-m", "leglab", "design", *TINY, "--out", str(tmp_path / "d")],
                            cwd=tmp_path, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stdout:
            if line.startswith("feasible fraction"):  # its last line: the interpreter is about to shut down
                proc.send_signal(signal.SIGTERM)
                break
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode in (0, 1, 130), (proc.returncode, err[-2000:])
    assert (tmp_path / "d" / "design.json").is_file()
