"""Every command of the project, found automatically, with its argparse parser and how to run it.

- ``python -m leglab NAME``: the subparsers of :func:`leglab.__main__.build_parser`;
- ``python -m validate`` and ``python -m validate NAME``: :data:`validate.__main__.SUBCOMMANDS`;
- ``python -m validate.studies.NAME`` (every module of the package with a ``main``) and
  ``python -m validate.bench``: each module's ``main(argv)`` and its parser (``build_parser()``, or the
  one ``main`` builds, caught as it parses).

A command added in any of these places gets the campaign's probes without being listed here.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
from dataclasses import dataclass
from typing import Callable

import leglab.__main__ as leglab_main
import validate.__main__ as validate_main
import validate.studies


@dataclass(frozen=True)
class Command:
    name: str  # as typed: "validate sweep"
    module: str  # for python -m
    args: tuple[str, ...]  # the subcommand's words after the module
    parser: argparse.ArgumentParser
    main: Callable[[list[str]], int]

    @property
    def argv(self) -> list[str]:
        """The command line before its options: ["-m", module, *args]."""
        return ["-m", self.module, *self.args]

    def run(self, options: list[str]) -> int:
        """Run in this process (the exit status; argparse's SystemExit turned into its code)."""
        try:
            return self.main([*self.args, *options])
        except SystemExit as exc:
            return exc.code if isinstance(exc.code, int) else 2

    def options(self) -> dict[str, argparse.Action]:
        """Every option string (the long one) -> its action, help and hidden ones included."""
        out = {}
        for action in self.parser._actions:
            longs = [o for o in action.option_strings if o.startswith("--")]
            if longs and not isinstance(action, argparse._HelpAction):
                out[longs[0]] = action
        return out


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


class _Caught(Exception):
    def __init__(self, parser: argparse.ArgumentParser):
        self.parser = parser


def _parser_of(mod) -> argparse.ArgumentParser:
    """The module's parser: its build_parser(), else the parser its main() builds (stopped at parse_args)."""
    if hasattr(mod, "build_parser"):
        return mod.build_parser()

    def catch(self, *args, **kwargs):
        raise _Caught(self)

    real = argparse.ArgumentParser.parse_args
    argparse.ArgumentParser.parse_args = catch
    try:
        mod.main([])
    except _Caught as caught:
        return caught.parser
    finally:
        argparse.ArgumentParser.parse_args = real
    raise AssertionError(f"{mod.__name__}.main() parsed no command line")


def discover() -> list[Command]:
    """Every command (see the module docstring)."""
    cmds = [Command(f"leglab {name}", "leglab", (name,), sub, leglab_main.main)
            for name, sub in _subparsers(leglab_main.build_parser()).items()]
    cmds.append(Command("validate", "validate", (), validate_main.build_parser(), validate_main.main))
    cmds += [Command(f"validate {name}", "validate", (name,), validate_main.build_parser(name), validate_main.main)
             for name in validate_main.SUBCOMMANDS]
    modules = [f"validate.studies.{m.name}" for m in pkgutil.iter_modules(validate.studies.__path__)]
    for name in [*modules, "validate.bench.__main__"]:
        mod = importlib.import_module(name)
        if not callable(getattr(mod, "main", None)):
            continue  # a helper module of the package, not a command
        module = name.removesuffix(".__main__")
        cmds.append(Command(module, module, (), _parser_of(mod), mod.main))
    return cmds
