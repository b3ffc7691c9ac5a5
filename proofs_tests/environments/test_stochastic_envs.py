"""The Gymnasium adapter on an environment that is stochastic by itself (FrozenLake, E-2).

Checks, each named by the claim:
- ``HolesTruncate`` turns a hole's termination into a truncation and leaves learning bit for
  bit unchanged under the paper's judgement (a hole's rows stay zero);
- ``SeedOnce`` seeds the first reset only, so the environment's random stream runs on;
- E-1 is the paper's method on FrozenLake bit for bit (the only reward is the goal's);
- ``greedy_return`` is gamma^(L-1) for a deterministic greedy path of L steps into the goal,
  never above ``optimal_return``, and the audit runs on the stochastic problem;
- ``masked_dynamics`` values a policy that ignores the mask as the world does, and an adapter
  trial under slip on a built-in world has, on it, the exact value of the reference trial.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

gymnasium = pytest.importorskip("gymnasium")

from subgoal_rl import engine  # noqa: E402
from subgoal_rl.audit import Thresholds, audit  # noqa: E402
from subgoal_rl.audit.gym_trials import problem_trials  # noqa: E402
from subgoal_rl.config import LearnConfig  # noqa: E402
from subgoal_rl.equations import composite_q  # noqa: E402
from subgoal_rl.graph import SubgoalGraph  # noqa: E402
from subgoal_rl.gym.adapter import AdapterResult, action_list, learn  # noqa: E402
from subgoal_rl.gym.envs import GridWorldEnv, key_detectors  # noqa: E402
from subgoal_rl.gym.evaluation import (  # noqa: E402
    greedy_return,
    masked_dynamics,
    masked_policy,
    optimal_return,
)
from subgoal_rl.gym.problems import (  # noqa: E402
    FROZENLAKE_EAST,
    PROBLEMS,
    HolesTruncate,
    SeedOnce,
    cell_detector,
)
from subgoal_rl.learner import subgoal_keys  # noqa: E402
from subgoal_rl.worlds import build_dynamics, load_world, parse_map  # noqa: E402
from subgoal_rl.worlds.evaluation import (  # noqa: E402
    greedy_policy,
    policy_goal_probability,
    policy_return,
)

from ..conftest import budget  # noqa: E402
from ..strategies import World, worlds  # noqa: E402

GRAPH = SubgoalGraph.parse("east -> F")
DETECTORS = {"east": cell_detector(FROZENLAKE_EAST)}


def _lake(*, slippery: bool = True, holes: bool = True, size: str = "8x8") -> Any:
    env = gymnasium.make("FrozenLake-v1", map_name=size, is_slippery=slippery)
    return SeedOnce(HolesTruncate(env) if holes else env)


def _run(env: Any, episodes: int, seed: int = 0, **config: Any) -> AdapterResult:
    return learn(env, GRAPH, DETECTORS, LearnConfig(seed=seed, episodes=episodes, **config))


def test_a_hole_is_a_truncation_and_the_goal_a_termination() -> None:
    env = HolesTruncate(gymnasium.make("FrozenLake-v1", map_name="4x4", is_slippery=False))
    env.reset(seed=0)
    _, reward, terminated, truncated, _ = env.step(2)  # right to (0, 1)
    assert (reward, terminated, truncated) == (0.0, False, False)
    _, reward, terminated, truncated, _ = env.step(1)  # down into the hole (1, 1)
    assert (reward, terminated, truncated) == (0.0, False, True)
    env.reset(seed=0)
    for action in (1, 1, 2, 2, 1, 2):  # down, down, right, right, down, right: the goal
        _, reward, terminated, truncated, _ = env.step(action)
    assert (reward, terminated, truncated) == (1.0, True, False)


def test_seed_once_lets_the_random_stream_run_on() -> None:
    def states(env: Any) -> list[Any]:
        out = []
        for _ in range(3):
            env.reset(seed=3)
            out.append(env.unwrapped.np_random.bit_generator.state["state"]["state"])
            env.step(0)
        return out

    plain = states(gymnasium.make("FrozenLake-v1", map_name="8x8", is_slippery=True))
    once = states(SeedOnce(gymnasium.make("FrozenLake-v1", map_name="8x8", is_slippery=True)))
    assert plain[0] == plain[1] == plain[2]  # every reset seeded again: the stream repeats
    assert once[0] == plain[0] and len(set(once)) == 3  # seeded once, then it runs on


@pytest.mark.parametrize("seed", [0, 1])
def test_holes_truncate_leaves_learning_unchanged(seed: int) -> None:
    """The paper's judgement reads no termination flag but the bootstrap's, and a hole's rows
    are zero: Q, Q_i, c and d are bit for bit those of the environment without the wrapper."""
    with_wrapper = _run(_lake(), 150, seed)
    without = _run(_lake(holes=False), 150, seed)
    assert with_wrapper.q_states == without.q_states
    assert with_wrapper.q.tobytes() == without.q.tobytes()
    assert all(
        a.tobytes() == b.tobytes() for a, b in zip(with_wrapper.q_sub, without.q_sub, strict=True)
    )
    assert with_wrapper.c.tobytes() == without.c.tobytes()
    assert with_wrapper.d.tobytes() == without.d.tobytes()
    assert with_wrapper.verdicts.tolist() == without.verdicts.tolist()


def test_e1_is_the_paper_on_frozenlake() -> None:
    """The only reward is +1 entering the goal, which is r_F: Q_F = Q and E-1 judges as the
    paper does (`docs/extensions.md`, FrozenLake)."""
    paper = _run(_lake(), 200, 2)
    e1 = _run(_lake(), 200, 2, extensions=("E-1",))
    assert paper.d.tobytes() == e1.d.tobytes() and paper.c.tobytes() == e1.c.tobytes()
    assert paper.verdicts.tolist() == e1.verdicts.tolist()
    assert paper.q.tobytes() == e1.q.tobytes()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_greedy_return_of_a_deterministic_path_is_gamma_to_its_length(seed: int) -> None:
    env = _lake(slippery=False, size="4x4")
    graph, detectors = SubgoalGraph.parse("none"), {}
    result = learn(env, graph, detectors, LearnConfig(seed=seed, episodes=300))
    value = greedy_return(env.unwrapped.P, 0, result, [], action_list(env, None), 0.9)
    length = result.greedy_lengths[-1]
    assert value == (pytest.approx(0.9 ** (length - 1), rel=1e-12) if length else 0.0)
    assert value <= optimal_return(env.unwrapped.P, 0, 0.9) + 1e-12


def test_greedy_return_is_never_above_the_optimum_on_the_slippery_lake() -> None:
    env = _lake()
    result = _run(env, 200, 4)
    value = greedy_return(
        env.unwrapped.P, 0, result, [DETECTORS["east"]], action_list(env, None), 0.9
    )
    best = optimal_return(env.unwrapped.P, 0, 0.9)
    assert 0.0 <= value <= best + 1e-15 and best == pytest.approx(0.0064111, rel=1e-4)


def test_the_audit_runs_on_the_stochastic_problem() -> None:
    """No optimum is known: every trial runs to the horizon, nothing is "helpful", and the
    share evidence decides harm."""
    spec = PROBLEMS["frozenlake8"]()
    assert spec.stochastic
    report = audit(
        "frozenlake8",
        "southwest -> east -> F",
        2,
        60,
        trials=problem_trials("frozenlake8", 1),
        thresholds=Thresholds(evidence="share"),
    )
    assert report.optimal_with == (None, None)
    assert all(label != "helpful" for s in report.subgoal_audits for label in s.labels)
    assert all(len(s.harm_share) == 2 for s in report.subgoal_audits)
    assert np.all(np.isfinite([x for s in report.subgoal_audits for x in s.d_final]))


# --- the adapter's states (s, mask) on a built-in world ---------------------------------------


@budget(0.2)
@given(worlds(), st.sampled_from([0.0, 0.1, 0.3]), st.integers(0, 2**32 - 1), st.data())
def test_the_masked_world_values_a_mask_blind_policy_as_the_world(
    world: World, p: float, seed: int, data: st.DataObject
) -> None:
    dyn = build_dynamics(parse_map(world.text, "random"))
    keys = data.draw(st.permutations(world.key_ids)).copy()[: data.draw(st.integers(0, 3))]
    masked = masked_dynamics(dyn, keys)
    policy = np.random.default_rng(seed).integers(0, 4, dyn.n_states)
    tiled = np.tile(policy, 1 << len(keys))
    assert masked.n_states == dyn.n_states << len(keys) and masked.start == dyn.start
    assert policy_return(masked, tiled, p, 0.9) == pytest.approx(
        policy_return(dyn, policy, p, 0.9), rel=1e-9, abs=1e-12
    )
    assert policy_goal_probability(masked, tiled, p) == pytest.approx(
        policy_goal_probability(dyn, policy, p), abs=1e-9
    )


@budget(0.2)
@given(worlds(), st.integers(0, 2**32 - 1), st.data())
def test_the_masked_world_keeps_the_keys_picked_so_far_in_its_mask(
    world: World, seed: int, data: st.DataObject
) -> None:
    """Along any walk, state (s, mask) of the masked world has s of the world and bit i set
    iff key ``keys[i]`` was picked up on the way."""
    dyn = build_dynamics(parse_map(world.text, "random"))
    keys = data.draw(st.permutations(world.key_ids)).copy()[: data.draw(st.integers(0, 3))]
    masked = masked_dynamics(dyn, keys)
    s, picked, x = dyn.start, set(), masked.start
    for a in np.random.default_rng(seed).integers(0, 4, 60):
        assert x == sum(1 << i for i, k in enumerate(keys) if k in picked) * dyn.n_states + s
        if dyn.terminal[s, a]:
            break
        picked.add(int(dyn.picked[s, a]))
        s, x = int(dyn.next_state[s, a]), int(masked.next_state[x, a])


@pytest.mark.parametrize(
    ("world", "text"),
    [("gw2", "key2 -> key1 -> F"), ("gw2two", "key1 -> F; key2 -> F"), ("gw3", "key1 -> F")],
)
@pytest.mark.slow
def test_an_adapter_trial_under_slip_has_the_reference_trials_exact_value(
    world: str, text: str
) -> None:
    dyn, graph = load_world(world), SubgoalGraph.parse(text)
    config = LearnConfig(episodes=150, seed=3, slip=0.1)
    native = engine.run(dyn, graph, config)
    adapter = learn(GridWorldEnv(world), graph, key_detectors(graph, dyn), config)
    assert native.d.tobytes() == adapter.d.tobytes()
    c, d = native.c[-1], native.d[-1]
    q_a = np.array([composite_q(q, native.q_sub[:, s], c, d) for s, q in enumerate(native.q)])
    masked = masked_dynamics(dyn, subgoal_keys(graph, dyn))
    policy = masked_policy(adapter, dyn.n_states, graph.n)
    value = policy_return(masked, policy, 0.1, 0.9)
    assert value == pytest.approx(policy_return(dyn, greedy_policy(q_a), 0.1, 0.9), rel=1e-12)
    assert value != policy_return(masked, np.zeros_like(policy), 0.1, 0.9)
