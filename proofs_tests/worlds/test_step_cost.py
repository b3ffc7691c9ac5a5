"""Step cost as a map directive (issue 25, item 2): ``!cost C`` on the grid engines.

The worlds ``gw1-cost`` ... ``gw2two-cost`` are maps (``!cost 0.01``) that the reference and
the compiled engine run from their tables; the Gymnasium problems of the same names put
``gymnasium.wrappers.TransformReward`` around the world without a cost. The tests: the tables
are the plain world's with ``float(r) - C`` in every reward; both engines give, bit for bit,
the adapter's results on the problem (greedy lengths, first arrival and optimal, steps, c, d,
the verdicts, Q and every Q_i); a cost of 0 changes no table; and ``!cost`` parses as its
decimal, which Python's ``float`` and JavaScript's ``Number`` read alike.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import engine
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import MapError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import adapter
from subgoal_rl.gym.problems import PROBLEMS, STEP_COST
from subgoal_rl.worlds import BUILTIN, COST_WORLDS, build_dynamics, load_map, load_world, parse_map

from ..environments.test_gym_adapter import assert_same_trial

HAS_FAST = engine.fast_available()

ENGINES = [
    "reference",
    pytest.param("fast", marks=pytest.mark.skipif(not HAS_FAST, reason="no numba")),
]


@pytest.mark.parametrize("world", BUILTIN)
def test_cost_map_is_the_world_with_its_rewards_less_the_cost(world: str) -> None:
    plain, costly = load_world(world), load_world(f"{world}-cost")
    assert costly.grid.step_cost == STEP_COST == 0.01
    assert plain.grid.step_cost == 0.0
    assert costly.grid.rows == plain.grid.rows
    assert costly.grid.doors == plain.grid.doors and costly.grid.keys == plain.grid.keys
    for field in ("next_state", "terminal", "picked"):
        assert getattr(costly, field).tobytes() == getattr(plain, field).tobytes()
    assert costly.optimal_length == plain.optimal_length
    wrapped = [[float(r) - STEP_COST for r in row] for row in plain.reward.tolist()]
    assert costly.reward.tobytes() == np.array(wrapped, dtype=np.float64).tobytes()
    text = load_map(f"{world}-cost").text
    assert text.endswith(load_map(world).text)


def test_cost_worlds_are_apart_from_the_paper_worlds() -> None:
    assert tuple(f"{w}-cost" for w in BUILTIN) == COST_WORLDS
    assert not set(COST_WORLDS) & set(BUILTIN)
    for name in COST_WORLDS:
        assert PROBLEMS[name]().world == name


CASES = [
    ("gw1", "correct", 0, 12, ()),
    ("gw2", "correct", 1, 40, ()),
    ("gw2", "wrong-correct", 2, 30, ("E-1",)),
    ("gw2x", "wrong", 3, 30, ()),
    ("gw3", "correct", 4, 30, ("E-1",)),
    ("gw2two", "wrong-correct", 5, 30, ()),
]


@pytest.mark.parametrize("engine_name", ENGINES)
@pytest.mark.parametrize(("world", "structure", "seed", "episodes", "extensions"), CASES)
def test_engines_on_cost_maps_equal_the_adapter_on_the_problems(
    engine_name: str,
    world: str,
    structure: str,
    seed: int,
    episodes: int,
    extensions: tuple[str, ...],
) -> None:
    problem = PROBLEMS[f"{world}-cost"]()
    graph = SubgoalGraph.parse(problem.structures[structure])
    cfg = LearnConfig(seed=seed, episodes=episodes, extensions=extensions)
    dyn = load_world(f"{world}-cost")
    ref = engine.run(dyn, graph, cfg, engine=engine_name)
    env = problem.make_env()
    got = adapter.learn(
        env,
        graph,
        {name: problem.detectors[name] for name in graph.subgoals},
        cfg,
        state_key=problem.state_key,
        actions=problem.actions,
        optimal_length=dyn.optimal_length,
    )
    env.close()
    assert_same_trial(ref, got)
    assert got.returns and min(got.returns) < 0  # the cost is felt


@pytest.mark.parametrize("engine_name", ENGINES)
def test_engines_on_cost_maps_equal_the_adapter_up_to_the_first_optimal(engine_name: str) -> None:
    problem = PROBLEMS["gw2-cost"]()
    graph = SubgoalGraph.parse(problem.structures["correct"])
    cfg = LearnConfig(seed=2, episodes=10, max_episodes=400)
    dyn = load_world("gw2-cost")
    ref = engine.run(dyn, graph, cfg, engine=engine_name)
    got = adapter.learn(
        problem.make_env(),
        graph,
        {name: problem.detectors[name] for name in graph.subgoals},
        cfg,
        optimal_length=dyn.optimal_length,
    )
    assert_same_trial(ref, got)
    assert ref.first_optimal is not None and ref.first_optimal > 10


@pytest.mark.parametrize("world", BUILTIN)
def test_a_zero_cost_changes_no_table(world: str) -> None:
    plain = load_world(world)
    text = plain.grid.text
    for line in ("!cost 0", "!cost 0.0", "!cost 000.000"):
        zero = build_dynamics(parse_map(f"{line}\n{text}", world))
        assert zero.grid.step_cost == 0.0
        for field in ("next_state", "reward", "terminal", "picked"):
            assert getattr(zero, field).tobytes() == getattr(plain, field).tobytes()


@given(
    whole=st.integers(0, 10**6),
    fraction=st.one_of(st.none(), st.text("0123456789", min_size=1, max_size=25)),
)
def test_the_cost_is_its_decimal(whole: int, fraction: str | None) -> None:
    token = str(whole) if fraction is None else f"{whole}.{fraction}"
    grid = parse_map(f"#SG#\n!cost {token}\n")
    assert grid.step_cost == float(token)
    dyn = build_dynamics(grid)
    assert dyn.reward[dyn.start, 1] == 1.0 - float(token)
    assert dyn.reward[dyn.start, 0] == -1.0 - float(token)


def test_a_cost_below_the_smallest_subnormal_is_zero_and_a_huge_one_is_finite() -> None:
    assert parse_map("#SG#\n!cost 0." + "0" * 400 + "1\n").step_cost == 0.0
    big = parse_map("#SG#\n!cost 1" + "0" * 308 + "\n").step_cost
    assert big == 1e308 and math.isfinite(big)
    with pytest.raises(MapError, match="not finite"):
        parse_map("#SG#\n!cost 1" + "0" * 309 + "\n")
