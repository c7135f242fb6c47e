"""Running mutants: a copy of the repository per worker, a traced baseline, a canary, one pytest per mutant."""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

from .mutants import Mutant, apply

PYTEST = ["-m", "pytest", "-x", "-q", "-p", "no:cacheprovider"]
TRACER = '''
import sys, threading, json, os, atexit
_want = os.environ["MUTATION_TRACE_ROOT"]
_lines = {}
def _local(frame, event, arg):
    if event == "line":
        _lines.setdefault(frame.f_code.co_filename, set()).add(frame.f_lineno)
    return _local
def _global(frame, event, arg):
    if frame.f_code.co_filename.startswith(_want):
        _lines.setdefault(frame.f_code.co_filename, set()).add(frame.f_lineno)
        return _local
    return None
sys.settrace(_global)
threading.settrace(_global)
@atexit.register
def _dump():
    with open(os.environ["MUTATION_TRACE_OUT"], "w") as f:
        json.dump({k: sorted(v) for k, v in _lines.items()}, f)
'''



def copy_tree(root: Path, dest: Path) -> None:
    """The repository's files (tracked and untracked, not ignored) copied into dest."""
    try:
        names = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=root, check=True,
                               capture_output=True).stdout.decode().split("\0")
    except (subprocess.CalledProcessError, FileNotFoundError):
        names = [p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file()
                 and not {".git", ".venv", "__pycache__"} & set(p.relative_to(root).parts)]
    for name in filter(None, names):
        src = root / name
        if src.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)


def run_command(python: str, copy: Path, args: list[str], timeout: float | None,
         extra_env: dict[str, str] | None = None) -> tuple[str, float, str]:
    """('pass' | 'fail' | 'usage' | 'timeout', seconds, output tail) of one command in the copy.

    'usage': pytest's exit 4 (usage error) or 5 (no tests collected), a fault of the selection, not a kill
    (unless a named test's module failed to import);
    exit 2 (a collection error, e.g. the mutant does not import) is a failure of the tests like exit 1.
    """
    env = {**os.environ, "PYTHONPATH": str(copy), "PYTHONDONTWRITEBYTECODE": "1", **(extra_env or {})}
    env.pop("PYTEST_ADDOPTS", None)
    t0 = time.monotonic()
    proc = subprocess.Popen([python, *args], cwd=copy, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # the whole test process group, no stray children
        proc.communicate()
        return "timeout", time.monotonic() - t0, ""
    tail = out.decode(errors="replace")[-2000:]
    # exit 4 also when a test named by its node id could not be collected (its module no longer imports): a kill
    broken = proc.returncode == 4 and ("found no collectors" in tail or "ERROR collecting" in tail)
    status = "pass" if proc.returncode == 0 else "usage" if proc.returncode in (4, 5) and not broken else "fail"
    return status, time.monotonic() - t0, tail


def check_import(python: str, copy: Path, package: str) -> None:
    """Raise unless the copy's package (not the editable install) is the one Python imports."""
    mod = package.split("/")[0]
    status, _, out = run_command(python, copy, ["-c", f"import {mod}; print({mod}.__file__)"], 120)
    where = out.strip().splitlines()[-1] if out.strip() else ""
    if status != "pass" or not Path(where).resolve().is_relative_to(copy.resolve()):
        raise RuntimeError(f"the copy's {mod} is not the one imported (got {where!r}, wanted under {copy})")


def baseline(python: str, copy: Path, package: str, tests: list[str]) -> tuple[float, dict[str, set[int]]]:
    """(seconds, executed lines per relative path) of the package's tests on the unmutated copy, traced."""
    tracer_dir = copy.parent / "tracer"
    tracer_dir.mkdir(exist_ok=True)
    (tracer_dir / "mutation_trace.py").write_text(TRACER)
    out_file = tracer_dir / "lines.json"
    env = {"PYTHONPATH": f"{copy}{os.pathsep}{tracer_dir}", "MUTATION_TRACE_ROOT": str(copy / package),
           "MUTATION_TRACE_OUT": str(out_file)}
    status, seconds, tail = run_command(python, copy, [*PYTEST, "-p", "mutation_trace", *tests], None, env)
    if status != "pass":
        raise RuntimeError(f"the unmutated tests of {package} fail in the copy:\n{tail}")
    lines = {Path(k).relative_to(copy).as_posix(): set(v) for k, v in json.loads(out_file.read_text()).items()}
    return seconds, lines


def run_mutant(python: str, copy: Path, m: Mutant, tests: list[str], timeout: float) -> None:
    """Write the mutant into the copy, run the tests, restore the file; set m.status and m.seconds."""
    target = copy / m.path
    original = target.read_text()
    target.write_text(apply(original, m))
    try:
        status, m.seconds, tail = run_command(python, copy, [*PYTEST, *tests], timeout)
    finally:
        target.write_text(original)
    m.status = {"pass": "survived", "fail": "killed", "timeout": "timeout", "usage": "error"}[status]
    m.detail = tail if status == "usage" else ""


def canary_mutant(copy: Path, package: str) -> Mutant:
    """A mutant every test of the package must die of: its ``__init__`` raising on import."""
    path = f"{package.rstrip('/')}/__init__.py"
    lines = (copy / path).read_text().splitlines(keepends=True) or [""]
    n, last = len(lines), lines[-1].encode()
    col = len(last.rstrip(b"\n"))
    return Mutant(path, n, col, n, col, "canary", "\nraise RuntimeError('mutation canary')\n")


def package_of(m: Mutant, packages: list[str]) -> str:
    return next(p for p in packages if m.path.startswith(p.rstrip("/") + "/"))


def run(root: Path, selection: dict[str, list[str]], mutants: list[Mutant], python: str, workers: int = 1,
        log=lambda s: print(s, file=sys.stderr, flush=True)) -> dict[str, float]:
    """Run every mutant (statuses set in place); the baseline seconds per package."""
    packages = sorted({package_of(m, list(selection)) for m in mutants})
    tmp = Path(tempfile.mkdtemp(prefix="mutation-"))
    try:
        copies = [tmp / f"w{w}" / "repo" for w in range(max(1, workers))]
        copies[0].mkdir(parents=True)
        copy_tree(root, copies[0])
        for c in copies[1:]:  # one snapshot of the tree for every worker
            shutil.copytree(copies[0], c, symlinks=True)
        check_import(python, copies[0], packages[0] if packages else "leglab")
        free = list(copies)

        def prepare(pkg: str) -> tuple[str, float, dict[str, set[int]]]:
            """The package's traced baseline and its canary, on a free copy."""
            copy = free.pop()
            try:
                log(f"baseline {pkg}: {' '.join(selection[pkg])}")
                seconds, lines = baseline(python, copy, pkg, selection[pkg])
                log(f"baseline {pkg}: passed in {seconds:.1f} s (traced)")
                canary = canary_mutant(copy, pkg)
                run_mutant(python, copy, canary, selection[pkg], timeout=1.5 * seconds + 20)
                if canary.status not in ("killed", "timeout"):
                    raise RuntimeError(f"the canary mutant of {pkg} ({canary.replacement.strip()!r} in "
                                       f"{canary.path}) was not killed: the tests do not run the copy's code")
                return pkg, seconds, lines
            finally:
                free.append(copy)

        base, covered = {}, {}
        with cf.ThreadPoolExecutor(max_workers=len(copies)) as pool:
            for pkg, seconds, lines in pool.map(prepare, packages):
                base[pkg] = seconds
                covered.update(lines)
        todo = []
        for m in mutants:
            if m.status:  # decided before running (equivalent)
                continue
            hit = covered.get(m.path, set())
            if any(line in hit for line in range(m.line, m.end_line + 1)):
                todo.append(m)
            else:
                m.status = "not covered"
        done = len(mutants) - len(todo)

        def one(m: Mutant) -> Mutant:
            copy = free.pop()
            try:
                pkg = package_of(m, list(selection))
                run_mutant(python, copy, m, selection[pkg], timeout=1.5 * base[pkg] + 20)
            finally:
                free.append(copy)
            return m

        with cf.ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
            for m in pool.map(one, todo):
                done += 1
                log(f"[{done}/{len(mutants)}] {m.path}:{m.line} {m.kind}: {m.status} ({m.seconds:.1f} s)")
        return base
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def report(mutants: list[Mutant], packages: list[str]) -> dict:
    """Score per package: killed + timeout over the mutants that count ('not covered' counts as survived;
    'equivalent' and 'error' do not count), the survivors and the equivalent ones with their reasons."""
    per = {}
    statuses = ("killed", "timeout", "survived", "not covered", "equivalent", "error")
    for pkg in packages:
        ms = [m for m in mutants if package_of(m, packages) == pkg]
        counts = {s: sum(m.status == s for m in ms) for s in statuses}
        scored = len(ms) - counts["error"] - counts["equivalent"]
        per[pkg] = {"mutants": len(ms), **counts,
                    "score": (counts["killed"] + counts["timeout"]) / scored if scored else None}
    scored = [m for m in mutants if m.status not in ("error", "equivalent")]
    total = sum(m.status in ("killed", "timeout") for m in scored) / len(scored) if scored else None
    keep = ("path", "line", "kind", "status", "original", "mutated")
    survivors = [{k: v for k, v in asdict(m).items() if k in keep}
                 for m in mutants if m.status in ("survived", "not covered", "error")]
    equivalent = [{**{k: v for k, v in asdict(m).items() if k in keep}, "reason": m.detail}
                  for m in mutants if m.status == "equivalent"]
    runs = [{"where": f"{m.path}:{m.line}", "kind": m.kind, "status": m.status, "seconds": round(m.seconds, 1)}
            for m in mutants]
    return {"packages": per, "score": total, "survivors": survivors, "equivalent": equivalent, "mutants": runs}
