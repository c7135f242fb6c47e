"""The computation of ``python -m validate spring``: the named gait's energies a stride, then fixed-spring
gaits at its speed for each stiffness of a grid (:mod:`leglab.stride.spring`), continued outward from the
grid value nearest the gait's mean k on both sides (two processes: the numbers do not depend on the
worker count); spring.json, spring.md, spring_energy.png, config.toml and timing.json.
"""

from __future__ import annotations

import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from leglab.model.params import Params, load_params, to_toml
from leglab.outputs import staged_output, write_json
from leglab.stride import family, gait, spring
from leglab.stride.stride import Reference

ALONG = "plan.Td"  # the stance axis that holds the speed (the family's)
# more rounds for a solve ending within family.NEAR_TOL of the tolerance (measured: 16 kN/m from the 14 kN/m
# gait stopped at 1.16e-6 against 1e-6 after the family's two rounds)
RETRIES = 2


def _side(args) -> list[dict[str, Any]]:
    """One side of the grid, in order, each solve from the last one that came near (a residual within
    family.NEAR_TOL of the tolerance); a solve that ends farther off ends the side."""
    raw, z0, speed, ks = args
    p = load_params(None, [], base=raw)  # Params travels as its dict (a Section does not pickle)
    out, z = [], np.asarray(z0, float)
    for k in ks:
        zk, res = family.solve_point(p, ALONG, z, speed, spring.fixed_spring_stride(k))
        for _ in range(RETRIES):  # a solve that stopped near the tolerance goes on from where it stopped
            if not gait.RESIDUAL_TOL <= res < family.NEAR_TOL * gait.RESIDUAL_TOL:
                break
            zk, res = family.solve_point(p, ALONG, zk, speed, spring.fixed_spring_stride(k))
        # residual: the five equations' (the map's four and the speed's), as leglab.stride.family's points
        entry: dict[str, Any] = {"k_N_per_m": k, "residual": res, "periodic": res < gait.RESIDUAL_TOL,
                                 "design": dict(zip(("phi0_deg", "dphi0_radps", "swing_s", ALONG), map(float, zk)))}
        if res >= family.NEAR_TOL * gait.RESIDUAL_TOL:
            entry["note"] = f"no fixed-spring gait at {k:g} N/m from the previous one (residual {res:.3g}): this side stops"
            out.append(entry)
            break
        if not entry["periodic"]:
            entry["note"] = (f"no fixed point at {k:g} N/m: the solve stops at residual {res:.3g} (tolerance "
                             f"{gait.RESIDUAL_TOL:g}); the next stiffness starts from it")
        pz = family.params_at(p, ALONG, zk)
        _, ref = spring.fixed_spring_stride(k)(pz, zk)
        entry.update(spring.energies(pz, ref, zk))
        out.append(entry)
        z = zk
    return out


def run(p: Params, swing: float, ks: list[float], workers: int, out: Path, overwrite: bool, command: str) -> dict[str, Any]:
    start = time.perf_counter()
    z0 = np.array([p.plan.phi0_deg, p.plan.dphi0, swing, p.plan.Td])
    pd = family.params_at(p, ALONG, z0)
    variable = spring.energies(pd, Reference(pd, swing), z0)
    mean_k = 0.5 * sum(variable["k_range_N_per_m"])
    ks = sorted(ks)
    first = int(np.argmin([abs(k - mean_k) for k in ks]))
    sides = [ks[first:], ks[:first][::-1]]
    jobs = [(pd.to_dict(), z0, variable["speed_mps"], side) for side in sides if side]
    if workers:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
            results = list(pool.map(_side, jobs))
    else:
        results = [_side(j) for j in jobs]
    fixed = sorted((e for r in results for e in r), key=lambda e: e["k_N_per_m"])
    found = [e for e in fixed if e["periodic"]]
    best = min(found, key=lambda e: e["cost_of_transport"]) if found else None
    inside = [e for e in found if p.spring.k_min <= e["k_N_per_m"] <= p.spring.k_max]
    doc = {"schema": 1, "command": command, "speed_mps": variable["speed_mps"], "along": ALONG,
           "variable": variable, "fixed": fixed, "best_fixed": best,
           "best_fixed_in_spring_range": min(inside, key=lambda e: e["cost_of_transport"]) if inside else None,
           "spring_range_N_per_m": [p.spring.k_min, p.spring.k_max], "parameters": pd.to_dict(),
           "units": "SI: J, N/m, m, m/s, s; cost_of_transport = motors' positive work / (m_tot g distance)"}
    with staged_output(out, "validate spring", overwrite) as stage:
        write_json(stage / "spring.json", doc)
        write_json(stage / "timing.json", {"elapsed_s": time.perf_counter() - start})
        (stage / "config.toml").write_text(to_toml(pd))
        (stage / "spring.md").write_text(report(doc))
        figure(stage / "spring_energy.png", doc)
    return doc


def report(doc: dict[str, Any]) -> str:
    v = doc["variable"]
    lines = [f"# validate spring: the gait's k(t) against fixed springs at {doc['speed_mps']:.4f} m/s", "",
             f"Command: `{doc['command']}`", "",
             "| spring | k [kN/m] | cost of transport | motors' W+ [J] | spring returned [J] | stored [J] | device [J] | residual |",
             "|---|---|---|---|---|---|---|---|",
             (f"| variable k(t) | {v['k_range_N_per_m'][0] / 1e3:.2f}-{v['k_range_N_per_m'][1] / 1e3:.2f} | "
              f"{v['cost_of_transport']:.4f} | {v['motor_positive_work_J']:.4f} | {v['spring_returned_J']:.4f} | "
              f"{v['spring_stored_J']:.4f} | {v['device_work_J']:.4f} | {v['map_residual']:.2g} |")]
    for e in doc["fixed"]:
        if e["periodic"]:
            lines.append(f"| fixed | {e['k_N_per_m'] / 1e3:.2f} | {e['cost_of_transport']:.4f} | {e['motor_positive_work_J']:.4f} | "
                         f"{e['spring_returned_J']:.4f} | {e['spring_stored_J']:.4f} | {e['device_work_J']:.2g} | {e['residual']:.2g} |")
        else:
            lines.append(f"| fixed | {e['k_N_per_m'] / 1e3:.2f} | no gait ({e['note']}) | | | | | {e['residual']:.2g} |")
    b = doc["best_fixed"]
    lines += ["", f"Best fixed spring: {b['k_N_per_m'] / 1e3:.2f} kN/m, cost of transport {b['cost_of_transport']:.4f}." if b
              else "", ""]
    return "\n".join(lines)


def figure(path: Path, doc: dict[str, Any]) -> None:
    found = [e for e in doc["fixed"] if e["periodic"]]
    v = doc["variable"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, key, label in ((axes[0], "cost_of_transport", "cost of transport"),
                           (axes[1], "spring_returned_J", "spring's returned energy a stride [J]")):
        ax.plot([e["k_N_per_m"] / 1e3 for e in found], [e[key] for e in found], "o-", label="fixed spring")
        ax.axhline(v[key], color="C3", label="the gait's variable k(t)")
        ax.axvspan(v["k_range_N_per_m"][0] / 1e3, v["k_range_N_per_m"][1] / 1e3, color="C3", alpha=0.12, label="its k(t) range")
        ax.axvspan(doc["spring_range_N_per_m"][0] / 1e3, doc["spring_range_N_per_m"][1] / 1e3, color="0.6", alpha=0.25,
                   label="the spring's range")
        ax.set_xlabel("k [kN/m]")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"variable vs fixed stiffness at {doc['speed_mps']:.3f} m/s (leglab's map, ideal servos)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
