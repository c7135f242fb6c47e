"""The named gait's orbit in the engines' physics: leglab's stride map with their servo law, its fixed point and stability.

:func:`leglab.stride.servo_gait.solve` on the named gait (the swing time freed, the landing held at the period's
end), then the map iterated from that orbit and from it moved along dF/dz's leading eigenvector
(:func:`leglab.stride.servo_gait.iterate`, :func:`leglab.stride.servo_gait.perturbed`): how fast a state near it
leaves it; then MuJoCo and Drake, open loop, from the touch-down before the orbit's impact (the landing study's
start, :func:`validate.studies.landing.engine_row`; that study is what ties this map to their landings). The
numbers in the README come from

    python -m validate.studies.servo_gait
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from leglab.cli import add_config_args, guarded, plain, run_process
from leglab.errors import ConfigError
from leglab.model.defaults import GAITS
from leglab.model.params import Params, load_params, to_toml
from leglab.outputs import check_out_dir, staged_output, write_json
from leglab.stance.planner import Stance, plan_stance
from leglab.stride import control, gait, servo_gait, servo_plant
from leglab.stride.stride import REFERENCE_SAMPLES
from validate.out_dirs import default_out
from validate.output.figure_style import new_figure, save
from validate.stride.periods import per_period
from validate.studies import landing

COMMAND = "validate.studies.servo_gait"
DEFAULT_STRIDES = 10
MAX_STRIDES = 100
MAX_BUDGET = 2000  # least_squares' evaluations: about an hour here


def engines_from_orbit(p: Params, stance: Stance, g: servo_gait.ServoGait, u_star: np.ndarray,
                       n: int) -> dict[str, dict[str, Any]]:
    """MuJoCo and Drake from the orbit's touch-down before its impact (the state leglab's servo-law stride from
    the orbit's z lands in, at the end of the map's first stride), open loop for n strides, the map's strides 2 ..
    n + 1: each one's per-stride rows (per_period) and note."""
    servo = (p.sim.kp, p.sim.kv)
    u = servo_gait.inputs(u_star, g.swing_s)
    ref = control.reference(p, stance, u)
    pre = servo_gait.landing(p, stance, g.z, u, servo)
    out = {}
    for engine in ("mujoco", "drake"):
        r = landing.engine_row(engine, control.input_params(p, u), ref, pre, n)
        out[engine] = {"strides": per_period(r["series"], ref.period, n), "note": r["note"]}
    return out


def figure(path: Path, rows: list[dict[str, float]], moved: list[dict[str, float]]) -> None:
    """servo_gait.png: the deviation from the orbit over the strides iterated from it and from the moved start (log)."""
    fig = new_figure(5.5, 3.4)
    ax = fig.subplots()
    for label, rr in (("from the orbit", rows), (f"moved by {servo_gait.PERTURBATION:g}", moved)):
        ax.semilogy([r["stride"] for r in rr], [max(r["deviation"], 1e-12) for r in rr], "o-", label=label)
    ax.legend()
    ax.set(xlabel="stride", ylabel="max |z_k - z*| / scale", title="the servo law's map iterated from its orbit")
    save(fig, path)


def _run(args: argparse.Namespace) -> int:
    if not 1 <= args.strides <= MAX_STRIDES:
        raise ConfigError(f"--strides = {args.strides}: out of range; allowed: an integer 1 .. {MAX_STRIDES}")
    if not 1 <= args.budget <= MAX_BUDGET:
        raise ConfigError(f"--budget = {args.budget}: out of range; allowed: an integer 1 .. {MAX_BUDGET} (least_squares' "
                          "evaluations, a stride of ~1.5 s each)")
    overrides, swing, _ = GAITS[args.gait]
    base = load_params(args.config, args.sets, base=overrides)
    out = args.out if args.out is not None else default_out("servo_gait")
    check_out_dir(out, COMMAND, args.overwrite)  # the folder as given (an empty name is refused as itself)
    out = Path(out)
    t0 = time.perf_counter()
    theta = np.array([base.plan.phi0_deg, base.plan.dphi0, swing])
    p, sw = gait.design_params(base, theta)
    stance = plan_stance(p, t_eval=np.linspace(0.0, p.plan.te, REFERENCE_SAMPLES))
    x_star = np.array([0.0, np.deg2rad(theta[0]), theta[1]])
    u_star = np.array([1.0, sw, p.stride.retract_deg])
    servo = (p.sim.kp, p.sim.kv)
    print(f"solving the servo law's orbit (budget {args.budget} strides, ~1.5 s each, and the Jacobians')", file=sys.stderr)
    g = servo_gait.solve(p, stance, x_star, u_star, servo, args.budget)
    rows, note = servo_gait.iterate(p, stance, g, u_star, servo, args.strides)
    start = servo_gait.perturbed(g)
    moved, moved_note = servo_gait.iterate(p, stance, g, u_star, servo, args.strides, start)
    print(f"MuJoCo and Drake from the orbit's landing, {args.strides} strides", file=sys.stderr)
    engines = engines_from_orbit(p, stance, g, u_star, args.strides - 1) if args.strides > 1 else {}
    growth = [b["deviation"] / a["deviation"] for a, b in itertools.pairwise(moved) if a["deviation"] > 0]
    res: dict[str, Any] = {
        "command": "python -m validate.studies.servo_gait" + "".join(f" --set {s}" for s in args.sets)
                   + (f" --budget {args.budget}" if args.budget != servo_gait.DEFAULT_BUDGET else ""),
        "gait": args.gait, "servo": {"kp": servo[0], "kv": servo[1], "motor_torque_max": p.leg.motor_torque_max},
        "state": list(control.READING), "z": g.z.tolist(), "swing_s": g.swing_s, "gait_swing_s": sw,
        "residual": g.residual, "apex": {"apex_z_m": float(g.apex[0]), "apex_dx_mps": float(g.apex[1])},
        "eigenvalues": [[e.real, e.imag] for e in g.eigenvalues], "stable": g.stable,
        "largest_eigenvalue_abs": max(abs(e) for e in g.eigenvalues), "nfev": g.nfev, "message": g.message,
        "iterated": rows, "iterated_note": note,
        "perturbation": servo_gait.PERTURBATION, "perturbed_start": start.tolist(), "perturbed": moved,
        "perturbed_note": moved_note,
        "engines": engines, "engines_start": "the touch-down that ends the map's first stride: an engine's stride k is "
                                             "the map's stride k + 1 (engines_vs_map_pct compares them)",
        "engines_vs_map_pct": {e: [{k: 100 * (r[k] - m[k]) / abs(m[k]) for k in ("apex_z_m", "apex_dx_mps")}
                                   for r, m in zip(v["strides"], rows[1:])] for e, v in engines.items()},
        "growth_per_stride_median": float(np.median(growth)) if growth else None,  # of the perturbed start's deviation
        "units": "SI: s, rad, rad/s, m, m/s; deviation and residual: max over z of |difference| / STATE_SCALE "
                 f"({', '.join(f'{s:g}' for s in servo_plant.STATE_SCALE)})"}
    md = ["# The named gait's orbit with the engines' servo law", "",
          (f"Command: `{res['command']}` ({time.perf_counter() - t0:.0f} s). Swing {g.swing_s:.5f} s (the gait's "
          f"{sw:.5f} s), residual {g.residual:.3g}, apex {g.apex[0]:.5f} m, speed {g.apex[1]:.5f} m/s; largest "
          f"|eigenvalue| {res['largest_eigenvalue_abs']:.3g} ({'stable' if g.stable else 'unstable'})."), "",
          ("| stride | leglab: deviation | apex [m] | speed [m/s] | from the orbit moved by "
          f"{servo_gait.PERTURBATION:g}: deviation | speed [m/s] | MuJoCo: apex, speed vs leglab [%] | Drake: the same |"),
          "|---|---|---|---|---|---|---|---|"]
    vs = res["engines_vs_map_pct"]

    def cell(e: str, i: int) -> str:  # the engines start at the landing that ends the map's first stride
        return f"{vs[e][i - 1]['apex_z_m']:+.3f}, {vs[e][i - 1]['apex_dx_mps']:+.2f}" if 0 < i <= len(vs.get(e, [])) else "-"
    def moved_cell(i: int) -> str:
        return f"{moved[i]['deviation']:.3g} | {moved[i]['apex_dx_mps']:.5f}" if i < len(moved) else "- | -"
    md += [f"| {r['stride']} | {r['deviation']:.3g} | {r['apex_z_m']:.5f} | {r['apex_dx_mps']:.5f} | {moved_cell(i)} "
           f"| {cell('mujoco', i)} | {cell('drake', i)} |" for i, r in enumerate(rows)]
    md += ["", ("Once the map's deviation is of order 1 the routes' strides are no longer the same strides (a late landing "
           "moves a flight into the next period's window), so the later rows compare different motions.")]
    md += [f"{e}: {v['note']}" for e, v in engines.items() if v["note"]]
    md += [f"from the moved start: {moved_note}"] if moved_note else []
    if note:
        md += ["", note]
    with staged_output(out, COMMAND, args.overwrite) as stage:
        write_json(stage / "servo_gait.json", res)
        (stage / "servo_gait.md").write_text("\n".join(md) + "\n")
        (stage / "config.toml").write_text(to_toml(p))
        figure(stage / "servo_gait.png", rows, moved)
    print("\n".join(md))
    print(f"wrote {out}/servo_gait.json, servo_gait.md, servo_gait.png, config.toml", file=sys.stderr)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate.studies.servo_gait", description=plain(__doc__.split("\n")[0]))
    add_config_args(parser)
    parser.add_argument("--gait", choices=sorted(GAITS), default="periodic", help="the named gait (default periodic)")
    parser.add_argument("--budget", type=int, default=servo_gait.DEFAULT_BUDGET,
                        help=f"least_squares' evaluations (default {servo_gait.DEFAULT_BUDGET})")
    parser.add_argument("--strides", type=int, default=DEFAULT_STRIDES,
                        help=f"strides the map is iterated from the orbit, 1 .. {MAX_STRIDES} (default {DEFAULT_STRIDES})")
    parser.add_argument("--out", metavar="DIR", help="output folder (default artifacts/servo_gait-<UTC>)")
    parser.add_argument("--overwrite", action="store_true", help="replace the contents of a non-empty --out")
    return parser


def main(argv: list[str] | None = None) -> int:
    return guarded(_run, build_parser().parse_args(argv))


if __name__ == "__main__":
    run_process(main)
