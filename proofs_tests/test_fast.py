"""The compiled engine is bit-identical to the reference engine (float64 bits, no tolerance).

Checks: :func:`subgoal_rl.fast.run_trial` runs the loop of :func:`subgoal_rl.learner.run_trial`
exactly: splitmix64 (I-11), the softmax and epsilon-greedy draws (I-11, I-15), Eqs. (3)(4)
with the virtual reward (I-1, I-2, I-13), Eq. (5), the control of Fig. 3 in update order with
Eqs. (6)-(16) (I-3, I-4, I-5, I-6, I-7), the greedy protocol with loop detection (I-12) and the
episodes / max_episodes rule: on hypothesis-built random key/door worlds with random subgoal
DAGs over their keys, on long runs of the built-in worlds into the flush-to-zero regime, and on
the golden trajectories. Also: the engine selection of :mod:`subgoal_rl.engine`.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass, replace

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from subgoal_rl import engine as engines
from subgoal_rl import fast
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import GOAL, SubgoalGraph
from subgoal_rl.learner import CONTROLS, SELECTORS, LearnConfig, TrialResult, run_trial
from subgoal_rl.rng import SplitMix64
from subgoal_rl.worlds import build_dynamics, load_world, parse_map
from subgoal_rl.worlds.dynamics import Dynamics

from .strategies import dags

DOOR_LETTERS = "ABCDEFHIJ"
"""Door letters (G and S are the goal and the start)."""


def bits(a: np.ndarray) -> bytes:
    """The raw float64 bytes of an array: equality of these is bit equality."""
    return np.ascontiguousarray(a, dtype=np.float64).tobytes()


def assert_identical(ref: TrialResult, got: TrialResult) -> None:
    """Every field of two trial results is equal, floats bit for bit."""
    assert got.steps == ref.steps
    assert got.greedy_lengths == ref.greedy_lengths
    assert got.first_arrival == ref.first_arrival
    assert got.first_optimal == ref.first_optimal
    assert got.optimal_length == ref.optimal_length
    assert got.c.shape == ref.c.shape and got.d.shape == ref.d.shape
    assert bits(got.c) == bits(ref.c), "c after some episode differs"
    assert bits(got.d) == bits(ref.d), "d after some episode differs"
    assert got.q.shape == ref.q.shape and got.q_sub.shape == ref.q_sub.shape
    assert bits(got.q) == bits(ref.q), "Q differs"
    assert bits(got.q_sub) == bits(ref.q_sub), "some Q_i differs"


# --- random worlds, built so that the goal is reachable ---------------------------------------


@dataclass(frozen=True)
class World:
    """A random map (its text) with its key ids."""

    text: str
    key_ids: tuple[int, ...]


def _subsets(items: list[int]) -> st.SearchStrategy[list[int]]:
    """A non-empty subset of distinct items (the keys that open a door)."""
    return st.permutations(sorted(set(items))).flatmap(
        lambda p: st.integers(1, len(p)).map(lambda k: list(p[:k]))
    )


@st.composite
def worlds(draw: st.DrawFn, max_keys: int = 3) -> World:
    """A random key/door world whose goal is reachable by construction.

    A monotone path of cells joins the start to the goal; every door on the path opens with a
    key that lies earlier on the path, so walking the path picks the keys up first (keys
    accumulate). Cells off the path are floor, wall or doors opened by any keys on the map.
    """
    width, height = draw(st.integers(2, 7)), draw(st.integers(1, 5))
    cells = [(x, y) for y in range(height) for x in range(width)]
    start, goal = draw(st.permutations(cells))[:2]
    if draw(st.booleans()):  # opposite corners: a longer path, more room for keys and doors
        start, goal = draw(st.permutations([cells[0], cells[-1]]))
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    moves = draw(st.permutations(["x"] * abs(dx) + ["y"] * abs(dy)))
    path = [start]
    for move in moves:
        x, y = path[-1]
        step_x, step_y = (1 if dx > 0 else -1, 0) if move == "x" else (0, 1 if dy > 0 else -1)
        path.append((x + step_x, y + step_y))
    free = [cell for cell in cells if cell not in (start, goal)]
    n_keys = min(draw(st.integers(0, max_keys)), len(free))
    key_ids = tuple(draw(st.permutations(range(1, 10)))[:n_keys])
    inner_path = path[1:-1]
    off_path = [cell for cell in free if cell not in inner_path]
    # keys on the path first (they are picked up on the way), the rest anywhere
    key_cells = (draw(st.permutations(inner_path)) + draw(st.permutations(off_path)))[:n_keys]
    if n_keys and draw(st.booleans()):
        key_cells = draw(st.permutations(free))[:n_keys]
    grid = {cell: "." for cell in cells}
    grid[start], grid[goal] = "S", "G"
    for k, cell in zip(key_ids, key_cells, strict=True):
        grid[cell] = str(k)
    door_lines: list[str] = []
    letters = iter(DOOR_LETTERS)

    def add_door(cell: tuple[int, int], openers: list[int]) -> None:
        letter = next(letters, None)
        if letter is not None:
            grid[cell] = letter
            door_lines.append(f"!door {letter} {' '.join(map(str, sorted(openers)))}")

    keys_so_far: list[int] = []
    for cell in path[1:-1]:
        if grid[cell] != ".":
            keys_so_far += [int(grid[cell])] if grid[cell].isdigit() else []
            continue
        if keys_so_far and draw(st.integers(0, 3)) == 0:
            add_door(cell, draw(_subsets(keys_so_far)))
    on_path = set(path)
    for cell in free:
        if grid[cell] != "." or cell in on_path:
            continue
        kind = draw(st.sampled_from(["floor", "floor", "wall", "door"]))
        if kind == "wall":
            grid[cell] = "#"
        elif kind == "door" and key_ids:
            add_door(cell, draw(_subsets(list(key_ids))))
    rows = ["#" * (width + 2)]
    rows += ["#" + "".join(grid[(x, y)] for x in range(width)) + "#" for y in range(height)]
    rows += ["#" * (width + 2)]
    return World("\n".join(rows + door_lines) + "\n", key_ids)


@st.composite
def gated_worlds(draw: st.DrawFn) -> World:
    """Rooms in a row joined by doors, each door's key in a room before it (as in GW1).

    1 to 3 rooms of 1 to 3 columns and 1 to 4 rows; the start in the first room, the goal in
    the last; door j opens with its own key (sometimes also with another key on the map),
    which lies in one of rooms 1..j; sometimes one extra key that opens nothing. The keys
    matter: the goal is reachable only through them.
    """
    height = draw(st.integers(1, 4))
    widths = draw(st.lists(st.integers(1, 3), min_size=1, max_size=3))
    if len(widths) == 1 and widths[0] * height < 2:  # room for a start and a goal
        widths = [2]
    n_doors = len(widths) - 1
    extra = draw(st.integers(0, 1))
    ids = draw(st.permutations(range(1, 10)))[: n_doors + extra]
    rooms: list[list[tuple[int, int]]] = []
    door_x: list[int] = []
    x0 = 0
    for j, w in enumerate(widths):
        rooms.append([(x, y) for x in range(x0, x0 + w) for y in range(height)])
        x0 += w
        if j < n_doors:
            door_x.append(x0)
            x0 += 1
    width = x0
    grid = {(x, y): "#" if x in door_x else "." for x in range(width) for y in range(height)}
    start = draw(st.sampled_from(rooms[0]))
    goal = draw(st.sampled_from([cell for cell in rooms[-1] if cell != start]))
    grid[start], grid[goal] = "S", "G"
    door_lines = []
    for j in range(n_doors):
        free = [cell for room in rooms[: j + 1] for cell in room if grid[cell] == "."]
        if not free:  # no room left for the key: leave the door open (floor)
            grid[(door_x[j], draw(st.integers(0, height - 1)))] = "."
            continue
        grid[draw(st.sampled_from(free))] = str(ids[j])
        letter = DOOR_LETTERS[j]
        grid[(door_x[j], draw(st.integers(0, height - 1)))] = letter
        openers = {ids[j]} | ({ids[-1]} if extra and draw(st.booleans()) else set())
        door_lines.append(f"!door {letter} {' '.join(map(str, sorted(openers)))}")
    free = [cell for cell, ch in grid.items() if ch == "."]
    if extra and free:
        grid[draw(st.sampled_from(free))] = str(ids[-1])
    rows = ["#" * (width + 2)]
    rows += ["#" + "".join(grid[(x, y)] for x in range(width)) + "#" for y in range(height)]
    rows += ["#" * (width + 2)]
    text = "\n".join(rows + door_lines) + "\n"
    return World(text, tuple(sorted(int(ch) for ch in grid.values() if ch.isdigit())))


@st.composite
def subgoal_graphs(draw: st.DrawFn, key_ids: tuple[int, ...]) -> SubgoalGraph:
    """A random subgoal DAG over some of the world's keys (``keyK``), indexed in random order."""
    dag = draw(dags(min_n=min(1, len(key_ids)), max_n=len(key_ids)))
    chosen = draw(st.permutations(key_ids))[: len(dag.names)]
    rename = {name: f"key{k}" for name, k in zip(dag.names, chosen, strict=True)}
    rename[GOAL] = GOAL
    return SubgoalGraph(
        [rename[name] for name in dag.names], [(rename[u], rename[v]) for u, v in dag.edges]
    )


@st.composite
def configs(draw: st.DrawFn, n: int, max_episodes: int = 8, max_steps: int = 40) -> LearnConfig:
    """Parameters in their domains (often the paper's), a seed, a control mode, a selector."""
    episodes = draw(st.one_of(st.just(max_episodes), st.integers(1, max_episodes)))
    delta = draw(
        st.one_of(
            st.none(),
            st.lists(
                st.one_of(st.sampled_from([0.01, 0.005, 1.0]), st.floats(1e-3, 1.0)),
                min_size=n,
                max_size=n,
            ).map(tuple),
        )
    )
    return LearnConfig(
        episodes=episodes,
        seed=draw(st.one_of(st.integers(0, 2**64 - 1), st.integers(0, 2**70))),
        alpha=draw(st.one_of(st.sampled_from([1.0, 0.5, 0.05]), st.floats(1e-3, 1.0))),
        gamma=draw(st.one_of(st.sampled_from([0.9, 0.99, 0.5, 0.0]), st.floats(0.0, 0.999))),
        temperature=draw(st.one_of(st.sampled_from([0.1, 1e-3, 10.0]), st.floats(1e-4, 1e3))),
        beta=draw(st.one_of(st.sampled_from([0.99, 0.5, 1e-3]), st.floats(1e-6, 0.999))),
        delta=delta,
        max_steps=draw(st.one_of(st.just(max_steps), st.integers(1, max_steps))),
        control=draw(st.sampled_from(CONTROLS)),
        selector=draw(st.sampled_from(SELECTORS)),
        epsilon=draw(st.one_of(st.sampled_from([0.0, 0.1, 1.0]), st.floats(0.0, 1.0))),
    )


@dataclass(frozen=True)
class Case:
    """A world's dynamics, a subgoal graph over its keys and a config."""

    dynamics: Dynamics
    graph: SubgoalGraph
    config: LearnConfig
    text: str


@st.composite
def cases(draw: st.DrawFn, max_episodes: int = 8, max_steps: int = 40) -> Case:
    """A random world, a random subgoal DAG over its keys and random parameters."""
    world = draw(st.one_of(worlds(), gated_worlds()))
    graph = draw(subgoal_graphs(world.key_ids))
    config = draw(configs(graph.n, max_episodes, max_steps))
    return Case(build_dynamics(parse_map(world.text, "random")), graph, config, world.text)


def _run_both(case: Case, config: LearnConfig | None = None) -> tuple[TrialResult, TrialResult]:
    cfg = case.config if config is None else config
    ref = run_trial(case.dynamics, case.graph, cfg)
    got = fast.run_trial(case.dynamics, case.graph, cfg)
    _events(case, ref)
    return ref, got


def _events(case: Case, result: TrialResult) -> None:
    """Label what a case exercised (``--hypothesis-show-statistics``)."""
    event(f"subgoals: {case.graph.n}, edges between subgoals: {len(case.graph.edges())}")
    event(f"control {case.config.control}, selector {case.config.selector}")
    if result.c.size:
        event(f"some c reduced: {bool((result.c < 1.0).any())}")
        event(f"some d reduced: {bool((result.d < 1.0).any())}")
        flushed = bool((result.c == 0.0).any() or (result.d == 0.0).any())
        event(f"some c or d flushed to 0: {flushed}")
    event(f"goal reached by a greedy rollout: {result.first_arrival is not None}")
    event(f"a greedy rollout failed: {None in result.greedy_lengths}")


@settings(max_examples=150)
@given(cases(max_episodes=6, max_steps=30))
def test_random_worlds_identical_after_every_episode(case: Case) -> None:
    # Q and Q_i after episode k are the final tables of the same trial cut at k episodes.
    for k in range(1, case.config.episodes + 1):
        ref, got = _run_both(case, replace(case.config, episodes=k))
        assert_identical(ref, got)


@settings(max_examples=300)
@given(cases(max_episodes=80, max_steps=60))
def test_random_worlds_identical_longer_trials(case: Case) -> None:
    # c, d and the greedy length after every episode; Q and Q_i at the end.
    ref, got = _run_both(case)
    assert_identical(ref, got)


@settings(max_examples=60)
@given(cases(max_episodes=4, max_steps=30), st.integers(0, 12))
def test_random_worlds_identical_with_max_episodes(case: Case, extra: int) -> None:
    # Learning goes on past `episodes` until the greedy path is optimal or max_episodes.
    cfg = replace(case.config, max_episodes=case.config.episodes + extra)
    ref, got = _run_both(case, cfg)
    assert_identical(ref, got)
    assert ref.episodes == got.episodes


@settings(max_examples=40)
@given(cases(max_episodes=10, max_steps=20), st.integers(1, 4))
def test_chunked_kernel_calls_and_progress(case: Case, chunk: int) -> None:
    # The kernel runs episodes in chunks; neither the chunk size nor progress changes a bit.
    ref = run_trial(case.dynamics, case.graph, case.config)
    seen: list[int] = []
    old = fast.CHUNK_EPISODES, fast.PROGRESS_CHUNK_EPISODES
    try:
        fast.CHUNK_EPISODES = fast.PROGRESS_CHUNK_EPISODES = chunk
        got = fast.run_trial(case.dynamics, case.graph, case.config)
        with_progress = fast.run_trial(case.dynamics, case.graph, case.config, progress=seen.append)
    finally:
        fast.CHUNK_EPISODES, fast.PROGRESS_CHUNK_EPISODES = old
    assert_identical(ref, got)
    assert_identical(ref, with_progress)
    assert seen == list(range(1, ref.episodes + 1))


@settings(max_examples=100)
@given(st.integers(0, 2**64 - 1))
def test_kernel_splitmix64_matches_rng(seed: int) -> None:
    rng = SplitMix64(seed)
    state = seed
    for _ in range(5):
        new_state, u = fast._splitmix64(np.uint64(state))
        assert u == rng.uniform()
        state = int(new_state)
        assert state == rng.state


@given(st.data())
def test_downstream_arrays_are_the_graphs_r_i(data: st.DataObject) -> None:
    graph = data.draw(dags()).graph
    ptr, idx = fast.downstream_arrays(graph)
    assert ptr.shape == (graph.n + 1,) and ptr[0] == 0
    for i in range(graph.n):
        assert idx[ptr[i] : ptr[i + 1]].tolist() == sorted(graph.downstream(i))


# --- long runs on the built-in worlds ---------------------------------------------------------

LONG_RUNS = [
    # (world, subgoals, config, the subgoals whose c must have flushed to 0.0)
    ("gw2", "key1 -> key2 -> F", LearnConfig(episodes=200, seed=1, beta=0.9), (0, 1)),
    ("gw3", "key1 -> F", LearnConfig(episodes=300, seed=1, beta=0.9), (0,)),
    ("gw2x", "key2 -> key1 -> F", LearnConfig(episodes=150, seed=3, control="d-only"), ()),
    ("gw2two", "key1 -> F; key2 -> F", LearnConfig(episodes=150, seed=2, control="c-only"), ()),
    ("gw2", "key1 -> key2 -> F", LearnConfig(episodes=100, seed=4, control="off"), ()),
    ("gw1", "none", LearnConfig(episodes=2000, seed=5), ()),
    (
        "gw1",
        "key1 -> key2 -> F",
        LearnConfig(episodes=60, seed=6, selector="epsilon-greedy", max_episodes=120),
        (),
    ),
]


@pytest.mark.parametrize(
    ("world", "subgoals", "config", "flushed"),
    LONG_RUNS,
    ids=[f"{w}-{s}-{c.episodes}-{c.control}-{c.selector}" for w, s, c, _ in LONG_RUNS],
)
def test_long_runs_on_builtin_worlds(
    world: str, subgoals: str, config: LearnConfig, flushed: tuple[int, ...]
) -> None:
    dynamics = load_world(world)
    graph = SubgoalGraph.parse(subgoals)
    ref = run_trial(dynamics, graph, config)
    got = fast.run_trial(dynamics, graph, config)
    assert_identical(ref, got)
    for i in flushed:  # the flush-to-zero regime (I-5) was reached, and identically
        assert got.c[-1, i] == 0.0
        first = int(np.argmax(got.c[:, i] == 0.0))
        assert 0.0 < got.c[first - 1, i] < 1e-300 if first > 0 else True


def test_flush_regime_reaches_zero_weights_in_the_sums() -> None:
    # With c flushed, the kernel skips the zero terms of Eq. (5)(6): still bit-identical, and
    # the trial goes on for hundreds of episodes after the flush.
    dynamics, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> F; key2 -> F")
    config = LearnConfig(episodes=400, seed=0, beta=0.5)
    ref, got = run_trial(dynamics, graph, config), fast.run_trial(dynamics, graph, config)
    assert_identical(ref, got)
    zero = np.flatnonzero((got.c == 0.0).all(axis=1))
    assert zero.size > 0 and zero[0] < 300


# --- the golden trajectories ------------------------------------------------------------------

# --- engine selection -------------------------------------------------------------------------


def test_auto_is_fast_when_numba_imports() -> None:
    assert engines.fast_available()
    assert engines.resolve("auto") == "fast"
    assert engines.resolve("fast") == "fast"
    assert engines.resolve("reference") == "reference"


def test_without_numba_auto_falls_back_with_one_notice_and_fast_is_an_error() -> None:
    script = (
        "import sys\n"
        "sys.modules['numba'] = None\n"  # makes `import numba` raise ImportError
        "from subgoal_rl import engine\n"
        "from subgoal_rl.errors import ParameterError\n"
        "from subgoal_rl.graph import SubgoalGraph\n"
        "from subgoal_rl.learner import LearnConfig\n"
        "from subgoal_rl.worlds import load_world\n"
        "w, g = load_world('gw2'), SubgoalGraph.parse('key1 -> F')\n"
        "a = engine.run(w, g, LearnConfig(episodes=2), engine='auto')\n"
        "b = engine.run(w, g, LearnConfig(episodes=2), engine='auto')\n"
        "print(engine.resolve('auto'), a.steps == b.steps)\n"
        "try:\n"
        "    engine.resolve('fast')\n"
        "except ParameterError as exc:\n"
        "    print('error:', exc)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    )
    out = proc.stdout.splitlines()
    assert out[0] == "reference True"
    assert out[1].startswith("error: ") and "numba" in out[1] and "--engine reference" in out[1]
    notices = [line for line in proc.stderr.splitlines() if "reference engine" in line]
    assert len(notices) == 1 and "numba" in notices[0]


def test_unknown_engine_is_a_parameter_error() -> None:
    with pytest.raises(ParameterError, match="engine must be one of"):
        engines.run(load_world("gw2"), SubgoalGraph.parse("none"), LearnConfig(), engine="gpu")


def test_run_with_keys_is_run_trial_with_the_keys_given() -> None:
    dynamics, config = load_world("gw2"), LearnConfig(episodes=60, seed=3)
    named = SubgoalGraph.parse("key2 -> key1 -> F")
    free = SubgoalGraph.parse("far -> near -> F")
    assert_identical(
        fast.run_trial(dynamics, named, config), fast.run_with_keys(dynamics, free, config, (2, 1))
    )
    for bad in ((1, 3), (1,), (1, 2, 2)):
        with pytest.raises(GraphError, match="one key of the map per subgoal"):
            fast.run_with_keys(dynamics, free, config, bad)


def test_fast_validates_like_the_reference() -> None:
    dynamics, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> F")
    for bad in (LearnConfig(alpha=0.0), LearnConfig(episodes=0), LearnConfig(delta=(0.1, 0.2))):
        with pytest.raises(ParameterError) as ref_exc:
            run_trial(dynamics, graph, bad)
        with pytest.raises(ParameterError) as fast_exc:
            fast.run_trial(dynamics, graph, bad)
        assert str(fast_exc.value) == str(ref_exc.value)
