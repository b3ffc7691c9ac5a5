"""The dynamics of a key/door grid world as explicit tables (``spec/worlds.md``).

State = (x, y, set of keys held), indexed ``s = (mask * height + y) * width + x`` where bit b of
``mask`` says that key ``key_ids[b]`` is held. Actions: 0 north (y-1), 1 east (x+1),
2 south (y+1), 3 west (x-1). Stepping onto key k's cell without k adds k (the event "key k
picked up"). A door is passable while holding a key that opens it; keys are not consumed.
A move into a wall, the boundary or a closed door leaves the agent in place with reward -1.0.
Entering the goal gives +1.0 and ends the episode (terminal). Otherwise the reward is 0.0.
A map's step cost C (``!cost C``, 0 by default) is taken from every one of those rewards, in
binary64: the real reward is ``r - C`` (``spec/worlds.md``), so C = 0 leaves every table as is.

That is the reading "accumulate" of I-10, the default. Two other readings of the paper's "which
key the agent has" are options (``spec/worlds.md``, section "Readings of I-10"): "one-key" (one
key held at a time; a new key is taken in exchange for the held one, which is left on the new
key's cell) and "keys-stay" (keys stay on the map; every step onto a key's cell picks it up
again). A world name ``NAME@READING`` selects one (:func:`split_reading`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from subgoal_rl import validate
from subgoal_rl.errors import MapError, ParameterError
from subgoal_rl.worlds.maps import GridMap, display_name

ACTIONS: tuple[tuple[int, int], ...] = ((0, -1), (1, 0), (0, 1), (-1, 0))
"""(dx, dy) of the actions north, east, south, west."""

WALL_REWARD = -1.0
GOAL_REWARD = 1.0
DEFAULT_MAX_STATES = 1 << 22
"""Default bound on the number of states (the tables grow as 2^K for K keys)."""
DEFAULT_READING = "accumulate"
READINGS: tuple[str, ...] = (DEFAULT_READING, "one-key", "keys-stay")
"""The readings of I-10 (``spec/worlds.md``); the first is the default and the normative one."""


@dataclass(frozen=True)
class Dynamics:
    """The transition tables of a world, shape (n_states, 4) each.

    Attributes:
        grid: the map.
        next_state: the state after taking action a in state s.
        reward: the real reward of that transition (the map's step cost taken from it).
        terminal: whether the transition enters the goal (the episode ends, no bootstrap).
        picked: the key id picked up on that transition, 0 if none.
        start: the start state (start cell, no keys).
        optimal_length: the number of steps of a shortest path from start to goal.
        reading: the reading of I-10 the tables follow (one of :data:`READINGS`).
        held: for "one-key", the keys held in each map configuration (state
            ``s = (config * height + y) * width + x``); empty for the readings indexed by mask.
    """

    grid: GridMap
    next_state: npt.NDArray[np.int64]
    reward: npt.NDArray[np.float64]
    terminal: npt.NDArray[np.bool_]
    picked: npt.NDArray[np.int64]
    start: int
    optimal_length: int
    reading: str = DEFAULT_READING
    held: tuple[frozenset[int], ...] = ()

    @property
    def n_states(self) -> int:
        """The number of states (including unreachable ones, e.g. wall cells)."""
        return int(self.next_state.shape[0])

    @property
    def n_actions(self) -> int:
        """The number of actions (4)."""
        return int(self.next_state.shape[1])

    def state_index(self, x: int, y: int, keys: frozenset[int] = frozenset()) -> int:
        """The index of state (x, y, keys).

        For "one-key", the first map configuration (in the order of ``held``) holding ``keys``.
        """
        g = self.grid
        if self.held:
            return (self.held.index(frozenset(keys)) * g.height + y) * g.width + x
        mask = sum(1 << b for b, k in enumerate(g.key_ids) if k in keys)
        return (mask * g.height + y) * g.width + x

    def decode(self, s: int) -> tuple[int, int, frozenset[int]]:
        """The (x, y, keys held) of state index s."""
        g = self.grid
        cell, mask = s % (g.width * g.height), s // (g.width * g.height)
        if self.held:
            return cell % g.width, cell // g.width, self.held[mask]
        keys = frozenset(k for b, k in enumerate(g.key_ids) if mask >> b & 1)
        return cell % g.width, cell // g.width, keys


def _check_reading(reading: object) -> None:
    """Raise ParameterError unless ``reading`` is one of :data:`READINGS`."""
    if reading not in READINGS:
        raise ParameterError(
            f"reading must be one of {', '.join(READINGS)}, not {validate.shown(reading)}"
        )


def split_reading(source: str) -> tuple[str, str]:
    """Split a world name ``NAME@READING`` into the name and the reading of I-10.

    Only a suffix naming one of :data:`READINGS` is split off, so a map path holding an ``@``
    elsewhere still loads; without a suffix the reading is the default.

    Returns:
        (name or path, reading).
    """
    name, sep, reading = source.rpartition("@")
    if sep and name and reading in READINGS:
        return name, reading
    return source, DEFAULT_READING


def with_reading(world: str, reading: str) -> str:
    """The world name that loads ``world`` under ``reading`` (``world`` itself for the default).

    Raises:
        ParameterError: an unknown reading.
    """
    _check_reading(reading)
    return world if reading == DEFAULT_READING else f"{world}@{reading}"


def build_dynamics(
    grid: GridMap, max_states: int = DEFAULT_MAX_STATES, reading: str = DEFAULT_READING
) -> Dynamics:
    """Tabulate every transition of a map and the shortest path length.

    Args:
        grid: the parsed map.
        max_states: the largest state count accepted (2^K * width * height; for "one-key" the
            reachable map configurations times width * height).
        reading: the reading of I-10, one of :data:`READINGS`.

    Returns:
        The dynamics tables.

    Raises:
        MapError: the tables would exceed ``max_states``, or the goal is unreachable
            from the start even with every key.
        ParameterError: ``max_states`` is not an integer >= 1, or an unknown reading.
    """
    max_states = validate.positive_int("max_states", max_states)
    _check_reading(reading)
    if reading == "one-key":
        return _build_one_key(grid, max_states)
    stay = reading == "keys-stay"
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
    helds = [{k for k in key_ids if mask >> bit[k] & 1} for mask in range(1 << len(key_ids))]

    def enter(mask: int, cell: tuple[int, int]) -> tuple[int, int]:
        k = key_at[cell]
        if stay or k not in helds[mask]:
            return mask | 1 << bit[k], k
        return mask, 0

    nxt, rew, term, picked = _tables(grid, helds, enter)
    start = grid.start[1] * grid.width + grid.start[0]
    length = _shortest_path_length(grid, nxt, term, start)
    if stay:
        return Dynamics(grid, nxt, rew, term, picked, start, length, reading)
    return Dynamics(grid, nxt, rew, term, picked, start, length)


_Config = tuple[int, tuple[int, ...]]
"""A map configuration of "one-key": the key held (0: none) and the key lying on each key cell
(in the order of ``key_ids``' cells, 0: the cell is empty)."""


def _exchange(config: _Config, j: int) -> tuple[_Config, int]:
    """The configuration after stepping onto key cell ``j``, and the key picked (0: none)."""
    held, lying = config
    found = lying[j]
    if found == 0:
        return config, 0
    return (found, (*lying[:j], held, *lying[j + 1 :])), found


def _build_one_key(grid: GridMap, max_states: int) -> Dynamics:
    """The tables of the reading "one-key": one key held at a time, exchanged on a key's cell.

    The configurations reachable from (no key, every key on its cell) are numbered in
    breadth-first order, key cells in the order of ``key_ids`` (configuration 0 is the start's).
    """
    key_ids = grid.key_ids
    cells = [grid.keys[k] for k in key_ids]
    first: _Config = (0, tuple(key_ids))
    configs: list[_Config] = [first]
    index: dict[_Config, int] = {first: 0}
    for config in configs:
        for cell_no in range(len(cells)):
            following, _ = _exchange(config, cell_no)
            if following not in index:
                index[following] = len(configs)
                configs.append(following)
    n_cells = grid.width * grid.height
    n_states = len(configs) * n_cells
    if n_states > max_states:
        raise MapError(
            f"{display_name(grid.name)}: {len(key_ids)} keys on {grid.width}x{grid.height} cells "
            f"make {n_states} states in the reading one-key, more than max_states={max_states}"
        )
    slot = {cell: j for j, cell in enumerate(cells)}

    def enter(c: int, cell: tuple[int, int]) -> tuple[int, int]:
        config_after, key = _exchange(configs[c], slot[cell])
        return index[config_after], key

    nxt, rew, term, picked = _tables(grid, [{h} - {0} for h, _ in configs], enter)
    start = grid.start[1] * grid.width + grid.start[0]
    length = _shortest_path_length(grid, nxt, term, start)
    held_sets = tuple(frozenset({h} - {0}) for h, _ in configs)
    return Dynamics(grid, nxt, rew, term, picked, start, length, "one-key", held_sets)


def _tables(
    grid: GridMap,
    helds: Sequence[set[int]],
    enter: Callable[[int, tuple[int, int]], tuple[int, int]],
) -> tuple[
    npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.bool_], npt.NDArray[np.int64]
]:
    """next_state, reward, terminal and picked for one layer of cells per key state.

    Layer j holds the keys ``helds[j]`` (they open doors); ``enter(j, cell)`` gives the layer
    after stepping onto a key cell and the key picked there (0: none). A wall or a closed door
    is a bump: stay, WALL_REWARD. The map's step cost is then taken from every reward.
    """
    key_cells = set(grid.keys.values())
    n_states = len(helds) * grid.width * grid.height
    nxt = np.empty((n_states, 4), dtype=np.int64)
    rew = np.zeros((n_states, 4), dtype=np.float64)
    term = np.zeros((n_states, 4), dtype=np.bool_)
    picked = np.zeros((n_states, 4), dtype=np.int64)
    for layer, held in enumerate(helds):
        for y in range(grid.height):
            for x in range(grid.width):
                s = (layer * grid.height + y) * grid.width + x
                for a, (dx, dy) in enumerate(ACTIONS):
                    tx, ty = x + dx, y + dy
                    openers = grid.doors.get((tx, ty))
                    if grid.is_wall(tx, ty) or (openers is not None and not openers & held):
                        nxt[s, a], rew[s, a] = s, WALL_REWARD
                        continue
                    after = layer
                    if (tx, ty) in key_cells:
                        after, picked[s, a] = enter(layer, (tx, ty))
                    nxt[s, a] = (after * grid.height + ty) * grid.width + tx
                    if (tx, ty) == grid.goal:
                        rew[s, a], term[s, a] = GOAL_REWARD, True
    rew -= np.float64(grid.step_cost)  # binary64 r - C, as float(r) - C; C = 0 changes nothing
    return nxt, rew, term, picked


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


def load_world(
    source: str, max_states: int = DEFAULT_MAX_STATES, *, walled_key: int = 0
) -> Dynamics:
    """Load a built-in world by name or a map file by path, and tabulate its dynamics.

    ``source`` may end in ``@READING`` (one of :data:`READINGS`, :func:`split_reading`); without
    it the reading is the default, "accumulate".

    Args:
        source: the world name or map path.
        max_states: the largest state count accepted.
        walled_key: a key id to put out of reach (:func:`~subgoal_rl.worlds.maps.walled`);
            0, the default, keeps the map as it is.

    Raises:
        MapError: see :func:`subgoal_rl.worlds.maps.load_map` and :func:`build_dynamics`
            (with ``walled_key``, also a key not on the map, or a goal only that key reaches).
    """
    from subgoal_rl.worlds.maps import load_map, walled

    name, reading = split_reading(source)
    grid = load_map(name)
    if walled_key:
        grid = walled(grid, walled_key)
    return build_dynamics(grid, max_states, reading)
