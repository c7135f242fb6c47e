"""The bad-input campaign over every command (tests/fuzz/commands.py finds them from their parsers).

Each class of bad input the campaigns found is sent to every command that has the option: an empty,
protected or over-long --out (--json for the bench); a missing, over-long or 5000-deep --config; an
unknown key, NaN, 1e308 or a 10 MB value in --set; -1 and 2**64 in every integer option; NaN in every
number option. What must hold is the README's promise for bad input: exit 2 (argparse's usage errors
are 2 too), never a traceback, a message naming the field, and nothing written (the working folder and
the --out target unchanged). By default every probe runs in this process (seconds for the lot) and
``--help`` runs in its own interpreter with MUJOCO_GL=bogus (mujoco reads it at import); ``-m fuzz``
runs every probe in its own interpreter, with a time-out, as a user would.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from leglab.cli import seed
from leglab.model.defaults import DEFAULTS
from tests import REPO
from tests.fuzz.commands import Command, discover

COMMANDS = {c.name: c for c in discover()}
OUTPUTS = ("--out", "--json")  # options naming what a command writes: a folder, a file
CAPPED = {"--workers"}  # a count past the CPUs is capped with a note, not refused (validate/executors.py)
TIMEOUT_S = 60  # a probe refused before the work takes seconds; one that ran would take minutes
HUGE_TEXT = "x" * 10_000_000  # in this process; a command line holds at most 128 KiB an argument


def _probes(cmd: Command, work: Path, in_process: bool) -> list[tuple[str, list[str], str]]:
    """(probe id, options, a text the error must contain: the field's name) for every option ``cmd`` has."""
    opts = cmd.options()
    out = next((o for o in OUTPUTS if o in opts), None)
    target = ["--out", str(work.parent / "target")] if out == "--out" else (
        ["--json", str(work.parent / "target" / "b.json")] if out else [])
    probes = []
    if out:
        probes += [("out_empty", [out, ""], f"{out} ''"), ("out_long_name", [out, "a" * 256], "255 bytes"),
                   ("out_long_path", [out, "/".join(["b" * 200] * 21)], "4096 bytes")]
        if out == "--out":
            probes += [("out_working_folder", [out, "."], "the working folder")]
    if "--config" in opts:
        probes += [("config_missing", [*target, "--config", "missing.toml"], "missing.toml"),
                   ("config_long", [*target, "--config", "c" * 300], "--config"),
                   ("config_nested", [*target, "--config", str(work.parent / "nested.toml")], "nests")]
    if "--set" in opts:
        huge = HUGE_TEXT if in_process else HUGE_TEXT[:100_000]
        probes += [("set_unknown", [*target, "--set", "plan.phi10=1"], "did you mean plan.phi10_deg?"),
                   ("set_nan", [*target, "--set", "leg.m=nan"], "leg.m"),
                   ("set_huge", [*target, "--set", "leg.m=1e308"], "leg.m"),
                   ("set_long", [*target, "--set", f"leg.m={huge}"], "characters)")]
    for name, action in opts.items():
        if action.type in (int, seed):
            probes.append((f"{name}_negative", [*target, name, "-1"], name))
            if name not in CAPPED:
                probes.append((f"{name}_2**64", [*target, name, str(2**64)], name))
        elif action.type is float:
            probes.append((f"{name}_nan", [*target, name, "nan"], name))
    return probes


def _cases(in_process: bool):
    for cmd in COMMANDS.values():
        for pid, _, _ in _probes(cmd, Path("/w/work"), in_process):
            yield pytest.param(cmd.name, pid, id=f"{cmd.name}:{pid}")


def _snapshot(folder: Path) -> dict[str, int]:
    return {str(p.relative_to(folder)): p.lstat().st_mtime_ns for p in folder.rglob("*")}


@pytest.fixture
def work(tmp_path: Path, monkeypatch) -> Path:
    """A scratch working folder with a user's file, and a 5000-deep TOML file beside it."""
    (tmp_path / "work").mkdir()
    (tmp_path / "work" / "notes.txt").write_text("mine")
    (tmp_path / "nested.toml").write_text("[leg]\nm = " + "[" * 5000 + "]" * 5000 + "\n")
    monkeypatch.chdir(tmp_path / "work")
    return tmp_path / "work"


class _Late(BaseException):
    """A probe still running after TIMEOUT_S: it started the work instead of refusing."""


def _check(err: str, says: str, work: Path, before: dict[str, int]) -> None:
    assert "Traceback" not in err, err[-3000:]
    assert says in err, err[-3000:]
    assert len(err) < 20_000  # a long value is echoed cut, not whole
    assert _snapshot(work) == before
    assert not (work.parent / "target").exists()


@pytest.mark.parametrize("name, probe", list(_cases(in_process=True)))
def test_bad_input_in_process(name: str, probe: str, work: Path, capsys) -> None:
    cmd = COMMANDS[name]
    options, says = next((o, s) for pid, o, s in _probes(cmd, work, True) if pid == probe)
    before = _snapshot(work)

    def late(signum, frame):
        raise _Late(f"{name} {probe}: still running after {TIMEOUT_S} s")

    old = signal.signal(signal.SIGALRM, late)
    signal.alarm(TIMEOUT_S)
    try:
        rc = cmd.run(options)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    err = capsys.readouterr().err
    assert rc == 2, err[-3000:]
    _check(err, says, work, before)


def _python(args: list[str], cwd: Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(REPO), **(env or {})}
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT_S)


@pytest.mark.parametrize("name", list(COMMANDS))
def test_help_answers_with_a_bad_mujoco_gl_and_shows_plain_text(name: str, work: Path) -> None:
    cmd = COMMANDS[name]
    run = _python([*cmd.argv, "--help"], work, {"MUJOCO_GL": "bogus"})
    assert run.returncode == 0 and "Traceback" not in run.stderr, run.stderr[-3000:]
    assert run.stdout.startswith("usage: ")
    if cmd.module.startswith("validate"):  # the package that imports mujoco says it set the value aside
        assert "MUJOCO_GL='bogus'" in run.stderr and "egl, osmesa, glfw" in run.stderr
    for markup in ("``", ":mod:", ":func:", ":class:", ":data:", "is in the tree"):
        assert markup not in run.stdout, markup
    if "--config" in cmd.options():  # the sections a parameter file may hold, all of them
        flat = " ".join(run.stdout.split())
        assert f"sections {', '.join(DEFAULTS)}" in flat
    assert _snapshot(work) == {"notes.txt": (work / "notes.txt").lstat().st_mtime_ns}


@pytest.mark.fuzz
@pytest.mark.parametrize("name, probe", list(_cases(in_process=False)))
def test_bad_input_in_its_own_interpreter(name: str, probe: str, work: Path) -> None:
    cmd = COMMANDS[name]
    options, says = next((o, s) for pid, o, s in _probes(cmd, work, False) if pid == probe)
    before = _snapshot(work)
    run = _python([*cmd.argv, *options], work)
    assert run.returncode == 2, (run.returncode, run.stderr[-3000:])
    _check(run.stderr, says, work, before)


def test_every_command_is_found() -> None:
    """The discovery reaches the places commands live (a floor: new ones add to it, none may vanish)."""
    assert {"leglab plan", "leglab reproduce", "leglab design", "validate", "validate sweep", "validate stride",
            "validate design", "validate.studies.contact", "validate.studies.drake", "validate.studies.timestep",
            "validate.bench"} <= set(COMMANDS)
    assert all(isinstance(c.parser, argparse.ArgumentParser) for c in COMMANDS.values())
