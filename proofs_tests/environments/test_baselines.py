"""Baselines and the problems of the worked examples (issue 6, items 3 and 4).

Checks: each baseline method is what it claims (none = the reference without subgoals, naive =
the reference with the control off, controlled = the reference, shaping = the adapter's
shaping run), on the same seeds; the Taxi and DoorKey detectors fire exactly on the
transitions they name, checked against the environments' own rules; records survive JSON;
the aggregates are the means they claim.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.config import LearnConfig
from subgoal_rl.engine import run
from subgoal_rl.errors import ParameterError
from subgoal_rl.experiments.gym_baselines.baselines import (
    METHODS,
    Record,
    Task,
    aggregate,
    run_task,
    tasks,
)
from subgoal_rl.experiments.gym_baselines.report import (
    baseline_tables,
    detours,
    example_sections,
    write_plots,
)
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import GridWorldEnv
from subgoal_rl.gym.adapter import learn, shortest_episode
from subgoal_rl.gym.envs import key_detectors
from subgoal_rl.gym.problems import (
    DOORKEY_ACTIONS,
    IN_TAXI,
    PROBLEMS,
    TAXI_DEPOTS,
    doorkey_corner,
    doorkey_door,
    doorkey_key,
    doorkey_state,
    make_doorkey,
    make_taxi,
    paper_reward,
    taxi_decode,
    taxi_pickup,
    taxi_wrong_depot,
)
from subgoal_rl.worlds import load_world

from ..conftest import budget

EPISODES = 40


def test_world_methods_are_the_reference_engine_runs() -> None:
    dyn = load_world("gw2")
    graph = SubgoalGraph.parse("key2 -> key1 -> F")
    expected = {
        "none": run(dyn, SubgoalGraph.parse("none"), LearnConfig(EPISODES, seed=3)),
        "naive": run(dyn, graph, LearnConfig(EPISODES, seed=3, control="off")),
        "controlled": run(dyn, graph, LearnConfig(EPISODES, seed=3)),
        "controlled-e1": run(dyn, graph, LearnConfig(EPISODES, seed=3, extensions=("E-1",))),
    }
    for method, ref in expected.items():
        structure = "-" if method == "none" else "wrong-correct"
        rec = run_task(Task("gw2", method, structure, 3), episodes=EPISODES, max_episodes=EPISODES)
        assert rec.lengths == ref.greedy_lengths
        assert (rec.first_arrival, rec.first_optimal) == (ref.first_arrival, ref.first_optimal)
        assert rec.steps == ref.steps and rec.optimal_length == 16
        names = () if method == "none" else ("key2", "key1")
        assert rec.d == {n: float(ref.d[-1, i]) for i, n in enumerate(names)}
        assert bool(rec.history) == (method in ("controlled", "controlled-e1"))
    assert expected["naive"].d.tolist() == [[1.0, 1.0]] * EPISODES


def test_shaping_is_the_adapter_shaping_run() -> None:
    dyn = load_world("gw3")
    graph = SubgoalGraph.parse("key1 -> F")
    ref = learn(
        GridWorldEnv(dyn),
        graph,
        key_detectors(graph, dyn),
        LearnConfig(EPISODES, seed=1),
        shaping=True,
        optimal_length=dyn.optimal_length,
    )
    rec = run_task(Task("gw3", "shaping", "correct", 1), episodes=EPISODES, max_episodes=EPISODES)
    assert rec.lengths == ref.greedy_lengths and rec.steps == ref.steps
    assert rec.c == {} and rec.d == {} and rec.history == {}


def test_taxi_runs_with_the_seed_as_layout_and_record_round_trips() -> None:
    rec = run_task(Task("taxi-paper", "controlled", "wrong-correct", 2), episodes=5, max_episodes=5)
    assert rec.optimal_length == shortest_episode(make_taxi(True), 2)
    assert rec.episodes == 5 and set(rec.d) == {"depot", "pickup"}
    assert Record.from_json(rec.to_json()) == rec
    assert [e for e, _, _ in rec.history["depot"]] == [1, 2, 3, 4, 5]


@pytest.mark.parametrize("method", ["controlled", "controlled-e1", "shaping"])
def test_gymnasium_tasks_are_the_adapter_runs(method: str) -> None:
    """A Gymnasium problem's task runs on the tabulated path: the adapter's run, bit for bit."""
    problem = PROBLEMS["taxi-paper"]()
    structure = "wrong-correct"
    graph = SubgoalGraph.parse(problem.structures[structure])
    env = problem.make_env()
    optimal = shortest_episode(env, 4, state_key=problem.state_key, actions=problem.actions)
    ref = learn(
        env,
        graph,
        {name: problem.detectors[name] for name in graph.subgoals},
        LearnConfig(6, seed=4, extensions=("E-1",) if method == "controlled-e1" else ()),
        state_key=problem.state_key,
        actions=problem.actions,
        optimal_length=optimal,
        shaping=method == "shaping",
    )
    rec = run_task(Task("taxi-paper", method, structure, 4), episodes=6, max_episodes=6)
    assert rec.lengths == ref.greedy_lengths and rec.steps == ref.steps
    assert (rec.first_arrival, rec.first_optimal) == (ref.first_arrival, ref.first_optimal)
    names = () if method == "shaping" else graph.subgoals
    assert rec.d == {n: float(ref.d[-1, i]) for i, n in enumerate(names)}
    assert rec.c == {n: float(ref.c[-1, i]) for i, n in enumerate(names)}


def test_task_list_and_aggregate() -> None:
    todo = tasks(["gw2", "gw1"], [0, 1])
    assert len(todo) == 2 * (1 + 4 * 3) + 2 * (1 + 4 * 1)
    assert {t.method for t in todo} == set(METHODS)
    assert all((t.structure == "-") == (t.method == "none") for t in todo)
    recs = [
        run_task(Task("gw2", "controlled", "wrong-correct", s), episodes=30, max_episodes=30)
        for s in (0, 1)
    ]
    (row,) = aggregate(recs)
    assert row.seeds == 2
    assert row.d_wrong == (recs[0].d["key2"] + recs[1].d["key2"]) / 2
    assert row.d_correct == (recs[0].d["key1"] + recs[1].d["key1"]) / 2
    found = [r.first_optimal for r in recs if r.first_optimal is not None]
    assert row.optimal == len(found)


def test_unknown_names_are_rejected() -> None:
    with pytest.raises(ParameterError, match="problem"):
        run_task(Task("nowhere", "none", "-", 0))
    with pytest.raises(ParameterError, match="method"):
        run_task(Task("gw2", "magic", "correct", 0))
    with pytest.raises(ParameterError, match="structure"):
        run_task(Task("gw1", "naive", "wrong", 0))


def test_taxi_decode_and_depots_match_the_environment() -> None:
    env = gymnasium.make("Taxi-v4")
    u = env.unwrapped
    assert [tuple(loc) for loc in u.locs] == list(TAXI_DEPOTS)
    assert all(taxi_decode(s) == tuple(u.decode(s)) for s in range(500))
    assert [paper_reward(r) for r in (20, -10, -1)] == [1.0, -1.0, 0.0]


@budget(0.1)
@given(seed=st.integers(0, 10_000), actions=st.lists(st.integers(0, 5), max_size=80))
def test_taxi_detectors_fire_on_the_transitions_they_name(seed: int, actions: list[int]) -> None:
    env = make_taxi(paper_rewards=True)
    x, _ = env.reset(seed=seed)
    for a in actions:
        x2, reward, terminated, _, info = env.step(a)
        legal_pickup = a == 4 and reward == 0.0
        assert taxi_pickup(x, a, x2, info) == legal_pickup
        row, col, passenger, destination = taxi_decode(x2)
        other = [d for k, d in enumerate(TAXI_DEPOTS) if k not in (passenger % 4, destination)]
        expected = passenger != IN_TAXI and a < 4 and (row, col) in other and x2 != x
        assert taxi_wrong_depot(x, a, x2, info) == expected
        assert reward in (1.0, -1.0, 0.0) and terminated == (reward == 1.0)
        x = x2
        if terminated:
            break


@budget(0.05)
@given(
    size=st.sampled_from([5, 6]),
    seed=st.integers(0, 1000),
    actions=st.lists(st.sampled_from(DOORKEY_ACTIONS), max_size=60),
)
def test_doorkey_detectors_fire_on_the_transitions_they_name(
    size: int, seed: int, actions: list[int]
) -> None:
    env = make_doorkey(size)
    obs, _ = env.reset(seed=seed)
    u = env.unwrapped
    x = doorkey_state(obs, env)
    assert x[3] is False and x[4] == 2
    for a in actions:
        front = u.grid.get(*u.front_pos)
        carrying = u.carrying is not None
        obs, _, terminated, _, info = env.step(a)
        x2 = doorkey_state(obs, env)
        assert doorkey_key(x, a, x2, info) == (a == 3 and front is not None and front.type == "key")
        opens = a == 5 and front is not None and front.type == "door" and x[4] != 0
        assert doorkey_door(x, a, x2, info) == (opens and (carrying or x[4] == 1))
        corner = (1, size - 2)
        arrived = a == 2 and tuple(u.agent_pos) == corner != x[:2]
        assert doorkey_corner(size)(x, a, x2, info) == arrived
        assert x2[:2] == tuple(int(v) for v in u.agent_pos) and x2[2] == u.agent_dir
        x = x2
        if terminated:
            break


def test_every_problem_has_its_detectors_and_structures() -> None:
    for name, make in PROBLEMS.items():
        problem = make()
        assert problem.name == name
        for text in problem.structures.values():
            graph = SubgoalGraph.parse(text)
            assert set(graph.subgoals) <= set(problem.detectors)
        assert set(problem.wrong) <= set(problem.detectors)
        assert "correct" in problem.structures


@pytest.mark.slow
def test_report_tables_and_plots(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    todo = tasks(["taxi-paper"], [0, 1])
    records = [run_task(t, episodes=4, max_episodes=4) for t in todo]
    text = baseline_tables(records)
    assert "| taxi-paper |" in text
    assert text.count("| controlled |") == 3 and text.count("\n| none | - |") == 1
    section = example_sections(records)
    expected_optima = f"| {records[0].optimal_length}; +{detours('taxi-paper', 0)['depot']} |"
    assert expected_optima in section
    assert section.count("depot -> pickup -> F") == 1
    (path,) = write_plots(records, tmp_path)
    assert path.name == "taxi-paper.png" and path.read_bytes()[:4] == b"\x89PNG"


def test_detour_of_the_wrong_key_on_the_worlds() -> None:
    assert detours("gw2", 0) == {"key2": 8}
    assert detours("gw2x", 0) == {"key2": 0}
    assert detours("gw1", 0) == {}


@pytest.mark.slow
def test_the_doorkey_corner_is_off_every_shortest_path_of_the_first_layouts() -> None:
    assert all(detours("doorkey5", seed)["corner"] > 0 for seed in range(3))
