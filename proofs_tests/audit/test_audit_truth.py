"""The audit benchmark's ground truth and task generator (``docs/audit.md``).

- the ground truth of :mod:`subgoal_rl.audit.truth` against brute force over action sequences
  on small maps;
- the task generator: deterministic, and each family's intent holds for its tasks.
"""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from subgoal_rl.audit import bench, tasks, truth
from subgoal_rl.errors import MapError, ParameterError
from subgoal_rl.worlds.dynamics import Dynamics, build_dynamics
from subgoal_rl.worlds.maps import parse_map

# --- the ground truth against brute force ------------------------------------------------------


@st.composite
def small_maps(draw: st.DrawFn) -> str:
    """A floor rectangle of at most 6 cells with S, G, keys 1 and 2 and possibly door A."""
    width = draw(st.integers(2, 3))
    height = 2 if width == 3 else draw(st.integers(2, 3))
    cells = [(x, y) for y in range(height) for x in range(width)]
    items = ["S", "G", "1", "2"] + (["A"] if draw(st.booleans()) and len(cells) > 4 else [])
    placed = draw(st.permutations(cells))[: len(items)]
    rows = [["."] * width for _ in range(height)]
    for (x, y), ch in zip(placed, items, strict=True):
        rows[y][x] = ch
    body = ["#" * (width + 2)] + ["#" + "".join(r) + "#" for r in rows] + ["#" * (width + 2)]
    return "\n".join(body) + "\n"


def _brute(dynamics: Dynamics, depth: int) -> dict[str, object]:
    """Every action sequence of at most ``depth`` steps that ends in the goal: the shortest
    length, and per key the shortest length of those that pick it up and the keys picked on
    every shortest one."""
    best: dict[int, int] = {}
    lengths: list[tuple[int, frozenset[int]]] = []
    for n in range(1, depth + 1):
        for actions in itertools.product(range(4), repeat=n):
            s, picked = dynamics.start, set()
            for k, a in enumerate(actions):
                if dynamics.picked[s, a]:
                    picked.add(int(dynamics.picked[s, a]))
                if dynamics.terminal[s, a]:
                    if k == n - 1:
                        lengths.append((n, frozenset(picked)))
                    break
                s = int(dynamics.next_state[s, a])
    shortest = min(n for n, _ in lengths)
    for n, picked in lengths:
        for key in picked:
            best[key] = min(best.get(key, n), n)
    on_shortest = [picked for n, picked in lengths if n == shortest]
    return {"shortest": shortest, "via": best, "on_shortest": on_shortest}


@settings(max_examples=30, deadline=None)
@given(small_maps())
def test_the_ground_truth_is_that_of_brute_force_over_action_sequences(text: str) -> None:
    try:
        dynamics = build_dynamics(parse_map(text))
    except MapError:
        return  # the door cuts the goal off from every key: no task, nothing to judge
    depth = dynamics.optimal_length + 4
    brute = _brute(dynamics, depth)
    for key in (1, 2):
        t = truth.key_truth(dynamics, key)
        assert t.shortest == brute["shortest"] == dynamics.optimal_length
        via = brute["via"]
        assert isinstance(via, dict)
        assert t.via == via[key] if key in via else t.via > depth
        picks = [key in p for p in brute["on_shortest"]]  # type: ignore[attr-defined]
        expected = "every" if all(picks) else "some" if any(picks) else "none"
        assert t.on_paths == expected
        assert t.wrong == (expected == "none")


def test_the_ground_truth_of_the_papers_worlds() -> None:
    """gw2's key 2 lies 8 steps off (the wrong key); gw2x's lies on the way (not wrong)."""
    from subgoal_rl.worlds import load_world

    gw2, gw2x = load_world("gw2"), load_world("gw2x")
    assert truth.key_truth(gw2, 2).detour == 8 and truth.key_truth(gw2, 2).wrong
    assert truth.key_truth(gw2, 1).on_paths == "every"
    assert not truth.key_truth(gw2x, 2).wrong
    with pytest.raises(Exception, match="not on the map"):
        truth.key_truth(gw2, 3)


# --- the generator -----------------------------------------------------------------------------

INTENT = {
    "detour": lambda t: t[2].wrong and t[2].detour in tasks.DETOURS and t[1].on_paths == "every",
    "wrong-door": lambda t: t[2].wrong and t[2].detour in tasks.DETOURS,
    "needed": lambda t: t[1].on_paths == "every",
    "on-path": lambda t: not t[2].wrong and t[1].on_paths == "every",
    "series": lambda t: t[1].on_paths == t[2].on_paths == "every",
    "parallel": lambda t: t[2].wrong and t[2].detour >= 2 and not t[1].wrong,
}


@pytest.mark.parametrize("family", tasks.FAMILIES)
@pytest.mark.slow
def test_every_generated_task_meets_its_familys_intent(family: str) -> None:
    """Generator seeds 0..9 and the test splits' 1000..1004, 2000..2004, 3200..3204,
    4303..4307, 5400..5404, 6504..6508 and 7602..7606: 45 per family."""
    splits = ("test-1", "test", "test-2", "test-3", "test-4", "test-5", "test-6")
    test_seeds = tuple(s for n in splits for s in bench.SPLITS[n].task_seeds)
    for seed in (*range(10), *test_seeds):
        task = tasks.generate(family, seed)
        assert task == tasks.generate(family, seed)  # deterministic
        dynamics = build_dynamics(parse_map(task.text))
        keys = {k: truth.key_truth(dynamics, k) for k in dynamics.grid.key_ids}
        assert INTENT[family](keys), (task.name, keys)


def test_the_generator_refuses_an_unknown_family() -> None:
    with pytest.raises(ParameterError, match="family"):
        tasks.generate("maze", 0)


def test_the_splits_share_neither_tasks_nor_trial_seeds() -> None:
    splits = list(bench.SPLITS.values())
    for a, b in itertools.combinations(splits, 2):
        assert not set(a.task_seeds) & set(b.task_seeds)
        assert not set(a.trial_seeds) & set(b.trial_seeds)


# --- the tests written for the survivors of the mutation run (docs/mutation.md) ----------------


def test_a_key_truth_is_frozen() -> None:
    """KeyTruth is a frozen record: the benchmark keeps the truth of its subgoals by name."""
    import dataclasses

    from subgoal_rl.worlds import load_world

    t = truth.key_truth(load_world("gw2"), 1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.via = 0.0  # type: ignore[misc]


def test_a_key_that_cannot_be_picked_up_has_an_infinite_detour() -> None:
    """The module's definition: the detour is infinite when the key cannot be picked up on the
    way to the goal (here key 2 is walled in); such a key lies on no shortest path."""
    text = "#########\n#S.1.G#2#\n#########\n"
    dynamics = build_dynamics(parse_map(text))
    t = truth.key_truth(dynamics, 2)
    assert t.shortest == dynamics.optimal_length == 4
    assert t.via == truth.UNREACHABLE == float("inf")
    assert t.detour == float("inf") and t.on_paths == "none" and t.wrong
    assert truth.key_truth(dynamics, 1).on_paths == "every"


def test_the_truth_of_a_graph_is_that_of_each_of_its_keys_by_name() -> None:
    """graph_truth: key_truth of each subgoal keyK, by name; a subgoal that is not a key of the
    map is a GraphError."""
    from subgoal_rl.errors import GraphError
    from subgoal_rl.graph import SubgoalGraph
    from subgoal_rl.worlds import load_world

    gw2 = load_world("gw2")
    graph = SubgoalGraph.parse("key2 -> key1 -> F")
    assert truth.graph_truth(gw2, graph) == {
        "key2": truth.key_truth(gw2, 2), "key1": truth.key_truth(gw2, 1),
    }
    assert list(truth.graph_truth(gw2, graph)) == ["key2", "key1"]
    for bad in ("key3 -> F", "door -> F"):
        with pytest.raises(GraphError):
            truth.graph_truth(gw2, SubgoalGraph.parse(bad))


# --- a truth given by name (the Gymnasium problems) ---------------------------------------------


def test_a_named_truth_is_wrong_exactly_for_the_listed_names_and_its_detour_is_unknown() -> None:
    import dataclasses
    import math

    from subgoal_rl.graph import SubgoalGraph

    graph = SubgoalGraph.parse("corner -> key -> door -> F")
    named = truth.named_truth(graph, ("corner",))
    assert list(named) == ["corner", "key", "door"]
    assert [t.wrong for t in named.values()] == [True, False, False]
    assert all(math.isnan(t.detour) for t in named.values())
    with pytest.raises(dataclasses.FrozenInstanceError):
        named["corner"].wrong = False  # type: ignore[misc]
