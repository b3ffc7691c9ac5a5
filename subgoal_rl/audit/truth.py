"""The ground truth of a key subgoal, from the state graph of its world (not from any audit).

A subgoal "key k" of a key/door world is judged by breadth-first search over the states
(cell, keys held) of the world's tables (:class:`~subgoal_rl.worlds.dynamics.Dynamics`):

- L*: the steps of a shortest path from the start into the goal;
- via_k: the steps of a shortest path from the start into the goal that picks key k up;
- the **detour** of k: via_k - L* (infinite when k cannot be picked up on the way to the goal);
- k is on **every** shortest path when no path avoiding its pick-up reaches the goal in L*
  steps, on **some** when its detour is 0 but a shortest path avoids it, on **none** when its
  detour is positive.

A subgoal is **wrong** (the audit should call it harmful) exactly when it lies on no shortest
path: the agent that follows it walks at least one step more than it needs. The order of the
subgoal graph is not read: the truth is a property of the subgoal and the world
(``docs/audit.md``, "The audit benchmark").

A subgoal of a Gymnasium problem (:mod:`subgoal_rl.gym.problems`) has no map to search: its
truth is :class:`NamedTruth`, wrong exactly when the problem lists it as wrong, detour unknown.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Collection
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from subgoal_rl.errors import GraphError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import subgoal_keys
from subgoal_rl.worlds.dynamics import Dynamics

OnPaths = Literal["every", "some", "none"]
"""On how many of the shortest paths a subgoal lies."""

UNREACHABLE = math.inf


@dataclass(frozen=True)
class KeyTruth:
    """The ground truth of one key subgoal.

    Attributes:
        key: the key id.
        shortest: L*, the steps of a shortest path from start to goal.
        via: the steps of a shortest path to the goal that picks the key up (inf: none).
        on_paths: ``every``, ``some`` or ``none`` of the shortest paths hold its pick-up.
    """

    key: int
    shortest: int
    via: float
    on_paths: OnPaths

    @property
    def detour(self) -> float:
        """via - L*: the extra steps of following the subgoal (0 on a shortest path)."""
        return self.via - self.shortest

    @property
    def wrong(self) -> bool:
        """Whether the subgoal lies on no shortest path (the audit should say harmful)."""
        return self.on_paths == "none"


class Truth(Protocol):
    """What the benchmark reads of a subgoal's ground truth."""

    @property
    def wrong(self) -> bool:
        """Whether the subgoal lies on no shortest path."""

    @property
    def detour(self) -> float:
        """The extra steps of following the subgoal (nan: unknown)."""


@dataclass(frozen=True)
class NamedTruth:
    """The ground truth of a subgoal given by its problem, not searched on a map.

    Attributes:
        wrong: whether the problem lists the subgoal as wrong (off every shortest path).
        detour: its detour in steps; nan, unknown.
    """

    wrong: bool
    detour: float = math.nan


def named_truth(graph: SubgoalGraph, wrong: Collection[str]) -> dict[str, NamedTruth]:
    """The truth of every subgoal of a graph by name: wrong iff its name is in ``wrong``."""
    return {name: NamedTruth(name in wrong) for name in graph.subgoals}


def distances_from_start(dynamics: Dynamics, blocked: np.ndarray | None = None) -> np.ndarray:
    """Steps from the start to every state (inf: unreachable), transitions into the goal not
    followed; ``blocked`` (shape (n_states, n_actions), bool) marks transitions not taken."""
    dist = np.full(dynamics.n_states, np.inf)
    dist[dynamics.start] = 0.0
    queue = deque([dynamics.start])
    while queue:
        s = queue.popleft()
        for a in range(dynamics.n_actions):
            t = int(dynamics.next_state[s, a])
            if dynamics.terminal[s, a] or (blocked is not None and blocked[s, a]):
                continue
            if dist[t] == np.inf:
                dist[t] = dist[s] + 1.0
                queue.append(t)
    return dist


def distances_to_goal(dynamics: Dynamics) -> np.ndarray:
    """Steps from every state into the goal (1 for a state with a transition into it; inf:
    the goal cannot be reached), by breadth-first search over the reversed transitions."""
    n, actions = dynamics.n_states, dynamics.n_actions
    predecessors: list[list[int]] = [[] for _ in range(n)]
    for s in range(n):
        for a in range(actions):
            if not dynamics.terminal[s, a]:
                predecessors[int(dynamics.next_state[s, a])].append(s)
    dist = np.full(n, np.inf)
    ends = np.flatnonzero(dynamics.terminal.any(axis=1))
    dist[ends] = 1.0
    queue = deque(int(s) for s in ends)
    while queue:
        t = queue.popleft()
        for s in predecessors[t]:
            if dist[s] == np.inf:
                dist[s] = dist[t] + 1.0
                queue.append(s)
    return dist


def shortest_to_goal(dynamics: Dynamics, start_dist: np.ndarray) -> float:
    """The steps of a shortest path into the goal, given the distances from the start."""
    rows = dynamics.terminal.any(axis=1) & np.isfinite(start_dist)
    return float(start_dist[rows].min() + 1.0) if rows.any() else UNREACHABLE


def key_truth(dynamics: Dynamics, key: int) -> KeyTruth:
    """The ground truth of the subgoal "pick up key ``key``" in a world.

    Args:
        dynamics: the world's tables (any reading of I-10).
        key: a key id on the map.

    Returns:
        L*, via_k and on how many shortest paths the pick-up lies.

    Raises:
        GraphError: no such key on the map.
    """
    if key not in dynamics.grid.keys:
        raise GraphError(f"key {key} is not on the map {dynamics.grid.name!r}")
    start = distances_from_start(dynamics)
    to_goal = distances_to_goal(dynamics)
    shortest = shortest_to_goal(dynamics, start)
    picks = dynamics.picked == key
    # Never empty: the tables hold every cell in every layer, so some step enters the key's
    # cell and picks it; via is inf when no such step is reachable from the start.
    s_idx, a_idx = np.nonzero(picks)
    via = float(np.min(start[s_idx] + 1.0 + to_goal[dynamics.next_state[s_idx, a_idx]]))
    if via > shortest:
        on_paths: OnPaths = "none"
    else:
        avoiding = shortest_to_goal(dynamics, distances_from_start(dynamics, blocked=picks))
        on_paths = "every" if avoiding > shortest else "some"
    return KeyTruth(key, int(shortest), via, on_paths)


def graph_truth(dynamics: Dynamics, graph: SubgoalGraph) -> dict[str, KeyTruth]:
    """The ground truth of every subgoal of a graph of key subgoals, by name.

    Raises:
        GraphError: a subgoal that is not a key on the map.
    """
    keys = subgoal_keys(graph, dynamics)
    return {name: key_truth(dynamics, k) for name, k in zip(graph.subgoals, keys, strict=True)}
