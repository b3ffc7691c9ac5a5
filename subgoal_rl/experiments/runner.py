"""Run many learning trials, in parallel worker processes, with results identical to serial.

A :class:`Job` names everything that determines a trial (world, subgoal graph, parameters,
seed, engine); :func:`run_jobs` runs a list of them and returns their summaries in order.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from typing import Any

from subgoal_rl import engine as engines
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import LearnConfig, TrialResult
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
            "engine": engines.resolve(self.engine),
            "config": asdict(self.config),
        }


@dataclass(frozen=True)
class Summary:
    """What an experiment keeps of a trial: the measurements and the c and d histories."""

    first_arrival: int | None
    first_optimal: int | None
    optimal_length: int
    greedy_lengths: tuple[int | None, ...]
    c: tuple[tuple[float, ...], ...]
    d: tuple[tuple[float, ...], ...]
    steps: int

    @classmethod
    def of(cls, result: TrialResult) -> Summary:
        """Summarise a trial result."""
        return cls(
            first_arrival=result.first_arrival,
            first_optimal=result.first_optimal,
            optimal_length=result.optimal_length,
            greedy_lengths=tuple(result.greedy_lengths),
            c=tuple(tuple(row) for row in result.c.tolist()),
            d=tuple(tuple(row) for row in result.d.tolist()),
            steps=result.steps,
        )

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (floats round-trip exactly)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Summary:
        """The inverse of :meth:`to_json`."""
        return cls(
            first_arrival=data["first_arrival"],
            first_optimal=data["first_optimal"],
            optimal_length=data["optimal_length"],
            greedy_lengths=tuple(data["greedy_lengths"]),
            c=tuple(tuple(row) for row in data["c"]),
            d=tuple(tuple(row) for row in data["d"]),
            steps=data["steps"],
        )


def run_job(job: Job) -> Summary:
    """Run one job in this process."""
    dynamics = load_world(job.world)
    graph = SubgoalGraph.parse(job.subgoals)
    return Summary.of(engines.run(dynamics, graph, job.config, engine=job.engine))


def default_jobs() -> int:
    """The number of worker processes by default: every core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[Summary]:
    """Run every job and return the summaries in the order of ``jobs``.

    Args:
        jobs: the trials to run.
        workers: worker processes (default: all cores); 1 runs serially in this process.
        progress: called with (finished, total) after each job.

    Returns:
        One summary per job, in order; identical whatever the number of workers.
    """
    workers = default_jobs() if workers is None else workers
    results: list[Summary | None] = [None] * len(jobs)
    if workers <= 1 or len(jobs) <= 1:
        for k, job in enumerate(jobs):
            results[k] = run_job(job)
            if progress is not None:
                progress(k + 1, len(jobs))
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
            futures = {pool.submit(run_job, job): k for k, job in enumerate(jobs)}
            for done, future in enumerate(as_completed(futures), start=1):
                results[futures[future]] = future.result()
                if progress is not None:
                    progress(done, len(jobs))
    return [r for r in results if r is not None]
