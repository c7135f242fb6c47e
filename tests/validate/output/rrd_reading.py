"""Reading a written .rrd back in tests (rerun-sdk 0.41's RrdReader): rows per entity and static batches."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path


def chunks(path: Path) -> tuple[dict[str, int], dict[str, list]]:
    """(temporal rows per entity path, the static record batches per entity path) of the file."""
    from rerun.chunk import RrdReader

    rows, static = defaultdict(int), defaultdict(list)
    for chunk in RrdReader(path).stream():
        if chunk.is_static:
            static[chunk.entity_path].append(chunk.to_record_batch())
        else:
            rows[chunk.entity_path] += chunk.num_rows
    return rows, static


def column(batches, suffix: str) -> list:
    """Every value of the columns whose name ends with ``suffix``, over the batches."""
    out = []
    for rb in batches:
        for i, f in enumerate(rb.schema):
            if f.name.endswith(suffix):
                out += rb.column(i).to_pylist()
    return out
