"""A learning trial as data: the :class:`Job` that determines it, the :class:`Summary` kept of
it, and :func:`run_job`, which runs one in this process.

A trial is a pure function of its job, so its summary is the same wherever it runs
(:mod:`subgoal_rl.trials.pools` runs many, locally or on Dask).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from subgoal_rl import engine, records
from subgoal_rl.config import LearnConfig
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult, greedy_path, subgoal_walks
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds import load_world


@dataclass(frozen=True)
class Job:
    """One learning trial: a world (built-in name or map path), a graph text and a config.

    ``walled_key`` (0: none) is a key put out of reach on the world's map
    (:func:`~subgoal_rl.worlds.maps.walled`), for the audit's avoidance trials.
    """

    world: str
    subgoals: str
    config: LearnConfig
    engine: str = "auto"
    walled_key: int = 0

    def describe(self) -> dict[str, Any]:
        """A JSON-able description of the job (used for cache keys and provenance); the walled
        key is named only when there is one, so the keys of other jobs stay as they were."""
        out = {
            "world": self.world,
            "subgoals": self.subgoals,
            "engine": engine.resolve(self.engine, self.config.extensions),
            "config": records.to_json(self.config),
        }
        if self.walled_key:
            out["walled_key"] = self.walled_key
        return out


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
    dynamics = load_world(job.world, walled_key=job.walled_key)
    graph = SubgoalGraph.parse(job.subgoals)
    result = engine.run(dynamics, graph, job.config, engine=job.engine)
    c, d = np.ones(graph.n), np.ones(graph.n)
    if result.episodes:
        c, d = result.c[-1], result.d[-1]
    path, _ = greedy_path(dynamics, result.q, result.q_sub, c, d, job.config.max_steps)
    walks = subgoal_walks(dynamics, graph, result.q, result.q_sub, c, d, job.config.max_steps)
    return Summary.of(result, path, walks)
