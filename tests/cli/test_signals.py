"""Signals: pool workers die with their parent (even SIGKILL); SIGTERM/SIGINT keep the jobs that finish
while stopping and say so; an interrupted run leaves no output folder."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from leglab.cli import guarded
from tests import REPO as ROOT

ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _as_from_a_terminal() -> None:
    """The child's SIGINT and SIGTERM at their defaults, as a shell's foreground command has them: a
    runner that started the suite in the background (SIGINT ignored, inherited through exec) would
    otherwise give a child that cannot be interrupted."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

# A parent running slow jobs on 2 pool workers; prints the worker pids, records each kept job.
_POOL = """
import os, sys, time
from leglab.cli import guarded
from validate.executors import run_jobs

def on_done(job, res):
    with open(sys.argv[1], "a") as fh:
        fh.write(f"{job}\\n")

def run(_):
    run_jobs(time.sleep, [float(sys.argv[2])] * 6, lambda j, r: on_done(time.time(), r), workers=2,
             progress=lambda n: None)
    return 0

sys.exit(guarded(run, None))
"""


def _children(pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                stat = Path(f"/proc/{d}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _start(tmp_path: Path, sleep: float):
    log = tmp_path / "kept.txt"
    proc = subprocess.Popen([sys.executable, "-c", _POOL, str(log), str(sleep)], env=ENV, cwd=tmp_path,
                            preexec_fn=_as_from_a_terminal,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 30
    workers: list[int] = []
    while time.time() < deadline:  # the 2 spawned workers (the resource tracker may be a 3rd child)
        workers = [c for c in _children(proc.pid) if "spawn_main" in Path(f"/proc/{c}/cmdline").read_text()]
        if len(workers) == 2:
            break
        time.sleep(0.1)
    assert len(workers) == 2
    return proc, workers, log


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_workers_end_when_the_parent_is_killed(tmp_path: Path) -> None:
    proc, workers, _ = _start(tmp_path, 30.0)
    proc.kill()  # SIGKILL: no Python code of the parent runs
    proc.wait()
    deadline = time.time() + 10
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    assert not any(_alive(w) for w in workers)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_an_interrupt_keeps_the_running_jobs_and_says_so(tmp_path: Path, sig) -> None:
    proc, workers, log = _start(tmp_path, 1.5)
    time.sleep(0.5)  # both workers are in their first job
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    kept = log.read_text().splitlines() if log.exists() else []
    assert len(kept) >= 2  # the jobs that were running finished and were handed over
    # the pool counts the job queued for the next free worker as running too (max_workers + 1)
    assert re.search(r"letting [1-9]\d* running job\(s\) finish", err), err
    assert f"interrupted: {len(kept)} job(s) finished and kept" in err


def test_sigterm_of_a_validate_run_leaves_no_folder(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "validate", "--out", str(out), "--quiet"], env=ENV, cwd=tmp_path,
                            preexec_fn=_as_from_a_terminal,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 30
    while time.time() < deadline and not out.exists():  # the staging folder appears once the run started
        time.sleep(0.05)
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted: nothing was written" in err
    assert not out.exists()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_a_process_ignores_signals_once_its_status_is_decided() -> None:
    """As its own process (run_process) a command ignores SIGINT and SIGTERM from the moment guarded() has its
    status, not only from exit_with on: a signal in between would kill it by -15 after its work was done (seen:
    `leglab design` sent SIGTERM as it printed its last line). In a caller's process (a test) the caller's
    SIGTERM handler is back instead."""
    code = ("import signal\nfrom leglab import cli\n"
            "def main():\n"
            "    status = cli.guarded(lambda args: 0, None)\n"
            "    print(signal.getsignal(signal.SIGTERM) is signal.SIG_IGN, signal.getsignal(signal.SIGINT) is signal.SIG_IGN)\n"
            "    return status\n"
            "cli.run_process(main)\n")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 0 and out.stdout.split() == ["True", "True"], (out.returncode, out.stdout, out.stderr[-2000:])
    before = signal.getsignal(signal.SIGTERM)
    assert guarded(lambda args: 0, None) == 0 and signal.getsignal(signal.SIGTERM) is before
