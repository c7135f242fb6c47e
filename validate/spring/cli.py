"""``python -m validate spring``: what the variable stiffness buys in leglab's map (ideal servos, rigid
landing): a named gait's cost of transport and spring energies a stride against gaits with a fixed
spring k_c at the same forward speed (plan.Td freed to hold it), for each k_c of a grid; the best
fixed spring overall and inside the spring's range. Writes spring.json, spring.md, spring_energy.png,
config.toml and timing.json (nothing when the input is bad).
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
from validate.out_dirs import default_out

DEFAULT_K = tuple(float(k) for k in range(10_000, 30_001, 2_000))  # [N/m] the grid's fixed springs
K_RANGE = (1e3, 1e5)  # [N/m] a stiffness outside this is no spring of this leg's scale


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate spring", description=plain(__doc__))
    add_config_args(parser)
    parser.add_argument("--gait", choices=sorted(GAITS), default="periodic", help="the named gait (default periodic)")
    parser.add_argument("--k", type=number_list("stiffnesses in N/m separated by commas"), default=list(DEFAULT_K), metavar="K,K,...",
                        help="fixed stiffnesses [N/m] (default 10000,12000,...,30000)")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                        help="processes: the grid's two sides (default: 2 or the CPUs; 0: this process)")
    return parser


def check_ks(ks: list[float]) -> None:
    lo, hi = K_RANGE
    for k in ks:
        if not lo <= k <= hi:
            raise ConfigError(f"--k: {k:g} N/m: out of range; allowed: {lo:g} .. {hi:g} N/m")
    if len(set(ks)) != len(ks):
        raise ConfigError(f"--k = {ks}: a stiffness given twice; allowed: distinct values")


def main(args: argparse.Namespace) -> int:
    from validate.spring.run import run  # matplotlib loads only for a run

    check_ks(args.k)
    if args.workers < 0:
        raise ConfigError(f"--workers = {args.workers}: out of range; allowed: an integer >= 0")
    base, swing, _ = GAITS[args.gait]
    params = load_params(args.config, args.sets, base=base)
    out = check_out_dir(args.out if args.out is not None else default_out("spring"), "validate spring", args.overwrite)
    command = ("python -m validate spring " + " ".join([f"--config {args.config}"] * bool(args.config) + [f"--gait {args.gait}"]
               + [f"--set {s}" for s in args.sets] + [f"--k {','.join(f'{k:g}' for k in args.k)}"] * (args.k != list(DEFAULT_K))))
    doc = run(params, swing, args.k, args.workers, out, args.overwrite, command)
    v = doc["variable"]
    print(f"variable k(t) {v['k_range_N_per_m'][0]:.0f}-{v['k_range_N_per_m'][1]:.0f} N/m at {doc['speed_mps']:.4g} m/s: cost of "
          f"transport {v['cost_of_transport']:.4g}, spring returned {v['spring_returned_J']:.4g} J a stride")
    for e in doc["fixed"]:
        print(f"fixed {e['k_N_per_m']:.0f} N/m: " + (f"cost of transport {e['cost_of_transport']:.4g}, returned "
                                                      f"{e['spring_returned_J']:.4g} J" if e["periodic"] else e["note"]))
    print(f"wrote {out}/ (spring.json, spring.md, spring_energy.png, config.toml, timing.json)")
    return 0
