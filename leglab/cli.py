"""What the command lines of leglab and validate share: config arguments and error handling."""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Callable

from leglab.errors import LeglabError


def add_config_args(parser: argparse.ArgumentParser) -> None:
    """--config FILE and repeatable --set section.key=value."""
    parser.add_argument("--config", metavar="FILE", help="TOML parameter file (sections leg, spring, plan, sim)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="override one parameter, e.g. --set leg.m=2.5 (repeatable)")


def guarded(func: Callable[[argparse.Namespace], int], args: argparse.Namespace,
            interrupted: str = "interrupted: nothing was written") -> int:
    """Run a command: a LeglabError is a clear message and exit 2, an interrupt exit 130.

    SIGTERM (a killed job, a CI time-out) is turned into KeyboardInterrupt so that the staging
    folders of :func:`leglab.artifacts.staged_output` are removed on the way out.
    """
    signal.signal(signal.SIGTERM, _terminate)
    try:
        return func(args)
    except LeglabError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        # An interrupt raised with a message (e.g. by validate.executors) says what was kept.
        print(str(exc) if str(exc) else interrupted, file=sys.stderr)
        return 130


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt
