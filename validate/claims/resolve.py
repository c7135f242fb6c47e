"""Reading a claim's value from an output folder and judging it: holds / differs / not produced.

Key paths walk JSON and TOML documents (a string: a mapping's key; an integer: a list's index; a
table ``{field = value}``: the one list element whose fields equal those (a value ">x" / "<x": above / below x;
a dotted field walks nested tables); ``{count = {field = value}}``: how many elements have them; ``{median = field,
where = {...}}`` (or max, min): over the matching elements' finite values; ``{find = regex}``: group 1 of the first
match in a text or list of texts; ``{findall = regex}``: every match's number, then ``"min()"`` / ``"max()"``;
``"len()"``: the length)
CSV files (a list of rows {column: value}) and markdown files (every table's rows as mappings of header -> cell; a cell "a / b" is split by an
integer component). A constant claim's document is its source: the named Python object as plain data
(a tuple or list a list, a mapping or named tuple a mapping, a function the mapping of its parameters'
defaults) or a repository file's text. Every miss is a reason, never an exception.
"""

from __future__ import annotations

import csv
import importlib
import inspect
import io
import json
import math
import re
import statistics
import tomllib
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path
from typing import Any

from validate.claims.spec import Claim

ROOT = Path(__file__).resolve().parents[2]  # the repository: commands run and file: sources are read from here
AGGREGATES = ("median", "max", "min")
CELL_NUMBER = re.compile(r"^\s*\**([-+]?\d[\d,]*(?:\.\d+)?(?:[eE][-+]?\d+)?)\**\s*(%|[a-zA-Z]+)?\s*$")


class NotProduced(Exception):
    """The output does not hold the claim's value (the message says why)."""


@dataclass(frozen=True)
class Result:
    """One claim judged against one output folder."""
    claim: Claim
    status: str  # "holds", "differs" or "not produced"
    found: float | None = None  # in the written unit
    rel_diff: float | None = None  # |found - written| / |written|
    why: str = ""

    def as_dict(self) -> dict[str, Any]:
        c = self.claim
        return {"id": c.id, "status": self.status, "command": c.command, "file": c.file, "source": c.source, "text": c.text,
                "written": c.value, "unit": c.unit, "found": self.found, "rel_diff": self.rel_diff,
                "tol_rel": c.tol_abs / abs(c.written) if c.written else None, "tol_abs": c.tol_abs,
                "compare": c.compare, "why": self.why}


def markdown_rows(text: str) -> list[dict[str, str]]:
    """Every markdown table's rows as {header: cell} (cells stripped)."""
    rows: list[dict[str, str]] = []
    header: list[str] | None = None
    for line in text.splitlines():
        line = line.strip()
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip() for c in line.strip("|").split("|")]
        if header is None:
            header = cells
        elif all(set(c) <= set("-: ") for c in cells):
            continue
        else:
            rows.append(dict(zip(header, cells)))
    return rows


def csv_rows(text: str) -> list[dict[str, Any]]:
    """A CSV file's rows as {column: value}, numbers as floats, other cells as text."""
    rows = []
    for row in csv.DictReader(io.StringIO(text)):
        out: dict[str, Any] = {}
        for k, v in row.items():
            try:
                out[k] = float(v)
            except (TypeError, ValueError):
                out[k] = v
        rows.append(out)
    return rows


def load_document(path: Path) -> Any:
    """The parsed file (JSON, TOML or markdown rows); NotProduced when absent or unreadable."""
    if not path.is_file():
        raise NotProduced(f"no {path.name} in {path.parent}")
    try:
        text = path.read_text()
        if path.suffix == ".json":
            return json.loads(text)
        if path.suffix == ".toml":
            return tomllib.loads(text)
        if path.suffix == ".md":
            return markdown_rows(text)
        if path.suffix == ".csv":
            return csv_rows(text)
    except (OSError, ValueError) as exc:
        raise NotProduced(f"{path.name} cannot be read: {exc}") from None
    raise NotProduced(f"{path.name}: not a JSON, TOML, CSV or markdown file")


def plain_data(value: Any) -> Any:
    """A Python object as the key paths walk it: tuples and lists as lists, mappings, named tuples and dataclasses
    as mappings, arrays as lists, a function as {parameter: default} (its named constants)."""
    if isinstance(value, dict):
        return {str(k): plain_data(v) for k, v in value.items()}
    if isinstance(value, tuple) and hasattr(value, "_asdict"):
        return plain_data(value._asdict())
    if is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain_data(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, (list, tuple)):
        return [plain_data(v) for v in value]
    if inspect.isfunction(value):
        return {n: plain_data(q.default) for n, q in inspect.signature(value).parameters.items()
                if q.default is not inspect.Parameter.empty}
    if hasattr(value, "tolist") and not isinstance(value, (int, float)):
        return value.tolist()  # a numpy array or scalar
    return value


def python_constant(name: str) -> Any:
    """The object ``package.module.NAME[.attr]`` names: the longest importable module, then attributes."""
    parts = name.split(".")
    for i in range(len(parts) - 1, 0, -1):
        module = ".".join(parts[:i])
        try:
            obj = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name is not None and (module == exc.name or module.startswith(exc.name + ".")):
                continue  # this prefix is no module: try a shorter one
            raise NotProduced(f"importing {module}: {exc}") from None
        except Exception as exc:  # noqa: BLE001 - whatever a module raises on import is the claim's reason
            raise NotProduced(f"importing {module}: {type(exc).__name__}: {exc}") from None
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                raise NotProduced(f"{'.'.join(parts[:i])} has no {'.'.join(parts[i:])!r} (no {attr!r})")
            obj = getattr(obj, attr)
        return obj
    raise NotProduced(f"no module of {name!r} can be imported")


def source_document(source: str, root: Path | None = None) -> Any:
    """A constant claim's document: the Python constant as plain data, or the text of a file of ``root`` (default:
    the repository)."""
    kind, _, name = source.partition(":")
    if kind == "python":
        return plain_data(python_constant(name))
    path = (root or ROOT) / name
    if not path.is_file():
        raise NotProduced(f"no file {name} in the repository")
    try:
        return path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise NotProduced(f"{name} cannot be read: {exc}") from None


def _cell(value: Any, part: int) -> Any:
    parts = [p.strip() for p in str(value).split("/")]
    if not 0 <= part < len(parts):
        raise NotProduced(f"cell {str(value)[:40]!r} has no part {part}")
    return parts[part]


def _field(e: Any, name: str) -> Any:
    """A list element's field; a dotted name walks nested mappings ("printed.plan.pass_fraction")."""
    for part in name.split("."):
        if not isinstance(e, dict) or part not in e:
            return None
        e = e[part]
    return e


def _meets(value: Any, want: Any) -> bool:
    """A field against a condition: equal as text, or ">x" / "<x" compared as numbers."""
    if isinstance(want, str) and want[:1] in "<>" and len(want) > 1:
        try:
            v, w = float(value), float(want[1:])
        except (TypeError, ValueError):
            return False
        return v > w if want[0] == ">" else v < w
    return str(value) == str(want)


def _selected(node: list, cond: dict) -> list:
    return [e for e in node if isinstance(e, dict) and all(_meets(_field(e, k), v) for k, v in cond.items())]


def _aggregate(node: list, part: dict, where: str) -> float:
    """{median|max|min = field, where = {...}}: over the matching elements' finite values of the field."""
    (how, name), = ((k, v) for k, v in part.items() if k in AGGREGATES)
    values = [_field(e, name) for e in _selected(node, part.get("where", {}))]
    finite = [float(v) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)]
    if not finite:
        raise NotProduced(f"no finite {name!r} among the {len(values)} selected elements of {where}")
    return float({"median": statistics.median, "max": max, "min": min}[how](finite))


def _find(node: Any, pattern: str, where: str) -> str:
    """{find = regex}: group 1 of the first match in a text or a list of texts (a binding's or note's number)."""
    texts = node if isinstance(node, list) else [node]
    for t in texts:
        m = re.search(pattern, t) if isinstance(t, str) else None
        if m:
            return m.group(1)
    raise NotProduced(f"no text of {where} matches {pattern!r}")


def walk(doc: Any, key: tuple[Any, ...]) -> Any:
    """The value at ``key`` in ``doc``; NotProduced naming the first component that misses."""
    node = doc
    for i, part in enumerate(key):
        where = "/".join(map(str, key[:i])) or "the top"
        if part == "len()":
            if not isinstance(node, (list, dict)):
                raise NotProduced(f"{where} has no length")
            node = len(node)
        elif isinstance(part, dict) and set(part) == {"find"}:
            node = _find(node, part["find"], where)
        elif isinstance(part, dict) and set(part) == {"findall"}:
            texts = node if isinstance(node, list) else [node]
            node = [float(m) for t in texts if isinstance(t, str) for m in re.findall(part["findall"], t)]
        elif part in ("min()", "max()"):
            if not isinstance(node, list) or not node:
                raise NotProduced(f"{where} is not a non-empty list of numbers")
            node = min(node) if part == "min()" else max(node)
        elif isinstance(part, dict) and (set(part) == {"count"} or set(part) & set(AGGREGATES)):
            if not isinstance(node, list):
                raise NotProduced(f"{where} is not a list to count or aggregate over")
            node = len(_selected(node, part["count"])) if "count" in part else _aggregate(node, part, where)
        elif isinstance(part, dict):
            if not isinstance(node, list):
                raise NotProduced(f"{where} is not a list to select {part} from")
            hits = _selected(node, part)
            if len(hits) != 1:
                raise NotProduced(f"{len(hits)} elements of {where} match {part} (one needed)")
            node = hits[0]
        elif isinstance(part, int):
            if isinstance(node, str):
                node = _cell(node, part)
            elif isinstance(node, list) and -len(node) <= part < len(node):
                node = node[part]
            else:
                raise NotProduced(f"{where} has no element {part}")
        else:
            if not isinstance(node, dict) or part not in node:
                raise NotProduced(f"{where} has no key {part!r}")
            node = node[part]
    return node


def number(value: Any) -> float:
    """A number from a JSON/TOML value (a boolean as 1 / 0) or a table cell ('0.47 %', '**3.2**', '6,622'); NotProduced otherwise."""
    if value is None:
        raise NotProduced("the value is null, not a number")
    if isinstance(value, bool):  # a verdict: true 1, false 0
        return float(value)
    if isinstance(value, (int, float)):
        return float(value)
    text = str(value).rsplit("=", 1)[-1]  # a setting "sim.impratio=100": its value
    m = CELL_NUMBER.match(text)
    if not m:
        raise NotProduced(f"the value {str(value)[:40]!r} is not a number")
    return float(m.group(1).replace(",", ""))


def found_value(claim: Claim, folder: Path | None) -> float:
    """The claim's value from ``folder`` (a constant claim: from its source) in the written unit (NotProduced
    when it is not there)."""
    if claim.source:
        doc = source_document(claim.source)
    elif folder is None:
        raise NotProduced("its command gave no output folder")
    else:
        doc = load_document(folder / claim.file)
    values = [number(walk(doc, k)) for k in claim.keys]
    if claim.reduce == "ratio":
        if len(values) != 2 or values[1] == 0:
            raise NotProduced(f"a ratio needs two keys and a non-zero divisor (got {values})")
        v = abs(values[0]) / abs(values[1])
    elif claim.reduce == "norm":  # e.g. a complex eigenvalue's modulus from its [re, im]
        v = math.hypot(*values)
    else:
        v = max(values) if claim.reduce == "max" else min(values)
    if not math.isfinite(v) or (claim.reciprocal and v == 0):
        raise NotProduced(f"the value is {v}" + (" (its reciprocal is written)" if claim.reciprocal else ""))
    return claim.offset + (claim.scale / v if claim.reciprocal else v * claim.scale)


def judge(claim: Claim, folder: Path | None, missing: str = "") -> Result:
    """Holds / differs / not produced for one claim; ``folder`` None: the command gave no output (``missing``); a
    constant claim needs no folder."""
    if folder is None and not claim.source:
        return Result(claim, "not produced", why=missing or "its command was not run")
    try:
        found = found_value(claim, folder)
    except NotProduced as exc:
        return Result(claim, "not produced", why=f"{claim.source or claim.file}: {exc}")
    written = claim.written
    diff = found - written
    rel = abs(diff) / abs(written) if written else None
    ok = {"eq": abs(diff) <= claim.tol_abs, "le": diff <= claim.tol_abs, "ge": diff >= -claim.tol_abs}[claim.compare]
    return Result(claim, "holds" if ok else "differs", found, rel)
