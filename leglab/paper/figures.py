"""The paper's Figs. 2 and 4-7 redrawn for both formulations (matplotlib, Agg backend, PNG).

Line style tells the formulation (solid: printed, dashed: consistent); colour tells the varied
initial state (viridis, increasing along the colour map like the paper's arrows).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from leglab.stance import deflection  # noqa: E402

STYLE = {"printed": "-", "consistent": "--"}
DPI = 110


def fig2(path: Path, Td: float, te: float, phi_m_deg: float, s_values: Sequence[float], s_marked: dict[str, float]) -> None:
    """Fig. 2: the deflection phi(t) of Eq. 9 for several s (same for both formulations)."""
    t = np.linspace(0.0, te, 400)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(s_values)))
    for s, c in zip(s_values, colors):
        phi = np.rad2deg(deflection.deflection(t, np.deg2rad(phi_m_deg), Td, s))
        tag = [name for name, v in s_marked.items() if abs(v - s) < 1e-9]
        ax.plot(t, phi, color=c, lw=2.2 if tag else 1.4, label=f"s = {s:.3f}" + (f" ({', '.join(tag)})" if tag else ""))
    ax.axhline(0, color="k", lw=0.6)
    ax.axvline(Td, color="0.5", ls=":", lw=1, label=f"Td = {Td} s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("ankle deflection phi [deg]")
    ax.set_title(f"Fig. 2: deflection phi(t) of Eq. 9, Td = {Td} s, te = {te} s, phi_m = {phi_m_deg:g} deg")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def _legend(fig, labels, colors, var_name):
    handles = [Line2D([], [], color=c, lw=2) for c in colors]
    handles += [Line2D([], [], color="k", ls=STYLE[f]) for f in STYLE]
    names = [f"{var_name} = {lab}" for lab in labels] + [f"{f} formulation" for f in STYLE]
    fig.legend(handles, names, loc="lower center", ncol=min(len(names), 5), fontsize=8, frameon=False)


def _plans(cases: dict[str, list], colors):
    """(stance, line style, colour) of every plan that exists: style per formulation, colour per case."""
    for form, stances in cases.items():
        for st, c in zip(stances, colors):
            if st is not None:
                yield st, STYLE[form], c


def fig_cases(path_dyn: Path, path_drive: Path, cases: dict[str, list], labels: Sequence[str], var_name: str,
              title_dyn: str, title_drive: str, mu_s: float, paper_k_range: tuple[float, float] | None = None,
              paper_amplitude_deg: float | None = None, paper_normal: Sequence[str] = ()) -> None:
    """Figs. 4/6 (kinematics, body motion, GRF) and 5/7 (torques, power, k) for a set of plans.

    ``cases[formulation]`` is a list of Stance (or None where the plan failed), one per label.
    The paper's own numbers are drawn in the same axes: ``paper_k_range`` [N/m] (Sec. 4.3, a
    band in the k panel), ``paper_amplitude_deg`` (Sec. 4.1, +- lines in the phi panel) and
    ``paper_normal`` (the labels the paper calls normal motion, marked in the legend).
    """
    labels = [f"{lab} (paper: normal)" if lab in paper_normal else lab for lab in labels]
    colors = plt.cm.viridis(np.linspace(0, 0.92, len(labels)))
    fig, axes = plt.subplots(2, 4, figsize=(17, 8.5))
    ax = axes.ravel()
    for st, ls, c in _plans(cases, colors):
        t = st.t
        ax[0].plot(t, np.rad2deg(st.q[0]), ls=ls, color=c)
        ax[1].plot(t, np.rad2deg(st.q[2]), ls=ls, color=c)
        ax[2].plot(st.x, st.z, ls=ls, color=c)
        ax[3].plot(t, st.dx, ls=ls, color=c)
        ax[4].plot(t, st.dz, ls=ls, color=c)
        ax[5].plot(t, st.Ff, ls=ls, color=c)
        ax[6].plot(t, st.Fn, ls=ls, color=c)
        with np.errstate(all="ignore"):
            ratio = np.where(st.Fn > 0, st.Ff / st.Fn, np.nan)
        ax[7].plot(t, ratio, ls=ls, color=c)
    st0 = next(s for ss in cases.values() for s in ss if s is not None)
    ax[0].plot(st0.t, np.rad2deg(st0.q[1]), color="r", lw=1, ls=":", label="phi2 (Eq. 11, input)")
    ax[0].legend(fontsize=8)
    for a in (ax[7],):
        a.axhline(mu_s, color="r", lw=0.8, ls=":")
        a.axhline(-mu_s, color="r", lw=0.8, ls=":")
        a.set_ylim(-1.5, 1.5)
    for a in (ax[3], ax[4], ax[6]):
        a.axhline(0, color="k", lw=0.5)
    titles = [("(a) thigh angle phi1", "t [s]", "phi1 [deg]"), ("(a') foot angle phi3 = phi1 + phi", "t [s]", "phi3 [deg]"),
              ("(b) body (hip) trajectory", "x [m]", "z [m]"), ("(c) horizontal velocity", "t [s]", "dx/dt [m/s]"),
              ("(d) vertical velocity", "t [s]", "dz/dt [m/s]"), ("(e) horizontal GRF Ff", "t [s]", "Ff [N]"),
              ("(f) vertical GRF Fn", "t [s]", "Fn [N]"), (f"(g) Ff/Fn (dotted: +-mu_s = {mu_s})", "t [s]", "Ff/Fn [-]")]
    for a, (ti, xl, yl) in zip(ax, titles):
        a.set_title(ti, fontsize=10)
        a.set_xlabel(xl)
        a.set_ylabel(yl)
        a.grid(alpha=0.3)
    fig.suptitle(title_dyn)
    _legend(fig, labels, colors, var_name)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    fig.savefig(path_dyn, dpi=DPI)
    plt.close(fig)

    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    ax = axes.ravel()
    for st, ls, c in _plans(cases, colors):
        t = st.t
        ax[0].plot(t, st.tau1, ls=ls, color=c)
        ax[1].plot(t, st.tau2, ls=ls, color=c)
        ax[2].plot(t, st.k / 1e3, ls=ls, color=c)
        ax[3].plot(t, st.tau1 * st.qd[0], ls=ls, color=c)
        ax[4].plot(t, st.tau2 * st.qd[1], ls=ls, color=c)
        ax[5].plot(t, np.rad2deg(st.phi), ls=ls, color=c)
    titles = [("(a) motor 1 torque tau1", "t [s]", "tau1 [N m]"), ("(a) motor 2 torque tau2", "t [s]", "tau2 [N m]"),
              ("(c) variable stiffness k (own fitted l30)", "t [s]", "k [kN/m]"),
              ("(b) motor 1 power tau1 dphi1", "t [s]", "P1 [W]"), ("(b) motor 2 power tau2 dphi2", "t [s]", "P2 [W]"),
              ("ankle deflection phi (Eq. 9, same for all)", "t [s]", "phi [deg]")]
    for a, (ti, xl, yl) in zip(ax, titles):
        a.set_title(ti, fontsize=10)
        a.set_xlabel(xl)
        a.set_ylabel(yl)
        a.grid(alpha=0.3)
        a.axhline(0, color="k", lw=0.5)
    if paper_k_range is not None:
        lo, hi = paper_k_range
        ax[2].axhspan(lo / 1e3, hi / 1e3, color="0.8", zorder=0, label=f"paper Sec. 4.3: {lo / 1e3:.2f}-{hi / 1e3:.2f} kN/m")
        ax[2].legend(fontsize=8, loc="best")
    if paper_amplitude_deg is not None:
        for sign in (1, -1):
            ax[5].axhline(sign * paper_amplitude_deg, color="k", ls=":", lw=1.2,
                          label=f"paper Sec. 4.1: amplitude {paper_amplitude_deg} deg" if sign > 0 else None)
        ax[5].legend(fontsize=8, loc="best")
    fig.suptitle(title_drive)
    _legend(fig, labels, colors, var_name)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    fig.savefig(path_drive, dpi=DPI)
    plt.close(fig)
