"""Writing run outputs so that they appear only when complete.

Everything a command writes is staged in a hidden temporary folder beside the output folder and
moved into place (``os.replace``, atomic per file on one file system) only after the whole run
succeeded; an error or an interrupt removes the staging folder and leaves nothing half-written.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np

from leglab.errors import ConfigError


def prepare_out_dir(out: str | Path) -> Path:
    """Create ``out`` if needed and check it is a writable folder (ConfigError otherwise)."""
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out '{path}': cannot create the folder ({exc.strerror}); allowed: a writable folder") from None
    if not path.is_dir() or not os.access(path, os.W_OK | os.X_OK):
        raise ConfigError(f"--out '{path}': not a writable folder; allowed: a writable folder")
    return path


@contextmanager
def staged_output(out: str | Path) -> Iterator[Path]:
    """Yield a staging folder; on success move its contents into ``out``, else delete it."""
    dest = prepare_out_dir(out)
    stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=dest))
    try:
        yield stage
        for src in sorted(stage.rglob("*")):
            if src.is_file():
                target = dest / src.relative_to(stage)
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(src, target)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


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
