"""Checks of the key/door world dynamics (``spec/worlds.md``, I-10, I-16).

The tables of ``build_dynamics`` are compared with a direct transcription of the spec's rules
(``_rule_step`` below) for every state and action of random small maps, and the five built-in
worlds are checked against the prose of the paper and their shortest path lengths.
"""

from __future__ import annotations

import tracemalloc
from collections import deque

import pytest
from hypothesis import given

from subgoal_rl.errors import MapError
from subgoal_rl.worlds import BUILTIN, Dynamics, build_dynamics, load_world, parse_map
from subgoal_rl.worlds.dynamics import READINGS
from subgoal_rl.worlds.maps import GridMap, load_map

from ..conftest import budget
from ..strategies import l_path_map_texts

MOVES = {0: (0, -1), 1: (1, 0), 2: (0, 1), 3: (-1, 0)}
"""The spec's actions: 0 north (y-1), 1 east (x+1), 2 south (y+1), 3 west (x-1)."""

SHORTEST = {"gw1": 35, "gw2": 16, "gw2x": 24, "gw3": 17, "gw2two": 16}
"""Shortest paths from the start to the goal, keys included (the worlds' README)."""


def _rule_step(
    grid: GridMap, x: int, y: int, held: frozenset[int], a: int
) -> tuple[int, int, frozenset[int], float, bool, int]:
    """One move by the spec's rules: (x', y', keys held, reward, terminal, key picked)."""
    dx, dy = MOVES[a]
    tx, ty = x + dx, y + dy
    inside = 0 <= tx < grid.width and 0 <= ty < grid.height
    if not inside or grid.rows[ty][tx] == "#":
        return x, y, held, -1.0, False, 0
    openers = grid.doors.get((tx, ty))
    if openers is not None and not openers & held:
        return x, y, held, -1.0, False, 0
    picked = 0
    for k, cell in grid.keys.items():
        if cell == (tx, ty) and k not in held:
            held, picked = held | {k}, k
    if (tx, ty) == grid.goal:
        return tx, ty, held, 1.0, True, picked
    return tx, ty, held, 0.0, False, picked


def _rule_distances(
    grid: GridMap, start: tuple[int, int, frozenset[int]]
) -> dict[tuple[int, int, frozenset[int]], int]:
    """Breadth-first distances over the rule steps (the goal is not expanded)."""
    dist = {start: 0}
    todo = deque([start])
    while todo:
        x, y, held = todo.popleft()
        for a in MOVES:
            nx_, ny, nheld, _, terminal, _ = _rule_step(grid, x, y, held, a)
            state = (nx_, ny, nheld)
            if state not in dist:
                dist[state] = dist[(x, y, held)] + 1
                if not terminal:
                    todo.append(state)
    return dist


def _shortest(grid: GridMap, keys: frozenset[int] = frozenset()) -> int | None:
    """Shortest number of steps from the start (holding ``keys``) into the goal, or None."""
    dist = _rule_distances(grid, (*grid.start, keys))
    goal = [d for (x, y, _), d in dist.items() if (x, y) == grid.goal]
    return min(goal) if goal else None


def _distance(grid: GridMap, a: tuple[int, int], b: tuple[int, int]) -> int:
    """Steps between two cells without keys (doors closed)."""
    dist = _rule_distances(grid, (*a, frozenset()))
    return min(d for (x, y, _), d in dist.items() if (x, y) == b)


@budget(0.5)
@given(l_path_map_texts())
def test_tables_follow_the_spec_rules_for_every_state_and_action(text: str) -> None:
    """I-10, I-16: walls, boundary, doors, key set, goal: every table entry follows the rules."""
    dyn = build_dynamics(parse_map(text, "random"))
    grid = dyn.grid
    assert dyn.n_states == 2 ** len(grid.keys) * grid.width * grid.height
    assert dyn.start == dyn.state_index(*grid.start)
    for s in range(dyn.n_states):
        x, y, held = dyn.decode(s)
        assert dyn.state_index(x, y, held) == s
        for a in MOVES:
            nx_, ny, nheld, reward, terminal, picked = _rule_step(grid, x, y, held, a)
            assert dyn.next_state[s, a] == dyn.state_index(nx_, ny, nheld)
            assert dyn.reward[s, a] == reward
            assert bool(dyn.terminal[s, a]) == terminal
            assert dyn.picked[s, a] == picked
    assert dyn.optimal_length == _shortest(grid)


def test_state_index_formula() -> None:
    """State index s = (mask * H + y) * W + x, bit b of mask = key_ids[b] held."""
    dyn = build_dynamics(parse_map("S.1\n2.G\n"))
    w, h = 3, 2
    for mask, keys in enumerate([frozenset(), frozenset({1}), frozenset({2}), frozenset({1, 2})]):
        for y in range(h):
            for x in range(w):
                s = (mask * h + y) * w + x
                assert dyn.state_index(x, y, keys) == s
                assert dyn.decode(s) == (x, y, keys)


THREE_KEYS = "S.1\n2.3\n..G\n"
"""A map with three keys: under "one-key" its configurations are no longer the key masks."""


@pytest.mark.parametrize("reading", READINGS)
@pytest.mark.parametrize("world", [*BUILTIN, THREE_KEYS])
def test_state_index_inverts_decode_in_every_reading(world: str, reading: str) -> None:
    """I-10, every state of every built-in world and of a three-key map in each reading: decode
    gives integer cells, and state_index of what decode gives is a state that decodes the same
    (for "one-key", the first configuration holding those keys)."""
    grid = parse_map(world, "three keys") if world == THREE_KEYS else load_map(world)
    dyn = build_dynamics(grid, reading=reading)
    assert dyn.decode(dyn.start) == (*grid.start, frozenset())
    for s in range(dyn.n_states):
        x, y, keys = dyn.decode(s)
        assert type(x) is int and type(y) is int
        back = dyn.state_index(x, y, keys)
        assert type(back) is int and 0 <= back <= s
        assert dyn.decode(back) == (x, y, keys)


def test_the_boundary_is_a_wall() -> None:
    """A move off the map leaves the agent in place with reward -1.0; moving on gives 0.0."""
    dyn = build_dynamics(parse_map("S.G\n"))
    s0 = dyn.start
    for a in (0, 2, 3):
        assert (dyn.next_state[s0, a], dyn.reward[s0, a], dyn.terminal[s0, a]) == (s0, -1.0, False)
    s1 = dyn.state_index(1, 0)
    assert (dyn.next_state[s0, 1], dyn.reward[s0, 1]) == (s1, 0.0)
    assert (dyn.reward[s1, 1], bool(dyn.terminal[s1, 1])) == (1.0, True)
    assert dyn.optimal_length == 2


def test_keys_accumulate_and_are_picked_up_once() -> None:
    """I-10: stepping on key k without k adds it (the event); with k held nothing happens."""
    dyn = build_dynamics(parse_map("S12G\n"))
    s = dyn.start
    s = _move(dyn, s, 1, picked=1)
    assert dyn.decode(s) == (1, 0, frozenset({1}))
    s = _move(dyn, s, 1, picked=2)
    assert dyn.decode(s) == (2, 0, frozenset({1, 2}))
    s = _move(dyn, s, 3, picked=0)
    assert dyn.decode(s) == (1, 0, frozenset({1, 2}))
    s = _move(dyn, s, 3, picked=0)
    s = _move(dyn, s, 1, picked=0)
    assert dyn.decode(s) == (1, 0, frozenset({1, 2}))


def _move(dyn: Dynamics, s: int, a: int, picked: int) -> int:
    assert dyn.picked[s, a] == picked
    assert dyn.reward[s, a] == 0.0
    return int(dyn.next_state[s, a])


def test_a_door_is_entered_with_its_key_and_the_key_is_kept() -> None:
    """I-16, I-18: a closed door is a bump (-1.0, stay); with the key the agent stands in it."""
    dyn = build_dynamics(parse_map("1SAG\n"))
    s = dyn.start
    assert (dyn.next_state[s, 1], dyn.reward[s, 1]) == (s, -1.0)
    s = _move(dyn, s, 3, picked=1)
    s = _move(dyn, s, 1, picked=0)
    s = _move(dyn, s, 1, picked=0)
    assert dyn.decode(s) == (2, 0, frozenset({1}))
    back = _move(dyn, s, 3, picked=0)
    assert dyn.decode(back) == (1, 0, frozenset({1}))
    assert _move(dyn, back, 1, picked=0) == s
    assert (dyn.reward[s, 1], bool(dyn.terminal[s, 1])) == (1.0, True)
    assert dyn.optimal_length == 4


def test_door_lines_choose_the_keys_that_open_a_door() -> None:
    """``!door A 2``: key 1 no longer opens A, key 2 does; ``!door A 1 2``: either opens it."""
    only2 = build_dynamics(parse_map("!door A 2\n1SAG\n2...\n"))
    s1 = only2.state_index(1, 0, frozenset({1}))
    s2 = only2.state_index(1, 0, frozenset({2}))
    assert only2.next_state[s1, 1] == s1 and only2.reward[s1, 1] == -1.0
    assert only2.next_state[s2, 1] == only2.state_index(2, 0, frozenset({2}))
    both = build_dynamics(parse_map("!door A 1 2\n1SAG\n2...\n"))
    for keys in ({1}, {2}, {1, 2}):
        s = both.state_index(1, 0, frozenset(keys))
        assert both.next_state[s, 1] == both.state_index(2, 0, frozenset(keys))
    s = both.state_index(1, 0)
    assert both.next_state[s, 1] == s


def test_the_goal_is_terminal_whatever_keys_are_held() -> None:
    """Entering G gives +1.0 and ends the episode, with any key set; no other move is terminal."""
    dyn = build_dynamics(parse_map("S1\n2G\n"))
    for keys in (set(), {1}, {2}, {1, 2}):
        s = dyn.state_index(1, 0, frozenset(keys | {1}))
        assert (dyn.reward[s, 2], bool(dyn.terminal[s, 2])) == (1.0, True)
    assert int(dyn.terminal.sum()) == int((dyn.reward == 1.0).sum())


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_shortest_paths(name: str) -> None:
    """The shortest paths of the five worlds: gw1 35, gw2 16, gw2x 24, gw3 17, gw2two 16."""
    dyn = load_world(name)
    assert dyn.optimal_length == SHORTEST[name]
    assert _shortest(dyn.grid) == SHORTEST[name]


def test_gw1_needs_both_keys_each_opening_its_own_door() -> None:
    """Fig. 4: two doors, two keys; key 1 opens door 1 (A), key 2 door 2 (B); both needed."""
    grid = load_world("gw1").grid
    assert sorted(grid.keys) == [1, 2]
    assert sorted(set(grid.doors.values()), key=min) == [frozenset({1}), frozenset({2})]
    assert _needs(grid, 1) and _needs(grid, 2)


def _needs(grid: GridMap, key: int) -> bool:
    """Whether the goal is unreachable when ``key`` is removed from the map."""
    rows = tuple(row.replace(str(key), ".") for row in grid.rows)
    keys = {k: c for k, c in grid.keys.items() if k != key}
    doors = {c: o - {key} for c, o in grid.doors.items()}
    stripped = GridMap(grid.name, rows, grid.start, grid.goal, keys, doors, grid.text)
    return _shortest(stripped) is None


def test_gw2_has_one_door_that_only_the_nearer_key_opens() -> None:
    """Fig. 6: one door; key 1 opens it, key 2 does not; key 1 is closer to the start."""
    grid = load_world("gw2").grid
    assert set(grid.doors.values()) == {frozenset({1})}
    assert _needs(grid, 1) and not _needs(grid, 2)
    assert _distance(grid, grid.start, grid.keys[1]) < _distance(grid, grid.start, grid.keys[2])


def test_gw2x_has_the_wrong_key_on_the_way_to_the_correct_one() -> None:
    """Table 3: gw2 with the keys exchanged: key 2 lies on a shortest way from S to key 1."""
    grid, base = load_world("gw2x").grid, load_world("gw2").grid
    assert grid.keys == {1: base.keys[2], 2: base.keys[1]}
    assert _needs(grid, 1) and not _needs(grid, 2)
    s, k1, k2 = grid.start, grid.keys[1], grid.keys[2]
    assert _distance(grid, s, k2) + _distance(grid, k2, k1) == _distance(grid, s, k1)


def test_gw3_has_the_keys_in_opposite_directions() -> None:
    """Fig. 8: the correct and the wrong key lie in opposite directions from the start."""
    grid = load_world("gw3").grid
    assert _needs(grid, 1) and not _needs(grid, 2)
    (sx, sy), (x1, y1), (x2, y2) = grid.start, grid.keys[1], grid.keys[2]
    assert (x1 - sx) * (x2 - sx) + (y1 - sy) * (y2 - sy) < 0


def test_gw2two_has_two_correct_keys_near_and_far() -> None:
    """Table 5: gw2 where key 2 also opens the door: either key suffices, key 1 is nearer."""
    grid, base = load_world("gw2two").grid, load_world("gw2").grid
    assert grid.rows == base.rows
    assert set(grid.doors.values()) == {frozenset({1, 2})}
    assert not _needs(grid, 1) and not _needs(grid, 2)
    assert _distance(grid, grid.start, grid.keys[1]) < _distance(grid, grid.start, grid.keys[2])


def test_tabulating_a_world_takes_the_documented_memory() -> None:
    """build_dynamics allocates about its tables, 100 bytes per state (docs/errors.md), at most
    1.5 times that at its peak: the shortest path search runs on the tables, with no graph object
    per state (which would take over 1 100 bytes per state, 4.5 GB at the default budget)."""
    side = 256
    first = ("S" + "G").ljust(side, ".")
    grid = parse_map("\n".join([first] + ["." * side] * (side - 1)) + "\n")
    tracemalloc.start()
    try:
        dynamics = build_dynamics(grid)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert dynamics.n_states == side * side
    assert peak <= 150 * dynamics.n_states


# The readings of I-10 (spec/worlds.md, "Readings of I-10"): hand-checked on a corridor.

CORRIDOR = "S1A2BG\n"
"""Key 1 at x=1, door A (key 1) at x=2, key 2 at x=3, door B (key 2) at x=4, goal at x=5."""

EAST, WEST = 1, 3


def _walk(
    dyn: Dynamics, moves: list[int]
) -> tuple[list[int], list[tuple[int, int, frozenset[int]]]]:
    """The keys picked and the (x, y, keys held) reached along ``moves`` from the start."""
    s, picks, states = dyn.start, [], []
    for a in moves:
        picks.append(int(dyn.picked[s, a]))
        s = int(dyn.next_state[s, a])
        states.append(dyn.decode(s))
    return picks, states


def test_the_default_reading_is_accumulate_and_its_tables_are_unchanged() -> None:
    """``reading="accumulate"`` and ``NAME@accumulate`` give the default's tables exactly."""
    for name in BUILTIN:
        default, named = load_world(name), load_world(f"{name}@accumulate")
        for dyn in (build_dynamics(default.grid, reading="accumulate"), named):
            assert dyn.reading == default.reading == "accumulate"
            assert dyn.held == default.held == ()
            for table in ("next_state", "reward", "terminal", "picked"):
                assert getattr(dyn, table).tobytes() == getattr(default, table).tobytes()
            assert (dyn.start, dyn.optimal_length) == (default.start, default.optimal_length)


def test_accumulate_on_the_corridor() -> None:
    """4 key sets x 6 cells; each key is picked once an episode, going back picks nothing."""
    dyn = build_dynamics(parse_map(CORRIDOR))
    assert (dyn.n_states, dyn.optimal_length) == (24, 5)
    picks, states = _walk(dyn, [EAST, EAST, EAST, EAST, WEST, WEST, WEST, EAST, EAST])
    assert picks == [1, 0, 2, 0, 0, 0, 0, 0, 0]
    assert states[3] == (4, 0, frozenset({1, 2}))
    assert states[-1] == (3, 0, frozenset({1, 2}))


def test_keys_stay_on_the_corridor() -> None:
    """Same states as accumulate; every step onto a key's cell picks the key again."""
    dyn = load_world_text(CORRIDOR, "keys-stay")
    assert (dyn.n_states, dyn.optimal_length, dyn.reading) == (24, 5, "keys-stay")
    picks, states = _walk(dyn, [EAST, WEST, EAST, EAST, EAST, WEST, EAST])
    assert picks == [1, 0, 1, 0, 2, 0, 2]
    assert states[0] == states[2] == (1, 0, frozenset({1}))
    assert states[-1] == (3, 0, frozenset({1, 2}))
    stay = dyn.picked
    accumulate = build_dynamics(parse_map(CORRIDOR)).picked
    assert int((stay > 0).sum()) == 2 * int((accumulate > 0).sum())  # held or not, 4 sets


def test_one_key_on_the_corridor() -> None:
    """5 map configurations x 6 cells; the held key is left on the new key's cell.

    Configurations (held, key on cell 1, key on cell 3), breadth first: (0, 1, 2),
    (1, 0, 2), (2, 1, 0), (2, 0, 1), (1, 2, 0). Going back onto key 2's cell holding key 2
    is impossible here (door B needs key 2, and stepping back from B takes key 1 in exchange).
    """
    dyn = load_world_text(CORRIDOR, "one-key")
    assert (dyn.n_states, dyn.optimal_length, dyn.reading) == (30, 5, "one-key")
    one, two, none = frozenset({1}), frozenset({2}), frozenset()
    assert dyn.held == (none, one, two, two, one)
    picks, states = _walk(dyn, [EAST, EAST, EAST, WEST, EAST, WEST, EAST, EAST])
    #  key 1 | door A | key 2 for key 1 | A shut (holding 2) | B | back: key 1 for key 2 |
    #  B shut (holding 1) | ...
    assert picks == [1, 0, 2, 0, 0, 1, 0, 0]
    assert [x for x, _, _ in states] == [1, 2, 3, 3, 4, 3, 3, 3]
    assert [held for _, _, held in states] == [one, one, two, two, two, one, one, one]
    s = dyn.start
    for a in [EAST, EAST, EAST]:
        s = int(dyn.next_state[s, a])
    assert s == (3 * 1 + 0) * 6 + 3  # configuration 3: holding 2, key 1 left on cell 3
    assert dyn.reward[s, WEST] == -1.0 and dyn.next_state[s, WEST] == s  # door A, key 2


def test_one_key_refuses_more_states_than_max_states() -> None:
    """The reading one-key counts its states (configurations x cells) against max_states:
    exactly max_states is built, one more is a MapError that gives the count."""
    grid = parse_map(THREE_KEYS, "three keys")
    n = build_dynamics(grid, reading="one-key").n_states
    assert n > grid.width * grid.height
    assert build_dynamics(grid, max_states=n, reading="one-key").n_states == n
    with pytest.raises(MapError, match=f"make {n} states in the reading one-key"):
        build_dynamics(grid, max_states=n - 1, reading="one-key")


def test_one_key_can_re_achieve_a_subgoal() -> None:
    """Two keys side by side and no doors: stepping back and forth exchanges them each time."""
    dyn = load_world_text("S12.G\n", "one-key")
    assert dyn.n_states == 5 * 5
    picks, _ = _walk(dyn, [EAST, EAST, WEST, EAST, WEST, EAST])
    assert picks == [1, 2, 0, 1, 0, 2]


def test_world_names_carry_the_reading() -> None:
    """``NAME@READING`` loads the reading; another ``@`` suffix stays part of the path."""
    from subgoal_rl.config import LearnConfig
    from subgoal_rl.errors import ParameterError
    from subgoal_rl.experiments.reproduce import selected_tables
    from subgoal_rl.trials import store
    from subgoal_rl.trials.jobs import Job
    from subgoal_rl.worlds.dynamics import READINGS, split_reading, with_reading

    assert READINGS == ("accumulate", "one-key", "keys-stay")
    assert split_reading("gw2@one-key") == ("gw2", "one-key")
    assert split_reading("maps/a@b.txt") == ("maps/a@b.txt", "accumulate")
    assert with_reading("gw2", "accumulate") == "gw2"
    assert with_reading("gw2", "keys-stay") == "gw2@keys-stay"
    with pytest.raises(ParameterError):
        with_reading("gw2", "one key")
    with pytest.raises(ParameterError):
        build_dynamics(load_world("gw2").grid, reading="set")
    assert load_world("gw2@one-key").n_states == 5 * 15 * 11
    assert load_world("gw2@keys-stay").n_states == load_world("gw2").n_states
    assert store.world_sha256("gw2@one-key") == store.world_sha256("gw2")
    keys = {
        store.job_key(Job(with_reading("gw2", r), "key1 -> F", LearnConfig(seed=0), "reference"))
        for r in READINGS
    }
    assert len(keys) == 3
    assert [t.name for t in selected_tables("tables")] == [f"table{i}" for i in range(1, 6)]
    for reading in READINGS:
        tables = selected_tables("all", reading=reading)
        assert {t.world for t in tables} == {
            with_reading(t.world, reading) for t in selected_tables("all")
        }


def load_world_text(text: str, reading: str) -> Dynamics:
    """The tables of a map text under ``reading``."""
    return build_dynamics(parse_map(text), reading=reading)
