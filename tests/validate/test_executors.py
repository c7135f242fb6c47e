"""validate.executors: the generic job runner the sweep (and other commands) use."""

from __future__ import annotations

import os

import pytest

from validate.executors import cap_workers, run_jobs


def _square(x: int) -> int:
    return x * x


@pytest.mark.parametrize("workers", [0, 2])
def test_every_job_is_handed_to_on_done_once(workers: int) -> None:
    got: dict[int, int] = {}
    steps: list[int] = []
    info = run_jobs(_square, [1, 2, 3], lambda job, res: got.setdefault(job, res), workers=workers,
                    progress=steps.append, weight=lambda job: job)
    assert got == {1: 1, 2: 4, 3: 9}
    assert sorted(steps) == [1, 2, 3]
    assert info.engine == ("in-process" if workers == 0 else "concurrent.futures.ProcessPoolExecutor")


def test_worker_count_is_capped_by_jobs_and_cpus() -> None:
    cpus = os.cpu_count() or 1
    n, note = cap_workers(1000, 3)
    assert n == min(3, cpus) and "capped" in note and "1000" in note
    assert cap_workers(0, 5) == (0, "")
    assert cap_workers(None, 1000)[0] == cpus and cap_workers(None, 1000)[1] == ""  # the default is not "capped"


def _fail(x: int) -> int:
    raise ValueError(f"job {x} failed")


def test_a_failing_job_propagates_and_stops_the_pool() -> None:
    with pytest.raises(ValueError, match="failed"):
        run_jobs(_fail, [1, 2], lambda job, res: None, workers=2)
