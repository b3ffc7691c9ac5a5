"""The tabulated path (issue 25, item 1): tables of an environment, then the compiled learner.

Each test runs the adapter (:func:`subgoal_rl.gym.adapter.learn`) and the tabulated path
(:func:`subgoal_rl.gym.compiled.learn`) on the same problem and compares every field of the
two results bit for bit: Q and every Q_i with their row keys in row order, c and d after every
episode, the greedy lengths, first arrival and first optimal, the real returns, the steps and
the verdicts. Episode counts are small so that the adapter's runs take seconds.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import ENV_IDS, GridWorldEnv, adapter, compiled
from subgoal_rl.gym.adapter import AdapterResult
from subgoal_rl.gym.detectors import Enters
from subgoal_rl.gym.envs import key_detectors
from subgoal_rl.gym.problems import PROBLEMS, HolesTruncate, Problem
from subgoal_rl.gym.tabulate import UNEXPLORED, shortest_length, tabulate, time_limit
from subgoal_rl.worlds import BUILTIN, Dynamics, load_world

from ..conftest import budget
from ..strategies import corridor_worlds

HAS_MINIGRID = importlib.util.find_spec("minigrid") is not None


def assert_same(a: AdapterResult, b: AdapterResult) -> None:
    """Every field of two adapter results equal, arrays bit for bit."""
    assert (a.first_arrival, a.first_optimal, a.optimal_length) == (
        b.first_arrival,
        b.first_optimal,
        b.optimal_length,
    )
    assert a.greedy_lengths == b.greedy_lengths
    assert a.steps == b.steps
    assert a.returns == b.returns
    assert a.walks == b.walks  # the walk through each subgoal after the trial
    assert a.q_states == b.q_states
    assert a.q_sub_states == b.q_sub_states
    for x, y in [(a.c, b.c), (a.d, b.d), (a.q, b.q), (a.verdicts, b.verdicts)]:
        assert x.shape == y.shape
        assert x.tobytes() == y.tobytes()
    assert len(a.q_sub) == len(b.q_sub)
    for x, y in zip(a.q_sub, b.q_sub, strict=True):
        assert x.tobytes() == y.tobytes()


def both(problem: Problem, structure: str, cfg: LearnConfig, **kwargs: Any) -> AdapterResult:
    """Run the problem's structure on both paths, assert them equal and return the result."""
    graph = SubgoalGraph.parse(problem.structures[structure])
    detectors = {name: problem.detectors[name] for name in graph.subgoals}
    common = dict(state_key=problem.state_key, actions=problem.actions, **kwargs)
    a = adapter.learn(problem.make_env(), graph, detectors, cfg, **common)
    b = compiled.learn(problem.make_env(), graph, detectors, cfg, **common)
    assert_same(a, b)
    return a


@pytest.mark.parametrize("world", BUILTIN)
def test_gridworld_envs_are_identical(world: str) -> None:
    problem = PROBLEMS[world]()
    cfg = LearnConfig(seed=5, episodes=30)
    both(problem, "correct", cfg, optimal_length=load_world(world).optimal_length)


def test_identical_up_to_the_first_optimal_episode() -> None:
    cfg = LearnConfig(seed=5, episodes=10, max_episodes=400)
    result = both(
        PROBLEMS["gw2"](), "correct", cfg, optimal_length=load_world("gw2").optimal_length
    )
    assert result.first_optimal is not None and result.first_optimal > 10
    assert result.episodes == result.first_optimal


@pytest.mark.parametrize("structure", ["wrong", "wrong-correct"])
@pytest.mark.slow
def test_gw2_wrong_subgoals_and_variants(structure: str) -> None:
    problem = PROBLEMS["gw2"]()
    for cfg in [
        LearnConfig(seed=1, episodes=30),
        LearnConfig(seed=2, episodes=30, selector="epsilon-greedy", epsilon=0.2),
        LearnConfig(seed=3, episodes=30, control="d-only"),
        LearnConfig(seed=4, episodes=30, control="c-only", beta=0.5),
        LearnConfig(seed=5, episodes=30, control="off"),
        LearnConfig(seed=6, episodes=20, temperature=0.05, alpha=0.3),
    ]:
        both(problem, structure, cfg)


@pytest.mark.parametrize("shaping", [False, True])
def test_registered_env_with_a_time_limit_shorter_than_max_steps(shaping: bool) -> None:
    graph = SubgoalGraph.parse("key1 -> key2 -> F")
    detectors = key_detectors(graph, load_world("gw2"))
    env = gymnasium.make(ENV_IDS["gw2"], max_episode_steps=37)
    assert time_limit(env) == 37
    cfg = LearnConfig(seed=7, episodes=25, max_steps=60)
    a = adapter.learn(env, graph, detectors, cfg, shaping=shaping)
    b = compiled.learn(env, graph, detectors, cfg, shaping=shaping)
    assert_same(a, b)
    assert a.steps <= 25 * 37  # episodes end at the limit, not at max_steps


def test_a_short_max_steps_cuts_the_exploration() -> None:
    problem = PROBLEMS["gw2"]()
    both(problem, "correct", LearnConfig(seed=8, episodes=30, max_steps=9))
    graph = SubgoalGraph.parse("key1 -> F")
    env = GridWorldEnv("gw2")
    tables = tabulate(
        env, graph.subgoals, [problem.detectors["key1"]], lambda o, e: int(o), (0, 1, 2, 3), 0, 3
    )
    assert tables.horizon == 3
    assert (tables.next_state == UNEXPLORED).any()


@pytest.mark.parametrize("world", ["gw2", "gw1"])
def test_step_cost_worlds_with_e1_are_identical(world: str) -> None:
    problem = PROBLEMS[f"{world}-cost"]()
    both(problem, "correct", LearnConfig(seed=2, episodes=30, extensions=("E-1",)))
    both(problem, "correct", LearnConfig(seed=2, episodes=20))


@pytest.mark.parametrize("name", ["taxi", "taxi-paper"])
def test_taxi_is_identical(name: str) -> None:
    problem = PROBLEMS[name]()
    both(problem, "wrong-correct", LearnConfig(seed=0, episodes=15))
    both(problem, "correct", LearnConfig(seed=1, episodes=10, max_steps=250, extensions=("E-1",)))


@pytest.mark.skipif(not HAS_MINIGRID, reason="minigrid is not installed")
@pytest.mark.parametrize("size", [5, 6])
def test_doorkey_is_identical_with_its_time_dependent_reward(size: int) -> None:
    problem = PROBLEMS[f"doorkey{size}"]()
    result = both(problem, "wrong-correct", LearnConfig(seed=1, episodes=12, max_steps=400))
    assert any(0.0 < r < 1.0 for r in result.returns)  # a goal reached, reward 1 - 0.9 t / T


@budget(0.2)
@given(
    world=corridor_worlds(),
    seed=st.integers(0, 2**64 - 1),
    episodes=st.integers(1, 12),
    max_steps=st.integers(1, 40),
    limit=st.none() | st.integers(1, 40),
    variant=st.sampled_from(["paper", "E-1", "epsilon-greedy", "shaping", "c-only"]),
    cells=st.lists(st.integers(0, 200), max_size=3),
)
def test_identical_on_random_small_worlds(
    world: tuple[Dynamics, SubgoalGraph],
    seed: int,
    episodes: int,
    max_steps: int,
    limit: int | None,
    variant: str,
    cells: list[int],
) -> None:
    """Random maps, subgoal DAGs, configs and time limits; key detectors, or "enter cell"
    detectors on state indices (several may fire on one transition)."""
    dyn, graph = world
    if cells:
        graph = SubgoalGraph.parse(" -> ".join(f"c{i}" for i in range(len(cells))) + " -> F")
        detectors: dict[str, Any] = {
            f"c{i}": Enters(cell % dyn.n_states) for i, cell in enumerate(cells)
        }
    else:
        detectors = key_detectors(graph, dyn)
    extra: dict[str, Any] = {
        "paper": {},
        "E-1": {"extensions": ("E-1",)},
        "epsilon-greedy": {"selector": "epsilon-greedy", "epsilon": 0.3},
        "shaping": {},
        "c-only": {"control": "c-only", "beta": 0.5},
    }[variant]
    cfg = LearnConfig(episodes=episodes, seed=seed, max_steps=max_steps, alpha=0.5, **extra)
    env: Any = GridWorldEnv(dyn)
    if limit is not None:
        env = gymnasium.wrappers.TimeLimit(env, limit)
    shaping = variant == "shaping"
    a = adapter.learn(env, graph, detectors, cfg, shaping=shaping)
    b = compiled.learn(env, graph, detectors, cfg, shaping=shaping)
    assert_same(a, b)


def test_a_reset_seed_other_than_the_run_seed_and_progress() -> None:
    problem = PROBLEMS["taxi"]()
    both(problem, "correct", LearnConfig(seed=0, episodes=8), reset_seed=7)
    graph = SubgoalGraph.parse("key1 -> F")
    detectors = {"key1": PROBLEMS["gw2"]().detectors["key1"]}
    calls: list[int] = []
    compiled.learn(GridWorldEnv("gw2"), graph, detectors, LearnConfig(episodes=70),
                   progress=calls.append)  # fmt: skip
    assert calls == list(range(1, 71))


@pytest.mark.parametrize("name", ["gw1", "gw2", "gw2x", "taxi", "doorkey5"])
def test_the_shortest_episode_on_the_tables_is_the_adapters(name: str) -> None:
    if name.startswith("doorkey") and not HAS_MINIGRID:
        pytest.skip("minigrid is not installed")
    problem = PROBLEMS[name]()
    env = problem.make_env()
    key = adapter.tabular_key(env, problem.state_key)
    acts = adapter.action_list(env, problem.actions)
    for seed in (0, 1):
        tables = tabulate(env, (), [], key, acts, seed, 200)
        want = adapter.shortest_episode(env, seed, state_key=problem.state_key, actions=acts)
        assert shortest_length(tables) == want
    if name in BUILTIN:
        assert want == load_world(name).optimal_length
    assert shortest_length(tabulate(env, (), [], key, acts, 0, 3)) is None  # beyond the horizon


def test_shaping_baseline_is_identical() -> None:
    problem = PROBLEMS["gw2"]()
    both(problem, "wrong-correct", LearnConfig(seed=9, episodes=30), shaping=True)


@pytest.mark.slow
def test_identical_after_the_weights_flush_to_zero() -> None:
    # The tabulated kernel leaves the terms of c_i d_i == 0.0 out of Q_A (5): the same bits
    # as the adapter's, which adds them, for hundreds of episodes after both weights flush.
    problem = PROBLEMS["gw2"]()
    graph = SubgoalGraph.parse("key1 -> F; key2 -> F")
    detectors = {name: problem.detectors[name] for name in graph.subgoals}
    cfg = LearnConfig(seed=0, episodes=400, beta=0.5)
    a = adapter.learn(GridWorldEnv("gw2"), graph, detectors, cfg)
    b = compiled.learn(GridWorldEnv("gw2"), graph, detectors, cfg)
    assert_same(a, b)
    zero = np.flatnonzero((b.c * b.d == 0.0).all(axis=1))
    assert zero.size > 100 and zero[0] < 300


def test_several_subgoals_on_one_transition() -> None:
    problem = PROBLEMS["gw2"]()
    graph = SubgoalGraph.parse("a -> b -> F")
    key1 = problem.detectors["key1"]
    detectors = {"a": key1, "b": key1}
    cfg = LearnConfig(seed=4, episodes=30)
    a = adapter.learn(GridWorldEnv("gw2"), graph, detectors, cfg)
    b = compiled.learn(GridWorldEnv("gw2"), graph, detectors, cfg)
    assert_same(a, b)


class _Coin(gymnasium.Env[int, int]):
    """A walk on 0..9 whose moves are random (a new seed every reset): not deterministic."""

    observation_space = gymnasium.spaces.Discrete(10)
    action_space = gymnasium.spaces.Discrete(2)

    def __init__(self) -> None:
        self._resets = 0
        self._x = 0

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[int, dict[str, Any]]:
        super().reset(seed=None if seed is None else seed + self._resets)
        self._resets += 1
        self._x = 0
        return 0, {}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        self._x = min(9, max(0, self._x + int(self.np_random.integers(2)) * 2 - 1))
        return self._x, 0.0, False, False, {}


def _learn(env: Any, **kwargs: Any) -> AdapterResult:
    graph = SubgoalGraph.parse("a -> F")
    detectors = {"a": lambda x, a, x2, info: False}
    return compiled.learn(env, graph, detectors, LearnConfig(seed=0, episodes=2), **kwargs)


def test_a_stochastic_transition_table_behind_a_wrapper_is_refused() -> None:
    """A stochastic P is tabulated (``test_stochastic_tables.py``) unless a wrapper other than
    gymnasium.make's may change what it says."""
    env = HolesTruncate(gymnasium.make("FrozenLake-v1", is_slippery=True))
    with pytest.raises(
        ParameterError,
        match=r"cannot tabulate 'FrozenLake-v1': it is stochastic and wrapped in HolesTruncate",
    ):
        _learn(env)


def test_a_random_env_without_p_is_refused() -> None:
    reasons = r"(it is not deterministic|its transitions are not a function of the tabular state)"
    with pytest.raises(ParameterError, match=rf"cannot tabulate _Coin: {reasons}"):
        _learn(_Coin())


class _HiddenSwitch(gymnasium.Env[int, int]):
    """Cells 0..5; action 2 flips a switch the observation does not show; action 1 moves
    right only while it is on, action 0 left. Deterministic, but the cell is not Markov."""

    observation_space = gymnasium.spaces.Discrete(6)
    action_space = gymnasium.spaces.Discrete(3)

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self._cell, self._on = 0, False
        return 0, {}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        if action == 2:
            self._on = not self._on
        elif action == 1 and self._on:
            self._cell = min(5, self._cell + 1)
        elif action == 0:
            self._cell = max(0, self._cell - 1)
        return self._cell, float(self._cell == 5), self._cell == 5, False, {}


def test_a_state_that_is_not_markov_is_refused() -> None:
    with pytest.raises(
        ParameterError,
        match=r"cannot tabulate _HiddenSwitch: its transitions are not a function of the "
        r"tabular state \(action \d from \d gave",
    ):
        _learn(_HiddenSwitch())
    graph = SubgoalGraph.parse("a -> F")
    adapter.learn(_HiddenSwitch(), graph, {"a": Enters(3)}, LearnConfig(episodes=2))  # runs


def test_an_unhashable_state_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"tabular state is an unhashable ndarray"):
        _learn(GridWorldEnv("gw2"), state_key=lambda obs, env: np.array([obs]))


def test_more_states_than_the_cap_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"more than max_states=5 states \(x, mask\)"):
        _learn(GridWorldEnv("gw2"), max_states=5)


def test_messages_are_one_line_and_tables_check_their_config() -> None:
    with pytest.raises(ParameterError) as caught:
        _learn(_Coin())
    assert "\n" not in str(caught.value)
    graph = SubgoalGraph.parse("key1 -> F")
    key1 = PROBLEMS["gw2"]().detectors["key1"]
    tables = tabulate(
        GridWorldEnv("gw2"), ("key1",), [key1], lambda o, e: int(o), (0, 1, 2, 3), 0, 20
    )
    with pytest.raises(ParameterError, match="tabulate with max_steps=200"):
        compiled.run_tables(tables, graph, LearnConfig())
    with pytest.raises(GraphError, match="made for the subgoals"):
        compiled.run_tables(tables, SubgoalGraph.parse("key2 -> F"), LearnConfig(max_steps=20))
    with pytest.raises(ParameterError, match="slip"):
        compiled.run_tables(tables, graph, LearnConfig(max_steps=20, slip=0.1))


@pytest.mark.slow
def test_the_benchmark_of_the_tabulated_path_reports_its_ratios() -> None:
    from subgoal_rl.benchmark import tabulated

    gw2, taxi = tabulated.bench_gw2(50, 1), tabulated.bench_taxi(1)
    assert gw2["same_as_fast"] is True
    assert gw2["tabulated_over_fast_paired"] > 0.0
    assert taxi["tabulate_over_adapter_trial"] > 0.0
    lines: list[str] = []
    tabulated.print_tabulated(gw2, taxi, lines.append)
    assert "tabulated / fast" in lines[1] and "tabulating / adapter trial" in lines[2]


def test_the_kernels_cache_key_holds_the_helpers_sources() -> None:
    import hashlib

    from subgoal_rl import equations, fast, rng

    sources = b"".join(Path(str(m.__file__)).read_bytes() for m in (fast, rng, equations))
    assert hashlib.sha256(sources).hexdigest() == compiled.HELPERS_DIGEST
    for entry, stochastic in [
        (compiled._run_table_episodes, False),
        (compiled._run_drawn_episodes, True),
    ]:
        function = entry.py_func
        names, closure = function.__code__.co_freevars, function.__closure__
        assert closure is not None
        frozen = {name: cell.cell_contents for name, cell in zip(names, closure, strict=True)}
        assert frozen == {"helpers": compiled.HELPERS_DIGEST, "stochastic": stochastic}
