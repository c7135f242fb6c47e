"""How far a plan's passive ankle is from the plan, and MuJoCo from the plan's physics, per spring law.

``python -m validate.studies.passive_ankle [--set KEY=VALUE]...``

The forward replay with the toe pinned compares MuJoCo with the plan. The plan sets k(t) from a first-order
expansion of row 3 in the deflection (leglab.stance.planner), so a truly passive ankle does not follow the
planned phi(t) exactly; the thigh motor then carries the spring's reaction to the phi that happens. This study
separates the two: leglab's own physics of the plan (the analytic contact reference, the toe held by
friction mu 5 so that it sticks, the engines' servo law) against the plan, and MuJoCo against that reference.
Each row is one spring law; errors are max |difference| over the stance, torques relative to the plan's peak,
phi in rad. MuJoCo's numbers come from MuJoCo's replay; the reference's from leglab.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from leglab.cli import add_config_args, guarded
from leglab.contact import reference
from leglab.errors import SimulationError
from leglab.model.params import Params, load_params
from leglab.stance.planner import plan_stance
from validate.mujoco.replay import forward_replay
from validate.run import time_grid

LAWS = ("torsional", "linear")
SIGNALS = ("tau1", "tau2", "phi")


def measure(p: Params) -> dict[str, dict[str, float]]:
    """{signal: {mujoco_vs_plan, reference_vs_plan, mujoco_vs_reference}} for one parameter set."""
    stance = plan_stance(p, t_eval=time_grid(p))
    held = p.replace(plan={"mu_s": 5.0, "mu_k": 5.0})  # the toe sticks: the pinned chain with a passive ankle
    ref = reference.simulate(held, stance, servo=(p.sim.kp, p.sim.kv))
    if np.abs(ref.toe_x).max() > 0.0:
        raise SimulationError(f"the held toe slid {np.abs(ref.toe_x).max():.3g} m: the reference is not the pinned chain")
    mj = forward_replay(p, stance, ground="pinned", feedforward=True)
    out = {}
    for name in SIGNALS:
        plan, r, m = getattr(stance, name), getattr(ref, name), np.asarray(mj[name])
        scale = float(np.abs(plan).max()) if name != "phi" else 1.0
        out[name] = {"mujoco_vs_plan": float(np.abs(m - plan).max() / scale),
                     "reference_vs_plan": float(np.abs(r - plan).max() / scale),
                     "mujoco_vs_reference": float(np.abs(m - r).max() / scale)}
    return out


def _run(args: argparse.Namespace) -> int:
    print("| spring law | signal | MuJoCo vs plan | leglab's passive ankle vs plan | MuJoCo vs leglab's passive ankle |")
    print("|---|---|---|---|---|")
    for law in LAWS:
        p = load_params(args.config, [*args.sets, f"spring.law={law}"])
        for name, row in measure(p).items():
            unit = "rad" if name == "phi" else "of peak"
            cells = " | ".join(f"{v:.3g}" if name == "phi" else f"{100 * v:.2f} %" for v in row.values())
            print(f"| {law} | {name} ({unit}) | {cells} |")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m validate.studies.passive_ankle",
                                     description=__doc__.splitlines()[0])
    add_config_args(parser)
    return guarded(_run, parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
