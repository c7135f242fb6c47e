"""The paper's own numbers drawn beside ours: Table II cells and Table III ranges (matplotlib, Agg, PNG).

Paper values are black markers/bars (read from the tables in leglab/paper/tables.py); ours are coloured
by formulation (printed orange, consistent blue), so a reader sees the agreement in one figure.
The Sec. 4.3 stiffness ranges and the 3.3 deg amplitude are drawn into Figs. 5 and 7 by
:mod:`leglab.paper.figures` (``paper_k_range``, ``paper_amplitude_deg``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from leglab.paper import tables  # noqa: E402

FORM_COLOR = {"printed": "tab:orange", "consistent": "tab:blue"}
DPI = 110


def table2_figure(path: Path, t2: dict[str, Any], mv: dict[str, float]) -> None:
    """Kv(Td) per t1 column: the paper's 105 cells (black dots) and Kv = pi^2 Mv/(Td^2 s^2) with
    the column's s for each formulation's Mv (lines); right: the relative error per cell."""
    td = tables.TABLE2_TD
    s_col = np.asarray(t2["fit"]["s_column"], float)
    fig, (ax, ax_err) = plt.subplots(1, 2, figsize=(13, 5.2), gridspec_kw={"width_ratios": [3, 2]})
    cmap = plt.cm.viridis(np.linspace(0, 0.9, len(tables.TABLE2_T1)))
    for j, (t1, s) in enumerate(zip(tables.TABLE2_T1, s_col)):
        ax.plot(td, tables.TABLE2_KV[:, j], "o", color="k", ms=3.5, zorder=3)
        kv_p = np.pi**2 * mv["printed"] / (td**2 * s**2)
        ax.plot(td, kv_p, "-", color=cmap[j], lw=1.4, label=f"t1 = {t1:.2f} s, s = {s:.3f}")
        ax_err.plot(td, 100 * (kv_p / tables.TABLE2_KV[:, j] - 1), "-o", ms=2.5, color=cmap[j])
    kv_c = np.pi**2 * mv["consistent"] / (td**2 * s_col[-1] ** 2)
    ax.plot(td, kv_c, "--", color=FORM_COLOR["consistent"], lw=1.4, label="consistent Mv, t1 = 0.06 s")
    ax.plot([], [], "o", color="k", ms=3.5, label="paper, Table II")
    ax.set_yscale("log")
    ax.set_xlabel("Td [s]")
    ax.set_ylabel("Kv [N m/rad]")
    ax.set_title(f"Table II: paper (dots) vs pi^2 Mv/(Td^2 s^2), printed Mv = {mv['printed']:.6f} kg m^2 (lines)", fontsize=9)
    ax.legend(fontsize=7.5, ncol=2)
    ax.grid(alpha=0.3, which="both")
    ax_err.axhline(0, color="k", lw=0.6)
    ax_err.axhspan(-0.5, 0.5, color="0.85", zorder=0, label="+-0.5 % (reproduced)")
    ax_err.set_xlabel("Td [s]")
    ax_err.set_ylabel("ours / paper - 1 [%] (printed Mv)")
    ax_err.set_title("Table II cells: relative error (colours: t1 column)", fontsize=9)
    ax_err.legend(fontsize=7.5)
    ax_err.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def table3_figure(path: Path, t3: dict[str, list[dict[str, Any]]]) -> None:
    """Per Table III row, the paper's dphi10 range (black bar) and ours (coloured bars) per formulation."""
    rows = next(iter(t3.values()))
    fig, ax = plt.subplots(figsize=(9.5, 0.42 * len(rows) + 1.6))
    forms = list(t3)
    for i, row in enumerate(rows):
        lo, hi = row["paper"]
        ax.plot([lo, hi], [i, i], color="k", lw=5, solid_capstyle="butt", zorder=3)
        for k, f in enumerate(forms):
            y = i + 0.22 * (k + 1)
            for a, b in t3[f][i]["ours"]:
                ax.plot([a, b], [y, y], color=FORM_COLOR.get(f, "0.5"), lw=3, solid_capstyle="butt")
            if not t3[f][i]["ours"]:
                ax.plot([lo], [y], "x", color=FORM_COLOR.get(f, "0.5"), ms=5)
    ax.set_yticks(range(len(rows)), [f"Td {r['Td']}, te {r['te']}, s {r['s']}, phi10 {r['phi10_deg']} deg" for r in rows], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("dphi10 range meeting Eq. 10 [rad/s]")
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color="k", lw=5, label="paper, Table III")]
    handles += [Line2D([], [], color=FORM_COLOR.get(f, "0.5"), lw=3, label=f"ours, {f} (x: none)") for f in forms]
    ax.legend(handles=handles, fontsize=8, loc="upper left")  # the top left is free of bars
    ax.grid(alpha=0.3, axis="x")
    ax.set_title("Table III: the paper's dphi10 ranges vs ours (mu_s = 0.6)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
