"""What the command lines of leglab and validate share: config arguments and error handling."""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Callable

from leglab.errors import ConfigError, LeglabError, OutputError, PlanError, SimulationError

# Exit statuses of every command (README.md, "Exit statuses").
EXIT_OK = 0
EXIT_CHECK = 1  # validate --check: a case expected to agree is outside tolerance
EXIT_BAD_INPUT = 2  # a ConfigError: bad parameters, options or paths; nothing written
EXIT_DIVERGED = 3  # an impossible plan (PlanError) or a simulation that diverged (SimulationError)
EXIT_WRITE = 4  # an output file could not be written (a full disk); nothing partial written
EXIT_INTERRUPTED = 130  # SIGINT / SIGTERM


def add_config_args(parser: argparse.ArgumentParser) -> None:
    """--config FILE and repeatable --set section.key=value."""
    parser.add_argument("--config", metavar="FILE", help="TOML parameter file (sections leg, spring, plan, sim)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="override one parameter, e.g. --set leg.m=2.5 (repeatable)")


def guarded(func: Callable[[argparse.Namespace], int], args: argparse.Namespace,
            interrupted: str = "interrupted: nothing was written") -> int:
    """Run a command: a LeglabError is a clear message and its exit status (above), an interrupt 130.

    SIGTERM (a killed job, a CI time-out) is turned into KeyboardInterrupt so that the staging
    folders of :func:`leglab.outputs.staged_output` are removed on the way out.
    """
    signal.signal(signal.SIGTERM, _terminate)
    try:
        return func(args)
    except (PlanError, SimulationError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_DIVERGED
    except OutputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_WRITE
    except (ConfigError, LeglabError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        # An interrupt raised with a message (e.g. by validate.executors) says what was kept.
        print(str(exc) if str(exc) else interrupted, file=sys.stderr)
        return EXIT_INTERRUPTED


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt
