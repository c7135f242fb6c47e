"""Static figures of a validation run, in ``figures/``: one PNG per compared signal
(:mod:`validate.output.signal_figures`), the leg at a few instants (:mod:`validate.output.leg_figure`),
every case's verdict (:mod:`validate.output.verdict_figure`) and the frictional-ground routes
(:mod:`validate.output.contact_views`).

How they are drawn and written: :mod:`validate.output.figure_style`; their colours, units and the leg's
chains, shared with the rerun recording: :mod:`validate.output.record_style`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from validate.judge.cases import Case, compared_signals
from validate.output.contact_views import write_contact_figure
from validate.output.figure_style import save
from validate.output.leg_figure import LEG_FIGURE, leg_figure
from validate.output.signal_figures import signal_figure
from validate.output.verdict_figure import VERDICT_FIGURE, verdict_figure


def write_figures(cases: Sequence[Case], out_dir: Path) -> list[Path]:
    """Write ``out_dir/figures/{signal}.png`` per compared signal, ``leg.png``, ``verdicts.png`` and ``contact.png``.

    Args:
        cases: the compared cases (any subset of formulation x replay x ground).
        out_dir: the run's output folder; ``figures/`` is created inside it.

    Returns:
        The paths written, signal figures first (in :func:`validate.judge.cases.compared_signals` order),
        then the leg, the verdicts and the frictional-ground figure. The leg figure is left out when no
        case has forward-replay points, the verdicts when no case is judged, the contact figure when
        no case is on frictional ground.
    """
    cases = list(cases)
    fig_dir = Path(out_dir) / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    written = [save(signal_figure(cases, signal), fig_dir / f"{signal}.png") for signal in compared_signals(cases)]
    for name, draw in ((LEG_FIGURE, leg_figure), (VERDICT_FIGURE, verdict_figure)):
        fig = draw(cases)
        if fig is not None:
            written.append(save(fig, fig_dir / name))
    written += write_contact_figure(cases, fig_dir)
    return written
