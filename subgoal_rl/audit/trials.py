"""The audit's trials: what it asks for (:class:`TrialRequest`), what it reads of each
(:class:`TrialOutcome`), the :data:`Trials` contract of a runner, the grid-world runner
(:func:`grid_trials`) and :func:`execute`, which runs each distinct trial once.

Any callable with the :data:`Trials` contract (for example one built on the Gymnasium
adapter, :mod:`subgoal_rl.audit.gym_trials`) can run an audit's trials.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import MapError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import key_of
from subgoal_rl.loop import Episodes
from subgoal_rl.trials.jobs import Job
from subgoal_rl.trials.pools import Backend, Cache, run_jobs
from subgoal_rl.validate import FloatArray, IntArray
from subgoal_rl.worlds.dynamics import build_dynamics, split_reading
from subgoal_rl.worlds.maps import load_map, walled


@dataclass(frozen=True)
class TrialRequest:
    """One trial the audit needs.

    Attributes:
        subgoals: the graph text; the d columns of the outcome follow the subgoal order of
            ``SubgoalGraph.parse(subgoals)``.
        config: the full parameters (seed, delta, ...). For a trial ``until_optimal``,
            ``episodes`` is 1 and ``max_episodes`` the horizon: learning may stop at the first
            optimal greedy path.
        until_optimal: only ``first_arrival`` and ``first_optimal`` are used.
        avoid: a subgoal to put out of reach (the avoidance trial, ``docs/audit.md``): on a
            grid world its key's cell becomes a wall (:func:`~subgoal_rl.worlds.maps.walled`);
            None, the default: the world as it is.
    """

    subgoals: str
    config: LearnConfig
    until_optimal: bool
    avoid: str | None = None


class TrialOutcome(Protocol):
    """What the audit reads of a trial (:class:`subgoal_rl.trials.jobs.Summary` is one).

    A full-graph outcome may also have ``verdicts``: the (redundant, harmful) verdict counts
    per subgoal, shape (n, 2) (``TrialResult.verdicts``); the rule's ``evidence="share"``
    needs them, and the report carries the harm shares when every full trial has them.
    """

    @property
    def first_arrival(self) -> int | None:
        """The first (1-based) episode whose greedy rollout reached the goal, or None."""

    @property
    def first_optimal(self) -> int | None:
        """The first (1-based) episode whose greedy rollout was optimal, or None."""

    def history(self, kind: str) -> FloatArray:
        """The history of ``"d"``: d after each episode, shape (episodes, n)."""


Trials = Callable[[Sequence[TrialRequest]], Sequence[TrialOutcome]]
"""Runs trials and returns one outcome per request, in order."""


@dataclass(frozen=True)
class ArrayOutcome:
    """A :class:`TrialOutcome` from plain values, e.g. of the Gymnasium adapter's result.

    Attributes:
        first_arrival: the first episode reaching the goal, or None.
        first_optimal: the first episode on an optimal path, or None.
        d: d after each episode, shape (episodes, n).
        verdicts: the (redundant, harmful) verdict counts per subgoal, shape (n, 2), or None
            (needed by the rule's ``evidence="share"``).
        walks: the steps of the walk through each subgoal after the trial
            (:func:`~subgoal_rl.loop.subgoal_walk`; None: failed), or None if not measured.
        final_length: the steps of the greedy walk on Q_A after the trial (None: failed).
    """

    first_arrival: int | None
    first_optimal: int | None
    d: FloatArray = field(repr=False, compare=False)
    verdicts: IntArray | None = field(default=None, repr=False, compare=False)
    walks: tuple[int | None, ...] | None = field(default=None, repr=False, compare=False)
    final_length: int | None = field(default=None, repr=False, compare=False)

    @classmethod
    def of(cls, result: Episodes) -> ArrayOutcome:
        """The outcome of a trial result with the fields of
        :class:`~subgoal_rl.loop.Episodes` (the Gymnasium adapter's :class:`AdapterResult`):
        its walks, if it has them, and the last greedy length."""
        walks = getattr(result, "walks", None)
        lengths = result.greedy_lengths
        return cls(
            result.first_arrival,
            result.first_optimal,
            result.d,
            result.verdicts,
            None if walks is None else tuple(walks),
            lengths[-1] if lengths else None,
        )

    def history(self, kind: str) -> FloatArray:
        """The d history (``kind`` must be ``"d"``).

        Raises:
            ParameterError: another kind.
        """
        if kind != "d":
            raise ParameterError(f"an ArrayOutcome keeps only the d history, not {kind!r}")
        return np.asarray(self.d, dtype=np.float64)


def grid_trials(
    world: str,
    *,
    engine: str = "auto",
    workers: int | None = None,
    cache: Cache | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: Backend | None = None,
) -> Trials:
    """The trials function of a grid world: each request becomes a runner :class:`Job`.

    Args:
        world: a built-in world name or a map path.
        engine: the learning engine.
        workers: worker processes (default: all cores); ignored with ``backend``.
        cache: where finished trials are looked up and kept.
        progress: called with (finished, total).
        backend: where the jobs run (default: local worker processes), e.g.
            :func:`~subgoal_rl.trials.pools.dask_backend`; the outcomes are the same.

    Returns:
        A :data:`Trials` function running the requests with :func:`run_grid`.
    """

    def run(requests: Sequence[TrialRequest]) -> Sequence[TrialOutcome]:
        return run_grid(
            [(world, r) for r in requests],
            engine=engine,
            workers=workers,
            cache=cache,
            progress=progress,
            backend=backend,
        )

    return run


UNREACHABLE = ArrayOutcome(None, None, np.zeros((0, 0)))
"""The outcome of an avoidance trial whose walled map has no path to the goal: nothing
learnt, no greedy walk (not run)."""


def request_job(world: str, request: TrialRequest, engine: str) -> Job:
    """The runner job of a grid-world request (its avoided subgoal's key walled)."""
    walled = 0 if request.avoid is None else key_of(request.avoid)
    return Job(world, request.subgoals, request.config, engine, walled)


def reachable(world: str, walled_key: int) -> bool:
    """Whether the goal of ``world`` stays reachable with ``walled_key`` walled (0: none).

    Raises:
        MapError: an invalid map, or a key not on it.
    """
    if not walled_key:
        return True
    name, reading = split_reading(world)
    grid = walled(load_map(name), walled_key)
    try:
        build_dynamics(grid, reading=reading)
    except MapError:  # fewer states than the world's own tables: only the goal can fail
        return False
    return True


def run_grid(
    requests: Sequence[tuple[str, TrialRequest]],
    *,
    engine: str = "auto",
    workers: int | None = None,
    cache: Cache | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: Backend | None = None,
) -> list[TrialOutcome]:
    """Run grid-world requests, each a (world, request) pair, with :func:`run_jobs`.

    An avoidance request whose walled map leaves the goal unreachable is not run: its
    outcome is :data:`UNREACHABLE`.

    Args:
        requests: the worlds and requests.
        engine, workers, cache, progress, backend: as for :func:`grid_trials`.

    Returns:
        One outcome per request, in order.
    """
    jobs = [request_job(w, r, engine) for w, r in requests]
    known: dict[tuple[str, int], bool] = {}
    for job in jobs:
        key = (job.world, job.walled_key)
        if key not in known:
            known[key] = reachable(*key)
    runnable = [k for k, job in enumerate(jobs) if known[(job.world, job.walled_key)]]
    summaries = run_jobs(
        [jobs[k] for k in runnable],
        workers=workers,
        progress=progress,
        cache=cache,
        backend=backend,
    )
    out: list[TrialOutcome] = [UNREACHABLE] * len(jobs)
    for k, summary in zip(runnable, summaries, strict=True):
        out[k] = summary
    return out


_FullKey = tuple[SubgoalGraph, LearnConfig, str | None]


def _full_key(request: TrialRequest) -> _FullKey:
    """The identity of the full-length trial whose measurements a request needs."""
    graph = SubgoalGraph.parse(request.subgoals)
    cfg = request.config
    if request.until_optimal:
        cfg = replace(cfg, episodes=cfg.checked(graph).max_episodes, max_episodes=None)
    return graph, cfg, request.avoid


@dataclass(frozen=True)
class Distinct:
    """The distinct trials of some requests, and which of them answers each request.

    An ``until_optimal`` request is answered by the full-length trial of the same graph and
    parameters when one is requested too (its first arrival and first optimal episodes are
    the same: learning is deterministic given the seed).

    Attributes:
        todo: the trials to run, each once.
        full: the identities of the full-length trials among the requests.
    """

    todo: tuple[TrialRequest, ...]
    full: frozenset[_FullKey]

    @classmethod
    def of(cls, requests: Sequence[TrialRequest]) -> Distinct:
        """The distinct trials of ``requests``."""
        full = frozenset(_full_key(r) for r in requests if not r.until_optimal)
        unique: dict[tuple[SubgoalGraph, LearnConfig, str | None, bool], TrialRequest] = {}
        # Full-length requests first: a trial that answers both kinds must run full length.
        for r in sorted(requests, key=lambda r: r.until_optimal):
            unique.setdefault(_identity(r, full), r)
        return cls(tuple(unique.values()), full)

    def lookup(self, outcomes: Sequence[TrialOutcome]) -> Callable[[TrialRequest], TrialOutcome]:
        """The outcome of each request, given one outcome per trial of ``todo``, in order.

        Raises:
            ParameterError: not one outcome per trial.
        """
        if len(outcomes) != len(self.todo):
            raise ParameterError(
                f"the trials function returned {len(outcomes)} outcomes for "
                f"{len(self.todo)} requests"
            )
        by_key = {_identity(r, self.full): o for r, o in zip(self.todo, outcomes, strict=True)}
        return lambda request: by_key[_identity(request, self.full)]


def _identity(
    request: TrialRequest, full: frozenset[_FullKey]
) -> tuple[SubgoalGraph, LearnConfig, str | None, bool]:
    """The trial that answers a request: its full-length identity, and whether it is short."""
    key = _full_key(request)
    return (*key, request.until_optimal and key not in full)


def execute(
    requests: Sequence[TrialRequest], trials: Trials
) -> Callable[[TrialRequest], TrialOutcome]:
    """Run each distinct trial once (:class:`Distinct`) and return the lookup of a request's
    outcome.

    Args:
        requests: the requests of one or several plans.
        trials: the function that runs trials.

    Returns:
        A function from a request (one of ``requests``) to its outcome.

    Raises:
        ParameterError: the trials function returned the wrong number of outcomes.
    """
    distinct = Distinct.of(requests)
    return distinct.lookup(list(trials(distinct.todo)))
