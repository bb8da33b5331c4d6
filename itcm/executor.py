"""The one seam every parallel piece of work goes through: map a function over jobs.

`execute(fn, jobs, workers, cluster=...)` yields `(job, fn(job))` as each job
finishes, `map_tasks(fn, jobs, workers=..., cluster=...)` yields `fn(job)` in job
order. Where the jobs run is a choice of the user, never of the result:

- local (default): this process for one worker or one job, else a pool of local
  processes (`spawn`ed: MuJoCo's GL contexts are not fork-safe);
- Ray (`cluster="ray"`, `"ray://HOST:PORT"`, or the `RAY_ADDRESS` environment
  variable with no `cluster` given): each job is a Ray task of one CPU, retried by
  Ray up to `max_retries` times when its worker process or node is lost. `workers`
  is then ignored: the cluster's CPUs bound the concurrency.

`fn`, the jobs, the initializer and its arguments must be picklable, and on Ray
importable on every node (the package installed there, `pip install
itcm-testbed[sim,cluster]`). `initializer(*initargs)` runs once per worker process
before its first job (on Ray: once per worker process and call), as
`concurrent.futures.ProcessPoolExecutor`'s does. An exception raised by a job is
raised here (on Ray: the job's own exception, not Ray's wrapper) and the jobs not
yet started are cancelled (on Ray the running ones too: Ray raises KeyboardInterrupt
in them; locally the pool's processes are terminated). The same holds when the
caller stops reading or is interrupted. Local worker processes die with this one
(`die_with_parent`), also when it is killed outright.

Ray is an optional dependency (the `[cluster]` extra); this module imports it only
when a cluster is asked for.
"""

from __future__ import annotations

import ctypes
import functools
import multiprocessing
import os
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, TypeVar

from itcm.errors import InvalidSetting, ItcmError

J = TypeVar("J")
R = TypeVar("R")

LOCAL = "local"
RAY = "ray"
RAY_CLIENT_PREFIX = "ray://"
# Ray's own default for tasks (ray.remote max_retries); a lost worker costs one retry.
MAX_RETRIES = 3
POLL_S = 0.2  # [s] between checks for a finished task (and for Ctrl-C)


_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent(parent: int) -> None:
    """In a worker process: be sent SIGTERM when the process `parent` dies (Linux;
    elsewhere nothing), and exit now if it has died already."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)


def _pool_worker(parent: int, initializer: Callable[..., Any] | None, initargs: tuple) -> None:
    die_with_parent(parent)
    if initializer is not None:
        initializer(*initargs)


def parse_cluster(text: str) -> str:
    """A `--cluster` value: `local`, `ray`, or `ray://HOST:PORT` (for argparse's `type`)."""
    if text in (LOCAL, RAY) or (
        text.startswith(RAY_CLIENT_PREFIX) and ":" in text[len(RAY_CLIENT_PREFIX) :]
    ):
        return text
    raise InvalidSetting(f"a cluster is 'local', 'ray' or 'ray://HOST:PORT', got {text!r}")


def resolve_cluster(cluster: str | None) -> str | None:
    """Where jobs run: None (local) or a Ray address (`ray`: Ray's own choice).

    No `cluster` means `RAY_ADDRESS` if set (Ray connects to it), else local.
    """
    if cluster is None:
        return RAY if os.environ.get("RAY_ADDRESS") else None
    cluster = parse_cluster(cluster)
    return None if cluster == LOCAL else cluster


def execute(
    fn: Callable[[J], R],
    jobs: Iterable[J],
    workers: int,
    *,
    cluster: str | None = None,
    initializer: Callable[..., Any] | None = None,
    initargs: tuple = (),
    max_retries: int = MAX_RETRIES,
) -> Iterator[tuple[J, R]]:
    """(job, fn(job)) for every job, in the order they finish (see the module docstring)."""
    jobs = list(jobs)
    address = resolve_cluster(cluster)
    if address is not None:
        yield from _ray_execute(
            fn, jobs, address, initializer, initargs, max_retries, ordered=False
        )
        return
    if workers <= 1 or len(jobs) <= 1:
        if initializer is not None and jobs:
            initializer(*initargs)
        for job in jobs:
            yield job, fn(job)
        return
    context = multiprocessing.get_context("spawn")
    others = set(multiprocessing.active_children())
    with ProcessPoolExecutor(
        min(workers, len(jobs)),
        context,
        initializer=_pool_worker,
        initargs=(os.getpid(), initializer, initargs),
    ) as pool:
        pending = {pool.submit(fn, job): job for job in jobs}
        try:
            while pending:
                finished, _ = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    yield pending.pop(future), future.result()
        finally:
            for future in pending:
                future.cancel()
            if pending:  # stopped early: the running jobs end now, not when they are done
                for process in set(multiprocessing.active_children()) - others:
                    process.terminate()


def map_tasks(
    fn: Callable[[J], R],
    jobs: Iterable[J],
    *,
    workers: int,
    cluster: str | None = None,
    initializer: Callable[..., Any] | None = None,
    initargs: tuple = (),
    max_retries: int = MAX_RETRIES,
    cancel: bool = True,
) -> Iterator[R]:
    """fn(job) for every job, in job order (see the module docstring).

    `cancel=False` leaves the Ray tasks running when the caller stops early (an
    interrupt): for tasks that the caller stops itself, cleanly (`ray.cancel` raises
    KeyboardInterrupt anywhere in a task, even inside a block that holds signals).
    """
    jobs = list(jobs)
    address = resolve_cluster(cluster)
    if address is not None:
        for _, result in _ray_execute(
            fn, jobs, address, initializer, initargs, max_retries, ordered=True, cancel=cancel
        ):
            yield result
        return
    done: dict[int, R] = {}
    following = 0
    indexed = functools.partial(_indexed, fn)
    for (i, _), result in execute(
        indexed, enumerate(jobs), workers, initializer=initializer, initargs=initargs
    ):
        done[i] = result
        while following in done:
            yield done.pop(following)
            following += 1


def _indexed(fn: Callable[[J], R], pair: tuple[int, J]) -> R:
    return fn(pair[1])


def _ray() -> Any:
    try:
        import ray
    except ImportError:
        raise InvalidSetting(
            "--cluster ray needs Ray: pip install 'itcm-testbed[cluster]'"
        ) from None
    return ray


def connect(address: str) -> Any:
    """The `ray` module, connected: to `ray://HOST:PORT`, or for `ray` to `RAY_ADDRESS`,
    else the cluster `ray start` started on this machine, else a new local instance.
    A connection made before (`ray.init` in this process) is used as it is."""
    ray = _ray()
    if not ray.is_initialized():
        main = threading.current_thread() is threading.main_thread()
        handler = signal.getsignal(signal.SIGTERM) if main else None
        try:
            ray.init(address=None if address == RAY else address, log_to_driver=False)
        except (ConnectionError, RuntimeError, ValueError) as err:
            raise InvalidSetting(f"cannot connect to the Ray cluster {address!r}: {err}") from None
        if main:  # ray.init sets its own SIGTERM handler; the caller's stays in charge
            signal.signal(signal.SIGTERM, handler)
    return ray


_initialised: dict[str, str] = {}  # a Ray worker process's last initializer run (call id)


def _ray_job(
    fn: Callable[[J], R],
    initializer: Callable[..., Any] | None,
    initargs: tuple,
    call: str,
    job: J,
) -> R:
    """One job in a Ray worker; the call's initializer first if this process has not run it."""
    if initializer is not None and _initialised.get("call") != call:
        initializer(*initargs)
        _initialised["call"] = call
    return fn(job)


@functools.cache
def _remote(max_retries: int) -> Any:
    return _ray().remote(num_cpus=1, max_retries=max_retries)(_ray_job)


def _ray_execute(
    fn: Callable[[J], R],
    jobs: list[J],
    address: str,
    initializer: Callable[..., Any] | None,
    initargs: tuple,
    max_retries: int,
    ordered: bool,
    cancel: bool = True,
) -> Iterator[tuple[J, R]]:
    """The jobs as Ray tasks: (job, result) in job order or as they finish."""
    if not jobs:
        return
    ray = connect(address)
    task = _remote(max_retries)
    fn_ref, args_ref = ray.put(fn), ray.put(initargs)
    call = uuid.uuid4().hex  # names this call's initializer runs; no effect on results
    refs = [task.remote(fn_ref, initializer, args_ref, call, job) for job in jobs]
    job_of = dict(zip(refs, jobs, strict=True))
    pending = list(refs)
    try:
        while pending:
            # Poll, and sleep here between polls: a signal that lands inside a blocking
            # ray.get / ray.wait waits for the task, or comes out as a plain
            # KeyboardInterrupt (a SIGTERM's `Terminated` lost).
            ready, _ = ray.wait(pending[:1] if ordered else pending, timeout=0)
            if ready:
                pending.remove(ready[0])
                yield job_of[ready[0]], _get(ray, ready[0])
            else:
                time.sleep(POLL_S)
    finally:
        for ref in pending if cancel else ():  # a caller that must see them end waits
            ray.cancel(ref)


def _get(ray: Any, ref: Any) -> Any:
    """A task's result; its own exception if it raised one, an `ItcmError` if Ray lost it."""
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as err:
        cause = err.cause
        raise (cause if isinstance(cause, BaseException) else err) from None
    except ray.exceptions.RayError as err:
        raise ItcmError(f"a Ray task was lost after its retries: {err}") from None
