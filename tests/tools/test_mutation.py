"""tools/mutation on a tiny package of its own: a mutant the tests see is killed, an equivalent one
survives, a line no test reaches is reported as not covered, and the sample is deterministic.

Expected: by construction of the tiny package (``add(2, 3) == 5`` kills ``a - b``; ``(-x) ** 2`` with the
minus dropped is the same function; ``unused`` is never called by the tests).
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

from tools.mutation import mutants as mutation
from tools.mutation.runner import report, run

MODULE = textwrap.dedent('''
    """A tiny module."""


    def add(a: float, b: float) -> float:
        """The sum."""
        return a + b


    def square(x: float) -> float:
        return (-x) ** 2


    def unused(x: float) -> float:
        if x > 1:
            raise ValueError(f"x must be <= 1, got {x + 0.5}")
        return x
    ''')
TESTS = textwrap.dedent('''
    from tinypkg.mod import add, square


    def test_add():
        assert add(2, 3) == 5


    def test_square():
        assert square(3) == 9
    ''')


def _tiny(root: Path) -> None:
    (root / "tinypkg").mkdir()
    (root / "tinypkg" / "__init__.py").write_text('"""Tiny."""\n')
    (root / "tinypkg" / "mod.py").write_text(MODULE)
    (root / "tinytests").mkdir()
    (root / "tinytests" / "test_tiny_mod.py").write_text(TESTS)


def _by_line(mutants, text):
    return [m for m in mutants if text in m.original]


def test_canary_killed_equivalent_survives_uncovered_reported(tmp_path):
    _tiny(tmp_path)
    before = (tmp_path / "tinypkg" / "mod.py").read_text()
    mutants = mutation.collect(tmp_path, ["tinypkg"])
    # skipped: the docstrings, the annotations, the raise and its f-string
    assert not [m for m in mutants if "raise" in m.original or '"""' in m.original]
    canary = next(m for m in _by_line(mutants, "return a + b") if m.kind == "binop Add->Sub")
    equivalent = next(m for m in _by_line(mutants, "(-x) ** 2") if m.kind == "unary drop USub")
    uncovered = next(m for m in _by_line(mutants, "if x > 1"))
    chosen = [canary, equivalent, uncovered]
    run(tmp_path, {"tinypkg": ["tinytests"]}, chosen, sys.executable, log=lambda s: None)
    assert canary.status == "killed"
    assert equivalent.status == "survived"
    assert uncovered.status == "not covered"
    assert (tmp_path / "tinypkg" / "mod.py").read_text() == before  # the original tree is never written
    doc = report(chosen, ["tinypkg"])
    assert doc["packages"]["tinypkg"]["score"] == 1 / 3
    assert {(s["line"], s["status"]) for s in doc["survivors"]} == {(equivalent.line, "survived"),
                                                                    (uncovered.line, "not covered")}


def test_sample_is_deterministic(tmp_path):
    _tiny(tmp_path)
    mutants = mutation.collect(tmp_path, ["tinypkg"])
    assert len(mutants) >= 6
    keys = [m.key for m in mutation.sample(mutants, 4, seed=3)]
    assert keys == [m.key for m in mutation.sample(mutation.collect(tmp_path, ["tinypkg"]), 4, seed=3)]
    assert len(set(keys)) == 4
    others = {tuple(m.key for m in mutation.sample(mutants, 4, seed=s)) for s in range(10)}
    assert len(others) > 1  # the seed chooses


def test_mutated_source_parses_and_differs():
    src = "def f(x: int) -> bool:\n    return x < 2 and -x != 0\n"
    mutants = mutation.find_mutants("m.py", src)
    kinds = {m.kind for m in mutants}
    assert {"compare0 Lt->GtE", "boolop And->Or", "unary drop USub", "const 2->3", "const 0->1",
            "return not", "compare0 NotEq->Eq"} <= kinds
    for m in mutants:
        new = mutation.apply(src, m)
        compile(new, "m.py", "exec")
        assert new != src


def test_listed_equivalent_mutants_are_not_run_nor_scored(tmp_path):
    _tiny(tmp_path)
    mutants = mutation.collect(tmp_path, ["tinypkg"])
    listed = tmp_path / "equivalent.toml"
    listed.write_text('[[equivalent]]\npath = "tinypkg/mod.py"\nkind = "unary drop USub"\n'
                      'original = "    return (-x) ** 2"\nscope = "square"\nreason = "(-x)**2 == x**2"\n')
    assert mutation.mark_equivalent(mutants, listed) == 1
    (eq,) = [m for m in mutants if m.status == "equivalent"]
    assert eq.detail == "(-x)**2 == x**2" and "(-x) ** 2" in eq.original
    killed = next(m for m in mutants if m.kind == "binop Add->Sub")
    killed.status = "killed"
    doc = report([eq, killed], ["tinypkg"])
    assert doc["packages"]["tinypkg"]["score"] == 1.0 and doc["equivalent"][0]["reason"] == "(-x)**2 == x**2"

