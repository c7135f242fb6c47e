"""Mutation testing of the physics core: how many small source changes do the tests catch?

Each mutant is one small change to one module of ``leglab/model``, ``leglab/stance`` or ``leglab/contact``:

- operator swaps: ``+``/``-``, ``*``/``/``, ``//`` -> ``*``, ``**`` -> ``*``, ``and``/``or``;
- comparison flips to the negation: ``<`` -> ``>=``, ``<=`` -> ``>``, ``==`` -> ``!=``, ``is`` -> ``is not``,
  ``in`` -> ``not in`` (and back);
- numeric constants: ``0`` -> ``1``, an int ``n`` -> ``n + 1``, a float ``x`` -> ``x * 1.01`` (``0.0`` -> ``1.0``);
  ``True``/``False`` swapped;
- a unary minus dropped (``-x`` -> ``x``), ``not x`` -> ``x``;
- return values: ``return e`` -> ``return not (e)`` in a function annotated ``-> bool``, ``return 0.0`` in one
  annotated ``-> float``.

Skipped (no behaviour a physics test should hold): docstrings and other string constants, type hints
(annotations of arguments, returns and variables), f-strings, everything inside a ``raise`` statement (the
error message's construction; the condition that leads to it is mutated), calls to ``print``, ``warnings.warn``
and loggers, ``assert`` statements, ``__all__`` and the table of accepted input ranges (``RULES``: input policy,
tested by tests/cli, not physics), and lines marked ``# no mutate``.

The working tree is never touched: the repository's files (``git ls-files -co --exclude-standard``, or every
file when there is no git) are copied into a temporary folder per worker, the mutant is written there, and
pytest runs in that copy (``-x -q -p no:cacheprovider``) with PYTHONPATH set to it; that the copy's package
is the one imported is checked before any mutant runs. A baseline run of each package's tests on the unmutated
copy, traced, must pass; it gives the per-mutant timeout (a mutant that runs past it counts as killed by
timeout) and the lines the tests execute: a mutant on a line they never reach survives without a run
(``not covered``).

Known equivalent mutants (no behaviour change, or only below rounding) are listed with a one-line reason in
``tools/mutation/equivalent.toml``: not run, not scored, reported. The score is (killed + timeout) over the
rest; ``not covered`` counts as survived. Each package's tests (``SELECTION`` in ``__main__``) are its own
folder plus the cross-cutting fast tests that reach its code, chosen by measuring coverage and time.

Usage: ``python -m tools.mutation [--package leglab/model]... [--sample N --seed S] [--workers W]
[--min-score 0.9] [--json FILE] [--list]``; progress on stderr, a summary on stdout; exit 1 below ``--min-score``.
"""
