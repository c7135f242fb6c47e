"""The frictional-ground cases drawn: GRF, toe displacement, toe velocity and contact mode of the
analytic reference, MuJoCo and Drake side by side (a figure per run and a recording tab).

Reads only ``case.contact_series`` (filled by :mod:`validate.judge.contact`); the mode codes are
leglab.contact.reference's (0 stick, +-1 slide, 2 flight; an engine reports 0 on the floor, 2 off it).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.figure import Figure

from validate.judge.cases import Case
from validate.judge.contact import CONTACT_SERIES
from validate.judge.contact_metrics import KEYS
from validate.judge.tolerances import CONTACT_REFERENCE_SETTLE
from validate.output.figure_style import mpl_rgb, new_figure, save
from validate.output.markdown import table
from validate.output.record_style import CONTACT_FIGURE_DISPLAY, contact_route_label, contact_route_rgb

FIGURE = "contact.png"


def contact_cases(cases: Sequence[Case]) -> list[Case]:
    return [c for c in cases if c.contact_series]


def contact_figure(cases: Sequence[Case]) -> Figure | None:
    """Columns: the frictional-ground cases; rows: Ff, Fn, toe x, toe velocity, mode. None if none."""
    mine = contact_cases(cases)
    if not mine:
        return None
    rows = list(CONTACT_SERIES)
    fig = new_figure(5.6 * len(mine) + 0.6, 2.0 * len(rows) + 1.0)
    grid = fig.add_gridspec(len(rows), len(mine))
    for j, c in enumerate(mine):
        top = None
        for i, key in enumerate(rows):
            ax = fig.add_subplot(grid[i, j], sharex=top)
            top = top or ax
            k, unit = CONTACT_FIGURE_DISPLAY.get(key, (1.0, CONTACT_SERIES[key]))
            for route, values in c.contact_series[key].items():
                ax.plot(c.t, k * np.asarray(values), color=mpl_rgb(contact_route_rgb(route)),
                        lw=2.2 if route == "reference" else 1.2, label=contact_route_label(route),
                        drawstyle="steps-post" if key == "mode" else "default")
            ax.set_ylabel(f"{key} [{unit}]")
            ax.grid(True, alpha=0.3)
            if i == 0:
                status = "pass" if c.passed else "FAIL"
                ax.set_title(f"{c.id} ({status} vs reference)")
                ax.legend(fontsize=8, loc="best")
            if key == "mode":
                ax.set_yticks([-1, 0, 1, 2, 3], ["slide-", "stick/on", "slide+", "flight/off", "jam"])
        ax.set_xlabel("time t [s]")
    fig.suptitle("frictional ground: the analytic contact reference vs the engines", fontsize=12)
    return fig


def write_contact_figure(cases: Sequence[Case], fig_dir: Path) -> list[Path]:
    """``fig_dir/contact.png`` when a case is on frictional ground: [its path], else []."""
    fig = contact_figure(cases)
    return [] if fig is None else [save(fig, Path(fig_dir) / FIGURE)]


def log_contact(rec, cases: Sequence[Case]) -> None:
    """``/contact/{quantity}/{case_id}/{route}`` series [SI] for every frictional-ground case."""
    import rerun as rr  # lazy: seconds of start-up, paid only when recording

    for c in contact_cases(cases):
        t = [rr.TimeColumn("time", duration=np.asarray(c.t, float))]
        for key, routes in c.contact_series.items():
            for route, values in routes.items():
                entity = f"/contact/{key}/{c.id}/{route}"
                rec.log(entity, rr.SeriesLines(names=f"{contact_route_label(route)} ({c.formulation})",
                                               colors=[contact_route_rgb(route, dark=True)],
                                               widths=2.5 if route == "reference" else 1.5), static=True)
                rec.send_columns(entity, indexes=t, columns=rr.Scalars.columns(scalars=np.asarray(values, float)))


def contact_tab(cases: Sequence[Case]):
    """A blueprint tab: one time-series view per quantity and case (None without contact cases)."""
    import rerun.blueprint as rrb  # lazy: seconds of start-up, paid only when recording

    mine = contact_cases(cases)
    if not mine:
        return None
    cols = [rrb.Vertical(*[rrb.TimeSeriesView(origin=f"/contact/{key}/{c.id}", name=f"{key} [{unit}], {c.id}")
                           for key, unit in CONTACT_SERIES.items()]) for c in mine]
    return rrb.Horizontal(*cols, name="contact")


def report_lines(cases: Sequence[Case]) -> list[str]:
    """report.md's frictional-ground section: the contact figures per route, each engine's checks."""
    mine = [c for c in cases if c.contact]
    if not mine:
        return []
    out = ["## Frictional ground vs the analytic contact reference", "",
           "Each frictional-ground case is judged against `leglab.contact.reference` run on the same plan with the engines' "
           "servo law (kp, kv, the plan's inverse-dynamics feed-forward): Coulomb friction, the toe sticking, "
           "sliding or lifting as the constraint forces say. Figures (SI): slip onset = toe moved > 0.5 mm; "
           "slip end = reference's last slide -> stick, an engine's speed < 1 mm/s for 10 ms; slip final = toe "
           "displacement at lift-off or te; lift-off = reference's Fn = 0, an engine's first 5 ms off the floor; "
           f"maxima over [{1000 * CONTACT_REFERENCE_SETTLE:.0f} ms, lift-off or te]; steps off floor = engine steps off the floor while the reference "
           "presses with more than 5 % of body weight.", ""]
    for c in mine:
        out += [f"### `{c.id}`: {'pass' if c.passed else 'FAIL'}", ""]
        rows = [[route] + [fig.get(k) for k in KEYS] + [fig.get("steps_off_floor")] for route, fig in c.contact.items()]
        out += table(["route", *KEYS, "steps_off_floor"], rows) + [""]
        rows = []
        for engine, chk in c.contact_checks.items():
            for name, s in chk["signals"].items():
                rows.append([engine, name, s["rms_rel_err"] if s["tol_rms_rel"] is not None else None, s["tol_rms_rel"],
                             s["max_abs_err"], s["tol_abs"], s["pass"]])
            for name, e in chk["events"].items():
                rows.append([engine, name, None, None, e.get("abs_err"), e.get("limit"), e["pass"]])
        out += table(["engine", "signal / figure", "RMS err / scale", "allowed", "max abs err (SI)", "allowed (SI)",
                      "status"], rows) + [""]
    return out
