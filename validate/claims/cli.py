"""``python -m validate claims [--fast] [--from DIR]... [--out DIR] [--only ID]...``: the README's numbers
checked against the commands that produce them (validate/claims/claims.toml).

Each needed command runs once into OUT/runs/NAME/ (or a previous output of it is read, given with
--from); a constant claim is read from the code's named constant or a repository file, running nothing
(it is in the --fast set); each claim is reported as holds, differs (found, written, relative difference,
tolerance) or not produced (why). Writes claims.json and claims.md; exit 1 when a claim differs or is not
produced, 2 on bad input (nothing written).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

from leglab.cli import plain
from leglab.errors import ConfigError
from leglab.outputs import check_out_dir, staged_output, write_json
from validate.claims import spec as claims_spec
from validate.claims.resolve import ROOT, NotProduced, Result, judge, load_document, walk
from validate.out_dirs import default_out

COMMAND = "validate claims"


def build_parser(add_config_args: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m validate claims", description=plain(__doc__))
    parser.add_argument("--fast", action="store_true", help="only the claims of the fast commands and the constant claims (the CI subset)")
    parser.add_argument("--from", dest="sources", action="append", default=[], metavar="DIR",
                        help="a previous output folder of a command, read instead of running it (repeatable)")
    parser.add_argument("--only", action="append", default=[], metavar="ID", help="only this claim (repeatable)")
    parser.add_argument("--out", metavar="DIR", help="output folder (default: a new folder under artifacts/)")
    parser.add_argument("--overwrite", action="store_true", help="replace the contents of a non-empty --out")
    parser.add_argument("--spec", default=str(claims_spec.SPEC_PATH), metavar="FILE", help="the claims file")
    return parser


def matches(cmd: claims_spec.Command, folder: Path) -> bool:
    """True if ``folder`` holds an output of ``cmd``: all its files, and its ``match`` values."""
    if not all((folder / f).is_file() for f in cmd.files):
        return False
    for m in cmd.match:
        try:
            if str(walk(load_document(folder / m["file"]), tuple(m["key"]))) != str(m["value"]):
                return False
        except NotProduced:
            return False
    return True


def recognise(spec: claims_spec.Spec, sources: list[str]) -> dict[str, Path]:
    """{command name: folder} for the --from folders (ConfigError for one that is no command's output)."""
    found: dict[str, Path] = {}
    for s in sources:
        folder = Path(s)
        if not folder.is_dir():
            raise ConfigError(f"--from '{s}': not a folder; allowed: a previous output folder of one of the commands")
        hits = [n for n, c in spec.commands.items() if matches(c, folder)]
        if not hits:
            wanted = "; ".join(f"{n}: {', '.join(c.files)}" for n, c in spec.commands.items())
            raise ConfigError(f"--from '{s}': holds no command's outputs; allowed: a folder with the files of one of "
                              f"({wanted})")
        for n in hits:
            found.setdefault(n, folder)
    return found


def select(spec: claims_spec.Spec, fast: bool, only: list[str]) -> list[claims_spec.Claim]:
    """The claims to check (ConfigError for an unknown --only id)."""
    ids = {c.id for c in spec.claims}
    for i in only:
        if i not in ids:
            near = sorted(ids, key=lambda x: -len(set(x.split("-")) & set(i.split("-"))))[:3]
            raise ConfigError(f"--only {i!r}: no such claim; allowed: an id of claims.toml (e.g. {', '.join(near)})")
    chosen = [c for c in spec.claims if not only or c.id in only]
    return [c for c in chosen if not fast or spec.speed(c) == "fast"]


def run_command(cmd: claims_spec.Command, folder: Path) -> tuple[int, float, str]:
    """Run ``cmd`` into ``folder`` from the repository's root; (exit status, wall time [s], last stderr line)."""
    argv = [sys.executable if a == "python" else a for a in cmd.argv]
    if not cmd.out_flag or cmd.out_file:
        folder.mkdir(parents=True, exist_ok=True)
    if cmd.out_flag:
        argv += [cmd.out_flag, str(folder / cmd.out_file if cmd.out_file else folder)]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, check=False)  # its status is reported
    if cmd.stdout:
        (folder / cmd.stdout).write_text(proc.stdout)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    return proc.returncode, time.perf_counter() - t0, lines[-1][-200:] if lines else ""


def _fmt(v: float | None) -> str:
    return "" if v is None else f"{v:.4g}"


def report(results: list[Result]) -> str:
    """claims.md: one row a claim."""
    lines = ["# The README's numbers against their commands", "",
             "| claim | status | written | found | rel. diff | tolerance | command or source | why |", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        d = {k: v.replace("|", "\\|") if isinstance(v, str) else v for k, v in r.as_dict().items()}
        tol = f"{'<= ' if d['compare'] == 'le' else '>= ' if d['compare'] == 'ge' else ''}{_fmt(d['tol_abs'])} {d['unit']}"
        lines.append(f"| {d['id']} | {d['status']} | {d['written']} {d['unit']} | {_fmt(d['found'])} | "
                     f"{_fmt(d['rel_diff'])} | {tol} | {d['command'] or d['source']} | {d['why']} |")
    counts = {s: sum(r.status == s for r in results) for s in ("holds", "differs", "not produced")}
    return "\n".join(lines + ["", ", ".join(f"{n} {s}" for s, n in counts.items())]) + "\n"


def main(args: argparse.Namespace) -> int:
    spec = claims_spec.load(Path(args.spec))
    claims = select(spec, args.fast, args.only)
    given = recognise(spec, args.sources)
    out = check_out_dir(args.out if args.out is not None else default_out("claims"), COMMAND, args.overwrite)
    needed = list(dict.fromkeys(c.command for c in claims if not c.source))
    runs: dict[str, dict] = {}
    folders: dict[str, Path | None] = {}
    with staged_output(out, COMMAND, args.overwrite) as stage:
        todo = [n for n in needed if n not in given]
        for n in needed:
            if n in given:
                folders[n] = given[n]
                runs[n] = {"from": str(given[n].resolve())}
        for i, n in enumerate(todo, 1):
            cmd = spec.commands[n]
            print(f"[{i}/{len(todo)}] {n}: {' '.join(cmd.argv)} (measured {cmd.measured_s:.0f} s)", file=sys.stderr, flush=True)
            rc, wall, last = run_command(cmd, stage / "runs" / n)
            print(f"      exit {rc} after {wall:.0f} s", file=sys.stderr, flush=True)
            ok = all((stage / "runs" / n / f).is_file() for f in cmd.files)
            folders[n] = stage / "runs" / n if ok else None
            runs[n] = {"argv": list(cmd.argv), "exit": rc, "elapsed_s": wall, "folder": f"runs/{n}",
                       **({} if ok else {"why": f"exit {rc}, outputs missing: {last}"})}
        results = [judge(c, folders.get(c.command), runs.get(c.command, {}).get("why", "")) for c in claims]
        write_json(stage / "claims.json", {"schema": 1, "fast": args.fast, "runs": runs,
                                           "claims": [r.as_dict() for r in results]})
        (stage / "claims.md").write_text(report(results))
    print(report(results))
    print(f"wrote {out}/ (claims.json, claims.md{', runs/' if todo else ''})", file=sys.stderr)
    return 0 if all(r.status == "holds" for r in results) else 1
