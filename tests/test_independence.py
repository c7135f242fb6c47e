"""Independence of the two routes (docs/design.md sec. 1), checked on the source by its AST.

- leglab/ (the analytic side) never imports mujoco nor pydrake (the second engine): no ``import mujoco``, ``import mujoco.x``,
  ``from mujoco(.x) import ...`` and no ``importlib.import_module`` / ``__import__`` of it,
  anywhere in a module (function-level imports included).
- The engines' replays (MuJoCo: validate/mujoco/replay.py, validate/mujoco/batch_replay.py, validate/mujoco/model.py;
  Drake: validate/drake/model.py, validate/drake/replay.py; and every validate module they import) take from leglab only its inputs and Eq. 10:
  leglab.errors, leglab.model.params, leglab.stance.eq10. Nothing from leglab.model.consistent, leglab.model.printed,
  leglab.model.kinematics, leglab.stance.planner, leglab.model.formulation, directly or through the leglab modules
  they import (a package's ``__init__`` run by Python on the way is not followed: it is not a
  use of its names).

Expected: the rule itself, from docs/design.md sec. 1; the checker is shown to catch each kind of
import on small snippets first.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from tests import REPO as ROOT

REPLAY_MODULES = ("validate.mujoco.replay", "validate.mujoco.batch_replay", "validate.mujoco.model")
DRAKE_MODULES = ("validate.drake.model", "validate.drake.replay")
ALLOWED_FROM_LEGLAB = {"leglab.errors", "leglab.model.params", "leglab.stance.eq10"}
FORBIDDEN = {"leglab.model.consistent", "leglab.model.printed", "leglab.model.kinematics", "leglab.stance.planner", "leglab.model.formulation"}


def _imports(source: str, module: str) -> set[str]:
    """Every module a source imports, as dotted names (``from a import b`` gives a.b: b may be a
    module or a name in a; ``import a.b`` gives a.b).

    ``module`` is the importing module's dotted name (for relative imports). String calls of
    importlib.import_module / __import__ count too.
    """
    package = module.rsplit(".", 1)[0] if "." in module else ""
    out: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.update(f"{name}.{alias.name}" if alias.name != "*" else name for alias in node.names)
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            fn = node.func
            fname = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
            if fname in ("import_module", "__import__") and isinstance(node.args[0].value, str):
                out.add(node.args[0].value)
    return out


def _is_mujoco(name: str) -> bool:
    return name == "mujoco" or name.startswith("mujoco.")


def _is_drake(name: str) -> bool:
    return name == "pydrake" or name.startswith("pydrake.")


def _leglab_names(names: set[str]) -> set[str]:
    """The leglab modules among imports (the module a name lives in; 'leglab' for the package itself)."""
    out = set()
    for n in names:
        if n.split(".")[0] == "leglab":
            found = _module_file(n)
            out.add(found[0] if found else n)
    return out


def _module_file(name: str) -> tuple[str, Path] | None:
    """The project module (not package) a dotted import name lives in: its longest prefix that is
    a .py file; None for packages (their __init__ is not followed) and third-party names."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        path = ROOT.joinpath(*parts[:n]).with_suffix(".py")
        if path.is_file():
            return ".".join(parts[:n]), path
    return None


def _closure(start: tuple[str, ...]) -> dict[str, set[str]]:
    """module -> its imports, for start and every project module (leglab.*, validate.*) reached."""
    seen: dict[str, set[str]] = {}
    todo = list(start)
    while todo:
        found = _module_file(todo.pop())
        if found is None or found[0] in seen:
            continue
        mod, path = found
        seen[mod] = _imports(path.read_text(), mod)
        todo += [n for n in seen[mod] if n.split(".")[0] in ("leglab", "validate")]
    return seen


# --- the checker catches what it must --------------------------------------------------------------
@pytest.mark.parametrize("snippet", [
    "import mujoco", "import mujoco.rollout", "from mujoco import rollout", "from mujoco.rollout import Rollout",
    "def f():\n    import mujoco as mj", "import importlib\nimportlib.import_module('mujoco')", "__import__('mujoco')",
])
def test_checker_sees_mujoco_imports(snippet: str) -> None:
    assert any(_is_mujoco(n) for n in _imports(snippet, "leglab.x"))


@pytest.mark.parametrize("snippet", [
    "import pydrake", "from pydrake.multibody.plant import MultibodyPlant", "import pydrake.systems.framework as f",
    "def f():\n    from pydrake import geometry", "__import__('pydrake.math')",
])
def test_checker_sees_drake_imports(snippet: str) -> None:
    assert any(_is_drake(n) for n in _imports(snippet, "leglab.x"))


@pytest.mark.parametrize("snippet, name", [
    ("from leglab.model import consistent", "leglab.model.consistent"), ("import leglab.stance.planner as p", "leglab.stance.planner"),
    ("from leglab.model.kinematics import jacobian", "leglab.model.kinematics"),
    ("from leglab.model import params, printed", "leglab.model.printed"),
    ("from . import formulation", "leglab.model.formulation"), ("from ..stance.planner import plan_stance", "leglab.stance.planner"),
])
def test_checker_sees_forbidden_leglab_imports(snippet: str, name: str) -> None:
    assert name in _leglab_names(_imports(snippet, "leglab.model.something"))


def test_checker_allows_the_inputs() -> None:
    src = "from leglab.errors import ConfigError\nfrom leglab.stance import eq10\nfrom leglab.model.params import Params"
    assert _leglab_names(_imports(src, "validate.mujoco.replay")) == ALLOWED_FROM_LEGLAB
    assert _leglab_names(_imports("import leglab", "validate.mujoco.replay")) == {"leglab"}  # the package: not allowed


# --- the project --------------------------------------------------------------------------------
def test_leglab_never_imports_an_engine() -> None:
    files = sorted((ROOT / "leglab").rglob("*.py"))
    assert len(files) > 10  # the whole analytic side is scanned
    for path in files:
        rel = path.relative_to(ROOT).with_suffix("")
        module = ".".join(rel.parts[:-1] if rel.name == "__init__" else rel.parts)
        bad = sorted(n for n in _imports(path.read_text(), module) if _is_mujoco(n) or _is_drake(n))
        assert not bad, f"{path.relative_to(ROOT)} imports {bad}"


@pytest.mark.parametrize("modules", [REPLAY_MODULES, DRAKE_MODULES], ids=["mujoco", "drake"])
def test_replays_take_from_leglab_only_inputs_and_eq10(modules: tuple[str, ...]) -> None:
    closure = _closure(modules)
    assert set(modules) <= set(closure)
    # Direct imports of the replays and of the validate modules they use: only the allowed leglab modules.
    for mod, names in closure.items():
        if mod.startswith("validate."):
            used = _leglab_names(names)
            assert used <= ALLOWED_FROM_LEGLAB, f"{mod} imports {sorted(used - ALLOWED_FROM_LEGLAB)} from leglab"
    # Nor through the leglab modules they import (leglab.model.params -> leglab.model.defaults, ...).
    reached = {m for mod, names in closure.items() for m in _leglab_names(names)} | set(closure)
    assert not reached & FORBIDDEN, sorted(reached & FORBIDDEN)
    # the scan reads the real files
    assert any(_is_mujoco(n) for n in closure["validate.mujoco.replay"])
    if modules == DRAKE_MODULES:
        assert any(_is_drake(n) for n in closure["validate.drake.model"])
        assert any(_is_drake(n) for n in closure["validate.drake.replay"])
