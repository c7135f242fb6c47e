"""The layout's rules, checked on the source by its AST: one package per subject and nothing hidden between them.

- No import circle among the project's modules (function-level imports included: a circle hidden by a local
  import is still a circle).
- No ``_private`` name of one module used by another (``from m import _x`` or ``m._x``).
- No module over 400 lines in leglab/ or validate/ (split by job past that).
- A project module is imported at the top of a module, not inside a function (a function-local import of one's
  own package dodges a circle or hides a dependency), unless what it brings in loads a heavy library
  (pydrake, matplotlib, rerun: seconds of start-up a command that does not draw or run Drake should not pay).
  Entry points (``__main__``) are thin and may defer theirs.
- Every package of leglab/ and validate/ has a docstring saying what it holds.

Expected: the rules themselves (README "Where things are"); each checker is shown to catch its case on small
snippets first.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests import REPO

PACKAGES = ("leglab", "validate")
MAX_LINES = 400
HEAVY = ("pydrake", "matplotlib", "rerun")  # third-party packages whose import costs seconds


def _modules() -> dict[str, Path]:
    """Every project module by dotted name (a package by its own name, from its __init__.py)."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((REPO / pkg).rglob("*.py")):
            rel = path.relative_to(REPO).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The project module a dotted import name lives in (its longest prefix that is a module)."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        head = ".".join(parts[:n])
        if head in modules:
            return head
    return None


def _absolute(node: ast.ImportFrom, module: str, is_package: bool) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports(source: str, module: str, modules: dict[str, Path], is_package: bool = False) -> list[tuple[str, str, bool]]:
    """(imported project module, imported name or '', is the import inside a function) for every import."""
    out: list[tuple[str, str, bool]] = []

    def visit(node: ast.AST, local: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = local or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                for alias in child.names:
                    target = _resolve(alias.name, modules)
                    if target:
                        out.append((target, "", local))
            elif isinstance(child, ast.ImportFrom):
                base = _absolute(child, module, is_package)
                for alias in child.names:
                    full = f"{base}.{alias.name}"
                    target = full if full in modules else _resolve(base, modules)
                    if target:
                        out.append((target, "" if full in modules else alias.name, local))
            visit(child, inner)

    visit(ast.parse(source), False)
    return out


def private_uses(source: str, module: str, modules: dict[str, Path], is_package: bool = False) -> list[str]:
    """Another module's private names used here: ``from m import _x`` and ``m._x`` on an imported module."""
    tree = ast.parse(source)
    bad = [f"{mod}.{name}" for mod, name, _ in imports(source, module, modules, is_package)
           if name.startswith("_") and not name.startswith("__") and mod != module]
    aliases: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name in modules:
                    aliases[a.asname or a.name] = a.name
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, module, is_package)
            for a in node.names:
                if f"{base}.{a.name}" in modules:
                    aliases[a.asname or a.name] = f"{base}.{a.name}"
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases
                and node.attr.startswith("_") and not node.attr.startswith("__") and aliases[node.value.id] != module):
            bad.append(f"{aliases[node.value.id]}.{node.attr}")
    return sorted(set(bad))


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return found


def third_party(source: str) -> set[str]:
    """The top-level names of every non-project package a source imports (anywhere in it)."""
    out = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            out.add(node.module.split(".")[0])
    return out - set(PACKAGES)


def loads_heavy(module: str) -> bool:
    """Does importing this project module load a heavy library (through its top-level imports)?"""
    seen, todo = set(), [module]
    while todo:
        mod = todo.pop()
        if mod in seen:
            continue
        seen.add(mod)
        path = MODULES[mod]
        top = ast.parse(path.read_text())
        for node in top.body:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names = third_party(ast.unparse(node)) if not getattr(node, "level", 0) else set()
                if names & set(HEAVY):
                    return True
        todo += [t for t, _, inside in imports(path.read_text(), mod, MODULES, path.name == "__init__.py") if not inside]
    return False


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for mod, path in MODULES.items():
        is_pkg = path.name == "__init__.py"
        graph[mod] = {t for t, _, _ in imports(path.read_text(), mod, MODULES, is_pkg) if t != mod}
    return graph


# --- the checkers catch what they must ------------------------------------------------------------
SNIPPETS = {"a.x": "", "a.y": "", "a": ""}


def test_checker_sees_a_circle_through_a_local_import() -> None:
    x = imports("from a.y import f", "a.x", SNIPPETS)
    y = imports("def g():\n    from a.x import h", "a.y", SNIPPETS)
    assert y == [("a.x", "h", True)]
    graph = {"a.x": {m for m, _, _ in x}, "a.y": {m for m, _, _ in y}}
    assert cycles(graph) == [["a.x", "a.y"]]
    assert cycles({"a.x": {"a.y"}, "a.y": set()}) == []


@pytest.mark.parametrize("snippet", [
    "from a.y import _hidden", "from a import y\ny._hidden()", "import a.y as m\nm._hidden", "from .y import _hidden",
])
def test_checker_sees_private_uses(snippet: str) -> None:
    assert private_uses(snippet, "a.x", SNIPPETS) == ["a.y._hidden"]


def test_checker_allows_public_and_own_names() -> None:
    assert private_uses("from a.y import shown, __version__\nfrom a import y\ny.shown()", "a.x", SNIPPETS) == []


# --- the project ---------------------------------------------------------------------------------
def test_the_scan_reads_the_real_packages() -> None:
    assert {"leglab.model.params", "leglab.stance.planner", "validate.mujoco.replay", "validate.judge.tolerances"} <= set(MODULES)
    graph = _graph()
    assert "leglab.model.params" in graph["leglab.stance.planner"]


def test_no_import_circles() -> None:
    assert cycles(_graph()) == []


def test_no_private_names_across_modules() -> None:
    bad = {mod: uses for mod, path in MODULES.items()
           if (uses := private_uses(path.read_text(), mod, MODULES, path.name == "__init__.py"))}
    assert bad == {}


def test_no_module_over_the_limit() -> None:
    long = {mod: n for mod, path in MODULES.items() if (n := len(path.read_text().splitlines())) > MAX_LINES}
    assert long == {}


def test_project_imports_at_the_top() -> None:
    assert loads_heavy("validate.drake.model") and not loads_heavy("leglab.stance.planner")  # the rule sees both
    local = {mod: sorted({t for t, _, inside in imports(path.read_text(), mod, MODULES, path.name == "__init__.py")
                          if inside and not loads_heavy(t)})
             for mod, path in MODULES.items() if not mod.endswith("__main__")}
    assert {m: t for m, t in local.items() if t} == {}


def test_every_package_says_what_it_holds() -> None:
    for mod, path in MODULES.items():
        if path.name == "__init__.py":
            doc = ast.get_docstring(ast.parse(path.read_text())) or ""
            assert len(doc.split()) >= 5, f"{mod}: package docstring {doc!r}"
