"""The reference engine: one learning trial of controlled subgoal use on a grid world.

The loop is :func:`subgoal_rl.loop.run_episodes` (the step order of ``spec/learner.md``);
this module gives it the grid world's tables (:class:`GridWorld`, :class:`DenseTables`), the
virtual rewards of the subgoals ("key K picked up") and the result type.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from subgoal_rl.config import LearnConfig, TrialConfig
from subgoal_rl.errors import GraphError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.loop import (
    Episodes,
    Progress,
    Rows,
    Transition,
    episodes_of,
    greedy_walk,
    run_episodes,
    subgoal_walk,
)
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds.dynamics import Dynamics
from subgoal_rl.worlds.maps import display_name

_KEY_NAME = re.compile(r"key([1-9])\Z")


def key_of(name: str) -> int:
    """The key id K of a subgoal named ``keyK`` ("key K picked up").

    Raises:
        GraphError: a name that is not ``key1``..``key9``.
    """
    match = _KEY_NAME.match(name)
    if match is None:
        raise GraphError(f"subgoal {name!r} is not of the form keyK (K = 1..9)")
    return int(match.group(1))


def subgoal_keys(graph: SubgoalGraph, dynamics: Dynamics) -> tuple[int, ...]:
    """The key id of each subgoal named ``keyK`` ("key K picked up").

    Raises:
        GraphError: a subgoal name that is not ``key1``..``key9``, or a key not on the map.
    """
    keys = []
    for name in graph.subgoals:
        k = key_of(name)
        if k not in dynamics.grid.keys:
            raise GraphError(
                f"subgoal {name!r}: there is no key {k} on map "
                f"{display_name(dynamics.grid.name)} "
                f"(keys: {list(dynamics.grid.key_ids)})"
            )
        keys.append(k)
    return tuple(keys)


class GridWorld:
    """A grid world's tables as a :class:`~subgoal_rl.loop.World`; the state is its index.

    Subgoal i is achieved on the transition that picks up key ``keys[i]``.
    """

    def __init__(self, dynamics: Dynamics, keys: Sequence[int] = ()) -> None:
        """The world of ``dynamics``, with the key id of each subgoal."""
        self._start = dynamics.start
        self._next = dynamics.next_state.tolist()
        self._reward = dynamics.reward.tolist()
        self._terminal = dynamics.terminal.tolist()
        self._picked = dynamics.picked.tolist()
        self._hits: dict[int, int] = {}
        for i, k in enumerate(keys):
            self._hits[k] = self._hits.get(k, 0) | 1 << i
        self._s = self._start

    def reset(self) -> int:
        """Back to the start state."""
        self._s = self._start
        return self._s

    def step(self, action: int) -> Transition[int]:
        """Take ``action`` from the current state (the tables are deterministic)."""
        s = self._s
        self._s = s2 = self._next[s][action]
        r = self._reward[s][action]
        hits = self._hits.get(self._picked[s][action], 0)
        return Transition(s2, r, r, self._terminal[s][action], False, hits)


class DenseTables:
    """Q of shape (S, A) and Q_i of shape (n, S, A), one row per state index."""

    def __init__(self, q: FloatArray, q_sub: FloatArray) -> None:
        """Tables over the arrays ``q`` and ``q_sub`` (updated in place)."""
        self.q = q
        self.q_sub = q_sub
        self._tables = list(q_sub)
        self._n = len(self._tables)

    def rows(self, state: int) -> Rows:
        """State s is row s of every table."""
        return state, (state,) * self._n

    def values(self, rows: Rows) -> tuple[FloatArray, FloatArray]:
        """Q(s, .) and Q_i(s, .) (views)."""
        s = rows[0]
        return self.q[s], self.q_sub[:, s]

    def peek(self, state: int) -> tuple[FloatArray, FloatArray]:
        """As :meth:`values` (every state has its rows)."""
        return self.q[state], self.q_sub[:, state]

    def arrays(self) -> tuple[FloatArray, Sequence[FloatArray]]:
        """Q and the Q_i (views into ``q_sub``)."""
        return self.q, self._tables


@dataclass(frozen=True)
class TrialResult(Episodes):
    """What one trial produced (the fields of :class:`~subgoal_rl.loop.Episodes`, and the tables).

    Attributes:
        optimal_length: the shortest path length of the world.
        q: the final Q table, shape (n_states, 4).
        q_sub: the final Q_i tables, shape (n, n_states, 4).
        q_f: the final goal table Q_F of extension E-1, shape (n_states, 4); None without it.
    """

    optimal_length: int
    q: FloatArray = field(repr=False)
    q_sub: FloatArray = field(repr=False)
    q_f: FloatArray | None = field(default=None, repr=False)


def greedy_path(
    dynamics: Dynamics,
    q: FloatArray,
    q_sub: FloatArray,
    c: FloatArray,
    d: FloatArray,
    max_steps: int,
) -> tuple[list[int], bool]:
    """The greedy path on Q_A from the start: the states visited and whether it reached the goal.

    Greedy = argmax of Q_A, lowest index on ties; at most ``max_steps`` steps; no learning, no
    random draws. A state visited twice means a loop (the policy is deterministic), so the
    path stops there and fails (protocol, interpretation I-12).
    """
    return greedy_walk(GridWorld(dynamics), DenseTables(q, q_sub), c, d, max_steps)


def greedy_rollout(
    dynamics: Dynamics,
    q: FloatArray,
    q_sub: FloatArray,
    c: FloatArray,
    d: FloatArray,
    max_steps: int,
) -> int | None:
    """The length of the greedy path on Q_A (steps to the goal), or None if it fails (I-12)."""
    path, reached = greedy_path(dynamics, q, q_sub, c, d, max_steps)
    return len(path) if reached else None


def subgoal_walks(
    dynamics: Dynamics,
    graph: SubgoalGraph,
    q: FloatArray,
    q_sub: FloatArray,
    c: FloatArray,
    d: FloatArray,
    max_steps: int,
) -> tuple[int | None, ...]:
    """The steps of the walk through each subgoal (:func:`~subgoal_rl.loop.subgoal_walk`):
    greedy on Q_i to key i, then greedy on Q_A; None where a walk fails."""
    world = GridWorld(dynamics, subgoal_keys(graph, dynamics))
    tables = DenseTables(q, q_sub)
    return tuple(subgoal_walk(world, tables, c, d, i, max_steps) for i in range(graph.n))


def run_trial(
    dynamics: Dynamics,
    graph: SubgoalGraph,
    config: LearnConfig | TrialConfig,
    *,
    progress: Progress | None = None,
) -> TrialResult:
    """Run one learning trial with the reference engine.

    Args:
        dynamics: the world's tables.
        graph: the subgoal graph (subgoals named keyK).
        config: the parameters.
        progress: called with the 1-based episode number after each episode.

    Returns:
        The trial's results.

    Raises:
        ParameterError: invalid parameters.
        GraphError: a subgoal that is not a key on this map.
    """
    cfg = config.checked(graph)
    world = GridWorld(dynamics, subgoal_keys(graph, dynamics))
    n = graph.n
    tables = DenseTables(
        np.zeros((dynamics.n_states, dynamics.n_actions)),
        np.zeros((n, dynamics.n_states, dynamics.n_actions)),
    )
    log = run_episodes(world, tables, n, graph, cfg, dynamics.optimal_length, progress)
    q_f = None if log.goal is None else log.goal.values.copy()
    return TrialResult(**episodes_of(log, n), q=tables.q, q_sub=tables.q_sub, q_f=q_f)
