"""Baselines beside the controlled method, on the same problems and seeds.

Methods (:data:`METHODS`):

- ``none``: plain Q-learning, no subgoals;
- ``naive``: the subgoals' virtual rewards with the control off (c = d = 1 fixed);
- ``shaping``: potential-based shaping on plain Q-learning, F = gamma Phi(s') - Phi(s), Phi the
  number of given subgoals achieved so far, Phi = 0 at the terminal state
  (:func:`subgoal_rl.gym.adapter.shaping_bonus`);
- ``controlled``: the paper's method;
- ``controlled-e1``: the paper's method with extension E-1, the judgement against the goal
  table Q_F (``spec/extensions.md``).

On the built-in worlds every method but ``shaping`` runs on the reference engine API
(:func:`subgoal_rl.engine.run`, the fast engine when there is one), which the adapter matches
bit for bit there; ``shaping`` and everything on the Gymnasium examples runs on the tabulated
path (:func:`subgoal_rl.gym.compiled.learn`, the adapter's results bit for bit), a stochastic
problem (FrozenLake slippery) on the adapter.
All methods use the paper's parameters and the same seeds (one seed = one layout and one
stream of splitmix64 draws).
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

from subgoal_rl import engine, records
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import adapter
from subgoal_rl.gym.adapter import shortest_episode
from subgoal_rl.gym.problems import PROBLEMS, Problem
from subgoal_rl.trials.jobs import decode_runs, encode_runs
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds import load_world

METHODS = ("none", "naive", "shaping", "controlled", "controlled-e1")
CONTROLLED = ("controlled", "controlled-e1")
"""The methods that run the coefficient control (their records keep the c and d history)."""
HISTORY_POINTS = 200
"""The c and d histories kept in a record are sampled at about this many episodes."""


@dataclass(frozen=True)
class Task:
    """One run: a problem, a method, a subgoal structure (``-`` for ``none``), a seed."""

    problem: str
    method: str
    structure: str
    seed: int


@dataclass(frozen=True)
class Record:
    """What a baseline run keeps.

    Attributes:
        task: the run.
        subgoals: the subgoal graph text.
        optimal_length: the shortest episode of the seed's layout.
        first_arrival, first_optimal: 1-based episodes, or None.
        episodes, steps: episodes and learning steps run.
        horizon: the fixed horizon at which ``c`` and ``d`` are taken.
        c, d: subgoal name -> coefficient after episode ``horizon`` (empty for none/shaping).
        lengths: the greedy length after each episode (None: failed).
        history: subgoal name -> [(episode, c, d)] sampled over the run (controlled only).
    """

    task: Task
    subgoals: str
    optimal_length: int | None
    first_arrival: int | None
    first_optimal: int | None
    episodes: int
    steps: int
    horizon: int
    c: dict[str, float]
    d: dict[str, float]
    lengths: list[int | None]
    history: dict[str, list[tuple[int, float, float]]]

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (``lengths`` run-length encoded as [[value, count], ...])."""
        data: dict[str, Any] = records.to_json(self)
        data["lengths"] = records.to_json(encode_runs(self.lengths))
        return data

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Record:
        """The inverse of :meth:`to_json`."""
        lengths = decode_runs(tuple((v, int(n)) for v, n in data["lengths"]))
        return records.from_json(cls, {**data, "lengths": lengths})


def graph_of(problem: Problem, method: str, structure: str) -> SubgoalGraph:
    """The subgoal graph of a method and structure (none: the empty graph).

    Raises:
        ParameterError: an unknown method or a structure the problem does not have.
    """
    if method not in METHODS:
        raise ParameterError(f"method must be one of {METHODS}, got {method!r}")
    if method == "none":
        return SubgoalGraph.parse("none")
    if structure not in problem.structures:
        raise ParameterError(
            f"{problem.name} has no structure {structure!r}; it has {list(problem.structures)}"
        )
    return SubgoalGraph.parse(problem.structures[structure])


def run_task(task: Task, episodes: int | None = None, max_episodes: int | None = None) -> Record:
    """Run one baseline task (``episodes``/``max_episodes`` override the problem's).

    Raises:
        ParameterError: an unknown problem, method or structure.
    """
    if task.problem not in PROBLEMS:
        raise ParameterError(f"problem must be one of {list(PROBLEMS)}, got {task.problem!r}")
    problem = PROBLEMS[task.problem]()
    graph = graph_of(problem, task.method, task.structure)
    horizon = problem.episodes if episodes is None else episodes
    cfg = LearnConfig(
        episodes=horizon,
        max_episodes=max(horizon, problem.max_episodes if max_episodes is None else max_episodes),
        seed=task.seed,
        control="off" if task.method == "naive" else "on",
        extensions=("E-1",) if task.method == "controlled-e1" else (),
    )
    if problem.world is not None and task.method != "shaping":
        dyn = load_world(problem.world)
        optimal: int | None = dyn.optimal_length
        result: Any = engine.run(dyn, graph, cfg)
    else:
        env = problem.make_env()
        optimal = shortest_episode(
            env, task.seed, state_key=problem.state_key, actions=problem.actions
        )
        run = adapter.learn if problem.stochastic else _compiled_learn()
        result = run(
            env,
            graph,
            {name: problem.detectors[name] for name in graph.subgoals},
            cfg,
            state_key=problem.state_key,
            actions=problem.actions,
            optimal_length=optimal,
            shaping=task.method == "shaping",
        )
        env.close()
    c: FloatArray = result.c
    d: FloatArray = result.d
    names = graph.subgoals if c.shape[1] else ()
    return Record(
        task=task,
        subgoals=graph.to_text(),
        optimal_length=optimal,
        first_arrival=result.first_arrival,
        first_optimal=result.first_optimal,
        episodes=len(result.greedy_lengths),
        steps=result.steps,
        horizon=horizon,
        c={n: float(c[horizon - 1, i]) for i, n in enumerate(names)},
        d={n: float(d[horizon - 1, i]) for i, n in enumerate(names)},
        lengths=list(result.greedy_lengths),
        history=_history(names, c, d) if task.method in CONTROLLED else {},
    )


def _compiled_learn() -> Callable[..., Any]:
    """:func:`subgoal_rl.gym.compiled.learn`, imported when first needed (it imports numba)."""
    from subgoal_rl.gym import compiled

    return compiled.learn


def _history(
    names: Sequence[str], c: FloatArray, d: FloatArray
) -> dict[str, list[tuple[int, float, float]]]:
    episodes = c.shape[0]
    step = max(1, episodes // HISTORY_POINTS)
    picks = sorted({*range(0, episodes, step), episodes - 1})
    return {
        n: [(e + 1, float(c[e, i]), float(d[e, i])) for e in picks] for i, n in enumerate(names)
    }


def tasks(problems: Sequence[str], seeds: Sequence[int]) -> list[Task]:
    """Every method x structure x seed of the problems (``none`` once, structure ``-``)."""
    out: list[Task] = []
    for name in problems:
        problem = PROBLEMS[name]()
        for method in METHODS:
            structures = ["-"] if method == "none" else list(problem.structures)
            out.extend(Task(name, method, s, seed) for s in structures for seed in seeds)
    return out


def run_tasks(
    todo: Sequence[Task],
    *,
    jobs: int = 1,
    progress: Callable[[int, int], None] | None = None,
) -> list[Record]:
    """Run the tasks in ``jobs`` worker processes; records in the order of ``todo``."""
    records: list[Record | None] = [None] * len(todo)
    if jobs <= 1:
        for k, task in enumerate(todo):
            records[k] = run_task(task)
            if progress is not None:
                progress(k + 1, len(todo))
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(run_task, task): k for k, task in enumerate(todo)}
            for done, future in enumerate(as_completed(futures), start=1):
                records[futures[future]] = future.result()
                if progress is not None:
                    progress(done, len(todo))
    return [r for r in records if r is not None]


@dataclass(frozen=True)
class Row:
    """The aggregate of one (problem, method, structure) over its seeds."""

    problem: str
    method: str
    structure: str
    seeds: int
    optimal: int
    mean_optimal: float | None
    mean_arrival: float | None
    d_wrong: float | None
    d_correct: float | None


def _mean(values: Sequence[float]) -> float | None:
    return statistics.fmean(values) if values else None


def aggregate(records: Sequence[Record]) -> list[Row]:
    """One row per (problem, method, structure), in order of first appearance."""
    groups: dict[tuple[str, str, str], list[Record]] = {}
    for r in records:
        groups.setdefault((r.task.problem, r.task.method, r.task.structure), []).append(r)
    rows = []
    for (problem, method, structure), mine in groups.items():
        wrong = set(PROBLEMS[problem]().wrong)
        optima = [r.first_optimal for r in mine if r.first_optimal is not None]
        arrivals = [r.first_arrival for r in mine if r.first_arrival is not None]
        d_wrong = [v for r in mine for k, v in r.d.items() if k in wrong]
        d_correct = [v for r in mine for k, v in r.d.items() if k not in wrong]
        rows.append(
            Row(
                problem, method, structure, len(mine), len(optima),
                _mean(optima), _mean(arrivals), _mean(d_wrong), _mean(d_correct),
            )
        )  # fmt: skip
    return rows


def markdown_table(rows: Sequence[Row], problem: str) -> str:
    """The rows of one problem as a Markdown table."""
    lines = [
        "| method | subgoals | optimal found | mean first optimal | mean first arrival "
        "| mean d (wrong) | mean d (correct) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r.problem != problem:
            continue
        lines.append(
            f"| {r.method} | {r.structure} | {r.optimal}/{r.seeds} | {_cell(r.mean_optimal, 1)} "
            f"| {_cell(r.mean_arrival, 1)} | {_cell(r.d_wrong, 3)} | {_cell(r.d_correct, 3)} |"
        )
    return "\n".join(lines)


def _cell(value: float | None, digits: int) -> str:
    if value is None:
        return "-"
    return f"{value:.{digits}f}" if digits == 1 else f"{value:.{digits}g}"
