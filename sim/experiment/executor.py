"""The one seam the experiment's work goes through: run jobs, yield their results.

`execute(fn, jobs, workers)` maps a picklable function over picklable jobs, on
this process (workers = 1) or on a pool of local processes (`spawn`ed: MuJoCo's
GL contexts are not fork-safe), yielding (job, result) as each one finishes. A
later backend (Ray) goes behind the same signature.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import TypeVar

J = TypeVar("J")
R = TypeVar("R")


def execute(fn: Callable[[J], R], jobs: Iterable[J], workers: int) -> Iterator[tuple[J, R]]:
    """(job, fn(job)) for every job, in the order they finish.

    An exception in a job is raised here; the jobs not yet started are cancelled.
    """
    jobs = list(jobs)
    if workers <= 1 or len(jobs) <= 1:
        for job in jobs:
            yield job, fn(job)
        return
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(min(workers, len(jobs)), mp_context=context) as pool:
        pending = {pool.submit(fn, job): job for job in jobs}
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    yield pending.pop(future), future.result()
        finally:
            for future in pending:
                future.cancel()
