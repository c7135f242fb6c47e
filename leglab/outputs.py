"""Writing run outputs so that they appear only when complete.

Everything a command writes is staged in a hidden temporary folder beside the output folder and
moved into place only after the whole run succeeded; an error or an interrupt removes the staging
folder and leaves nothing half-written (and no output folder the run created). Rules for ``--out``:

- ``""`` is refused (it would mean the working folder), and so is a folder whose contents must never
  be replaced: the working folder, a folder holding it, a repository's root (a folder with ``.git``),
  ``/`` and a home folder, with or without ``--overwrite``; a path the file system cannot hold
  (a name over 255 bytes, a path over 4096) is refused by name;
- an existing folder must be empty, hold only a previous run's outputs of the same command (listed
  in its ``.leglab-outputs`` manifest: a JSON object ``{"command": str, "files": [names]}``; they are
  replaced, stale ones removed), or be given with ``overwrite=True`` (``--overwrite``: everything in
  it is replaced). A manifest of another shape is no manifest: the folder is someone else's;
- the publish (old outputs removed, new ones moved in, the manifest last) holds the folder's
  ``flock`` and blocks SIGINT and SIGTERM, so it is never cut half-way, and checks again under the
  lock that the folder still holds only what it held (another command may have written there
  meanwhile: then nothing of this run is written, and nothing of the other's removed). An interrupt
  that arrives during the publish is delivered after it; :func:`published` tells what was written;
- a staging folder of a run that died (SIGKILL) is removed by the next run into the same folder:
  each staging folder holds an ``flock``-ed ``.lock`` that the kernel releases when its process
  dies, so a folder whose lock can be taken is stale, and one in use is never touched;
- a file that cannot be written (a full disk) is an :class:`~leglab.errors.OutputError` naming it.
"""

from __future__ import annotations

import csv
import errno
import fcntl
import json
import os
import pwd
import shutil
import signal
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import numpy as np

from leglab.errors import ConfigError, OutputError
from leglab.model.inputs import check_path_length

MANIFEST = ".leglab-outputs"
LOCK_NAME = ".lock"
_PUBLISHED: list[Path] = []  # folders this process published into (for an interrupt's message)


def published() -> list[Path]:
    """The output folders this process has completely written (oldest first)."""
    return list(_PUBLISHED)


def _home_folders() -> set[Path]:
    homes = set()
    try:
        homes |= {Path(e.pw_dir).resolve() for e in pwd.getpwall() if e.pw_dir and e.pw_dir != "/nonexistent"}
    except OSError:
        pass
    if os.environ.get("HOME"):
        homes.add(Path(os.environ["HOME"]).resolve())
    return homes


def protected_reason(path: Path) -> str | None:
    """Why ``path`` must never be an output folder (its contents would be replaced), or None."""
    real = path.resolve()
    cwd = Path.cwd().resolve()
    if real == Path(real.anchor):
        return "the file system's root"
    if real == cwd:
        return "the working folder"
    if real in cwd.parents:
        return "a folder that holds the working folder"
    if real in _home_folders():
        return "a home folder"
    if (real / ".git").exists():
        return "a repository's root"
    return None


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def prepare_out_dir(out: str | Path, create: bool = True) -> Path:
    """Check ``out`` can be a writable output folder (ConfigError otherwise); create it if ``create``."""
    if str(out) == "":
        raise ConfigError("--out '': an empty path; allowed: a folder path (a new or empty folder, or a previous "
                          "output of the same command)")
    path = Path(out)
    check_path_length(path, "--out")
    check_path_length(path.absolute(), "--out")
    why = protected_reason(path)
    if why:
        raise ConfigError(f"--out '{path}': {why} ({path.resolve()}); its contents are never replaced; allowed: a "
                          "new or empty folder, or a previous output of the same command")
    if path.exists() and not path.is_dir():
        raise ConfigError(f"--out '{path}': not a writable folder (it is a file); allowed: a writable folder")
    base = _nearest_existing(path)
    if not base.is_dir():
        raise ConfigError(f"--out '{path}': cannot create the folder ('{base}' is a file); allowed: a writable folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise ConfigError(f"--out '{path}': not a writable folder ('{base}' is read-only); allowed: a writable folder")
    if create:
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ConfigError(f"--out '{path}': cannot create the folder ({exc.strerror}); allowed: a writable folder") from None
    return path


def _stale_stage(stage: Path) -> bool:
    """True if no live process holds the stage's lock (its owner died), False if one does."""
    lock = stage / LOCK_NAME
    try:
        fd = os.open(lock, os.O_RDWR)
    except OSError:
        return True  # no lock: from a version before locks, or a run that died before locking
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError:
        return False
    finally:
        os.close(fd)


def clean_stale_stages(dest: Path) -> list[Path]:
    """Remove the staging folders of dead runs in ``dest``; returns those removed."""
    removed = []
    if dest.is_dir():
        for stage in dest.glob(".staging-*"):
            if stage.is_dir() and not stage.is_symlink() and _stale_stage(stage):
                shutil.rmtree(stage, ignore_errors=True)
                removed.append(stage)
    return removed


def read_manifest(dest: Path) -> dict[str, Any] | None:
    """The folder's manifest ``{"command": str, "files": [names]}``, or None (absent or of another shape).

    A name is one path component (no ``/``, not ``.`` or ``..``): the manifest never names anything outside
    the folder, so nothing else is ever removed on its word.
    """
    path = dest / MANIFEST
    if not path.is_file() or path.is_symlink():
        return None
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(doc, dict) or not isinstance(doc.get("command"), str) or not isinstance(doc.get("files"), list):
        return None
    files = doc["files"]
    if not all(isinstance(f, str) and f not in ("", ".", "..", MANIFEST) and "/" not in f and "\0" not in f for f in files):
        return None
    return {"command": doc["command"], "files": list(files)}


def _entries(dest: Path, keep: set[str]) -> set[str]:
    return {e.name for e in dest.iterdir() if not e.name.startswith(".staging-")} - keep - {MANIFEST}


def _refusal(dest: Path, command: str, keep: set[str], overwrite: bool) -> str | None:
    """Why this run may not write into ``dest`` as it is now, or None."""
    entries = _entries(dest, keep)
    man_path = dest / MANIFEST
    bad_manifest = (man_path.exists() or man_path.is_symlink()) and read_manifest(dest) is None
    if overwrite or (not entries and not bad_manifest):
        return None
    man = read_manifest(dest)
    if man is not None and man["command"] == command and entries <= set(man["files"]):
        return None  # a previous run of this command: its outputs are replaced
    listed = ", ".join(sorted(entries)[:4]) + (", ..." if len(entries) > 4 else "")
    if man is not None and man["command"] != command:
        return f"the folder holds the outputs of '{man['command']}' ({listed})"
    if bad_manifest:
        return f"its {MANIFEST} is not a leglab manifest (a JSON object with 'command' and 'files')"
    return f"the folder is not empty ({listed}) and not a previous '{command}' output"


def check_out_dir(out: str | Path, command: str, overwrite: bool = False, keep: Iterable[str] = ()) -> Path:
    """Refuse an ``--out`` that would mix this run's files with others' (see the module docstring).

    ``keep``: names a command owns beside its outputs (a sweep's ``.chunks``); never refused or removed.
    """
    dest = prepare_out_dir(out, create=False)
    if not dest.is_dir():
        return dest
    clean_stale_stages(dest)
    why = _refusal(dest, command, set(keep), overwrite)
    if why:
        raise ConfigError(f"--out '{dest}': {why}; allowed: an empty or new folder, a previous '{command}' output, "
                          "or --overwrite to replace its contents")
    return dest


def _created_dirs(dest: Path) -> list[Path]:
    """The folders ``dest.mkdir(parents=True)`` would create, deepest first."""
    out, p = [], dest.absolute()
    while not p.exists() and p != p.parent:
        out.append(p)
        p = p.parent
    return out


@contextmanager
def _folder_lock(dest: Path) -> Iterator[None]:
    """The folder's own flock (on its directory), held by every publish into it."""
    fd = os.open(dest, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


@contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block ends (then they are delivered as usual).

    The mask alone is not enough: a signal sent to the process goes to any thread that does not block
    it (numpy's BLAS threads), and Python then runs its handler in the main thread. So the handlers are
    replaced by one that notes the signal, and the first noted signal is raised again at the end.
    """
    held = (signal.SIGINT, signal.SIGTERM)
    noted: list[int] = []
    try:
        old = {s: signal.signal(s, lambda signum, frame: noted.append(signum)) for s in held}
    except ValueError:  # not the main thread, where Python runs every handler: the mask is all there is
        old = {}
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        for s, handler in old.items():
            signal.signal(s, handler if handler is not None else signal.SIG_DFL)
        if noted:
            signal.raise_signal(noted[0])


def _publish(stage: Path, dest: Path, command: str, overwrite: bool, keep: tuple[str, ...]) -> None:
    """Move the staged files into ``dest`` (see the module docstring): all of them or, refused, none."""
    new = sorted(str(src.relative_to(stage)) for src in stage.rglob("*") if src.is_file() and src.name != LOCK_NAME)
    write_json(stage / MANIFEST, {"command": command, "files": sorted({n.split("/")[0] for n in new})})
    with _signals_held(), _folder_lock(dest):
        why = _refusal(dest, command, set(keep), overwrite)
        if why:
            raise ConfigError(f"--out '{dest}': while this run worked, the folder changed: {why}; nothing of this run "
                              "was written and nothing there was removed")
        _remove_old(dest, overwrite, keep)
        for name in new + [MANIFEST]:
            target = dest / name
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / name, target)
        _PUBLISHED.append(dest)


@contextmanager
def staged_output(out: str | Path, command: str = "leglab", overwrite: bool = False,
                  keep: Iterable[str] = ()) -> Iterator[Path]:
    """Yield a staging folder; on success move its contents into ``out``, else delete it.

    On failure nothing of the run remains: not the staging folder, nor ``out`` if this run created
    it. An OSError while writing (a full disk) becomes an OutputError naming the file.
    """
    keep = tuple(keep)
    dest = check_out_dir(out, command, overwrite, keep)
    created = _created_dirs(dest)
    prepare_out_dir(dest)
    stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=dest))
    lock_fd = os.open(stage / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    fcntl.flock(lock_fd, fcntl.LOCK_EX)
    ok = False
    try:
        try:
            yield stage
            _publish(stage, dest, command, overwrite, keep)
        except OSError as exc:
            raise _output_error(exc, stage, dest) from None
        ok = True
    finally:
        os.close(lock_fd)
        shutil.rmtree(stage, ignore_errors=True)
        if not ok:
            for d in created:  # deepest first; only the empty folders this run made
                try:
                    d.rmdir()
                except OSError:
                    break


def _remove_old(dest: Path, overwrite: bool, keep: tuple[str, ...]) -> None:
    """Before moving the new files in: remove the previous run's outputs, exactly the names its manifest
    lists (everything but ``keep`` with overwrite, a damaged manifest included)."""
    man = read_manifest(dest)
    old = set(man["files"]) if man is not None else set()
    for entry in dest.iterdir():
        name = entry.name
        if name.startswith(".staging-") or name in keep or (name == MANIFEST and not overwrite):
            continue
        if overwrite or name in old:
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry)
            else:
                entry.unlink(missing_ok=True)


def _output_error(exc: OSError, stage: Path, dest: Path) -> OutputError:
    """An OutputError naming the file that could not be written (its final name in ``dest``)."""
    name = exc.filename
    if name is None:  # a failed write() carries no name: the newest file in the stage is the one
        files = [f for f in stage.rglob("*") if f.is_file() and f.name != LOCK_NAME]
        name = str(max(files, key=lambda f: f.stat().st_mtime_ns)) if files else str(stage)
    try:
        shown = dest / Path(name).relative_to(stage)
    except ValueError:
        shown = Path(name)
    why = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else (exc.strerror or str(exc))
    return OutputError(f"cannot write '{shown}': {why}; none of this run's outputs was written to '{dest}'")


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None if np.isnan(obj) else ("inf" if obj > 0 else "-inf")
    return obj


def write_json(path: Path, data: Any) -> None:
    """JSON with numpy values converted; NaN -> null, inf -> "inf"."""
    path.write_text(json.dumps(_jsonable(data), indent=2, sort_keys=False) + "\n")


def write_csv(path: Path, columns: Mapping[str, np.ndarray]) -> None:
    """One column per key, header first, full float precision (repr); units go in the JSON beside it."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], float) for n in names])
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(names)
        writer.writerows([[repr(float(v)) for v in row] for row in data])


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a file written by :func:`write_csv` back into arrays."""
    lines = Path(path).read_text().splitlines()
    names = lines[0].split(",")
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return {n: data[:, i] for i, n in enumerate(names)}
