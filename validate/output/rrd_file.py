"""Writing one .rrd file whole or not at all: rerun saves to a temporary name beside the target,
which is moved into place only when every log call has gone through (rerun-sdk 0.41)."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from leglab.errors import LeglabError


@contextmanager
def rrd_file(path: Path, application_id: str, recording_id: str, name: str, blueprint: Any) -> Iterator[Any]:
    """A RecordingStream saving to ``path`` with its default ``blueprint`` and recording ``name``; the
    file appears at ``path`` when the block ends without an error, and no partial file stays behind."""
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
    if not rr.is_enabled(recording=rec):
        raise LeglabError(f"recording '{path}': rerun logging is disabled (environment RERUN={os.environ.get('RERUN', '')!r}); "
                          "unset RERUN or set RERUN=on to write the recording")
    try:
        rec.save(tmp, default_blueprint=blueprint)
        rec.send_recording_name(name)
        yield rec
        rec.flush()
        rec.disconnect()  # closes the file and writes its footer
        if not tmp.is_file():
            raise LeglabError(f"recording '{path}': rerun wrote no file")
        os.replace(tmp, path)
    finally:
        try:
            rec.disconnect()  # no-op after success; closes the file after an error
        finally:
            tmp.unlink(missing_ok=True)
