"""Markdown tables of report.md: one cell format (pass/FAIL, 4 significant digits, "-" for none)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np


def cell(v: Any) -> str:
    """One table cell: a bool as pass/FAIL, a float to 4 significant digits, None as "-"."""
    if isinstance(v, (bool, np.bool_)):
        return "pass" if v else "FAIL"
    if isinstance(v, (float, np.floating)):
        if not np.isfinite(v):
            return str(v)
        return f"{v:.4g}"
    if v is None:
        return "-"
    return str(v).replace("|", "\\|")  # a literal pipe would split the markdown cell


def table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """A markdown table's lines: the header, the rule, one line per row."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return lines
