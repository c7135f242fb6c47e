"""Every case at one glance (``figures/verdicts.png``): per signal max |MuJoCo - plan| / allowed, and the verdict."""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.colors import TwoSlopeNorm
from matplotlib.figure import Figure

from validate.judge.cases import Case, compared_signals
from validate.judge.compare import allowed_error
from validate.judge.verdict import short
from validate.output.figure_style import new_figure

VERDICT_FIGURE = "verdicts.png"


def verdict_figure(cases: Sequence[Case]) -> Figure | None:
    """Rows: the judged cases and those of an impossible plan (no cells: nothing was replayed); columns:
    their signals; colour: log10 of error / allowed. None if no case is either."""
    judged = [c for c in cases if c.signals or c.impossible]
    if not judged:
        return None
    signals = compared_signals([c for c in judged if c.signals]) or ["-"]
    ratio = np.full((len(judged), len(signals)), np.nan)
    for i, c in enumerate(judged):
        for j, sig in enumerate(signals):
            s = c.signals.get(sig)
            allowed = allowed_error(c, sig) if s else None
            if s and allowed:
                ratio[i, j] = float(s["max_abs_err"]) / allowed
    fig = new_figure(1.1 * len(signals) + 5.5, 0.55 * len(judged) + 1.9)
    ax = fig.add_subplot()
    with np.errstate(divide="ignore"):
        logr = np.log10(ratio)
    im = ax.imshow(np.clip(logr, -2, 2), cmap="RdYlGn_r", norm=TwoSlopeNorm(0.0, -2.0, 2.0), aspect="auto")
    for i in range(len(judged)):
        for j in range(len(signals)):
            if np.isfinite(ratio[i, j]):
                ax.text(j, i, f"{ratio[i, j]:.2g}", ha="center", va="center", fontsize=8)
        if judged[i].impossible:  # one line across the row: why there is nothing to compare
            ax.text((len(signals) - 1) / 2, i, "impossible plan: " + judged[i].impossible["message"].split(";")[0], ha="center",
                    va="center", fontsize=6.5, color="0.25")
    ax.set_xticks(range(len(signals)), signals)
    ax.set_yticks(range(len(judged)), [f"{c.id} (expected: {c.expectation})\n{short(c)}" for c in judged], fontsize=8)
    ax.tick_params(top=True, labeltop=True, bottom=False, labelbottom=False)
    cb = fig.colorbar(im, ax=ax, shrink=0.9)
    cb.set_label("log10(max |MuJoCo - plan| / allowed); frictional ground: MuJoCo - contact reference", fontsize=8)
    ax.set_title("Every case: max error / allowed error per signal (<= 1 passes); verdict against the expectation", fontsize=9)
    return fig
