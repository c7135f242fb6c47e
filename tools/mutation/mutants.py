"""The mutants of a module: where they are, what they replace, and the source with one applied."""

from __future__ import annotations

import ast
import random
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

# Names whose assigned value is not physics: the export list, and the table of accepted input ranges
# (leglab/model/defaults.py RULES: a bound moved by 1 % is a change of input policy, tested by tests/cli).
SKIP_NAMES = {"__all__", "RULES"}
SKIP_CALLS = {"print", "warn", "debug", "info", "warning", "error", "exception", "critical"}
COMPARE_FLIP = {ast.Lt: ast.GtE, ast.GtE: ast.Lt, ast.LtE: ast.Gt, ast.Gt: ast.LtE, ast.Eq: ast.NotEq,
                ast.NotEq: ast.Eq, ast.Is: ast.IsNot, ast.IsNot: ast.Is, ast.In: ast.NotIn, ast.NotIn: ast.In}
BINOP_SWAP = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult,
              ast.FloorDiv: ast.Mult, ast.Pow: ast.Mult}

@dataclass
class Mutant:
    """One change: ``path`` (relative to the root), the replaced span and its new text."""

    path: str
    line: int
    col: int
    end_line: int
    end_col: int
    kind: str
    replacement: str
    original: str = ""  # the source line(s) before
    mutated: str = ""  # the source line(s) after
    scope: str = ""  # the enclosing function's name ('' at module level)
    status: str = ""  # killed, timeout, survived, not covered, equivalent, error
    seconds: float = 0.0
    detail: str = field(default="", repr=False)

    @property
    def key(self) -> str:
        return f"{self.path}:{self.line}:{self.col}:{self.kind}"


def _skipped_nodes(tree: ast.AST) -> set[int]:
    """ids of nodes whose whole subtree is left alone (see the module docstring)."""
    skip: set[int] = set()

    def drop(node: ast.AST | None) -> None:
        if node is not None:
            skip.update(id(n) for n in ast.walk(node))

    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            drop(body[0])
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            drop(node.returns)
            for a in node.args.posonlyargs + node.args.args + node.args.kwonlyargs + [node.args.vararg,
                                                                                       node.args.kwarg]:
                if a is not None:
                    drop(a.annotation)
        elif isinstance(node, ast.AnnAssign):
            drop(node.annotation)
        elif isinstance(node, (ast.Raise, ast.Assert, ast.JoinedStr)):
            drop(node)
        elif isinstance(node, ast.Call):
            f = node.func
            name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
            if name in SKIP_CALLS:
                drop(node)
        if isinstance(node, (ast.Assign, ast.AnnAssign)) and any(
                isinstance(t, ast.Name) and t.id in SKIP_NAMES
                for t in (node.targets if isinstance(node, ast.Assign) else [node.target])):
            drop(node)
    return skip


def _return_kinds(tree: ast.AST) -> dict[int, str]:
    """id of each ``return`` node -> the annotation of its function (``bool``/``float``) or ''."""
    out: dict[int, str] = {}
    for fn in ast.walk(tree):
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            ann = ast.unparse(fn.returns) if fn.returns is not None else ""
            stack = list(fn.body)
            while stack:  # returns of this function, not of nested ones
                node = stack.pop()
                if isinstance(node, ast.Return):
                    out[id(node)] = ann
                if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
                    stack.extend(ast.iter_child_nodes(node))
    return out


def _variants(node: ast.AST, returns: dict[int, str]) -> list[tuple[str, str]]:
    """(kind, replacement source) for every mutant of this one node."""
    out: list[tuple[str, str]] = []
    if isinstance(node, ast.BinOp) and type(node.op) in BINOP_SWAP:
        new = ast.BinOp(node.left, BINOP_SWAP[type(node.op)](), node.right)
        out.append((f"binop {type(node.op).__name__}->{type(new.op).__name__}", f"({ast.unparse(new)})"))
    elif isinstance(node, ast.BoolOp):
        new = ast.BoolOp(ast.Or() if isinstance(node.op, ast.And) else ast.And(), node.values)
        out.append((f"boolop {type(node.op).__name__}->{type(new.op).__name__}", f"({ast.unparse(new)})"))
    elif isinstance(node, ast.Compare):
        for i, op in enumerate(node.ops):
            ops = list(node.ops)
            ops[i] = COMPARE_FLIP[type(op)]()
            new = ast.Compare(node.left, ops, node.comparators)
            out.append((f"compare{i} {type(op).__name__}->{type(ops[i]).__name__}", f"({ast.unparse(new)})"))
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.Not)):
        out.append((f"unary drop {type(node.op).__name__}", f"({ast.unparse(node.operand)})"))
    elif isinstance(node, ast.Constant) and isinstance(node.value, bool):
        out.append(("const bool", repr(not node.value)))
    elif isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
            and not isinstance(node.value, complex):
        v = node.value
        new = (v + 1) if isinstance(v, int) else (1.0 if v == 0 else v * 1.01)
        out.append((f"const {v!r}->{new!r}", repr(new)))
    elif isinstance(node, ast.Return) and node.value is not None \
            and not (isinstance(node.value, ast.Constant) and node.value.value is None):
        ann = returns.get(id(node), "")
        if ann == "bool":
            out.append(("return not", f"return not ({ast.unparse(node.value)})"))
        elif ann == "float":
            out.append(("return 0.0", "return 0.0"))
    return out


def find_mutants(path: str, source: str) -> list[Mutant]:
    """Every mutant of one module's source, in source order; each one's mutated module parses."""
    tree = ast.parse(source)
    skip, returns = _skipped_nodes(tree), _return_kinds(tree)
    lines = source.splitlines(keepends=True)
    scope: dict[int, str] = {}
    for fn in ast.walk(tree):  # breadth first: an inner function's name overrides its outer one's
        if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
            scope.update((id(n), fn.name) for n in ast.walk(fn))
    out: list[Mutant] = []
    for node in ast.walk(tree):
        if id(node) in skip or not hasattr(node, "lineno"):
            continue
        if any("# no mutate" in lines[i] for i in range(node.lineno - 1, node.end_lineno)):
            continue
        for kind, text in _variants(node, returns):
            m = Mutant(path, node.lineno, node.col_offset, node.end_lineno, node.end_col_offset, kind, text,
                       scope=scope.get(id(node), ""))
            new_source = apply(source, m)
            try:
                ast.parse(new_source)
            except SyntaxError:
                continue
            m.original = "".join(lines[m.line - 1:m.end_line]).rstrip("\n")
            new_lines = new_source.splitlines()
            m.mutated = "\n".join(new_lines[m.line - 1:m.line + text.count("\n")])
            out.append(m)
    out.sort(key=lambda m: (m.line, m.col, m.kind))
    return out


def apply(source: str, m: Mutant) -> str:
    """The source with the mutant's span replaced (columns are UTF-8 byte offsets, as ast gives them)."""
    lines = source.splitlines(keepends=True)
    first = lines[m.line - 1].encode()
    last = lines[m.end_line - 1].encode()
    head, tail = first[:m.col].decode(), last[m.end_col:].decode()
    return "".join(lines[:m.line - 1]) + head + m.replacement + tail + "".join(lines[m.end_line:])


def collect(root: Path, packages: list[str]) -> list[Mutant]:
    """Every mutant of every module under the packages, ordered by path then position."""
    out: list[Mutant] = []
    for pkg in packages:
        for f in sorted((root / pkg).rglob("*.py")):
            out.extend(find_mutants(f.relative_to(root).as_posix(), f.read_text()))
    return out


def sample(mutants: list[Mutant], n: int | None, seed: int) -> list[Mutant]:
    """A deterministic sample of n mutants (all of them when n is None), in collection order."""
    if n is None or n >= len(mutants):
        return list(mutants)
    keep = set(random.Random(seed).sample(range(len(mutants)), n))
    return [m for i, m in enumerate(mutants) if i in keep]


def mark_equivalent(mutants: list[Mutant], path: Path) -> int:
    """Set status 'equivalent' (reason in ``detail``) on the mutants listed in a TOML file of
    ``[[equivalent]]`` entries (path, kind, original: the source line(s), whitespace-insensitive; reason; and
    optionally scope, the enclosing function, where the same line occurs twice).
    Matched by text, not line number, so an entry outlives edits elsewhere in the module. How many matched."""
    if not path.exists():
        return 0
    entries = tomllib.loads(path.read_text()).get("equivalent", [])

    def norm(text: str) -> str:
        return " ".join(text.split())

    table = {(e["path"], e["kind"], norm(e["original"]), e.get("scope")): e["reason"] for e in entries}
    n = 0
    for m in mutants:
        key = (m.path, m.kind, norm(m.original))
        reason = table.get((*key, m.scope), table.get((*key, None)))
        if reason is not None:
            m.status, m.detail, n = "equivalent", reason, n + 1
    return n

