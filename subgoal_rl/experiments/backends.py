"""Run many learning trials, locally or on Dask, with results identical to serial.

A :class:`Job` names everything that determines a trial (world, subgoal graph, parameters,
seed, engine) and :class:`Summary` is what is kept of it; :func:`run_jobs` runs a list of them
on a backend and returns their summaries in order. The two backends: :func:`local_backend`
(worker processes of this machine) and :func:`dask_backend` (tasks of a Dask distributed
cluster, the optional extra ``dask``: a scheduler address ``tcp://HOST:PORT``, a local cluster
of N workers, or a client the caller made). A trial is a pure function of its job, so the
summaries are identical wherever they ran. Dask is imported only when jobs run on it.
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
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from subgoal_rl import engine, records
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult, greedy_path, subgoal_walks
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds import load_world


@dataclass(frozen=True)
class Job:
    """One learning trial: a world (built-in name or map path), a graph text and a config."""

    world: str
    subgoals: str
    config: LearnConfig
    engine: str = "auto"

    def describe(self) -> dict[str, Any]:
        """A JSON-able description of the job (used for cache keys and provenance)."""
        return {
            "world": self.world,
            "subgoals": self.subgoals,
            "engine": engine.resolve(self.engine, self.config.extensions),
            "config": records.to_json(self.config),
        }


Runs = tuple[tuple[Any, int], ...]
"""A run-length encoded sequence: ((value, count), ...)."""


def encode_runs(values: Sequence[Any]) -> Runs:
    """Run-length encode a sequence (values compared with ==; floats keep their exact bits)."""
    runs: list[tuple[Any, int]] = []
    for v in values:
        if runs and runs[-1][0] == v:
            runs[-1] = (v, runs[-1][1] + 1)
        else:
            runs.append((v, 1))
    return tuple(runs)


def decode_runs(runs: Runs) -> list[Any]:
    """The inverse of :func:`encode_runs`."""
    out: list[Any] = []
    for value, count in runs:
        out.extend([value] * count)
    return out


@dataclass(frozen=True)
class Summary:
    """What an experiment keeps of a trial: measurements, histories (run-length encoded, so
    that 200000-episode runs stay small) and the final greedy path.

    Attributes:
        first_arrival, first_optimal, optimal_length, steps: as in TrialResult.
        episodes: the number of episodes run.
        lengths: greedy rollout length after each episode (None: failed), encoded.
        c, d: one encoded history per subgoal (the value after each episode).
        path: the states of the final greedy path from the start.
        verdicts: per subgoal, the control's (redundant, harmful) verdicts over the trial
            (``TrialResult.verdicts``, E-3).
        walks: per subgoal, the steps of the walk through it after the trial
            (:func:`~subgoal_rl.learner.subgoal_walks`; None: the walk failed).
    """

    first_arrival: int | None
    first_optimal: int | None
    optimal_length: int
    steps: int
    episodes: int
    lengths: Runs
    c: tuple[Runs, ...]
    d: tuple[Runs, ...]
    path: tuple[int, ...]
    verdicts: tuple[tuple[int, int], ...] = ()
    walks: tuple[int | None, ...] = ()

    @classmethod
    def of(
        cls,
        result: TrialResult,
        path: Sequence[int] = (),
        walks: Sequence[int | None] = (),
    ) -> Summary:
        """Summarise a trial result (``path``: its final greedy path, ``walks``: the walk
        through each subgoal, if wanted)."""
        return cls(
            first_arrival=result.first_arrival,
            first_optimal=result.first_optimal,
            optimal_length=result.optimal_length,
            steps=result.steps,
            episodes=result.episodes,
            lengths=encode_runs(result.greedy_lengths),
            c=tuple(encode_runs(col) for col in result.c.T.tolist()),
            d=tuple(encode_runs(col) for col in result.d.T.tolist()),
            path=tuple(path),
            verdicts=tuple((int(r), int(h)) for r, h in result.verdicts.tolist()),
            walks=tuple(walks),
        )

    def greedy_lengths(self) -> list[int | None]:
        """The greedy rollout length after each episode."""
        return decode_runs(self.lengths)

    def history(self, kind: str) -> FloatArray:
        """The history of ``kind`` ("c" or "d"), shape (episodes, n)."""
        cols = self.c if kind == "c" else self.d
        if not cols:
            return np.zeros((self.episodes, 0))
        return np.array([decode_runs(col) for col in cols], dtype=np.float64).T

    def at(self, kind: str, episode: int) -> tuple[float, ...]:
        """The coefficients ``kind`` after the 1-based ``episode`` (clamped to the last)."""
        k = min(episode, self.episodes)
        values = []
        for col in self.c if kind == "c" else self.d:
            seen = 0
            for value, count in col:
                seen += count
                if seen >= k:
                    values.append(float(value))
                    break
        return tuple(values)

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (floats round-trip exactly through ``json``)."""
        data: dict[str, Any] = records.to_json(self)
        return data

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Summary:
        """The inverse of :meth:`to_json`."""
        return records.from_json(cls, data)


def run_job(job: Job) -> Summary:
    """Run one job in this process."""
    dynamics = load_world(job.world)
    graph = SubgoalGraph.parse(job.subgoals)
    result = engine.run(dynamics, graph, job.config, engine=job.engine)
    c, d = np.ones(graph.n), np.ones(graph.n)
    if result.episodes:
        c, d = result.c[-1], result.d[-1]
    path, _ = greedy_path(dynamics, result.q, result.q_sub, c, d, job.config.max_steps)
    walks = subgoal_walks(dynamics, graph, result.q, result.q_sub, c, d, job.config.max_steps)
    return Summary.of(result, path, walks)


def default_jobs() -> int:
    """The number of worker processes by default: every core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


class Cache(Protocol):
    """Where finished jobs are kept (see :class:`subgoal_rl.experiments.store.ResultCache`)."""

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


def local_backend(workers: int | None = None) -> Backend:
    """Run jobs in ``workers`` local processes (default: all cores; 1: in this process).

    The worker processes end when this process dies, even by kill -9 (see :func:`_die_with`);
    on any exception here (Ctrl-C, SIGTERM made one by the command line) they are killed.
    """

    def run_local(jobs: Sequence[Job]) -> Iterator[tuple[int, Summary]]:
        n = default_jobs() if workers is None else workers
        if n <= 1 or len(jobs) <= 1:
            for k, job in enumerate(jobs):
                yield k, run_job(job)
            return
        pool = ProcessPoolExecutor(
            max_workers=min(n, len(jobs)), initializer=_die_with, initargs=(os.getpid(),)
        )
        try:
            futures = {pool.submit(run_job, job): k for k, job in enumerate(jobs)}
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
    processes, one thread each, on the loopback interface) says where. A cluster or client
    started here is closed when the jobs are done.

    Raises:
        ParameterError: not exactly one of them, ``workers`` < 1, or Dask not installed.
    """
    if sum(x is not None for x in (scheduler, workers, client)) != 1:
        raise ParameterError("give exactly one of a Dask scheduler address, workers or a client")
    if workers is not None and workers < 1:
        raise ParameterError(f"workers must be >= 1, got {workers}")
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
            cluster = distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
            )
            own = distributed.Client(cluster)
        elif scheduler is not None:
            own = connect(distributed, scheduler)
        try:
            futures = own.map(run_job, list(jobs), pure=False)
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
    """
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
        ParameterError: not exactly one of them, ``workers`` < 1, or Dask not installed.
    """
    backend = dask_backend(scheduler=scheduler, workers=workers, client=client)
    return run_jobs(jobs, progress=progress, backend=backend)
