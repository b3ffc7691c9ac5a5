"""The reference learner on tiny worlds where the result is known by hand (``spec/learner.md``).

With epsilon-greedy at epsilon = 0 the learner is deterministic and every value of the first
episodes can be computed on paper; the expected numbers below are that computation, written
with the arithmetic order of I-14 (``q + alpha * (target - q)``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.config import LearnConfig, default_delta
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult, run_trial
from subgoal_rl.rng import SplitMix64
from subgoal_rl.worlds import build_dynamics, load_world, parse_map

from ..conftest import budget

ALPHA, GAMMA = 0.05, 0.9
NORTH, EAST, SOUTH, WEST = 0, 1, 2, 3


def _update(q: float, target: float) -> float:
    """Eq. (3) by hand with the paper's alpha."""
    return q + ALPHA * (target - q)


def _corridor(text: str, subgoals: str = "none", **config: object) -> tuple[TrialResult, list[int]]:
    """Run a trial on a one-row corridor; return it and the state index of each cell (no keys)."""
    dyn = build_dynamics(parse_map(text))
    result = run_trial(dyn, SubgoalGraph.parse(subgoals), LearnConfig(**config))  # type: ignore[arg-type]
    return result, [dyn.state_index(x, 0) for x in range(dyn.grid.width)]


def test_greedy_corridor_by_hand() -> None:
    """Eq. (3) (I-1, I-13, I-14): "S.G" with epsilon = 0: every Q value of two episodes by hand.

    Episode 1: north (wall, -0.05), east, north at x = 1 (wall), east into G (+1, terminal:
    target 1.0, no bootstrap). Episode 2: east, bootstrapping on max Q(x=1) = 0.05, then G.
    """
    result, (s0, s1, _) = _corridor("S.G\n", episodes=2, selector="epsilon-greedy", epsilon=0.0)
    q0 = [_update(0.0, -1.0 + GAMMA * 0.0), 0.0, 0.0, 0.0]
    q1 = [_update(0.0, -1.0 + GAMMA * 0.0), _update(0.0, 1.0), 0.0, 0.0]
    q0[EAST] = _update(q0[EAST], 0.0 + GAMMA * q1[EAST])
    q1[EAST] = _update(q1[EAST], 1.0)
    assert result.q[s0].tolist() == q0
    assert result.q[s1].tolist() == q1
    assert q0[EAST] == 0.05 * (0.9 * 0.05) and q1[EAST] == 0.05 + 0.05 * (1.0 - 0.05)
    assert result.steps == 4 + 2
    assert result.greedy_lengths == [2, 2]
    assert (result.first_arrival, result.first_optimal, result.optimal_length) == (1, 1, 2)


def test_greedy_corridor_with_a_key_subgoal_by_hand() -> None:
    """Eqs. (4)(9)(11) (I-2, I-7): "S1G", key1 -> F, epsilon = 0: Q_1 and c by hand.

    Episode 1: north (wall), east picking key 1 (virtual reward 1.0: Q_1 = 0.05), then north
    and east into G. (9) fails at every step: Q~_1 = Q has no positive entry yet. Episode 2:
    Q_A(S) = Q + Q_1 sends it east; after the updates at s_t (I-7) Q(S, east) = 0.00225 > 0 and
    a~* = east maximises Q_1(S, .): redundant, c = 0.99 (11). If the control ran before the
    updates, (9) would still fail and c would stay 1.
    """
    result, (s0, _, _) = _corridor(
        "S1G\n", "key1 -> F", episodes=2, selector="epsilon-greedy", epsilon=0.0
    )
    dyn = build_dynamics(parse_map("S1G\n"))
    k1 = dyn.state_index(1, 0, frozenset({1}))
    q1_key = _update(0.0, 1.0)
    q0_east = _update(0.0, GAMMA * q1_key)
    assert result.q[s0].tolist() == [_update(0.0, -1.0), q0_east, 0.0, 0.0]
    assert result.q[k1].tolist() == [_update(0.0, -1.0), _update(q1_key, 1.0), 0.0, 0.0]
    first = _update(0.0, 1.0 + GAMMA * 0.0)
    assert result.q_sub[0, s0].tolist() == [0.0, _update(first, 1.0 + GAMMA * 0.0), 0.0, 0.0]
    assert result.q_sub[0, k1].tolist() == [0.0, 0.0, 0.0, 0.0]
    assert result.c.tolist() == [[1.0], [0.99]]
    assert result.d.tolist() == [[1.0], [1.0]]
    assert result.steps == 4 + 2


def _first_uniform_actions() -> dict[int, int]:
    """For each action a, a seed whose first uniform draws a on all-zero values (a = floor(4U))."""
    seeds: dict[int, int] = {}
    seed = 0
    while len(seeds) < 4:
        a = math.floor(4 * SplitMix64(seed).uniform())
        seeds.setdefault(a, seed)
        seed += 1
    return seeds


@pytest.mark.parametrize("action", [NORTH, EAST, SOUTH, WEST])
def test_first_softmax_step_by_hand(action: int) -> None:
    """Eq. (3) (I-11): all-zero Q_A gives weights 1, so a_1 = floor(4 U_1); one step learnt."""
    seed = _first_uniform_actions()[action]
    result, (s0, _, _) = _corridor("S.G\n", episodes=1, max_steps=1, seed=seed)
    want = [0.0] * 4
    want[action] = _update(0.0, -1.0) if action != EAST else 0.0
    assert result.q[s0].tolist() == want
    assert result.steps == 1
    assert result.greedy_lengths == [None]
    assert result.first_arrival is None and result.first_optimal is None


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_last_step_of_a_truncated_episode_bootstraps(seed: int) -> None:
    """Eq. (3) (I-13): the 200th (here: 2nd) step of an episode bootstraps.

    With max_steps = 2 on "S.G" and uniformly random actions (epsilon = 1), Q(x=1, west) is
    only ever learnt on the truncated 2nd step. Truncation bootstraps, so it picks up
    0.9 max Q(S, .) > 0; if truncation ended the episode like the goal does, its target would
    be 0.0 and it would stay exactly 0.
    """
    result, (s0, s1, _) = _corridor(
        "S.G\n", episodes=300, max_steps=2, seed=seed, selector="epsilon-greedy", epsilon=1.0
    )
    assert result.q[s0].max() > 0.0
    assert result.q[s1, WEST] > 0.0
    assert result.steps <= 300 * 2


@budget(0.05)
@given(st.integers(0, 2**32), st.sampled_from(["key1 -> key2 -> F", "key2 -> F; key1 -> F"]))
def test_subgoal_values_vanish_once_the_key_is_held(seed: int, subgoals: str) -> None:
    """Eq. (4) (I-2, I-10): Q_i >= 0 (no wall penalty) and Q_i = 0 wherever key i is held.

    Keys accumulate, so no virtual reward follows the achieving transition: its bootstrap
    reads zeros. Only cells that are never occupied (walls, G) keep all-zero Q rows.
    """
    dyn = load_world("gw2")
    graph = SubgoalGraph.parse(subgoals)
    result = run_trial(dyn, graph, LearnConfig(episodes=5, seed=seed))
    assert result.q_sub.min() >= 0.0
    for i, name in enumerate(graph.subgoals):
        key = int(name[-1])
        for s in range(dyn.n_states):
            if key in dyn.decode(s)[2]:
                assert not result.q_sub[i, s].any()
    assert result.q.min() < 0.0
    for s in range(dyn.n_states):
        x, y, _ = dyn.decode(s)
        if dyn.grid.rows[y][x] in "#G":
            assert not result.q[s].any() and not result.q_sub[:, s].any()


@pytest.fixture(scope="module")
def gw2_modes() -> dict[str, TrialResult]:
    """40 episodes of gw2 with correct -> wrong subgoals under each control mode, seed 0."""
    dyn = load_world("gw2")
    graph = SubgoalGraph.parse("key1 -> key2 -> F")
    return {
        mode: run_trial(dyn, graph, LearnConfig(episodes=40, seed=0, control=mode))  # type: ignore[arg-type]
        for mode in ("on", "off", "c-only", "d-only")
    }


def test_control_off_keeps_c_and_d_at_one(gw2_modes: dict[str, TrialResult]) -> None:
    """Fig. 3 ablation: control off: c = d = 1.0 after every episode."""
    r = gw2_modes["off"]
    assert (r.c == 1.0).all() and (r.d == 1.0).all()


def test_c_only_keeps_d_at_one(gw2_modes: dict[str, TrialResult]) -> None:
    """Eq. (11) ablation: c only: d stays 1.0 while c falls (redundant states are met)."""
    r = gw2_modes["c-only"]
    assert (r.d == 1.0).all()
    assert r.c.min() < 1.0


def test_d_only_keeps_c_at_one(gw2_modes: dict[str, TrialResult]) -> None:
    """Eq. (16) ablation: d only: c stays 1.0 while d falls (harmful states are met)."""
    r = gw2_modes["d-only"]
    assert (r.c == 1.0).all()
    assert r.d.min() < 1.0


def test_the_control_modes_decode_to_the_updates_they_allow() -> None:
    """Fig. 3 ablations: each control mode of a checked config allows exactly its updates."""
    graph = SubgoalGraph.parse("key1 -> F")
    decoded = {
        mode: (cfg.update_c, cfg.update_d, cfg.controlled)
        for mode in ("on", "off", "c-only", "d-only")
        for cfg in [LearnConfig(control=mode).checked(graph)]  # type: ignore[arg-type]
    }
    assert decoded == {
        "on": (True, True, True),
        "off": (False, False, False),
        "c-only": (True, False, True),
        "d-only": (False, True, True),
    }


def test_a_checked_config_is_checked_again_against_the_graph_it_is_used_with() -> None:
    """I-9: a TrialConfig (frozen) made for one graph is refused by a graph of another size."""
    one, two = SubgoalGraph.parse("key1 -> F"), SubgoalGraph.parse("key1 -> key2 -> F")
    cfg = LearnConfig(episodes=3).checked(two)
    assert cfg.checked(two) is cfg
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.seed = 1  # type: ignore[misc]
    with pytest.raises(ParameterError, match=r"^delta must have one value per subgoal: 1 value"):
        cfg.checked(one)
    with pytest.raises(ParameterError, match=r"^delta must have one value per subgoal"):
        run_trial(load_world("gw2"), one, cfg)


def test_coefficient_histories_never_increase(gw2_modes: dict[str, TrialResult]) -> None:
    """Eqs. (11)(16): with the paper's deltas (0.005, 0.01) c and d never increase, stay >= 0."""
    for r in gw2_modes.values():
        for hist in (r.c, r.d):
            assert (hist >= 0.0).all() and np.isfinite(hist).all()
            assert (np.diff(np.vstack([np.ones(hist.shape[1]), hist]), axis=0) <= 0.0).all()


def test_protocol_fields_agree_with_the_greedy_lengths(gw2_modes: dict[str, TrialResult]) -> None:
    """I-12: first arrival / first optimal are the 1-based first episodes with a (shortest) path."""
    for r in [*gw2_modes.values(), _corridor("S.G\n", episodes=30, seed=3)[0]]:
        arrived = [k + 1 for k, n in enumerate(r.greedy_lengths) if n is not None]
        optimal = [k + 1 for k, n in enumerate(r.greedy_lengths) if n == r.optimal_length]
        assert r.first_arrival == (arrived[0] if arrived else None)
        assert r.first_optimal == (optimal[0] if optimal else None)
        assert all(n is None or r.optimal_length <= n <= 200 for n in r.greedy_lengths)
        assert r.c.shape == r.d.shape == (r.episodes, r.c.shape[1])


def test_default_delta_halves_per_subgoal_downstream_in_series() -> None:
    """I-9: delta 0.01 single or parallel; 0.005 / 0.01 in series; 0.0025 for three."""
    cases = {
        "key1 -> F": (0.01,),
        "key1 -> F; key2 -> F": (0.01, 0.01),
        "key1 -> key2 -> F": (0.005, 0.01),
        "key2 -> key1 -> F": (0.005, 0.01),
        "key1 -> key2 -> key3 -> F": (0.0025, 0.005, 0.01),
        "key1 -> key2 -> F; key1 -> key3 -> key4 -> F": (0.0025, 0.01, 0.005, 0.01),
    }
    for text, want in cases.items():
        assert default_delta(SubgoalGraph.parse(text)) == want


def test_max_episodes_runs_on_until_the_optimal_path() -> None:
    """I-12: episodes past ``episodes`` run only until the greedy path is optimal."""
    short, _ = _corridor("S..G\n", episodes=1, max_episodes=500, seed=1)
    assert short.first_optimal == short.episodes
    assert short.episodes > 1


def test_invalid_configurations_raise() -> None:
    """Parameter domains (spec/numerics.md) and subgoals that are not keys of the map."""
    dyn = build_dynamics(parse_map("S1G\n"))
    graph = SubgoalGraph.parse("key1 -> F")
    bad = [
        {"alpha": 0.0},
        {"gamma": 1.0},
        {"temperature": 0.0},
        {"beta": 1.0},
        {"delta": (0.0,)},
        {"delta": (0.1, 0.1)},
        {"episodes": 0},
        {"max_steps": 0},
        {"control": "sometimes"},
        {"selector": "greedy"},
    ]
    for fields in bad:
        with pytest.raises(ParameterError):
            run_trial(dyn, graph, LearnConfig(**fields))  # type: ignore[arg-type]
    for text in ("key2 -> F", "door -> F"):
        with pytest.raises(GraphError):
            run_trial(dyn, SubgoalGraph.parse(text), LearnConfig(episodes=1))


def test_action_values_stay_within_the_return_bound(gw2_modes: dict[str, TrialResult]) -> None:
    """N-8 (P-54): |Q| and |Q_i| stay <= max |r| / (1 - gamma) in learning runs (checked).

    Rewards are +-1 (goal, wall) and the virtual rewards 0 or 1; gamma = 0.9 by default.
    """
    bound = 1.0 / (1.0 - LearnConfig().gamma)
    for r in gw2_modes.values():
        assert np.abs(r.q).max() <= bound
        assert r.q_sub.min() >= 0.0 and r.q_sub.max() <= bound
        assert np.abs(r.q).max() > 0.0 and r.q_sub.max() > 0.0
