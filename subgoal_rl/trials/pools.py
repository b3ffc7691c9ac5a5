"""Run many jobs, locally or on Dask, with results identical to serial.

:func:`run_jobs` runs a list of :class:`~subgoal_rl.trials.jobs.Job` on a backend and returns
their summaries in order. The two backends: :func:`local_backend` (worker processes of this
machine) and :func:`dask_backend` (tasks of a Dask distributed cluster, the optional extra
``dask``: a scheduler address ``tcp://HOST:PORT``, a local cluster of N workers, or a client
the caller made). Dask is imported only when jobs run on it.
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Protocol

from subgoal_rl.errors import ParameterError
from subgoal_rl.trials import jobs as _jobs
from subgoal_rl.trials.jobs import Job, Summary


def default_jobs() -> int:
    """The number of worker processes by default: every core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


class Cache(Protocol):
    """Where finished jobs are kept (see :class:`subgoal_rl.trials.store.ResultCache`)."""

    def get(self, job: Job) -> Summary | None:
        """The summary of a finished job, or None."""

    def put(self, job: Job, summary: Summary) -> None:
        """Keep the summary of a finished job."""


Backend = Callable[[Sequence[Job]], Iterator[tuple[int, Summary]]]
"""Where jobs run: given jobs, yields (position in the list, summary) as each one finishes."""


PARENT_POLL_SECONDS = 1.0
"""How often a worker's watchdog checks that its parent process is still alive."""

_PR_SET_PDEATHSIG = 1
"""The ``prctl`` option of Linux that signals a process when its parent dies."""


def _die_with(parent: int) -> None:
    """Make this worker process exit when process ``parent`` dies (kill -9 included).

    On Linux the kernel sends SIGKILL at the parent's death (``prctl(PR_SET_PDEATHSIG)``);
    everywhere, a daemon thread also checks every :data:`PARENT_POLL_SECONDS` that the parent
    is still this process's parent and ends the process if not. Ctrl-C is left to the parent
    (SIGINT ignored here), which stops the workers itself, so a worker never prints a traceback.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stop a pool at once: cancel what has not started, kill the workers, wait for them.

    Killing the workers before the shutdown keeps the pool's manager thread from writing to
    pipes that are closing (the "Bad file descriptor" traceback after Ctrl-C).
    """
    processes = list(getattr(pool, "_processes", {}).values())
    for process in processes:
        with contextlib.suppress(OSError, ValueError):
            process.kill()
    for process in processes:
        with contextlib.suppress(OSError, ValueError, AssertionError):
            process.join()
    with contextlib.suppress(Exception):
        pool.shutdown(wait=True, cancel_futures=True)


MAX_WORKERS = 256
"""The most worker processes of a local pool or a local Dask cluster (``--jobs``,
``--dask-workers``): each is a Python process of about 160 MiB, so 256 of them need 40 GiB; a
larger cluster is given by its scheduler's address."""


def check_workers(workers: object, name: str = "workers") -> None:
    """Check a number of worker processes: None (the default) or an integer 1..MAX_WORKERS.

    Raises:
        ParameterError: not an integer, below 1 or above :data:`MAX_WORKERS`.
    """
    if workers is None:
        return
    if isinstance(workers, bool) or not isinstance(workers, int):
        raise ParameterError(f"{name} must be an integer >= 1, got {type(workers).__name__}")
    if workers < 1:
        raise ParameterError(f"{name} must be >= 1, got {workers}")
    if workers > MAX_WORKERS:
        raise ParameterError(f"{name} must be <= {MAX_WORKERS}, got {workers}")


def local_backend(workers: int | None = None) -> Backend:
    """Run jobs in ``workers`` local processes (default: all cores; 1: in this process).

    The worker processes end when this process dies, even by kill -9 (see :func:`_die_with`);
    on any exception here (Ctrl-C, SIGTERM made one by the command line) they are killed.

    Raises:
        ParameterError: ``workers`` not None nor an integer 1..:data:`MAX_WORKERS`.
    """
    check_workers(workers)

    def run_local(jobs: Sequence[Job]) -> Iterator[tuple[int, Summary]]:
        n = default_jobs() if workers is None else workers
        if n <= 1 or len(jobs) <= 1:
            for k, job in enumerate(jobs):
                yield k, _jobs.run_job(job)
            return
        pool = ProcessPoolExecutor(
            max_workers=min(n, len(jobs)), initializer=_die_with, initargs=(os.getpid(),)
        )
        try:
            futures = {pool.submit(_jobs.run_job, job): k for k, job in enumerate(jobs)}
            for future in as_completed(futures):
                yield futures[future], future.result()
        except BaseException:
            _stop(pool)
            raise
        pool.shutdown(wait=True)

    return run_local


def dask_backend(
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    client: Any = None,
) -> Backend:
    """Run jobs as tasks on Dask distributed, one task per job (a runner backend).

    Exactly one of ``client`` (an existing ``distributed.Client``), ``scheduler`` (an address
    such as ``tcp://HOST:PORT``) or ``workers`` (start a local cluster of that many worker
    processes, one thread each, on the loopback interface, without a dashboard) says where.
    A cluster or client started here is closed when the jobs are done.

    Raises:
        ParameterError: not exactly one of them, ``workers`` outside 1..:data:`MAX_WORKERS`,
            or Dask not installed.
    """
    if sum(x is not None for x in (scheduler, workers, client)) != 1:
        raise ParameterError("give exactly one of a Dask scheduler address, workers or a client")
    check_workers(workers)
    try:
        distributed: Any = importlib.import_module("distributed")
    except ImportError:
        raise ParameterError(
            "running on Dask needs the optional extra 'dask' "
            "(in the checkout: pip install -e '.[dask]')"
        ) from None

    def run_on_cluster(jobs: Sequence[Job]) -> Iterator[tuple[int, Summary]]:
        cluster = None
        own = client
        if workers is not None:
            # Port 0: the scheduler's HTTP server (started even without a dashboard) takes a
            # free port, so that two clusters on one machine do not collide on 8787.
            cluster = distributed.LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                host="127.0.0.1",
                dashboard_address=None,
                # No dashboard; the scheduler's own HTTP server (health, metrics) on a free
                # loopback port, not on 8787, which another cluster may hold.
                scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
            )
            own = distributed.Client(cluster)
        elif scheduler is not None:
            own = connect(distributed, scheduler)
        try:
            futures = own.map(_jobs.run_job, list(jobs), pure=False)
            position = {future.key: k for k, future in enumerate(futures)}
            for future in distributed.as_completed(futures):
                yield position[future.key], future.result()
        finally:
            if own is not client:
                own.close()
            if cluster is not None:
                cluster.close()

    return run_on_cluster


SCHEDULER_TIMEOUT = "10s"
"""How long to try to reach a Dask scheduler before giving up with a one-line error."""


def connect(distributed: Any, scheduler: str) -> Any:
    """A ``distributed.Client`` of the scheduler at ``scheduler``.

    Args:
        distributed: the imported ``distributed`` module.
        scheduler: the address, ``tcp://HOST:PORT`` (or another protocol Dask knows).

    Returns:
        The client.

    Raises:
        ParameterError: a malformed address, or no scheduler answers there in
            :data:`SCHEDULER_TIMEOUT`.
    """
    try:
        return distributed.Client(scheduler, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        reason = " ".join(str(exc).split())[:160] or type(exc).__name__
        raise ParameterError(
            f"--scheduler {scheduler!r}: cannot connect to a Dask scheduler there ({reason})"
        ) from None


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    cache: Cache | None = None,
    backend: Backend | None = None,
) -> list[Summary]:
    """Run every job and return the summaries in the order of ``jobs``.

    Args:
        jobs: the trials to run.
        workers: local worker processes (default: all cores); 1 runs serially in this process.
        progress: called with (finished, total) after each job (cached ones count at once).
        cache: where finished jobs are looked up first and kept as soon as each finishes.
        backend: where the jobs run (default: :func:`local_backend` with ``workers``), e.g.
            :func:`dask_backend`.

    Returns:
        One summary per job, in order; identical whatever the backend and number of workers.

    Raises:
        ParameterError: a ``cache`` without ``get`` and ``put`` (checked before any job runs).
    """
    if cache is not None and not all(callable(getattr(cache, m, None)) for m in ("get", "put")):
        raise ParameterError(
            "cache must have get(job) and put(job, summary), as a ResultCache "
            f"(subgoal_rl.trials.store) has; got {type(cache).__name__}"
        )
    backend = local_backend(workers) if backend is None else backend
    results: list[Summary | None] = [None] * len(jobs)
    if cache is not None:
        results = [cache.get(job) for job in jobs]
    todo = [k for k, r in enumerate(results) if r is None]
    done = len(jobs) - len(todo)
    if progress is not None and done:
        progress(done, len(jobs))
    if todo:
        finished = backend([jobs[k] for k in todo])
        try:
            for position, summary in finished:
                k = todo[position]
                results[k] = summary
                if cache is not None:
                    cache.put(jobs[k], summary)
                done += 1
                if progress is not None:
                    progress(done, len(jobs))
        finally:
            # An error here (a cache file that cannot be written) stops the backend's workers
            # now, not when the generator is collected.
            close = getattr(finished, "close", None)
            if close is not None:
                close()
    return [r for r in results if r is not None]


def run_on_dask(
    jobs: Sequence[Job],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    client: Any = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Summary]:
    """Run every job as one task on Dask distributed; summaries in the order of ``jobs``.

    See :func:`dask_backend` for ``scheduler``, ``workers`` and ``client``.

    Raises:
        ParameterError: not exactly one of them, ``workers`` outside 1..:data:`MAX_WORKERS`,
            or Dask not installed.
    """
    backend = dask_backend(scheduler=scheduler, workers=workers, client=client)
    return run_jobs(jobs, progress=progress, backend=backend)
