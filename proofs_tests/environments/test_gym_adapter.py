"""The adapter learner on Gymnasium environments (issue 6, item 2).

The strongest proof: on the built-in worlds (and on random small worlds), the adapter with
key-pickup detectors, stepping the Gymnasium environment, gives exactly the reference engine's
results for the same seed: greedy lengths, first arrival and first optimal, c and d after
every episode, step count, and the Q and Q_i tables row for row (its rows are the states it
saw, identified through the observation = state index). Also: the shaping baseline's bonus
telescopes (so it keeps the optimal policies), a given state key and the default one learn the
same values, and the breadth-first optimum equals the worlds' shortest path.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import ENV_IDS, GridWorldEnv
from subgoal_rl.gym.adapter import AdapterResult, learn, shaping_bonus, shortest_episode
from subgoal_rl.gym.envs import key_detectors
from subgoal_rl.learner import TrialResult, run_trial
from subgoal_rl.worlds import BUILTIN, Dynamics, load_world

from ..conftest import budget
from ..strategies import corridor_worlds

WORLDS = {world: load_world(world) for world in BUILTIN}


def assert_same_trial(ref: TrialResult, got: AdapterResult) -> None:
    """Bit-for-bit equality of an adapter trial with a reference trial."""
    assert got.greedy_lengths == ref.greedy_lengths
    assert (got.first_arrival, got.first_optimal) == (ref.first_arrival, ref.first_optimal)
    assert got.optimal_length == ref.optimal_length
    assert got.steps == ref.steps
    assert got.c.tolist() == ref.c.tolist()
    assert got.d.tolist() == ref.d.tolist()
    assert got.verdicts.tolist() == ref.verdicts.tolist()
    rows = [x if isinstance(x, int) else x[0] for x in got.q_states]
    assert len(set(rows)) == len(rows)
    assert got.q.tolist() == ref.q[rows].tolist()
    unseen = np.setdiff1d(np.arange(ref.q.shape[0]), rows)
    assert not ref.q[unseen].any()
    assert len(got.q_sub) == ref.q_sub.shape[0]
    for i, (keys, table) in enumerate(zip(got.q_sub_states, got.q_sub, strict=True)):
        sub_rows = [x for x, _ in keys]
        assert len(set(sub_rows)) == len(sub_rows)
        assert table.tolist() == ref.q_sub[i, sub_rows].tolist()
        assert not ref.q_sub[i, np.setdiff1d(np.arange(ref.q.shape[0]), sub_rows)].any()


def run_both(
    dyn: Dynamics, env: Any, graph: SubgoalGraph, cfg: LearnConfig
) -> tuple[TrialResult, AdapterResult]:
    ref = run_trial(dyn, graph, cfg)
    got = learn(env, graph, key_detectors(graph, dyn), cfg, optimal_length=dyn.optimal_length)
    return ref, got


CASES = [
    ("gw1", "key1 -> key2 -> F", 0, 25),
    ("gw1", "none", 2, 15),
    ("gw2", "key1 -> key2 -> F", 7, 200),
    ("gw2", "key2 -> F", 1, 120),
    ("gw2x", "key2 -> key1 -> F", 3, 80),
    ("gw3", "key1 -> F; key2 -> F", 4, 80),
    ("gw2two", "key1 -> F", 5, 80),
]


@pytest.mark.parametrize(("world", "subgoals", "seed", "episodes"), CASES)
@pytest.mark.slow
def test_adapter_on_registered_env_equals_reference_engine(
    world: str, subgoals: str, seed: int, episodes: int
) -> None:
    env = gymnasium.make(ENV_IDS[world])
    graph = SubgoalGraph.parse(subgoals)
    cfg = LearnConfig(episodes=episodes, seed=seed)
    ref, got = run_both(WORLDS[world], env, graph, cfg)
    assert_same_trial(ref, got)
    assert len(got.returns) == episodes


@pytest.mark.slow
def test_equality_covers_control_variants_and_epsilon_greedy() -> None:
    dyn = WORLDS["gw2"]
    graph = SubgoalGraph.parse("key1 -> key2 -> F")
    for cfg in (
        LearnConfig(episodes=40, seed=11, control="off"),
        LearnConfig(episodes=40, seed=12, control="d-only", delta=(0.3, 0.2)),
        LearnConfig(episodes=40, seed=13, control="c-only", beta=0.5),
        LearnConfig(episodes=40, seed=14, selector="epsilon-greedy", epsilon=0.3),
        LearnConfig(episodes=30, seed=15, temperature=0.05, alpha=0.3),
    ):
        ref, got = run_both(dyn, GridWorldEnv(dyn), graph, cfg)
        assert_same_trial(ref, got)


def test_long_run_reaches_the_optimum_like_the_reference() -> None:
    dyn = WORLDS["gw2"]
    graph = SubgoalGraph.parse("key1 -> F")
    ref, got = run_both(dyn, GridWorldEnv(dyn), graph, LearnConfig(episodes=1, max_episodes=500))
    assert ref.first_optimal is not None
    assert_same_trial(ref, got)


@budget(0.1)
@given(
    world=corridor_worlds(),
    seed=st.integers(0, 2**64 - 1),
    episodes=st.integers(1, 12),
    max_steps=st.integers(1, 40),
    temperature=st.sampled_from([0.05, 0.1, 1.0]),
    beta=st.sampled_from([0.5, 0.99]),
    control=st.sampled_from(["on", "off", "c-only", "d-only"]),
)
def test_adapter_equals_reference_on_random_small_worlds(
    world: tuple[Dynamics, SubgoalGraph],
    seed: int,
    episodes: int,
    max_steps: int,
    temperature: float,
    beta: float,
    control: Any,
) -> None:
    dyn, graph = world
    cfg = LearnConfig(
        episodes=episodes,
        seed=seed,
        max_steps=max_steps,
        temperature=temperature,
        beta=beta,
        control=control,
        alpha=0.5,
    )
    ref, got = run_both(dyn, GridWorldEnv(dyn), graph, cfg)
    assert_same_trial(ref, got)


def test_a_given_state_key_learns_the_same_values() -> None:
    dyn = WORLDS["gw3"]
    graph = SubgoalGraph.parse("key2 -> key1 -> F")
    cfg = LearnConfig(episodes=60, seed=9)
    env = GridWorldEnv(dyn)
    default = learn(env, graph, key_detectors(graph, dyn), cfg)
    decoded = learn(
        env, graph, key_detectors(graph, dyn), cfg, state_key=lambda obs, _env: dyn.decode(obs)
    )
    assert decoded.greedy_lengths == default.greedy_lengths
    assert decoded.d.tolist() == default.d.tolist()
    assert [dyn.decode(x) for x in default.q_states] == decoded.q_states
    assert decoded.q.tolist() == default.q.tolist()
    assert default.first_optimal is None and default.optimal_length is None


class _RewardLog(gymnasium.Wrapper[Any, Any, Any, Any]):
    """Sums the environment's rewards between resets (learning and greedy episodes alike)."""

    def __init__(self, env: gymnasium.Env[Any, Any]) -> None:
        super().__init__(env)
        self.sums: list[float] = []

    def reset(self, **kwargs: Any) -> Any:
        self.sums.append(0.0)
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> Any:
        out = self.env.step(action)
        self.sums[-1] += float(out[1])
        return out


@pytest.mark.parametrize("shaping", [False, True])
def test_returns_are_the_real_rewards_of_each_learning_episode(shaping: bool) -> None:
    """I-12: returns[k] is the environment's reward summed over learning episode k + 1.

    Every learning episode is followed by a greedy one, so the learning episodes are every
    other reset; the shaping bonus is not part of the return.
    """
    dyn = WORLDS["gw2"]
    graph = SubgoalGraph.parse("key1 -> key2 -> F")
    env = _RewardLog(GridWorldEnv(dyn))
    result = learn(
        env, graph, key_detectors(graph, dyn), LearnConfig(episodes=12, seed=4), shaping=shaping
    )
    # After learning, the walk through each subgoal takes one or two more resets (not shaping).
    assert result.returns == env.sums[0 : 2 * len(result.returns) : 2]
    extra = len(env.sums) - 2 * len(result.returns)
    assert len(result.walks) <= extra <= 2 * len(result.walks)
    assert len(result.returns) == 12 and any(r != 0.0 for r in result.returns)


def test_shaping_without_subgoals_is_plain_q_learning() -> None:
    dyn = WORLDS["gw2"]
    none = SubgoalGraph.parse("none")
    cfg = LearnConfig(episodes=60, seed=2)
    ref = run_trial(dyn, none, cfg)
    got = learn(GridWorldEnv(dyn), none, {}, cfg, shaping=True, optimal_length=16)
    assert_same_trial(ref, got)


def test_shaping_with_subgoals_changes_q_but_learns_no_subgoal_tables() -> None:
    dyn = WORLDS["gw2"]
    graph = SubgoalGraph.parse("key1 -> F")
    cfg = LearnConfig(episodes=60, seed=2)
    plain = learn(GridWorldEnv(dyn), SubgoalGraph.parse("none"), {}, cfg, shaping=True)
    shaped = learn(GridWorldEnv(dyn), graph, key_detectors(graph, dyn), cfg, shaping=True)
    assert shaped.q_sub == [] and shaped.c.shape == (60, 0)
    assert shaped.greedy_lengths != plain.greedy_lengths or shaped.q.shape != plain.q.shape
    assert any(m for _, m in shaped.q_states)


@given(
    increments=st.lists(st.integers(0, 2), min_size=1, max_size=30),
    gamma=st.floats(0.0, 0.99),
    terminated=st.booleans(),
)
def test_shaping_bonus_telescopes(increments: list[int], gamma: float, terminated: bool) -> None:
    masks = [0]
    for inc in increments:
        grown, bit = masks[-1], 0
        for _ in range(inc):
            while grown >> bit & 1:
                bit += 1
            grown |= 1 << bit
        masks.append(grown)
    total = 0.0
    for t in range(len(increments)):
        last = t == len(increments) - 1
        total += gamma**t * shaping_bonus(masks[t], masks[t + 1], terminated and last, gamma)
    phi_end = 0.0 if terminated else masks[-1].bit_count()
    expected = gamma ** len(increments) * phi_end - masks[0].bit_count()
    assert math.isclose(total, expected, rel_tol=1e-9, abs_tol=1e-9)


@pytest.mark.parametrize("world", BUILTIN)
def test_breadth_first_optimum_equals_the_shortest_path(world: str) -> None:
    env = gymnasium.make(ENV_IDS[world])
    assert shortest_episode(env, 0) == WORLDS[world].optimal_length


def test_bad_inputs_are_rejected() -> None:
    dyn = WORLDS["gw2"]
    env = GridWorldEnv(dyn)
    graph = SubgoalGraph.parse("key1 -> F")
    cfg = LearnConfig(episodes=2)
    with pytest.raises(GraphError, match="missing"):
        learn(env, graph, {}, cfg)
    with pytest.raises(GraphError, match="unknown"):
        learn(env, graph, {**key_detectors(graph, dyn), "key9": lambda *a: False}, cfg)
    with pytest.raises(ParameterError, match="optimal_length"):
        learn(env, graph, key_detectors(graph, dyn), LearnConfig(episodes=2, max_episodes=5))
    with pytest.raises(ParameterError, match="distinct"):
        learn(env, graph, key_detectors(graph, dyn), cfg, actions=[0, 0])
    box = gymnasium.make("CartPole-v1")
    with pytest.raises(ParameterError, match="state_key"):
        learn(box, SubgoalGraph.parse("none"), {}, cfg)
    box.close()
