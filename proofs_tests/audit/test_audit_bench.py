"""The audit benchmark's command side: seed ranges, the reports' seed headers, and the
done-when of issue 24: on a two-room map whose second key opens nothing,
``key2 -> key1 -> F``, the default audit calls key2 harmful.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from subgoal_rl.audit import audit, truth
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
    assert bench.FAMILY_ORDER[-2:] == (bench.PAPER, bench.STEP_COST)
