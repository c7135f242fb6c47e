"""Run a list of independent, picklable jobs with one function: in this process, on a local process
pool or on a Dask distributed cluster. Used by ``python -m validate sweep`` and reusable by any
command whose work splits into jobs (a design search, a study).

What every engine guarantees:

- ``on_done(job, result)`` is called in this process, once per finished job, as it finishes (so a
  caller can save each result at once);
- ``progress(n)`` advances a progress bar by the job's weight;
- an interrupt (KeyboardInterrupt, which :func:`leglab.cli.guarded` also makes of SIGTERM) cancels the
  jobs not started, lets the running ones finish and hands their results to ``on_done`` before it
  propagates as :class:`Interrupted` (a second interrupt abandons them at once);
- local workers end when this process dies, even by SIGKILL (``PR_SET_PDEATHSIG``, Linux), and ignore
  the terminal's SIGINT (the parent decides what happens to running jobs);
- the number of local workers is capped by the number of jobs and the CPU count.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from leglab.errors import ConfigError

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


class Interrupted(KeyboardInterrupt):
    """An interrupt during :func:`run_jobs`; ``kept`` jobs finished (and were handed to on_done)."""

    def __init__(self, kept: int, abandoned: int, pending: int, message: str = ""):
        super().__init__(message or f"interrupted: {kept} job(s) finished and kept, {abandoned} running abandoned, "
                                    f"{pending} not started")
        self.kept, self.abandoned, self.pending = kept, abandoned, pending


@dataclass
class RunInfo:
    """What ran the jobs (for a command's JSON settings)."""

    engine: str = "none"
    workers: int | None = None
    note: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def cap_workers(requested: int | None, n_jobs: int) -> tuple[int, str]:
    """Local worker count: ``requested`` (None = the CPU count) capped by the jobs and the CPUs.

    Returns the count and a note saying why it was capped ("" if not). More processes than CPUs
    only add memory (each worker holds its own models) without adding speed.
    """
    cpus = os.cpu_count() or 1
    want = cpus if requested is None else requested
    if want == 0:
        return 0, ""
    n = max(1, min(want, n_jobs, cpus))
    why = []
    if want > n_jobs and n == n_jobs:
        why.append(f"{n_jobs} job(s)")
    if want > cpus and n == cpus:
        why.append(f"{cpus} CPU(s)")
    return n, (f"--workers {want} capped at {n} ({', '.join(why)})" if requested is not None and n < want else "")


def _worker_init(parent: int) -> None:
    """Pool worker start-up: die with the parent, leave SIGINT to the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def dask_client(address: str, timeout: str = "30s"):
    """A Dask client for ``address``; an unreachable scheduler is a ConfigError, not a traceback."""
    try:
        from dask.distributed import Client
    except ImportError:
        raise ConfigError("--scheduler needs the optional Dask extra: pip install 'leglab[dask]'") from None
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(f"--scheduler {address!r}: cannot connect ({exc}); allowed: the address of a running "
                          "Dask scheduler, e.g. tcp://127.0.0.1:8786") from None


def run_jobs(fn: Callable[[Any], Any], jobs: Sequence[Any], on_done: Callable[[Any, Any], None], *,
             workers: int | None = 0, scheduler: str | None = None,
             progress: Callable[[int], Any] | None = None, weight: Callable[[Any], int] = lambda job: 1,
             name: Callable[[Any, int], str] = lambda job, i: f"job-{i}") -> RunInfo:
    """Run ``fn(job)`` for every job; see the module docstring for the guarantees.

    Args:
        workers: local processes (0 = this process; None = the CPU count), capped by :func:`cap_workers`.
        scheduler: a Dask scheduler address (then ``workers`` is ignored).
        name: a unique Dask key per job (Dask caches by key).
    """
    info = RunInfo()
    if not jobs:
        return info
    step = progress or (lambda n: None)
    if scheduler:
        return _run_dask(fn, jobs, on_done, scheduler, step, weight, name, info)
    n, info.note = cap_workers(workers, len(jobs))
    if n == 0 or len(jobs) == 1:
        info.engine, info.workers = "in-process", 0
        for i, job in enumerate(jobs):
            try:
                res = fn(job)
            except KeyboardInterrupt:
                raise Interrupted(i, 1, len(jobs) - i - 1) from None
            on_done(job, res)
            step(weight(job))
        return info
    info.engine, info.workers = "concurrent.futures.ProcessPoolExecutor", n
    pool = ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_init, initargs=(os.getpid(),))
    futures: dict[Future, Any] = {}
    handled: set[Future] = set()
    try:
        futures = {pool.submit(fn, job): job for job in jobs}
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                _hand_over(fut, futures, handled, on_done, step, weight)
    except KeyboardInterrupt:
        raise _drain(pool, futures, handled, on_done, step, weight) from None
    except BaseException:
        _kill(pool)
        raise
    pool.shutdown(wait=True)
    return info


def _hand_over(fut: Future, futures: dict[Future, Any], handled: set[Future], on_done, step, weight) -> None:
    """Give one finished future's result to on_done (its exception propagates)."""
    handled.add(fut)
    job = futures[fut]
    on_done(job, fut.result())
    step(weight(job))


def _drain(pool: ProcessPoolExecutor, futures: dict[Future, Any], handled: set[Future], on_done, step,
           weight) -> Interrupted:
    """After an interrupt: cancel what has not started, keep what finishes (a 2nd interrupt: abandon)."""
    not_started = sum(1 for fut in futures if fut not in handled and fut.cancel())
    running = {fut for fut in futures if fut not in handled and not fut.cancelled()}
    abandoned = 0
    try:
        if running:
            print(f"interrupted: letting {len(running)} running job(s) finish to keep them (interrupt again to abandon "
                  "them)", file=sys.stderr, flush=True)
        while running:
            finished, running = wait(running, return_when=FIRST_COMPLETED)
            for fut in finished:
                if not fut.cancelled() and fut.exception() is None:
                    _hand_over(fut, futures, handled, on_done, step, weight)
                else:
                    abandoned += 1
    except KeyboardInterrupt:
        abandoned += len(running)
    finally:
        _kill(pool)
    kept = len(handled)
    return Interrupted(kept, abandoned, not_started)


def _kill(pool: ProcessPoolExecutor) -> None:
    """Stop a pool now: cancel queued jobs, kill its worker processes."""
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        if proc.is_alive():
            proc.kill()
    for proc in procs:
        proc.join(timeout=5)


def _run_dask(fn, jobs, on_done, address, step, weight, name, info: RunInfo) -> RunInfo:
    from dask.distributed import as_completed as dask_completed

    with dask_client(address) as client:
        info.engine = "dask.distributed"
        info.extra["dask_workers"] = len(client.scheduler_info().get("workers", {}))
        by_key = {}
        futures = []
        for i, job in enumerate(jobs):
            fut = client.submit(fn, job, key=name(job, i), pure=False)
            by_key[fut.key] = job
            futures.append(fut)
        kept = 0
        try:
            for fut in dask_completed(futures):
                on_done(by_key[fut.key], fut.result())
                kept += 1
                step(weight(by_key[fut.key]))
        except KeyboardInterrupt:
            left = [f for f in futures if not f.done()]
            client.cancel(left)
            raise Interrupted(kept, 0, len(left)) from None
    return info
