"""``python -m validate stride``: the gait planned (leglab.stride.gait), then N strides open-loop in leglab,
MuJoCo and Drake on frictional ground; writes stride.json, figures and stride.rrd.

stride.json: ``fixed_point`` (the map's state: phase_s, phi_rad, dphi_radps, swing_s, apex_z_m,
apex_dx_mps), ``residual`` (scaled norm of F(x) - x), ``eigenvalues`` ([re, im] of dF/dx),
``strides`` {analytic, mujoco, drake}: per-stride dicts (apex_z_m, apex_dx_mps, liftoff_s,
touchdown_s, max_Fn_N, slip_m), ``notes`` (why a route stopped early), ``binding``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Callable

import numpy as np

from leglab.errors import ConfigError
from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.outputs import check_out_dir
from validate.out_dirs import default_out
from validate.stride.routes import NUDGE_RADPS, PARTED_PCT
from validate.stride.run import run


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate stride", description=__doc__)
    add_config_args(parser)
    parser.add_argument("--strides", type=int, default=10, help="strides to run open-loop (default 10)")
    parser.add_argument("--swing", type=float, default=None, metavar="S",
                        help="swing time [s]: skip the search and run the design plan.phi0_deg, plan.dphi0 with it")
    parser.add_argument("--gait", choices=sorted(GAITS), default=None,
                        help="start from a named periodic gait (leglab.model.defaults.GAITS: its stance, damper and swing); "
                             "--config and --set apply on top")
    parser.add_argument("--search", action="store_true",
                        help="when the parameter set's stance has no periodic gait, screen 4096 stance designs "
                             "(batched planner) and solve the best 3 (minutes)")
    return parser


def check_args(args: argparse.Namespace) -> None:
    """Bad input before any work (ConfigError: exit 2, nothing written)."""
    if args.strides < 1:
        raise ConfigError(f"--strides = {args.strides}: out of range; allowed: an integer >= 1")
    if args.swing is not None and not (np.isfinite(args.swing) and args.swing > 0):
        raise ConfigError(f"--swing = {args.swing}: out of range; allowed: a swing time > 0 s")


def main(args: argparse.Namespace) -> int:
    check_args(args)
    named = GAITS[args.gait] if args.gait else None
    params = load_params(args.config, args.sets, base=named[0] if named else None)
    out = Path(args.out) if args.out is not None else default_out("stride")
    check_out_dir(out, "validate stride", args.overwrite)  # before the computations, not after
    res = run(params, args.strides, out, args.swing, args.overwrite, args.search, named[1] if named else None)
    fp = res["fixed_point"]
    print(f"gait: {'periodic' if res['periodic'] else 'NO fixed point'} (residual {res['residual']:.3g}); "
          f"design phi0 {res['design']['phi0_deg']:.4g} deg, dphi0 {res['design']['dphi0_radps']:.4g} rad/s, "
          f"swing {fp['swing_s']:.4g} s")
    for b in res["binding"]:
        print(f"  binding: {b}")
    for name, rows in res["strides"].items():
        print(f"{name:<14} {len(rows)} strides" + (f"  ({res['notes'][name]})" if res["notes"][name] else ""))
    parts = ", ".join(f"{k} {v['stride']} ({v['why']})" if v else f"{k} -" for k, v in res["parts_at_stride"].items())
    print(f"first stride where the routes part (> {PARTED_PCT} % in apex height or speed): {parts}; leglab from "
          f"itself after a {NUDGE_RADPS} rad/s nudge: {res['sensitivity']['parts_at']}")
    print(f"wrote {out}/ (stride.json, timing.json, stride_states.png, stride_grf.png, stride.rrd, config.toml)")
    return 0
