"""The computation and outputs of ``python -m validate family``: a named gait re-solved as the start,
its continuation to each target speed (:mod:`leglab.stride.family`), and family.json, family.md,
gait_family.png and timing.json written together (staged: all or nothing).

family.json: ``command``, ``along`` (the freed stance axis), ``start`` (the named gait re-solved:
its design z, speed, residual), ``points`` (per target, nearest the start first on each side:
target_mps, periodic, residual, design {phi0_deg, dphi0_radps, swing_s, along's key}, speed_mps,
apex_z_m, eigenvalues [re, im], stable, cost_of_transport, positive_work_J, distance_m, limits
(each limit's {bound, value, margin, binding}), binding), ``path`` (every converged continuation
step, the start's included, by speed: speed_mps, design).
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from leglab.contact import limits
from leglab.errors import ConfigError
from leglab.model.params import Params, load_params
from leglab.outputs import staged_output, write_json
from leglab.stride import family, gait
from validate.gait.run import gait_limits


def start_gait(p: Params, swing_s: float, along: str) -> dict[str, Any]:
    """The named gait re-solved in ``p`` (its stored values are a guess): z, speed, residual.
    ConfigError when it is no fixed point in this parameter set (nothing to continue from)."""
    g = gait.solve(p, (p.plan.phi0_deg, p.plan.dphi0, swing_s))
    if not g.periodic:
        raise ConfigError(f"the start gait: no fixed point in this parameter set (scaled residual {g.residual:.3g} against "
                          f"{gait.RESIDUAL_TOL:g}); allowed: a parameter set whose named gait is a fixed point "
                          "(python -m validate gait re-finds one)")
    section, key = along.split(".")
    z = [g.theta["phi0_deg"], g.theta["dphi0_radps"], g.theta["swing_s"], float(getattr(p, section)[key])]
    return {"z": z, "speed_mps": g.record.apex_dx_mps, "apex_z_m": g.record.apex_z_m, "residual": g.residual,
            "eigenvalues": [[e.real, e.imag] for e in g.eigenvalues], "stable": g.stable}


def _branch(args) -> tuple[list[family.Point], list]:
    """One side's continuation in a worker: Params travels as its dict (a Section does not pickle)."""
    raw, along, z, v, targets, quiet = args
    p = load_params(None, [], base=raw)
    t0 = time.perf_counter()

    def progress(speed: float) -> None:
        if not quiet:
            print(f"family: {speed:.4g} m/s reached ({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)

    path: list = []
    return family.branch(p, along, z, v, targets, progress, path), path


def run(p: Params, swing_s: float, along: str, speeds: list[float], workers: int, out: Path, overwrite: bool,
        command: str, quiet: bool = False) -> dict[str, Any]:
    """The family and its outputs in ``out``; returns family.json's document."""
    start = time.perf_counter()
    st = start_gait(p, swing_s, along)
    v0 = st["speed_mps"]
    family.check_reach(v0, speeds)
    down = sorted((v for v in speeds if v < v0), reverse=True)
    up = sorted(v for v in speeds if v >= v0)
    jobs = [(p.to_dict(), along, st["z"], v0, side, quiet) for side in (down, up) if side]
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
            branches = list(pool.map(_branch, jobs))
    else:
        branches = [_branch(j) for j in jobs]
    points = [_point(p, along, pt) for b, _ in branches for pt in b]
    path = sorted([(v0, st["z"])] + [step for _, steps in branches for step in steps])
    doc = {"schema": 1, "command": command, "along": along, "speeds_mps": speeds, "start": st, "points": points,
           "path": [{"speed_mps": v, "design": dict(zip(("phi0_deg", "dphi0_radps", "swing_s", along), z))} for v, z in path],
           "units": "SI: m, m/s, s, J, N m, rad; angles _deg in degrees; margins relative to the bound; cost of "
                    "transport dimensionless (motors' positive work / (m_tot g distance))"}
    timing = {"elapsed_s": time.perf_counter() - start}
    with staged_output(out, "validate family", overwrite) as stage:
        write_json(stage / "family.json", doc)
        write_json(stage / "timing.json", timing)
        (stage / "family.md").write_text(_report(doc))
        _figure(stage / "gait_family.png", doc)
    return {**doc, **timing}


def _point(p: Params, along: str, pt: family.Point) -> dict[str, Any]:
    """family.json's entry for one point, with the gait's limits' margins when it is a fixed point."""
    d = asdict(pt)
    z = d.pop("z")
    d["design"] = dict(zip(("phi0_deg", "dphi0_radps", "swing_s", along), z))
    d["eigenvalues"] = [[e.real, e.imag] for e in pt.eigenvalues]
    d["limits"] = {}
    if pt.periodic:
        d["limits"] = gait_limits(family.params_at(p, along, z), z[2])
        d["binding"] = d["binding"] + limits.binding(d["limits"])
    return d


def _report(doc: dict[str, Any]) -> str:
    st = doc["start"]
    along = doc["along"]
    lines = ["# Gaits at stated speeds", "", f"Command: `{doc['command']}`", "",
             (f"Start: the named gait re-solved, forward speed {st['speed_mps']:.4g} m/s, {along} = {st['z'][3]:.5g} "
              f"(scaled residual {st['residual']:.2g}). Continued in {along}, the flight's speed held to each target."), "",
             f"| target [m/s] | fixed point | {along} | swing [s] | max abs(eigenvalue) | stable | cost of transport | k [kN/m] | motor torque [N m] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for pt in sorted(doc["points"], key=lambda x: x["target_mps"]):
        eig = max((abs(complex(*e)) for e in pt["eigenvalues"]), default=float("nan"))
        lim = pt["limits"]
        krange = f"{lim['k_min']['value'] / 1e3:.4g}-{lim['k_max']['value'] / 1e3:.4g}" if lim else "-"
        torque = f"{max(lim['torque']['value']):.3g}" if lim else "-"
        if not pt["periodic"]:  # its design is where the failed solve stopped: no gait to describe
            lines.append(f"| {pt['target_mps']:g} | NO | - | - | - | - | - | - | - |")
            continue
        lines.append(f"| {pt['target_mps']:g} | yes | {pt['design'][along]:.5g} | "
                     f"{pt['design']['swing_s']:.4g} | {eig:.3g} | {pt['stable']} | {pt['cost_of_transport']:.3g} | {krange} | {torque} |")
    lines += ["", "What binds:", ""]
    for pt in doc["points"]:
        lines += [f"- {pt['target_mps']:g} m/s: {b}" for b in pt["binding"]]
    return "\n".join(lines) + "\n"


def _figure(path: Path, doc: dict[str, Any]) -> None:
    """gait_family.png: per gait against its speed, the freed axis, the largest eigenvalue modulus,
    the cost of transport, and the k(t) range against the spring's."""
    import matplotlib  # lazy: matplotlib is slow to import

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = sorted((x for x in doc["points"] if x["periodic"]), key=lambda x: x["speed_mps"])
    v = np.array([x["speed_mps"] for x in pts])
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    along = doc["along"]
    st = doc["start"]
    axes[0, 0].plot([x["speed_mps"] for x in doc["path"]], [x["design"][along] for x in doc["path"]], ".-", color="0.6",
                    label="continuation steps")
    axes[0, 0].plot(v, [x["design"][along] for x in pts], "o", color="C0", label="the gaits at the target speeds")
    axes[0, 0].plot([st["speed_mps"]], [st["z"][3]], "k*", ms=12, label="start (named gait)")
    axes[0, 0].set_ylabel(along)
    axes[0, 0].legend(loc="best")
    eig = [max(abs(complex(*e)) for e in x["eigenvalues"]) for x in pts]
    axes[0, 1].plot(v, eig, "o-")
    if st["eigenvalues"]:
        axes[0, 1].plot([st["speed_mps"]], [max(abs(complex(*e)) for e in st["eigenvalues"])], "k*", ms=12)
    axes[0, 1].axhline(1.0, color="k", lw=0.8, ls="--")
    axes[0, 1].set_ylabel("largest |eigenvalue| of dF/dx (< 1 stable)")
    axes[1, 0].plot(v, [x["cost_of_transport"] for x in pts], "o-")
    axes[1, 0].set_ylabel("cost of transport (motors' positive work)")
    if pts:
        lo = [x["limits"]["k_min"]["value"] / 1e3 for x in pts]
        hi = [x["limits"]["k_max"]["value"] / 1e3 for x in pts]
        axes[1, 1].fill_between(v, lo, hi, alpha=0.4, label="the gait's k(t)")
        b = pts[0]["limits"]
        axes[1, 1].axhspan(b["k_min"]["bound"] / 1e3, b["k_max"]["bound"] / 1e3, color="C2", alpha=0.2,
                           label="spring.k_min .. k_max")
        axes[1, 1].legend(loc="best")
    axes[1, 1].set_ylabel("stiffness [kN/m]")
    for ax in axes[1]:
        ax.set_xlabel("forward speed in flight [m/s]")
    missed = [x["target_mps"] for x in doc["points"] if not x["periodic"]]
    fig.suptitle(f"gaits by continuation in {along}" + (f" (no gait at {', '.join(f'{m:g}' for m in missed)} m/s)" if missed else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
