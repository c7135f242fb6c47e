"""The sweep's chunk store: one ``.npz`` per finished chunk in ``OUT/.chunks``, written atomically.

A chunk file carries what it was computed for and a checksum of its contents:

- ``meta|key``: the hash of everything the chunk's result depends on (:func:`chunk_key`);
- ``meta|names``: the names of the result arrays it holds;
- ``meta|checksum``: SHA-256 over every array's name, dtype, shape and bytes (:func:`checksum`).

:func:`load_chunk` accepts a file only if it is readable, complete, made for this job (same key and
the same points) and unaltered; otherwise it raises :class:`ChunkRejected` saying which and why,
and the caller recomputes the chunk.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from leglab.errors import ConfigError, LeglabError, OutputError

SCHEMA = 2  # bump when a chunk's content changes meaning (old cached chunks are then recomputed)
_META = ("meta|key", "meta|names", "meta|checksum")


class ChunkRejected(LeglabError):
    """A cached chunk that cannot be used (unreadable, incomplete, foreign or altered)."""


@dataclass
class Job:
    """One chunk: a slice of one group's points (everything a worker needs, picklable)."""

    key: str
    block: str
    group: int
    index: int
    params: dict[str, Any]
    phi10_deg: np.ndarray
    dphi10: np.ndarray
    threads: int = 1
    feedforward: bool = False

    @property
    def filename(self) -> str:
        return f"{self.block}-g{self.group:03d}-c{self.index:04d}-{self.key}.npz"


def chunk_key(params: dict[str, Any], phi10_deg: np.ndarray, dphi10: np.ndarray, feedforward: bool) -> str:
    """Hash of everything a chunk's result depends on (parameters, points, settings, versions)."""
    import mujoco

    blob = json.dumps({"schema": SCHEMA, "params": params, "phi10_deg": np.asarray(phi10_deg).tolist(),
                       "dphi10": np.asarray(dphi10).tolist(), "feedforward": feedforward,
                       "mujoco": mujoco.__version__}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:16]


def checksum(arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 over the arrays' names, dtypes, shapes and bytes, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}\n".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def prepare_store(out: Path) -> Path:
    """``out/.chunks`` as a folder (ConfigError if something else has that name)."""
    cache = out / ".chunks"
    if cache.exists() and not cache.is_dir():
        raise ConfigError(f"--out '{out}': '{cache}' exists and is not a folder (the chunk store); allowed: remove it or "
                          "choose another --out")
    try:
        cache.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out '{out}': cannot create the chunk store '{cache}' ({exc.strerror})") from None
    return cache


def lock_store(cache: Path) -> int:
    """Hold ``cache/.lock`` (flock, released by the kernel when this process dies) for the run; then
    remove the temporary files of runs that died mid-save. ConfigError if another sweep holds it."""
    fd = os.open(cache / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise ConfigError(f"--out '{cache.parent}': another sweep is running on this folder (its chunk store is "
                          "locked); allowed: a folder no running sweep uses") from None
    for tmp in cache.glob(".tmp-*.npz"):  # only a dead run's: a live one would hold the lock
        tmp.unlink(missing_ok=True)
    return fd


def save_chunk(path: Path, result: dict[str, np.ndarray], job: Job) -> None:
    """Write a chunk's arrays with its key, names and checksum, atomically (temporary file, os.replace).

    An OSError (a full disk) leaves no temporary file and names the chunk file.
    """
    arrays = {k.replace("/", "|"): np.asarray(v) for k, v in result.items()}
    meta = {"meta|key": np.array(job.key), "meta|names": np.array(sorted(arrays)), "meta|checksum": np.array(checksum(arrays))}
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".npz", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays, **meta)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        why = "the disk is full" if exc.errno in (errno.ENOSPC, errno.EDQUOT) else (exc.strerror or str(exc))
        raise OutputError(f"cannot write chunk '{path}': {why}") from None
    finally:
        if tmp is not None and Path(tmp).exists():
            Path(tmp).unlink(missing_ok=True)


def load_chunk(path: Path, job: Job | None = None) -> dict[str, np.ndarray]:
    """Read a chunk written by :func:`save_chunk`; ChunkRejected (with the reason) if it is not usable."""
    try:
        with np.load(path, allow_pickle=False) as z:
            raw = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise ChunkRejected(f"unreadable ({type(exc).__name__}: {exc})") from None
    missing_meta = [k for k in _META if k not in raw]
    if missing_meta:
        raise ChunkRejected(f"incomplete (no {', '.join(missing_meta)}; written by an older version or damaged)")
    names = [str(n) for n in raw.pop("meta|names").tolist()]
    key = str(raw.pop("meta|key"))
    stored = str(raw.pop("meta|checksum"))
    missing = sorted(set(names) - set(raw))
    if missing:
        raise ChunkRejected(f"incomplete (missing {len(missing)} array(s): {', '.join(missing[:3])}"
                            f"{', ...' if len(missing) > 3 else ''})")
    if set(raw) != set(names):
        raise ChunkRejected(f"altered (unexpected arrays: {', '.join(sorted(set(raw) - set(names))[:3])})")
    if job is not None and key != job.key:
        raise ChunkRejected(f"foreign (computed for job {key}, this file name is job {job.key}'s)")
    if checksum(raw) != stored:
        raise ChunkRejected("altered (contents do not match their checksum)")
    out = {k.replace("|", "/"): v for k, v in raw.items()}
    if job is not None:
        for name, want in (("phi10_deg", job.phi10_deg), ("dphi10", job.dphi10)):
            got = out.get(name)
            if got is None or got.shape != np.shape(want) or not np.array_equal(got, np.asarray(want, float)):
                raise ChunkRejected(f"foreign (its {name} points are not this job's)")
    return out
