"""What the command lines of leglab and validate share: config arguments and error handling."""

from __future__ import annotations

import argparse
import re
import signal
import sys
from collections.abc import Callable
from typing import NoReturn

from leglab.errors import ConfigError, LeglabError, OutputError, PlanError, SimulationError
from leglab.model.defaults import DEFAULTS
from leglab.outputs import published

# Exit statuses of every command (README.md, "Exit statuses").
EXIT_OK = 0
EXIT_CHECK = 1  # validate --check: a case expected to agree is outside tolerance
EXIT_BAD_INPUT = 2  # a ConfigError: bad parameters, options or paths; nothing written
EXIT_DIVERGED = 3  # an impossible plan (PlanError) or a simulation that diverged (SimulationError)
EXIT_WRITE = 4  # an output file could not be written (a full disk); nothing partial written
EXIT_INTERRUPTED = 130  # SIGINT / SIGTERM


# True once a command runs as its own process (run_process): guarded() then ignores SIGINT and SIGTERM
# as soon as the status is decided, not only from exit_with on (a signal in between would kill it by -15)
_AS_PROCESS = False
SEED_MAX = 2**32 - 1  # numpy's and scipy's seeds are 0 .. 2**32 - 1


def plain(doc: str | None) -> str:
    """A docstring as ``--help`` shows it: Sphinx roles and double back-quotes dropped (:mod:`a.b` -> a.b,
    :func:`~a.b` -> b, ``x`` -> x)."""
    text = doc or ""
    text = re.sub(r":[a-z]+:`~[\w.]*?\.?(\w+)`", r"\1", text)
    text = re.sub(r":[a-z]+:`([^`]+)`", r"\1", text)
    return text.replace("``", "")


def seed(text: str) -> int:
    """argparse type of --seed: an integer 0 .. 2**32 - 1 (numpy's range), else a clear usage error."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:60]!r} is not an integer; allowed: 0 .. {SEED_MAX}") from None
    if not 0 <= v <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"{v if abs(v) < 10**30 else str(v)[:30] + '...'} is out of range; allowed: "
                                         f"an integer 0 .. {SEED_MAX} (2**32 - 1, numpy's seed range)")
    return v


def number_list(allowed: str) -> Callable[[str], list[float]]:
    """argparse type of a comma-separated list of numbers; ``allowed`` says what the list holds (its
    units and an example) in the usage error."""
    def parse(text: str) -> list[float]:
        try:
            return [float(x) for x in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: allowed: {allowed}") from None
    return parse


def add_config_args(parser: argparse.ArgumentParser) -> None:
    """--config FILE and repeatable --set section.key=value."""
    parser.add_argument("--config", metavar="FILE",
                        help=f"TOML parameter file (sections {', '.join(DEFAULTS)}; every key in leglab/model/defaults.py)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="override one parameter, e.g. --set leg.m=2.5 (repeatable)")


def guarded(func: Callable[[argparse.Namespace], int], args: argparse.Namespace,
            interrupted: str = "interrupted: nothing was written") -> int:
    """Run a command: a LeglabError is a clear message and its exit status (above), an interrupt 130.

    SIGTERM (a killed job, a CI time-out) is turned into KeyboardInterrupt so that the staging
    folders of :func:`leglab.outputs.staged_output` are removed on the way out; the caller's SIGTERM
    handler is back once the status is decided (a process, :func:`run_process`, ignores both signals from
    then on and ends by :func:`exit_with`). An
    interrupt after this run's outputs were published (the publish holds signals until it is
    complete) says so instead of ``interrupted``.
    """
    before = len(published())
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        status = func(args)
    except (PlanError, SimulationError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        status = EXIT_DIVERGED
    except OutputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        status = EXIT_WRITE
    except (ConfigError, LeglabError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        status = EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:
        written = published()[before:]
        if written:
            where = ", ".join(f"{d}/" for d in written)
            print(f"interrupted after the outputs were written completely to {where} (they are complete and kept)",
                  file=sys.stderr)
        else:  # an interrupt raised with a message (e.g. by validate.executors) says what was kept
            print(str(exc) if str(exc) else interrupted, file=sys.stderr)
        status = EXIT_INTERRUPTED
    finally:
        if _AS_PROCESS:  # the status is decided: a signal from here on no longer changes it (exit_with)
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        else:
            signal.signal(signal.SIGTERM, previous)  # the caller's (a test's) handler again
    return status


def run_process(main: Callable[[], int]) -> NoReturn:
    """A command as its own process: ``main()`` (which runs :func:`guarded`), then :func:`exit_with` its status."""
    global _AS_PROCESS
    _AS_PROCESS = True
    exit_with(main())


def exit_with(status: int) -> NoReturn:
    """End the process with ``status``: SIGINT and SIGTERM are ignored from here, so that one arriving
    while the interpreter shuts down (tenths of a second with numpy and matplotlib loaded) does not kill
    the process by the signal (exit 143) after its work is done and its status decided."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    sys.exit(status)


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt
