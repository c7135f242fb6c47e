"""Measure MuJoCo's replay error against timestep, integrator, gains and contact settings.

Every row replays the default consistent plan (or the one given by ``--set``) forward in MuJoCo
and compares with the plan: deflection phi [deg], Ff and Fn [% body weight], tau1 and tau2
[% of their peak], four-bar loop closure [m], toe drift [m]. A diverged run is a row too. The
numbers in models/README.md come from

    .venv/bin/python -m validate.studies.timestep > artifacts/timestep_study.md
"""

from __future__ import annotations

import argparse
import itertools
import sys
from typing import Any, Iterable

import numpy as np

from leglab.cli import guarded, plain, run_process
from leglab.errors import SimulationError
from leglab.model.params import Params, load_params
from leglab.stance.planner import plan_stance
from validate.judge.tolerances import CONTACT_SETTLE_TIME
from validate.mujoco import replay


def errors(p: Params, ground: str = "pinned", reference: dict[str, np.ndarray] | None = None,
           after: float = 0.0) -> dict[str, Any]:
    """Max errors of one forward replay vs the plan (or vs ``reference``, e.g. the pinned run)."""
    stance = plan_stance(p, t_eval=replay.sim_times(p))
    try:
        f = replay.forward_replay(p, stance, ground)
    except SimulationError as exc:
        return {"status": f"diverged: {exc}"}
    ref = reference if reference is not None else stance.columns()
    bw = p.body_weight
    m = stance.t >= after
    err = lambda name: np.abs(f[name] - ref[name])[m].max()  # noqa: E731
    drift = np.hypot(f["toe_dx"] - ref.get("toe_dx", 0.0), f["toe_dz"] - ref.get("toe_dz", 0.0))
    return {
        "status": "ok",
        "phi_deg": np.rad2deg(err("phi")),
        "Ff_bw": 100 * err("Ff") / bw,
        "Fn_bw": 100 * err("Fn") / bw,
        "tau1_pk": 100 * err("tau1") / np.abs(ref["tau1"]).max(),
        "tau2_pk": 100 * err("tau2") / np.abs(ref["tau2"]).max(),
        "loop_m": f["loop_closure"].max(),
        "toe_m": drift[m].max(),
        "no_contact_steps": int((f["contact"][m] == 0).sum()),
        "run": f,
    }


_COLS = (("phi_deg", "phi [deg]", ".4f"), ("Ff_bw", "Ff [%BW]", ".3f"), ("Fn_bw", "Fn [%BW]", ".3f"),
         ("tau1_pk", "tau1 [%pk]", ".3f"), ("tau2_pk", "tau2 [%pk]", ".3f"), ("loop_m", "loop [m]", ".1e"),
         ("toe_m", "toe [m]", ".1e"))


def table(title: str, keys: Iterable[str], rows: list[tuple[tuple, dict[str, Any]]], extra: str = "") -> str:
    """A markdown table: one row per setting."""
    keys = list(keys)
    cols = list(_COLS) + ([("no_contact_steps", "steps w/o contact", "d")] if extra == "contact" else [])
    head = "| " + " | ".join(keys + [c[1] for c in cols]) + " |"
    out = [f"### {title}", "", head, "|" + "---|" * (len(keys) + len(cols))]
    for setting, e in rows:
        cells = [str(v) for v in setting]
        if e["status"] != "ok":
            cells += [e["status"][:60]] + [""] * (len(cols) - 1)
        else:
            cells += [format(e[c], f) for c, _, f in cols]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def sweep(base: list[str], grid: dict[str, list], ground: str = "pinned", vs_pinned: bool = False,
          after: float = 0.0) -> list[tuple[tuple, dict[str, Any]]]:
    """errors() for every combination of ``grid`` ({"sim.timestep": [...], ...}) over ``base``."""
    rows = []
    for values in itertools.product(*grid.values()):
        sets = base + [f"{k}={v!r}".replace("'", '"') for k, v in zip(grid, values)]
        p = load_params(sets=sets)
        ref = None
        if vs_pinned:
            pinned = errors(p, "pinned")
            ref = pinned.get("run")
        rows.append((values, errors(p, ground, ref, after)))
        print(".", end="", file=sys.stderr, flush=True)
    return rows


def link_effect(base: list[str]) -> str:
    """What the four-bar links' mass and armature add to MuJoCo's inverse-replay torques."""
    lines = ["### Four-bar link mass and armature (inverse replay, vs the plan)", "",
             "| link_mass [kg] | link_armature [kg m^2] | tau1 [%pk] | tau2 [%pk] | Ff [%BW] | Fn [%BW] |",
             "|---|---|---|---|---|---|"]
    for mass, arm in ((0.0, 0.0), (1e-3, 0.0), (1e-3, 1e-6), (1e-3, 1e-5), (1e-3, 1e-4), (1e-3, 1e-3), (1e-2, 1e-4)):
        p = load_params(sets=base + [f"sim.link_mass={mass}", f"sim.link_armature={arm}"])
        stance = plan_stance(p)
        inv = replay.inverse_replay(p, stance)
        bw = p.body_weight
        rel = lambda n: 100 * np.abs(inv[n] - getattr(stance, n)).max() / np.abs(getattr(stance, n)).max()  # noqa: E731
        absbw = lambda n: 100 * np.abs(inv[n] - getattr(stance, n)).max() / bw  # noqa: E731
        lines.append(f"| {mass} | {arm} | {rel('tau1'):.2e} | {rel('tau2'):.2e} | {absbw('Ff'):.2e} | {absbw('Fn'):.2e} |")
    return "\n".join(lines) + "\n"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate.studies.timestep", description=plain(__doc__.split("\n")[0]))
    parser.add_argument("--set", action="append", default=[], metavar="section.key=value",
                        help="override one parameter of the replayed plan (repeatable); a table's own settings win")
    parser.add_argument("--quick", action="store_true", help="fewer rows")
    return parser


def main(argv: list[str] | None = None) -> int:
    return guarded(_run, build_parser().parse_args(argv))


def _run(args: argparse.Namespace) -> int:
    base = args.set
    load_params(sets=base)  # bad input before the first replay
    dts = [1e-3, 5e-4, 2.5e-4, 1.25e-4] if args.quick else [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5]
    out = ["# MuJoCo replay error vs settings", "",
           f"Command: `python -m validate.studies.timestep {' '.join('--set ' + s for s in base)}`".rstrip(), "",
           "Forward replay of the default consistent plan, toe pinned unless said otherwise; max over the",
           "stance of |MuJoCo - plan|. Defaults: see leglab/model/defaults.py [sim].", ""]
    grid = {"sim.integrator": ["Euler", "implicitfast", "implicit", "RK4"], "sim.timestep": dts}
    out.append(table("Integrator and timestep (pinned, four-bar with links)", ["integrator", "timestep [s]"],
                     sweep(base, grid)))
    grid = {"sim.timestep": dts}
    out.append(table("Timestep, four-bar left out (sim.link_mass = 0)", ["timestep [s]"],
                     sweep(base + ["sim.link_mass=0"], grid)))
    grid = {"sim.kp": [5e3, 2e4, 5e4], "sim.kv": [5.0, 20.0, 50.0, 200.0]}
    out.append(table("Servo gains (Euler, 2.5e-4 s)", ["kp [N m/rad]", "kv [N m s/rad]"], sweep(base, grid)))
    grid = {"sim.eq_solref": [5e-4, 1e-3, 2e-3], "sim.link_armature": [1e-6, 1e-5, 1e-4]}
    out.append(table("Equality time constant and link armature", ["eq_solref [s]", "link_armature"],
                     sweep(base, grid)))
    out.append(link_effect(base))
    grid = {"sim.timestep": [2.5e-4, 1e-4], "sim.contact_solref": [5e-4, 2e-3], "sim.contact_solimp": [0.99, 0.9999]}
    out.append(table("Frictional contact, mu_s = 1 (plan inside the friction cone), vs the pinned run after 10 ms",
                     ["timestep [s]", "contact_solref [s]", "contact_solimp"],
                     sweep(base + ["plan.mu_s=1.0"], grid, "contact", vs_pinned=True, after=CONTACT_SETTLE_TIME), "contact"))
    grid = {"sim.toe_radius": [2e-3, 1e-3, 5e-4, 2e-4]}
    out.append(table("Stock geom contact vs toe radius (the sphere rolls), mu_s = 1, vs pinned after 10 ms",
                     ["toe_radius [m]"], sweep(base + ["plan.mu_s=1.0", "sim.contact_model=geom"], grid, "contact", vs_pinned=True,
                                               after=CONTACT_SETTLE_TIME), "contact"))
    grid = {"plan.mu_s": [0.6, 0.8, 1.0]}
    out.append(table("Frictional contact vs mu_s (default plan needs |Ff|/Fn up to 0.74), vs pinned after 10 ms",
                     ["mu_s"], sweep(base, grid, "contact", vs_pinned=True, after=CONTACT_SETTLE_TIME), "contact"))
    print(file=sys.stderr)
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    run_process(main)
