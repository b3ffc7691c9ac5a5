"""The audit's avoidance trials (``docs/audit.md``, "The combined rule", vote 6): the walled
map, the trials that run on it, and what the evidence reads of them.

The walled map is checked against a breadth-first search over the original map's tables
that never takes a transition picking up the key: on the generated tasks of seeds 0..9 of
every family and the built-in worlds, for each of their keys.
"""

from __future__ import annotations

import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from subgoal_rl.audit import evidence, plan, tasks
from subgoal_rl.audit.trials import (
    UNREACHABLE,
    ArrayOutcome,
    Distinct,
    TrialOutcome,
    TrialRequest,
    reachable,
    request_job,
    run_grid,
)
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import GraphError, MapError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.trials.jobs import Job, Summary, run_job
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds import BUILTIN, build_dynamics, load_world, parse_map
from subgoal_rl.worlds.dynamics import Dynamics
from subgoal_rl.worlds.maps import GridMap, load_map, walled


def shortest_never_picking(dynamics: Dynamics, key: int) -> int | None:
    """Brute force: the fewest steps from the start into the goal over transitions that do
    not pick up ``key`` (None: none reaches the goal)."""
    frontier, seen, steps = [dynamics.start], {dynamics.start}, 0
    while frontier:
        steps += 1
        following = []
        for s in frontier:
            for a in range(dynamics.n_actions):
                if dynamics.picked[s, a] == key:
                    continue
                if dynamics.terminal[s, a]:
                    return steps
                t = int(dynamics.next_state[s, a])
                if t not in seen:
                    seen.add(t)
                    following.append(t)
        frontier = following
    return None


def maps() -> Iterator[GridMap]:
    for family in tasks.FAMILIES:
        for seed in range(10):
            yield parse_map(tasks.generate(family, seed).text, f"{family}-{seed}")
    for name in BUILTIN:
        yield load_map(name)


CASES = [(grid, key) for grid in maps() for key in grid.key_ids]


def test_the_walled_map_has_exactly_the_shortest_paths_that_never_pick_up_the_key() -> None:
    """Over 60 generated maps and the 5 built-in worlds, every key of each."""
    unreachable = 0
    for grid, key in CASES:
        expected = shortest_never_picking(build_dynamics(grid), key)
        derived = walled(grid, key)
        assert key not in derived.keys and parse_map(derived.text).rows == derived.rows
        try:
            got: int | None = build_dynamics(derived).optimal_length
        except MapError:
            got = None
        assert got == expected, (grid.name, key)
        unreachable += got is None
    assert len(CASES) > 100 and 0 < unreachable < len(CASES)  # both kinds are checked


def test_a_door_another_key_opens_stays_and_one_only_the_key_opens_is_a_wall() -> None:
    grid = parse_map("!door A 1 2\n#######\n#S1A2B#\n#....G#\n#######\n")
    without_1 = walled(grid, 1)
    assert without_1.rows[1] == "#S#A2B#"
    assert without_1.doors == {(3, 1): frozenset({2}), (5, 1): frozenset({2})}
    without_2 = walled(grid, 2)
    assert without_2.rows[1] == "#S1A###" and without_2.doors == {(3, 1): frozenset({1})}


def test_a_walled_key_not_on_the_map_is_refused() -> None:
    with pytest.raises(MapError, match="no key 7 on the map"):
        walled(load_map("gw2"), 7)
    with pytest.raises(MapError, match="no key 7 on the map"):
        load_world("gw2", walled_key=7)


def test_a_job_names_its_walled_key_only_when_it_has_one() -> None:
    """So the cache keys of every other job are the ones written before the field."""
    cfg = LearnConfig(episodes=3)
    plain = Job("gw2", "key1 -> F", cfg, "reference")
    assert set(plain.describe()) == {"world", "subgoals", "engine", "config"}
    walled_job = replace(plain, subgoals="none", walled_key=2)
    assert walled_job.describe()["walled_key"] == 2
    assert run_job(walled_job).optimal_length == load_world("gw2", walled_key=2).optimal_length


def test_a_request_avoiding_a_subgoal_is_its_own_trial() -> None:
    cfg = LearnConfig(episodes=1, max_episodes=5)
    plain = TrialRequest("key1 -> F", cfg, True)
    avoiding = replace(plain, avoid="key2")
    assert len(Distinct.of([plain, avoiding, plain]).todo) == 2
    assert request_job("gw2", avoiding, "fast").walled_key == 2
    assert request_job("gw2", plain, "fast").walled_key == 0
    with pytest.raises(GraphError, match="keyK"):
        request_job("gw2", replace(plain, avoid="door"), "fast")


def test_an_avoidance_trial_whose_goal_is_unreachable_is_not_run() -> None:
    """gw2's key 1 opens the only door to the goal: walled, nothing reaches it."""
    assert not reachable("gw2", 1) and reachable("gw2", 2) and reachable("gw2", 0)
    ran: list[Job] = []

    def backend(jobs: Sequence[Job]) -> Iterator[tuple[int, Summary]]:
        ran.extend(jobs)
        for k, job in enumerate(jobs):
            yield k, run_job(job)

    cfg = LearnConfig(episodes=1, max_episodes=5)
    requests = [("gw2", TrialRequest("none", cfg, True, name)) for name in ("key1", "key2")]
    out = run_grid(requests, engine="reference", backend=backend)
    assert out[0] is UNREACHABLE and out[1] is not UNREACHABLE
    assert [job.walled_key for job in ran] == [2]


class History:
    """An outcome with a greedy history, the world's shortest length and its first optimum."""

    def __init__(self, lengths: list[int | None], shortest: int = 7) -> None:
        self.lengths, self.optimal_length = lengths, shortest
        self.first_optimal = next((k + 1 for k, x in enumerate(lengths) if x == shortest), None)

    def greedy_lengths(self) -> list[int | None]:
        return self.lengths


def test_the_best_length_is_the_shortest_walk_over_the_episodes() -> None:
    assert evidence.best_length(History([None, 9, 7, 8])) == 7
    assert evidence.best_length(History([None, None])) is None
    last = ArrayOutcome(None, None, np.zeros((0, 0)), final_length=11)
    assert evidence.best_length(last) == 11
    assert evidence.best_length(UNREACHABLE) is None


def test_avoiding_counts_when_it_alone_learnt_a_shortest_path_of_the_world() -> None:
    """The avoidance trial's best walk must equal the world's shortest (7 here), and the trial
    without the subgoal must never have been optimal."""
    assert evidence.avoided_optimal(History([9, 7]), History([9, 9]))
    assert evidence.avoided_optimal(History([None, 8, 7]), History([None]))  # never arrived
    assert not evidence.avoided_optimal(History([9, 8]), History([9, 9]))  # shorter, not optimal
    assert not evidence.avoided_optimal(History([7]), History([9, 7]))  # both optimal
    assert not evidence.avoided_optimal(UNREACHABLE, History([None]))
    unknown = ArrayOutcome(None, None, np.zeros((0, 0)), final_length=9)
    assert not evidence.avoided_optimal(History([7]), unknown)  # no shortest length known


def test_the_plan_has_one_avoidance_trial_per_subgoal_and_seed_on_a_grid_only() -> None:
    p = plan.plan_audit("gw2", "key2 -> key1 -> F", seeds=(3, 4), episodes=20)
    assert [[(r.avoid, r.subgoals, r.config.seed) for r in rs] for rs in p.avoiding] == [
        [("key2", "key1 -> F", 3), ("key2", "key1 -> F", 4)],
        [("key1", "key2 -> F", 3), ("key1", "key2 -> F", 4)],
    ]
    assert all(r.until_optimal and r.config.max_episodes == 20 for rs in p.avoiding for r in rs)
    assert set(p.requests()) >= {r for rs in p.avoiding for r in rs}
    assert plan.plan_audit("gw2", "key1 -> F", episodes=20, avoid=False).avoiding == ()


@pytest.mark.slow
def test_a_wrong_key_the_learner_takes_anyway_is_found_by_avoiding_it() -> None:
    """The generated task wrong-door-6504 (of ``test-5``): key 2 lies beside key 1, and every
    trial of seeds 600..609 learns the path through both keys, 2 steps longer than a
    shortest path, with key 2 in the graph or not; walling key 2 off gives the shortest."""
    from subgoal_rl.audit.core import audit

    task = tasks.generate("wrong-door", 6504)
    with tempfile.TemporaryDirectory() as folder:
        world = str(Path(folder) / "map.txt")
        Path(world).write_text(task.text, encoding="utf-8")
        report = audit(world, "key2 -> key1 -> F", range(600, 610), 1000, engine="fast",
                       workers=1)  # fmt: skip
    found = {a.name: (a.agreement.finding, a.votes.avoided) for a in report.subgoal_audits}
    assert found == {"key2": ("harmful", "harm"), "key1": ("redundant-but-harmless", None)}


class _Outcome:
    """A constructed trial outcome: d constant 1, a greedy history, the world's shortest."""

    def __init__(self, lengths: list[int | None], n: int, shortest: int = 8) -> None:
        self.lengths, self.optimal_length, self.n = lengths, shortest, n
        self.first_arrival = next((k + 1 for k, x in enumerate(lengths) if x is not None), None)
        self.first_optimal = next((k + 1 for k, x in enumerate(lengths) if x == shortest), None)

    def greedy_lengths(self) -> list[int | None]:
        return self.lengths

    def history(self, kind: str) -> FloatArray:
        return np.ones((len(self.lengths), self.n))


def test_the_report_reads_the_avoid_vote_from_the_avoidance_outcomes() -> None:
    """Constructed outcomes of a 3-seed audit of ``key2 -> key1 -> F``: no trial with the graph
    or without a subgoal is ever optimal (10 steps against 8); with key 2 walled the agent
    learns 8 steps in 2 seeds of 3, with key 1 walled the goal is unreachable."""
    from subgoal_rl.audit.evidence import assemble

    p = plan.plan_audit("gw2", "key2 -> key1 -> F", seeds=3, episodes=4)
    avoid_key2 = {r: k for k, r in enumerate(p.avoiding[0])}

    def lookup(request: TrialRequest) -> TrialOutcome:
        n = SubgoalGraph.parse(request.subgoals).n
        if request.avoid == "key1":
            return UNREACHABLE
        if request.avoid == "key2":
            return _Outcome([10, 9, 8, 8] if avoid_key2[request] < 2 else [10] * 4, n)
        return _Outcome([None, 10, 10, 10], n)

    report = assemble(p, lookup)
    key2, key1 = report.subgoal("key2"), report.subgoal("key1")
    assert key2.votes.avoided == "harm" and key2.agreement.finding == "harmful"
    assert not key2.votes.no_optimal_path
    assert key1.votes.avoided is None and key1.agreement.finding != "harmful"
    assert key1.votes.no_optimal_path
    assert assemble(replace(p, avoiding=()), lookup).subgoal("key2").votes.avoided is None
