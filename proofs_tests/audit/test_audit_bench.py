"""The audit benchmark's command side: seed ranges, the reports' seed headers, the done-when
of issue 24 (on a two-room map whose second key opens nothing, ``key2 -> key1 -> F``, the
default audit calls key2 harmful), and the family ``gym`` of the Gymnasium problems.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.audit import audit, bench, truth
from subgoal_rl.audit.paper_validation import seed_span
from subgoal_rl.commands.options import seed_range
from subgoal_rl.errors import ParameterError
from subgoal_rl.worlds.dynamics import build_dynamics
from subgoal_rl.worlds.maps import parse_map

# --- seeds ------------------------------------------------------------------------------------


def test_seed_ranges() -> None:
    assert seed_range("20..39") == range(20, 40)
    assert seed_range("10", 5) == range(5, 15)
    assert seed_range("3") == range(3)
    for bad in ("5..4", "a..b", "1.5", "", "-1"):
        with pytest.raises(ParameterError, match="--seeds"):
            seed_range(bad)
    with pytest.raises(ParameterError, match="--first-seed"):
        seed_range("1..3", 2)


def test_the_reports_name_the_seeds_they_ran() -> None:
    assert seed_span((20, 21, 22)) == "20..22"
    assert seed_span((3, 5)) == "3, 5"
    from subgoal_rl.audit.paper_validation import TABLE2, markdown, render, validate

    report = validate([20, 21], horizon=20, tables=(TABLE2,), workers=1)
    assert report.seeds == (20, 21)
    assert markdown(report).startswith("Seeds 20..21 (2 per row)")
    assert "seeds 20..21" in render(report)


# --- the done-when ----------------------------------------------------------------------------

TWO_ROOMS = """\
##############
#......#.....#
#.S....#.....#
#......A...G.#
#.1....#.....#
#......#.....#
#.....2#.....#
##############
"""
"""Two rooms; key 1 opens the door to the goal; key 2 opens nothing, 4 steps off every
shortest path (the kind of map of issue 24)."""


def test_the_default_audit_calls_a_useless_key_upstream_of_the_needed_one_harmful(
    tmp_path: Path,
) -> None:
    path = tmp_path / "two-rooms.txt"
    path.write_text(TWO_ROOMS, encoding="utf-8")
    dynamics = build_dynamics(parse_map(TWO_ROOMS))
    assert truth.key_truth(dynamics, 2).detour == 4
    report = audit(str(path), "key2 -> key1 -> F", seeds=10, episodes=1000, workers=1)
    assert report.thresholds.evidence == "combined"
    assert report.findings()["key2"] == "harmful"
    assert report.findings()["key1"] != "harmful"


# --- the step-cost rows ------------------------------------------------------------------------


def test_the_step_cost_rows_are_the_paper_rows_on_the_cost_maps_with_their_truth(
    tmp_path: Path,
) -> None:
    from subgoal_rl.audit import bench
    from subgoal_rl.graph import SubgoalGraph
    from subgoal_rl.worlds import load_world

    units = bench._units(bench.SPLITS["test"], tmp_path)
    paper = [(u.task, u.world, u.graph) for u in units if u.family == bench.PAPER]
    costly = [(u.task, u.world, u.graph) for u in units if u.family == bench.STEP_COST]
    assert len(paper) == 20
    assert costly == [(f"{t}-cost", f"{w}-cost", g) for t, w, g in paper]
    for _, world, graph in paper:
        parsed = SubgoalGraph.parse(graph)
        plain = truth.graph_truth(load_world(world), parsed)
        assert truth.graph_truth(load_world(f"{world}-cost"), parsed) == plain
    assert bench.FAMILY_ORDER[-3:] == (bench.PAPER, bench.STEP_COST, bench.GYM)


# --- the family gym ----------------------------------------------------------------------------


def test_the_gym_units_are_the_structures_of_the_deterministic_problems_with_their_truth() -> None:
    pytest.importorskip("gymnasium")
    pytest.importorskip("minigrid")
    from subgoal_rl.audit import bench
    from subgoal_rl.gym.problems import PROBLEMS

    assert bench.GYM_PROBLEMS == ("taxi", "doorkey5", "doorkey6")
    units = bench.gym_units()
    assert len(units) == 9
    for name in bench.GYM_PROBLEMS:
        problem = PROBLEMS[name]()
        assert not problem.stochastic and problem.wrong
        mine = [(graph, wrong) for task, p, graph, wrong in units if p == name]
        assert mine == [(graph, problem.wrong) for graph in problem.structures.values()]
        assert all(task == name for task, p, _, _ in units if p == name)
    assert PROBLEMS["taxi"]().wrong == ("depot",)
    assert PROBLEMS["doorkey5"]().wrong == PROBLEMS["doorkey6"]().wrong == ("corner",)


def test_an_unknown_detour_is_said_in_the_misses_and_is_null_in_the_json() -> None:
    import math

    from subgoal_rl.audit import bench
    from subgoal_rl.trials import store

    never = dict.fromkeys(bench.RULES, False)
    item = bench.Scored("taxi", bench.GYM, "depot -> F", "depot", 5, True, math.nan, never,
                        "redundant-but-harmless", "confident", True)  # fmt: skip
    assert bench.misses([item], 5) == [
        "- taxi `depot -> F` depot: wrong (detour unknown), called redundant-but-harmless "
        "(confident)"
    ]
    data = bench.to_json([item], bench.SPLITS["test-4"])
    assert data["items"][0]["detour"] is None
    store.json_bytes(data)  # no NaN: strict JSON
    known = bench.Scored("t", bench.PAPER, "key1 -> F", "key1", 5, True, 4.0, never, "helpful",
                         "confident", True)  # fmt: skip
    assert "wrong (detour 4), called helpful" in bench.misses([known], 5)[0]


def test_audit_bench_gym_adds_the_gym_family_and_only_with_the_option(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from subgoal_rl.audit import bench

    from ..reliability.test_reliability import run_cli

    calls: list[tuple[bench.Split, tuple[int, ...], int | None]] = []

    def fake_gym(split: bench.Split, **kw: object) -> list[bench.Audited]:
        calls.append((split, tuple(kw["horizons"]), kw["workers"]))  # type: ignore[arg-type]
        return []

    monkeypatch.setattr(bench, "run_split", lambda *a, **kw: [])
    monkeypatch.setattr(bench, "run_gym", fake_gym)
    argv = ("audit", "bench", "--horizons", "7", "--jobs", "1")
    assert run_cli(*argv, "--out", str(tmp_path / "plain"))[0] == 0
    assert calls == []
    assert run_cli(*argv, "--gym", "--out", str(tmp_path / "gym"))[0] == 0
    assert calls == [(bench.SPLITS["test-6"], (7,), 1)]
    head = (tmp_path / "gym" / "bench.md").read_text(encoding="utf-8").splitlines()[0]
    assert head.endswith("command: `subgoal-rl audit bench --split test-6 --horizons 7 --gym`.")
    plain = (tmp_path / "plain" / "bench.md").read_text(encoding="utf-8")
    assert "--gym" not in plain


@pytest.mark.slow
def test_the_gym_family_audits_every_structure_against_its_named_truth() -> None:
    pytest.importorskip("gymnasium")
    pytest.importorskip("minigrid")
    from dataclasses import replace

    from subgoal_rl.audit import bench

    split = replace(bench.SPLITS["test-4"], trial_seeds=(500,))
    audited = bench.run_gym(split, horizons=(3,), workers=1, resamples=50)
    assert [(a.task, a.graph) for a in audited] == [(t, g) for t, _, g, _ in bench.gym_units()]
    items = bench.score(audited)
    assert len(items) == (1 + 1 + 2) + 2 * (2 + 1 + 3)  # taxi, then doorkey5 and doorkey6
    assert {s.family for s in items} == {bench.GYM}
    assert {s.subgoal for s in items if s.wrong} == {"depot", "corner"}
    assert sum(s.wrong for s in items) == 6
    text = bench.markdown(items, split, "c")
    assert "| gym | " in text and "| paper | " not in text


# --- the table over the findings where some trial found an optimal path -----------------------

SCORED = st.builds(
    bench.Scored,
    task=st.just("t"),
    family=st.sampled_from(bench.FAMILY_ORDER),
    graph=st.just("key1 -> F"),
    subgoal=st.just("key1"),
    horizon=st.sampled_from([200, 500]),
    wrong=st.booleans(),
    detour=st.just(2.0),
    harmful=st.fixed_dictionaries({r: st.booleans() for r in bench.RULES}),
    finding=st.just("harmful"),
    confidence=st.sampled_from(bench.CONFIDENCE_BINS),
    optimal_found=st.booleans(),
)
"""Scored findings with every field the tables read drawn."""


def _cells(row: str) -> list[str]:
    return row.removesuffix(" |").split(" | ")


@given(st.lists(SCORED, min_size=1, max_size=30))
def test_the_found_table_counts_exactly_the_findings_with_an_optimal_trial(
    items: list[bench.Scored],
) -> None:
    """bench.found_table: per horizon, the findings left out are those without
    ``optimal_found``, and each rule's rates are those of the others; with every finding
    kept, its rates are the "all" row of rate_table."""
    rows = bench.found_table(items)[2:]
    horizons = sorted({s.horizon for s in items})
    assert [_cells(r)[0] for r in rows] == [f"| {h}" for h in horizons]
    for h, row in zip(horizons, rows, strict=True):
        at = [s for s in items if s.horizon == h]
        kept = [s for s in at if s.optimal_found]
        assert _cells(row)[1] == str(len(at) - len(kept))
        assert _cells(row)[2:] == bench._rule_cells(kept)
        every = [replace(s, optimal_found=True) for s in at]
        assert _cells(bench.found_table(every)[2])[2:] == _cells(bench.rate_table(every, h)[-1])[1:]
