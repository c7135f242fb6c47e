"""python -m validate stride: the gait planned (leglab.stride.gait), then N strides open-loop in leglab,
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

from leglab.cli import plain
from leglab.errors import ConfigError
from leglab.model.defaults import GAITS
from leglab.model.params import MIN_STEPS_PER_STANCE, Params, explicit_keys, load_params, refuse_ignored
from leglab.outputs import check_out_dir
from validate.out_dirs import default_out
from validate.stride.routes import NUDGE_RADPS, PARTED_PCT
from validate.stride.run import run


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate stride", description=plain(__doc__))
    add_config_args(parser)
    parser.add_argument("--strides", type=int, default=10,
                        help=f"strides to run open-loop, 1 .. {MAX_STRIDES} (default 10)")
    parser.add_argument("--swing", type=float, default=None, metavar="S",
                        help=f"swing time [s], {MIN_STEPS_PER_STANCE} engine steps .. {MAX_SWING_S:g} s: skip the search "
                             "and run the design plan.phi0_deg, plan.dphi0 with it")
    parser.add_argument("--gait", choices=sorted(GAITS), default=None,
                        help="start from a named periodic gait (leglab.model.defaults.GAITS: its stance, damper and swing); "
                             "--config and --set apply on top")
    parser.add_argument("--search", action="store_true",
                        help="when the parameter set's stance has no periodic gait, screen 4096 stance designs "
                             "(batched planner) and solve the best 3 (minutes)")
    return parser


# A run keeps every route's time series and takes seconds a stride in the engines and leglab together (the
# default 10 strides: under a minute with the gait solve): 1000 strides, 100x the default, are about an hour, and
# the finite-servo routes leave the periodic orbit within ten strides (README, "the routes agree for four strides").
MAX_STRIDES = 1000
MAX_SWING_S = 10.0  # the longest stance is 10 s too (plan.te's range): a longer swing is no stride of this leg
IGNORED_BY_STRIDE = {"sim.ground": "python -m validate stride runs every route on frictional ground by design"}


def check_args(args: argparse.Namespace) -> None:
    """Bad input before any work (ConfigError: exit 2, nothing written)."""
    if not 1 <= args.strides <= MAX_STRIDES:
        raise ConfigError(f"--strides = {args.strides}: out of range; allowed: an integer 1 .. {MAX_STRIDES} (each "
                          "stride costs seconds and its time series; the routes part within ten strides)")
    if args.swing is not None and args.search:
        raise ConfigError("--search with --swing: --swing skips the search for the gait; allowed: one of them")
    if args.swing is not None and not (np.isfinite(args.swing) and 0 < args.swing <= MAX_SWING_S):
        raise ConfigError(f"--swing = {args.swing}: out of range; allowed: a swing time 0 < S <= {MAX_SWING_S:g} s")


def check_swing(p: Params, swing: float | None) -> None:
    """The swing must span MIN_STEPS_PER_STANCE steps of both engines (as the stance must): a minimum-jerk
    swing's accelerations grow as 1 / S^2, and a shorter one is not resolved (1e-9 s underflows the integrator)."""
    if swing is None:
        return
    step = max(p.sim.timestep, p.drake.time_step)
    if swing < MIN_STEPS_PER_STANCE * step:
        raise ConfigError(f"--swing = {swing}: out of range; allowed: {MIN_STEPS_PER_STANCE} x the engines' step "
                          f"({step:g} s) = {MIN_STEPS_PER_STANCE * step:g} s <= S <= {MAX_SWING_S:g} s (the engines "
                          "must resolve the swing's minimum-jerk motion)")


def _parted(v: dict | None, n: int) -> str:
    """Where two routes part (stride.json's ``parts_at``), for a reader: "stride 3 (apex_z_m 2.4 %)" or
    "none in n strides"."""
    return f"stride {v['stride']} ({v['why']})" if v else f"none in {n} strides"


def main(args: argparse.Namespace) -> int:
    check_args(args)
    named = GAITS[args.gait] if args.gait else None
    params = load_params(args.config, args.sets, base=named[0] if named else None)
    refuse_ignored(explicit_keys(args.config, args.sets), IGNORED_BY_STRIDE)
    check_swing(params, args.swing)
    out = args.out if args.out is not None else default_out("stride")
    check_out_dir(out, "validate stride", args.overwrite)  # before the computations, not after
    out = Path(out)
    res = run(params, args.strides, out, args.swing, args.overwrite, args.search, named[1] if named else None,
              progress=not args.quiet)
    fp = res["fixed_point"]
    print(f"gait: {'periodic' if res['periodic'] else 'NO fixed point'} (residual {res['residual']:.3g}); "
          f"design phi0 {res['design']['phi0_deg']:.4g} deg, dphi0 {res['design']['dphi0_radps']:.4g} rad/s, "
          f"swing {fp['swing_s']:.4g} s")
    for b in res["binding"]:
        print(f"  binding: {b}")
    for name, rows in res["strides"].items():
        print(f"{name:<14} {len(rows)} strides" + (f"  ({res['notes'][name]})" if res["notes"][name] else ""))
    strides = res["strides"]
    parts = ", ".join(f"{k} {_parted(v, min(len(strides[r]) for r in k.split('_vs_')))}"
                      for k, v in res["parts_at_stride"].items())
    print(f"first stride where the routes part (> {PARTED_PCT} % in apex height or speed): {parts}; leglab from "
          f"itself after a {NUDGE_RADPS} rad/s nudge: {_parted(res['sensitivity']['parts_at'], args.strides)}")
    print(f"wrote {out}/ (stride.json, timing.json, stride_states.png, stride_grf.png, stride.rrd, config.toml)")
    return 0
