"""Where a ``python -m validate`` command writes when ``--out`` is not given: a new folder under artifacts/."""

from __future__ import annotations

from datetime import datetime, timezone
from pathlib import Path


def default_out(kind: str) -> Path:
    """``artifacts/<kind>-<UTC time stamp>`` (e.g. artifacts/stride-20250101T120000Z), under the working folder."""
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    return Path("artifacts") / f"{kind}-{stamp}"
