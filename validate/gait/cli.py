"""``python -m validate gait``: a screen of designs in leglab's contact physics over a stated space
(the stance axes, Eq. 11's coefficient scales, the ankle damper, the touch-down state, the swing:
fixed wide ranges, or +-5 % around a named gait), drawn until --budget of them pass the leg's limits on
their planned stances, then the nested fixed-point solve and polish of the best (scipy.optimize), reproducible with
--seed. Writes gait.json, screen.csv, gait.md and gait.png (nothing when the input is bad).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable

import numpy as np

from leglab.cli import plain, seed
from leglab.errors import ConfigError
from leglab.model.defaults import GAITS
from leglab.model.params import explicit_keys, load_params, refuse_ignored
from leglab.outputs import check_out_dir
from leglab.stride import prescreen, search
from validate.gait.run import run
from validate.out_dirs import default_out

# designs screened by default; measured here (2 shared cores, --workers 2): 22 s at the default limits
# (all 64 refused by spring.k_min), 2 min 39 s with --set spring.k_min=10000 (40 ranked, 3 solved)
DEFAULT_BUDGET = 64
# at ~1-2 s a screened design (measured above) 4096 designs take 1-2 h: a larger screen is a cluster job
MAX_BUDGET = 4096
DEFAULT_SWING_S = 0.2  # [s] the swing the default space centres on when the base is not a named gait


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate gait", description=plain(__doc__))
    add_config_args(parser)
    parser.add_argument("--gait", choices=sorted(GAITS), default=None,
                        help="centre the space on a named gait (leglab.model.defaults.GAITS); --config, --set on top")
    parser.add_argument("--space", action="append", default=[], metavar="KEY=LO:HI",
                        help=f"one axis's range (repeatable; KEY one of {', '.join(search.AXES)}; "
                             "eq11.cN are scales of Eq. 11's coefficients)")
    target = parser.add_mutually_exclusive_group()
    target.add_argument("--speed", type=float, default=None, metavar="V",
                        help=f"forward speed [m/s] the gait's flight should have (within {100 * search.TARGET_TOL:g} %%)")
    target.add_argument("--height", type=float, default=None, metavar="H",
                        help=f"apex COM height [m] the gait's flight should reach (within {100 * search.TARGET_TOL:g} %%)")
    parser.add_argument("--seed", type=seed, default=0, help="the Sobol screen's scramble (default 0)")
    parser.add_argument("--budget", type=int, default=DEFAULT_BUDGET, help=f"designs screened in the contact physics, each within the leg's limits on its planned stance "
                             f"(default {DEFAULT_BUDGET})")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                        help="processes for the screen (default: 2 or the CPUs; 0 or 1: this one)")
    return parser


def check_args(args: argparse.Namespace) -> None:
    """Bad input before any work (ConfigError: exit 2, nothing written)."""
    if not 1 <= args.budget <= MAX_BUDGET:
        shown = args.budget if abs(args.budget) < 10**12 else f"{str(args.budget)[:12]}..."
        raise ConfigError(f"--budget = {shown}: out of range; allowed: an integer 1 .. {MAX_BUDGET} (designs screened; "
                          f"{MAX_BUDGET} take 1-2 h here at ~1-2 s a design)")
    if args.workers < 0:
        raise ConfigError(f"--workers = {args.workers}: out of range; allowed: an integer >= 0")
    for name in ("speed", "height"):
        v = getattr(args, name)
        if v is not None and not (np.isfinite(v) and v > 0):
            raise ConfigError(f"--{name} = {v}: out of range; allowed: a number > 0 ({'m/s' if name == 'speed' else 'm'})")


def main(args: argparse.Namespace) -> int:
    check_args(args)
    named = GAITS[args.gait] if args.gait else None
    params = load_params(args.config, args.sets, base=named[0] if named else None)
    swing = named[1] if named else DEFAULT_SWING_S
    if not named:  # the wide space varies these keys itself: a value given for one would be dropped
        refuse_ignored(explicit_keys(args.config, args.sets), {
            k: f"the wide gait search varies it over {lo:g}..{hi:g} (leglab.stride.search.WIDE_SPACE; set its range or "
               f"value with --space {k}=LO:HI or --space {k}=V)" for k, (lo, hi) in search.WIDE_SPACE.items()
            if k.split(".")[0] in ("plan", "spring", "stride")})
    space = search.parse_space(args.space, search.default_space(params, swing) if named else dict(search.WIDE_SPACE))
    target = ("speed", args.speed) if args.speed is not None else ("height", args.height) if args.height is not None else None
    # checked as given (an empty --out is refused, not read as "."), before the computations
    out = check_out_dir(args.out if args.out is not None else default_out("gait"), "validate gait", args.overwrite)
    command = "python -m validate gait " + " ".join(_argv(args))
    res = run(params, swing, space, args.budget, args.seed, target, args.workers, out, args.overwrite, command)
    c = res["screen"]["counts"]
    print(f"pre-screen: {c['drawn']} designs drawn, refused on their planned stances: "
          + (", ".join(f"{c['prescreen_' + r]} {r}" for r in prescreen.REASONS if c["prescreen_" + r]) or "none"))
    print(f"screen: {c['designs']} designs, {c['ranked']} ranked; rejected: "
          + (", ".join(f"{c[r]} {r}" for r in search.REASONS if c[r]) or "none"))
    if res["periodic"]:
        print(f"gait: a fixed point (residual {res['residual']:.3g}), eigenvalue moduli "
              f"{', '.join(f'{abs(complex(*e)):.3g}' for e in res['eigenvalues'])}")
    else:
        print("gait: NO fixed point" + (f" (best residual {res['residual']:.3g})" if res["residual"] is not None else ""))
    for b in res["binding"]:
        print(f"  binding: {b}")
    print(f"wrote {out}/ (gait.json, screen.csv, gait.md, gait.png)")
    return 0


def _argv(args: argparse.Namespace) -> list[str]:
    """The arguments that change the result, as a command line (written beside the gait)."""
    out = [f"--config {args.config}"] if args.config else []
    out += [f"--gait {args.gait}"] if args.gait else []
    out += [f"--set {s}" for s in args.sets] + [f"--space {s}" for s in args.space]
    out += [f"--speed {args.speed:g}"] if args.speed is not None else []
    out += [f"--height {args.height:g}"] if args.height is not None else []
    return out + [f"--seed {args.seed}", f"--budget {args.budget}"]
