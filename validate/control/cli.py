"""``python -m validate control``: stride-to-stride control of a named gait with the leg's own inputs
(the variable stiffness's scale, the swing time, the swing's knee retraction), designed on leglab's
linearised stride map (LQR), run open loop, with the variable stiffness and with the stiffness held,
under named disturbances, in leglab's map, MuJoCo and Drake, each engine's own measured touch-down
state feeding the controller. Writes control.json, control.md, control_states.png,
control_inputs.png, control.rrd, config.toml and timing.json (nothing when the input is bad).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable

from leglab.cli import plain
from leglab.errors import ConfigError
from leglab.model.defaults import GAITS, SERVO_GAITS
from leglab.model.params import load_params
from leglab.outputs import check_out_dir
from leglab.stride import gait
from leglab.stride.disturbances import CASES, check_names
from validate.control.routes import ALL_ROUTES, ANALYTIC_ROUTES, ROUTES
from validate.out_dirs import default_out

DEFAULT_GAIT = "periodic"
DEFAULT_STRIDES = 50
MAX_STRIDES = 500  # each stride is seconds in each engine, for every case and controller


def _routes(text: str) -> list[str]:
    names = [r for r in text.split(",") if r]
    bad = [r for r in names if r not in ALL_ROUTES]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"{text!r}: allowed: routes from {', '.join(ALL_ROUTES)} separated by commas")
    return names


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate control", description=plain(__doc__))
    add_config_args(parser)
    parser.add_argument("--gait", choices=sorted(GAITS), default=DEFAULT_GAIT,
                        help=f"the named gait controlled (default {DEFAULT_GAIT}); --config, --set on top")
    parser.add_argument("--disturbance", action="append", default=[], metavar="NAME",
                        help=f"a case to run (repeat for more; default all): {', '.join(CASES)}")
    parser.add_argument("--strides", type=int, default=DEFAULT_STRIDES,
                        help=f"strides a run, 1 .. {MAX_STRIDES} (default {DEFAULT_STRIDES})")
    parser.add_argument("--routes", type=_routes, default=list(ROUTES), metavar="R,R,...",
                        help=f"routes to run, from {', '.join(ALL_ROUTES)} (default {','.join(ROUTES)}; leglab_servo: "
                             "leglab's map with the engines' servo law, minutes a run)")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                        help="processes for the runs (default: 2 or the CPUs; 0: this process); the numbers do not depend on it")
    return parser


def check_args(args: argparse.Namespace, cases) -> None:
    """Bad input before any work (ConfigError: exit 2, nothing written)."""
    if not 1 <= args.strides <= MAX_STRIDES:
        raise ConfigError(f"--strides = {args.strides}: out of range; allowed: an integer 1 .. {MAX_STRIDES}")
    if args.workers < 0:
        raise ConfigError(f"--workers = {args.workers}: out of range; allowed: an integer >= 0")
    late = [c for c in cases if c.kind != "servos" and c.stride >= args.strides]
    if late:
        raise ConfigError(f"--strides = {args.strides}: too few for {late[0].name}, which acts at stride {late[0].stride}; "
                          f"allowed: more than {late[0].stride} strides (its recovery is counted after it)")
    if len(set(args.routes)) != len(args.routes):
        raise ConfigError(f"--routes = {','.join(args.routes)}: a route given twice; allowed: each once")


def main(args: argparse.Namespace) -> int:
    from validate.control.run import run  # matplotlib and rerun load only for a run

    cases = check_names(args.disturbance)
    check_args(args, cases)
    base, swing, _ = GAITS[args.gait]
    params = load_params(args.config, args.sets, base=base)
    engines = [r for r in args.routes if r not in ANALYTIC_ROUTES]
    if engines and params.control.read_delay_s == 0.0:
        raise ConfigError(f"control.read_delay_s = 0: out of range for the route {engines[0]}; allowed: > 0 with an "
                          "engine route (an engine's impact lasts a few steps: it has no post-impact instant)")
    out = check_out_dir(args.out if args.out is not None else default_out("control"), "validate control", args.overwrite)
    command = ("python -m validate control " + " ".join(
        [f"--config {args.config}"] * bool(args.config) + [f"--gait {args.gait}"] + [f"--set {s}" for s in args.sets]
        + [f"--disturbance {c.name}" for c in cases] * bool(args.disturbance) + [f"--strides {args.strides}"]
        + [f"--routes {','.join(args.routes)}"] * (list(args.routes) != list(ROUTES))))
    orbit = SERVO_GAITS[args.gait][:2] if args.gait in SERVO_GAITS else None
    res = run(params, swing, cases, args.strides, tuple(args.routes), out, args.workers, args.overwrite, command,
              progress=not args.quiet, orbit=orbit)
    if res["gait"]["residual"] > gait.RESIDUAL_TOL:
        print(f"note: the gait's residual is {res['gait']['residual']:.3g} (> {gait.RESIDUAL_TOL:g}): not a fixed point")
    print(f"gait {args.gait}: apex {res['gait']['apex_z_m']:.4f} m, {res['gait']['apex_dx_mps']:.4f} m/s; open loop "
          f"|eigenvalue| max {abs(complex(*res['linearisation']['open_loop_eigenvalues'][0])):.3g}, closed loop "
          + ", ".join(f"{m} {abs(complex(*c['closed_loop_eigenvalues'][0])):.3g}" for m, c in res["controllers"].items()
                      if m != "open"))
    design = res["servo_design"]
    if design is not None:
        print(f"finite-servo routes: designed on the servo law's map at {design['operating_point']} (residual "
              f"{design['operating_point_residual']:.2g}), open loop |eigenvalue| max "
              f"{abs(complex(*design['open_loop_eigenvalues'][0])):.3g}, closed loop "
              + ", ".join(f"{m} {abs(complex(*c['closed_loop_eigenvalues'][0])):.3g}"
                          for m, c in res["finite_servo_controllers"].items() if m != "open"))
    for name, entry in res["cases"].items():
        for m, per_route in entry["runs"].items():
            cells = []
            for r, run_ in per_route.items():
                s = run_["summary"]
                state = (f"fell at stride {s['fall']['stride']}" if s["fall"] else
                         f"recovered at stride {s['recovered_at']}" if s["recovered_at"] else "not recovered")
                cells.append(f"{r} {state} (worst {s['worst_pct']['apex_z_m']:.2g} / {s['worst_pct']['apex_dx_mps']:.2g} %)")
            print(f"{name:<16} {m:<9} " + "; ".join(cells))
    print(f"wrote {out}/ (control.json, control.md, control_states.png, control_inputs.png, control.rrd, config.toml, "
          "timing.json)")
    return 0
