"""The command line: ``python -m tools.mutation`` (see the package's docstring)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from . import __doc__ as DOC
from .mutants import collect, mark_equivalent, sample
from .runner import report, run

ROOT = Path(__file__).resolve().parents[2]
# Per package: the tests run against its mutants, fastest files first (-x stops at the first failure).
# Measured (s, alone on 2 cores): tests/validate/mujoco/test_identity.py 4, tests/leglab/model 16,
# tests/leglab/stance 17, tests/leglab/design/test_design.py 25, tests/leglab/contact 67 (of which 25 s is one
# damped work-energy case, left out: the undamped and torsional-damped cases of the same test run), the named
# gait's fixed-point test 8.
SELECTION: dict[str, list[str]] = {
    # leglab/model/freetoe.py (the free-toe chain of the contact modes) is checked in the contact tests; the
    # defaults written elsewhere too against their other holders: models/leg.xml (the sim defaults) and the
    # named gait GAITS["periodic"], whose stored values are a fixed point of the stride map
    "leglab/model": ["tests/validate/mujoco/test_identity.py",
                     "tests/validate/mujoco/test_model.py::test_scene_xml_documents_the_default_parameter_set",
                     "tests/leglab/model",
                     "tests/leglab/contact/test_contact.py::test_free_toe_equations_match_pinocchio",
                     "tests/leglab/contact/test_contact.py::test_free_toe_reduces_to_pinned_chain",
                     "tests/leglab/stride/test_gait.py::test_the_named_gait_is_a_stable_fixed_point_of_the_physics"],
    # the design tests reach stance/margins.py (Eq. 10 margins of many stances), which tests/leglab/stance do not
    "leglab/stance": ["tests/leglab/stance", "tests/leglab/design/test_design.py"],
    "leglab/contact": ["tests/leglab/contact/test_limits.py", "tests/leglab/contact",
                       "--deselect",
                       "tests/leglab/contact/test_contact.py::test_work_energy_balance_while_sliding[linear-damped]"],
}

def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m tools.mutation", description=DOC.splitlines()[0])
    ap.add_argument("--package", action="append", choices=sorted(SELECTION),
                    help="a package to mutate (repeatable; default: all three)")
    ap.add_argument("--sample", type=int, help="run a deterministic sample of N mutants (default: all)")
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    ap.add_argument("--workers", type=int, default=1, help="mutants run at once, one copy each (default 1)")
    ap.add_argument("--min-score", type=float, help="exit 1 when the killed share is below this (0..1)")
    ap.add_argument("--json", type=Path, help="write the scores and survivors to this file")
    ap.add_argument("--equivalent", type=Path, default=Path(__file__).with_name("equivalent.toml"),
                    help="known equivalent mutants, not run and not scored (default: tools/mutation/equivalent.toml)")
    ap.add_argument("--list", action="store_true", help="print the mutants and stop")
    ap.add_argument("--python", default=str(ROOT / ".venv/bin/python") if (ROOT / ".venv/bin/python").exists()
                    else sys.executable, help="the interpreter that runs the tests (default: the venv's)")
    a = ap.parse_args(argv)
    if a.sample is not None and a.sample < 1:
        ap.error(f"--sample must be a positive number of mutants, got {a.sample}")
    if a.workers < 1:
        ap.error(f"--workers must be at least 1, got {a.workers}")
    if a.min_score is not None and not 0 <= a.min_score <= 1:
        ap.error(f"--min-score is a share of mutants killed, in 0..1, got {a.min_score}")
    packages = a.package or sorted(SELECTION)
    selection = {p: SELECTION[p] for p in packages}
    mutants = sample(collect(ROOT, packages), a.sample, a.seed)
    n_equivalent = mark_equivalent(mutants, a.equivalent)
    print(f"{len(mutants)} mutants, {n_equivalent} known equivalent ({a.equivalent})", file=sys.stderr)
    if a.list:
        for m in mutants:
            print(f"{m.key}: {' '.join(m.original.split())}  ->  {' '.join(m.mutated.split())}")
        return 0
    t0 = time.monotonic()
    run(ROOT, selection, mutants, a.python, a.workers)
    doc = {"command": " ".join(["python -m tools.mutation", *(argv if argv is not None else sys.argv[1:])]),
           "sample": a.sample, "seed": a.seed, "elapsed_s": round(time.monotonic() - t0, 1),
           **report(mutants, packages)}
    for pkg, r in doc["packages"].items():
        print(f"{pkg}: {r['killed'] + r['timeout']}/{r['mutants']} killed ({r['timeout']} by timeout), "
              f"{r['survived']} survived, {r['not covered']} not covered, {r['equivalent']} equivalent (not scored), "
              f"{r['error']} errors, "
              f"score {r['score']:.3f}" if r["score"] is not None else f"{pkg}: no mutants")
    for s in doc["survivors"]:
        print(f"  {s['status']}: {s['path']}:{s['line']} {s['kind']}: {s['original'].strip()} -> "
              f"{s['mutated'].strip()}")
    print(f"score {doc['score']:.3f} in {doc['elapsed_s']} s" if doc["score"] is not None else "no mutants")
    if a.json:
        a.json.write_text(json.dumps(doc, indent=1) + "\n")
    if a.min_score is not None and (doc["score"] is None or doc["score"] < a.min_score):
        print(f"mutation score below --min-score {a.min_score}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
