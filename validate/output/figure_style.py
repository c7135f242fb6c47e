"""How a validation run's static figures are made: an Agg canvas, one DPI, atomic PNG writes.

Every figure is drawn with matplotlib's object API on an Agg canvas (no pyplot, no display, no global
state), so it runs headless and can be called from any thread. Each PNG is written under a temporary
name and moved into place, so a figure appears only when complete. The colours are the tables of
:mod:`validate.output.record_style` (RGB 0-255, shared with the rerun recording): :func:`mpl_rgb`
turns one into matplotlib's 0-1 floats.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator

DPI = 110


def new_figure(width: float, height: float) -> Figure:
    """A figure of ``width`` x ``height`` inches at :data:`DPI`, constrained layout, on its own Agg canvas."""
    fig = Figure(figsize=(width, height), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def null_locator() -> NullLocator:
    """A tick locator that places no ticks (e.g. no minor ticks on a symlog axis)."""
    return NullLocator()


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG at :data:`DPI` to ``path``, under a temporary name moved into place."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        fig.savefig(tmp, format="png", dpi=DPI)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def mpl_rgb(rgb) -> tuple[float, float, float]:
    """An RGB 0-255 colour as matplotlib's 0-1 floats."""
    return tuple(v / 255.0 for v in rgb)


def fmt(v: float) -> str:
    """A number in a label: three significant digits, "nan" when not finite."""
    return "nan" if not np.isfinite(v) else f"{v:.3g}"
