"""``python -m validate family``: gaits at stated forward speeds by continuation from a named gait in
leglab's contact physics (ideal servos, rigid landing): one stance axis (--along) freed and the
flight's speed held to each target; each gait's stability, cost of transport and limits' margins.
Writes family.json, family.md, gait_family.png and timing.json (nothing when the input is bad).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable

from leglab.cli import number_list, plain
from leglab.errors import ConfigError
from leglab.model.defaults import GAITS
from leglab.model.params import load_params
from leglab.outputs import check_out_dir
from leglab.stride import family
from validate.family.run import run
from validate.out_dirs import default_out

DEFAULT_SPEEDS = (0.2, 0.4, 0.6)  # [m/s] the speeds a family covers by default
DEFAULT_GAIT = "periodic"


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate family", description=plain(__doc__))
    add_config_args(parser)
    parser.add_argument("--gait", choices=sorted(GAITS), default=DEFAULT_GAIT,
                        help=f"the named gait continued from (default {DEFAULT_GAIT}); --config, --set on top")
    parser.add_argument("--speeds", type=number_list("speeds in m/s separated by commas (0.2,0.4,0.6)"), default=list(DEFAULT_SPEEDS), metavar="V,V,...",
                        help=f"target forward speeds [m/s] (default {','.join(map(str, DEFAULT_SPEEDS))})")
    parser.add_argument("--along", choices=family.ALONG_KEYS, default=family.ALONG,
                        help=f"the stance axis freed for the speed (default {family.ALONG})")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                        help="processes: the branches below and above the start's speed (default: 2 or the CPUs)")
    return parser


def main(args: argparse.Namespace) -> int:
    family.check_targets(args.speeds)
    if args.workers < 0:
        raise ConfigError(f"--workers = {args.workers}: out of range; allowed: an integer >= 0")
    base, swing, _ = GAITS[args.gait]
    params = load_params(args.config, args.sets, base=base)
    out = check_out_dir(args.out if args.out is not None else default_out("family"), "validate family", args.overwrite)
    command = ("python -m validate family " + " ".join([f"--config {args.config}"] * bool(args.config) + [f"--gait {args.gait}"]
               + [f"--set {s}" for s in args.sets] + [f"--speeds {','.join(f'{v:g}' for v in args.speeds)}",
                                                      f"--along {args.along}"]))
    res = run(params, swing, args.along, args.speeds, args.workers, out, args.overwrite, command, args.quiet)
    st = res["start"]
    print(f"start: {args.gait}, {st['speed_mps']:.4g} m/s, {args.along} = {st['z'][3]:.5g}")
    for pt in sorted(res["points"], key=lambda x: x["target_mps"]):
        if not pt["periodic"]:
            print(f"{pt['target_mps']:g} m/s: NO gait")
        else:
            eig = max(abs(complex(*e)) for e in pt["eigenvalues"])
            print(f"{pt['target_mps']:g} m/s: {args.along} = {pt['design'][args.along]:.5g}, swing {pt['design']['swing_s']:.4g} s, "
                  f"max |eigenvalue| {eig:.3g} ({'stable' if pt['stable'] else 'unstable'}), cost of transport "
                  f"{pt['cost_of_transport']:.3g}")
        for b in pt["binding"]:
            print(f"  binding: {b}")
    print(f"wrote {out}/ (family.json, family.md, gait_family.png, timing.json)")
    return 0
