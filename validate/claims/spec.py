"""The README's numbers as data: loading and checking ``claims.toml``.

A claim is one number of README.md: the text it is written in (verbatim, so a test finds it), the
command that produces it, the output file and the key inside it, the value as written with its unit,
the scale from the output's SI value to the written unit, and the tolerance (default: half a unit of
the last written digit). A command is an argv run from the repository's root, the files that
recognise its output folder, whether it is fast (CI runs it) and its measured duration [s].

A constant claim names no command: its ``source`` is a named constant of the code
(``python:package.module.NAME``; a function stands for its parameters' defaults) or the text of a
repository file (``file:path``, read with a ``{find = regex}`` key). It is read without running
anything, so it belongs to the fast set.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from leglab.errors import ConfigError

SPEC_PATH = Path(__file__).with_name("claims.toml")
SPEEDS = ("fast", "slow")
COMPARES = ("eq", "le", "ge")  # the found value equals / is at most / is at least the written one
REDUCES = ("max", "min", "ratio", "norm")  # ratio: |first key| / |second key|; norm: sqrt of the keys' squares
# named scales from the output's unit to the written one
NAMED_SCALES = {"deg": 180.0 / math.pi, "%": 100.0, "ms": 1e3, "mm": 1e3, "kN": 1e-3, "1": 1.0}
COMMAND_KEYS = {"argv", "files", "speed", "measured_s", "out_flag", "out_file", "stdout", "match", "note"}
CLAIM_KEYS = {"id", "text", "command", "file", "source", "key", "keys", "reduce", "value", "unit", "scale", "offset", "tol",
              "compare", "reciprocal", "note"}
NUMBER = re.compile(r"^[-+]?\d[\d,]*(\.\d+)?([eE][-+]?\d+)?$")
SOURCE_KINDS = ("python", "file")
PYTHON_NAME = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)+$")  # package.module.NAME (at least a module and a name)


@dataclass(frozen=True)
class Command:
    """One command line whose outputs the claims read."""
    name: str
    argv: tuple[str, ...]  # run with the repository's interpreter from its root ("python" = that interpreter)
    files: tuple[str, ...]  # the files an output folder of it holds (recognises a --from folder)
    speed: str  # "fast" (CI runs it) or "slow"
    measured_s: float  # [s] wall time measured here (2 shared cores)
    out_flag: str | None = "--out"  # how it is given its folder; None: its stdout is kept as ``stdout``
    stdout: str | None = None  # the file its captured stdout is written to (a command without --out)
    out_file: str | None = None  # the command takes a file, not a folder, after out_flag (the bench's --json)
    match: tuple[dict[str, Any], ...] = ()  # {file, key, value}: what tells its folder from a sibling's


@dataclass(frozen=True)
class Claim:
    """One README number and where it comes from."""
    id: str
    text: str  # verbatim in README.md, containing ``value``
    command: str  # "" for a constant claim
    file: str  # "" for a constant claim
    keys: tuple[tuple[Any, ...], ...]  # one or more key paths into ``file`` (or the constant); () is the whole
    value: str  # as written (digits kept: they set the default tolerance)
    unit: str
    scale: float = 1.0  # written = offset + found * scale (reciprocal: offset + scale / found)
    offset: float = 0.0
    tol: float | None = None  # relative, when stated; None: half a unit of the last written digit
    compare: str = "eq"
    reduce: str = "max"  # how several keys make one value
    note: str = ""
    source: str = ""  # a constant claim's "python:..." or "file:..." (then command and file are "")
    reciprocal: bool = False  # the written unit is the inverse of the found one (1 cm = 5 N from 0.002 m/N)

    @property
    def written(self) -> float:
        return float(self.value.replace(",", ""))

    @property
    def tol_abs(self) -> float:
        """The allowed |found - written| in the written unit."""
        if self.tol is not None:
            return self.tol * abs(self.written)
        return half_unit(self.value)


@dataclass
class Spec:
    commands: dict[str, Command] = field(default_factory=dict)
    claims: list[Claim] = field(default_factory=list)

    def speed(self, claim: Claim) -> str:
        """"fast" or "slow": its command's; a constant claim runs nothing, so it is fast."""
        return "fast" if claim.source else self.commands[claim.command].speed


def half_unit(value: str) -> float:
    """Half a unit of the last written digit of ``value`` ("0.47" -> 0.005, "1.006e-3" -> 5e-7, "6,622" -> 0.5)."""
    text = value.replace(",", "").lstrip("+-")
    mant, _, exp = text.lower().partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    return 0.5 * 10.0 ** (-decimals + (int(exp) if exp else 0))


def _need(table: dict, key: str, kind: type | tuple, where: str) -> Any:
    if key not in table:
        raise ConfigError(f"{where}: missing key '{key}'; allowed: a table with {key} ({_kinds(kind)})")
    v = table[key]
    if not isinstance(v, kind) or isinstance(v, bool):
        raise ConfigError(f"{where}: {key} = {str(v)[:60]!r}: not {_kinds(kind)}")
    return v


def _kinds(kind: type | tuple) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join(k.__name__ for k in kinds)


def _unknown(table: dict, allowed: set[str], where: str) -> None:
    extra = sorted(set(table) - allowed)
    if extra:
        raise ConfigError(f"{where}: unknown key '{extra[0]}'; allowed: {', '.join(sorted(allowed))}")


def _command(name: str, t: dict) -> Command:
    where = f"claims.toml [commands.{name}]"
    _unknown(t, COMMAND_KEYS, where)
    argv = _need(t, "argv", list, where)
    files = _need(t, "files", list, where)
    speed = _need(t, "speed", str, where)
    if speed not in SPEEDS:
        raise ConfigError(f"{where}: speed = {speed!r}; allowed: {', '.join(SPEEDS)}")
    measured = float(_need(t, "measured_s", (int, float), where))
    if not argv or not all(isinstance(a, str) for a in argv) or not files:
        raise ConfigError(f"{where}: argv and files must be non-empty lists of strings")
    stdout = t.get("stdout")
    out_flag = t.get("out_flag", None if stdout else "--out")
    if stdout is not None and stdout not in files:
        raise ConfigError(f"{where}: stdout = {stdout!r} must be one of its files {files}")
    match = tuple(t.get("match", ()))
    for m in match:
        if not isinstance(m, dict) or set(m) != {"file", "key", "value"}:
            raise ConfigError(f"{where}: match entry {str(m)[:60]!r}; allowed: {{file, key, value}}")
    out_file = t.get("out_file")
    if out_file is not None and out_file not in files:
        raise ConfigError(f"{where}: out_file = {out_file!r} must be one of its files {files}")
    return Command(name, tuple(argv), tuple(files), speed, measured, out_flag=out_flag, stdout=stdout, out_file=out_file,
                   match=match)


def _source(t: dict, where: str) -> str:
    """A constant claim's source, checked: "python:package.module.NAME" or "file:a/relative/path"."""
    source = _need(t, "source", str, where)
    for k in ("command", "file"):
        if k in t:
            raise ConfigError(f"{where}: {k} = {str(t[k])[:60]!r} with source = {source!r}; allowed: either command and "
                              "file (a command's output) or source (a constant)")
    kind, _, name = source.partition(":")
    allowed = "allowed: 'python:package.module.NAME' or 'file:a/path/from/the/repository/root'"
    if kind not in SOURCE_KINDS:
        raise ConfigError(f"{where}: source = {source[:60]!r}: unknown kind {kind[:20]!r}; {allowed}")
    if kind == "python" and not PYTHON_NAME.match(name):
        raise ConfigError(f"{where}: source = {source[:60]!r}: not a dotted Python name; {allowed}")
    if kind == "file" and (not name or Path(name).is_absolute() or ".." in Path(name).parts):
        raise ConfigError(f"{where}: source = {source[:60]!r}: not a path inside the repository; {allowed}")
    return source


def _keys(t: dict, where: str, optional: bool) -> list:
    """The claim's key paths: exactly one of key or keys (a constant's may be absent: the constant itself)."""
    if ("key" in t and "keys" in t) or (not optional and "key" not in t and "keys" not in t):
        raise ConfigError(f"{where}: missing key 'key'; allowed: exactly one of key (a path) or keys (a list of paths)")
    if "key" not in t and "keys" not in t:
        return [[]]
    name = "key" if "key" in t else "keys"
    keys = [t["key"]] if "key" in t else t["keys"]
    if not isinstance(keys, list) or not keys or not all(isinstance(k, list) and (k or optional) for k in keys):
        raise ConfigError(f"{where}: {name} = {str(t[name])[:60]!r}: not a non-empty list of path components")
    return keys


def _claim(i: int, t: dict, commands: dict[str, Command]) -> Claim:
    where = f"claims.toml claim #{i + 1}" + (f" ('{t['id']}')" if isinstance(t.get("id"), str) else "")
    _unknown(t, CLAIM_KEYS, where)
    cid = _need(t, "id", str, where)
    text = _need(t, "text", str, where)
    source = _source(t, where) if "source" in t else ""
    command = file = ""
    if not source:
        command = _need(t, "command", str, where)
        if command not in commands:
            raise ConfigError(f"{where}: command = {command!r}: unknown; allowed: {', '.join(sorted(commands))}")
        file = _need(t, "file", str, where)
        if file not in commands[command].files:
            raise ConfigError(f"{where}: file = {file!r} is not among {command}'s files {list(commands[command].files)}")
    keys = _keys(t, where, optional=bool(source))
    value = _need(t, "value", str, where)
    if not NUMBER.match(value):
        raise ConfigError(f"{where}: value = {value!r}: not a number as written (e.g. '0.47', '1.006e-3', '6,622')")
    if value not in text:
        raise ConfigError(f"{where}: value {value!r} is not in its text {text!r}")
    unit = _need(t, "unit", str, where)
    scale = t.get("scale", 1.0)
    if isinstance(scale, str):
        if scale not in NAMED_SCALES:
            raise ConfigError(f"{where}: scale = {scale!r}; allowed: a number or one of {', '.join(NAMED_SCALES)}")
        scale = NAMED_SCALES[scale]
    offset = t.get("offset", 0.0)
    if not isinstance(offset, (int, float)) or isinstance(offset, bool):
        raise ConfigError(f"{where}: offset = {offset!r}: not a number")
    tol = t.get("tol")
    if tol is not None and not (isinstance(tol, (int, float)) and tol >= 0):
        raise ConfigError(f"{where}: tol = {tol!r}: not a relative tolerance >= 0")
    compare = t.get("compare", "eq")
    if compare not in COMPARES:
        raise ConfigError(f"{where}: compare = {compare!r}; allowed: {', '.join(COMPARES)}")
    reduce = t.get("reduce", "max")
    if reduce not in REDUCES:
        raise ConfigError(f"{where}: reduce = {reduce!r}; allowed: {', '.join(REDUCES)}")
    reciprocal = t.get("reciprocal", False)
    if not isinstance(reciprocal, bool):
        raise ConfigError(f"{where}: reciprocal = {str(reciprocal)[:60]!r}: not true or false")
    return Claim(cid, text, command, file, tuple(tuple(k) for k in keys), value, unit, float(scale), float(offset),
                 None if tol is None else float(tol), compare, reduce, t.get("note", ""), source, reciprocal)


def parse(doc: dict[str, Any]) -> Spec:
    """A Spec from claims.toml's document (ConfigError naming the claim and key when malformed)."""
    _unknown(doc, {"commands", "claims"}, "claims.toml")
    commands = {n: _command(n, t) for n, t in doc.get("commands", {}).items()}
    claims = [_claim(i, t, commands) for i, t in enumerate(doc.get("claims", []))]
    seen: set[str] = set()
    for c in claims:
        if c.id in seen:
            raise ConfigError(f"claims.toml: id {c.id!r} is given twice; allowed: unique ids")
        seen.add(c.id)
    return Spec(commands, claims)


def load(path: Path = SPEC_PATH) -> Spec:
    """The claims of ``path`` (default: the package's claims.toml)."""
    try:
        doc = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read the claims ({exc})") from None
    return parse(doc)
