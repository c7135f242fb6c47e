"""Writing run outputs so that they appear only when complete.

Everything a command writes is staged in a hidden temporary folder beside the output folder and
moved into place (``os.replace``, atomic per file on one file system) only after the whole run
succeeded; an error or an interrupt removes the staging folder and leaves nothing half-written
(and no output folder the run created). Rules for ``--out``:

- ``""`` is refused (it would mean the working folder);
- an existing folder must be empty, hold only a previous run's outputs of the same command (listed
  in its ``.leglab-outputs`` manifest; they are replaced, stale ones removed), or be given with
  ``overwrite=True`` (``--overwrite``: everything in it is replaced);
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
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import numpy as np

from leglab.errors import ConfigError, OutputError

MANIFEST = ".leglab-outputs"
_LOCK = ".lock"


def _nearest_existing(path: Path) -> Path:
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def prepare_out_dir(out: str | Path, create: bool = True) -> Path:
    """Check ``out`` can be a writable folder (ConfigError otherwise); create it if ``create``."""
    if str(out) == "":
        raise ConfigError("--out '': an empty path; allowed: a folder path (use '.' for the working folder)")
    path = Path(out)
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
    lock = stage / _LOCK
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
            if stage.is_dir() and _stale_stage(stage):
                shutil.rmtree(stage, ignore_errors=True)
                removed.append(stage)
    return removed


def _manifest(dest: Path) -> dict[str, Any]:
    try:
        return json.loads((dest / MANIFEST).read_text())
    except (OSError, ValueError):
        return {}


def check_out_dir(out: str | Path, command: str, overwrite: bool = False, keep: Iterable[str] = ()) -> Path:
    """Refuse an ``--out`` that would mix this run's files with others' (see the module docstring).

    ``keep``: names a command owns beside its outputs (a sweep's ``.chunks``); never refused or removed.
    """
    dest = prepare_out_dir(out, create=False)
    if not dest.is_dir():
        return dest
    clean_stale_stages(dest)
    keep = set(keep) | {MANIFEST}
    entries = {e.name for e in dest.iterdir() if not e.name.startswith(".staging-")} - keep
    if not entries or overwrite:
        return dest
    man = _manifest(dest)
    if man.get("command") == command and entries <= set(man.get("files", [])):
        return dest  # a previous run of this command: its outputs are replaced
    shown = ", ".join(sorted(entries)[:4]) + (", ..." if len(entries) > 4 else "")
    raise ConfigError(f"--out '{dest}': the folder is not empty ({shown}) and not a previous '{command}' output; allowed: "
                      "an empty or new folder, or --overwrite to replace its contents")


def _created_dirs(dest: Path) -> list[Path]:
    """The folders ``dest.mkdir(parents=True)`` would create, deepest first."""
    out, p = [], dest.absolute()
    while not p.exists() and p != p.parent:
        out.append(p)
        p = p.parent
    return out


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
    lock_fd = os.open(stage / _LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    fcntl.flock(lock_fd, fcntl.LOCK_EX)
    ok = False
    try:
        try:
            yield stage
        except OSError as exc:
            raise _output_error(exc, stage, dest) from None
        new = sorted(str(src.relative_to(stage)) for src in stage.rglob("*") if src.is_file() and src.name != _LOCK)
        _remove_old(dest, new, overwrite, keep)
        try:
            write_json(stage / MANIFEST, {"command": command, "files": sorted({n.split("/")[0] for n in new})})
        except OSError as exc:
            raise _output_error(exc, stage, dest) from None
        for name in new + [MANIFEST]:
            target = dest / name
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / name, target)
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


def _remove_old(dest: Path, new: list[str], overwrite: bool, keep: tuple[str, ...]) -> None:
    """Before moving the new files in: remove the previous run's outputs (all entries with overwrite)."""
    old = set(_manifest(dest).get("files", []))
    for entry in dest.iterdir():
        name = entry.name
        if name.startswith(".staging-") or name in keep or name == MANIFEST:
            continue
        if overwrite or name in old:
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                entry.unlink(missing_ok=True)


def _output_error(exc: OSError, stage: Path, dest: Path) -> OutputError:
    """An OutputError naming the file that could not be written (its final name in ``dest``)."""
    name = exc.filename
    if name is None:  # a failed write() carries no name: the newest file in the stage is the one
        files = [f for f in stage.rglob("*") if f.is_file() and f.name != _LOCK]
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
