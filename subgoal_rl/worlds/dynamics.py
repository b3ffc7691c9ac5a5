"""The dynamics of a key/door grid world as explicit tables (``spec/worlds.md``).

State = (x, y, set of keys held), indexed ``s = (mask * height + y) * width + x`` where bit b of
``mask`` says that key ``key_ids[b]`` is held. Actions: 0 north (y-1), 1 east (x+1),
2 south (y+1), 3 west (x-1). Stepping onto key k's cell without k adds k (the event "key k
picked up"). A door is passable while holding a key that opens it; keys are not consumed.
A move into a wall, the boundary or a closed door leaves the agent in place with reward -1.0.
Entering the goal gives +1.0 and ends the episode (terminal). Otherwise the reward is 0.0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from subgoal_rl import validate
from subgoal_rl.errors import MapError
from subgoal_rl.worlds.maps import GridMap, display_name

ACTIONS: tuple[tuple[int, int], ...] = ((0, -1), (1, 0), (0, 1), (-1, 0))
"""(dx, dy) of the actions north, east, south, west."""

WALL_REWARD = -1.0
GOAL_REWARD = 1.0
DEFAULT_MAX_STATES = 1 << 22
"""Default bound on the number of states (the tables grow as 2^K for K keys)."""


@dataclass(frozen=True)
class Dynamics:
    """The transition tables of a world, shape (n_states, 4) each.

    Attributes:
        grid: the map.
        next_state: the state after taking action a in state s.
        reward: the real reward of that transition.
        terminal: whether the transition enters the goal (the episode ends, no bootstrap).
        picked: the key id picked up on that transition, 0 if none.
        start: the start state (start cell, no keys).
        optimal_length: the number of steps of a shortest path from start to goal.
    """

    grid: GridMap
    next_state: npt.NDArray[np.int64]
    reward: npt.NDArray[np.float64]
    terminal: npt.NDArray[np.bool_]
    picked: npt.NDArray[np.int64]
    start: int
    optimal_length: int

    @property
    def n_states(self) -> int:
        """The number of states (including unreachable ones, e.g. wall cells)."""
        return int(self.next_state.shape[0])

    @property
    def n_actions(self) -> int:
        """The number of actions (4)."""
        return int(self.next_state.shape[1])

    def state_index(self, x: int, y: int, keys: frozenset[int] = frozenset()) -> int:
        """The index of state (x, y, keys)."""
        g = self.grid
        mask = sum(1 << b for b, k in enumerate(g.key_ids) if k in keys)
        return (mask * g.height + y) * g.width + x

    def decode(self, s: int) -> tuple[int, int, frozenset[int]]:
        """The (x, y, keys held) of state index s."""
        g = self.grid
        cell, mask = s % (g.width * g.height), s // (g.width * g.height)
        keys = frozenset(k for b, k in enumerate(g.key_ids) if mask >> b & 1)
        return cell % g.width, cell // g.width, keys


def build_dynamics(grid: GridMap, max_states: int = DEFAULT_MAX_STATES) -> Dynamics:
    """Tabulate every transition of a map and the shortest path length.

    Args:
        grid: the parsed map.
        max_states: the largest state count accepted (2^K * width * height).

    Returns:
        The dynamics tables.

    Raises:
        MapError: the tables would exceed ``max_states``, or the goal is unreachable
            from the start even with every key.
        ParameterError: ``max_states`` is not an integer >= 1.
    """
    max_states = validate.positive_int("max_states", max_states)
    key_ids = grid.key_ids
    n_cells = grid.width * grid.height
    n_states = (1 << len(key_ids)) * n_cells
    if n_states > max_states:
        raise MapError(
            f"{display_name(grid.name)}: {len(key_ids)} keys on {grid.width}x{grid.height} cells "
            f"make {n_states} states, more than max_states={max_states} (the tables grow as 2^K)"
        )
    bit = {k: b for b, k in enumerate(key_ids)}
    key_at = {cell: k for k, cell in grid.keys.items()}
    nxt = np.empty((n_states, 4), dtype=np.int64)
    rew = np.zeros((n_states, 4), dtype=np.float64)
    term = np.zeros((n_states, 4), dtype=np.bool_)
    picked = np.zeros((n_states, 4), dtype=np.int64)
    for mask in range(1 << len(key_ids)):
        held = {k for k in key_ids if mask >> bit[k] & 1}
        for y in range(grid.height):
            for x in range(grid.width):
                s = (mask * grid.height + y) * grid.width + x
                for a, (dx, dy) in enumerate(ACTIONS):
                    tx, ty = x + dx, y + dy
                    openers = grid.doors.get((tx, ty))
                    if grid.is_wall(tx, ty) or (openers is not None and not openers & held):
                        nxt[s, a], rew[s, a] = s, WALL_REWARD
                        continue
                    new_mask = mask
                    k = key_at.get((tx, ty))
                    if k is not None and k not in held:
                        new_mask |= 1 << bit[k]
                        picked[s, a] = k
                    nxt[s, a] = (new_mask * grid.height + ty) * grid.width + tx
                    if (tx, ty) == grid.goal:
                        rew[s, a], term[s, a] = GOAL_REWARD, True
    start = grid.start[1] * grid.width + grid.start[0]
    length = _shortest_path_length(grid, nxt, term, start)
    return Dynamics(grid, nxt, rew, term, picked, start, length)


def _shortest_path_length(
    grid: GridMap, nxt: npt.NDArray[np.int64], term: npt.NDArray[np.bool_], start: int
) -> int:
    """The number of steps of a shortest path from ``start`` to a transition into the goal.

    A breadth-first search over the tables, one level of states at a time in numpy (a
    transition into the goal ends the path; its next state is not followed); memory is two
    boolean arrays and a frontier, instead of a graph object per state.

    Raises:
        MapError: no transition into the goal is reachable from ``start``.
    """
    seen = np.zeros(nxt.shape[0], dtype=np.bool_)
    seen[start] = True
    frontier = np.array([start], dtype=np.int64)
    steps = 0
    while frontier.size:
        ends = term[frontier]
        if ends.any():
            return steps + 1
        following = np.unique(nxt[frontier][~ends])
        frontier = following[~seen[following]]
        seen[frontier] = True
        steps += 1
    raise MapError(
        f"{display_name(grid.name)}: the goal is unreachable from the start, even with every "
        "key: open a path of floor, keys and doors from S to G"
    )


def load_world(source: str, max_states: int = DEFAULT_MAX_STATES) -> Dynamics:
    """Load a built-in world by name or a map file by path, and tabulate its dynamics.

    Raises:
        MapError: see :func:`subgoal_rl.worlds.maps.load_map` and :func:`build_dynamics`.
    """
    from subgoal_rl.worlds.maps import load_map

    return build_dynamics(load_map(source), max_states)
