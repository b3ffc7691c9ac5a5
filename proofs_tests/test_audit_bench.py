"""The audit benchmark and the combined rule (``docs/audit.md``, "The audit benchmark").

- the ground truth of :mod:`subgoal_rl.audit.truth` against brute force over action sequences
  on small maps;
- the task generator: deterministic, and each family's intent holds for its tasks;
- the combined rule: a subgoal whose removal clearly speeds learning is harmful; more harm
  evidence never makes a verdict milder; contradicting evidence is never confident;
- seed ranges and the reports' seed headers;
- the done-when of issue 24: on a two-room map whose second key opens nothing,
  ``key2 -> key1 -> F``, the default audit calls key2 harmful.
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from subgoal_rl.audit import audit, bench, rule, tasks, truth
from subgoal_rl.audit.rule import SeedEvidence, Thresholds
from subgoal_rl.audit.validation import seed_span
from subgoal_rl.commands.options import seed_range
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
def test_every_generated_task_meets_its_familys_intent(family: str) -> None:
    """Generator seeds 0..9 and the test split's 1000..1004: 15 tasks per family."""
    for seed in (*range(10), *bench.SPLITS["test"].task_seeds):
        task = tasks.generate(family, seed)
        assert task == tasks.generate(family, seed)  # deterministic
        dynamics = build_dynamics(parse_map(task.text))
        keys = {k: truth.key_truth(dynamics, k) for k in dynamics.grid.key_ids}
        assert INTENT[family](keys), (task.name, keys)


def test_the_generator_refuses_an_unknown_family() -> None:
    with pytest.raises(ParameterError, match="family"):
        tasks.generate("maze", 0)


def test_the_splits_share_neither_tasks_nor_trial_seeds() -> None:
    cal, test = bench.SPLITS["calibration"], bench.SPLITS["test"]
    assert not set(cal.task_seeds) & set(test.task_seeds)
    assert not set(cal.trial_seeds) & set(test.trial_seeds)


# --- the combined rule -------------------------------------------------------------------------

COMBINED = Thresholds().checked()
HORIZON = 50
SEVERITY = {"helpful": 0, "redundant-but-harmless": 1, "harmful": 2}


@st.composite
def seed_evidence(draw: st.DrawFn) -> SeedEvidence:
    with_optimal = draw(st.none() | st.integers(1, HORIZON))
    return SeedEvidence(
        d=draw(st.floats(0.0, 1.0)),
        d_others=tuple(draw(st.lists(st.floats(0.0, 1.0), max_size=2))),
        with_optimal=with_optimal,
        without_optimal=draw(st.none() | st.integers(1, HORIZON)),
        horizon=HORIZON,
        harm_share=draw(st.none() | st.floats(0.0, 1.0)),
        detour=draw(st.none() | st.integers(-6, 6)),
    )


evidence_lists = st.lists(seed_evidence(), min_size=1, max_size=12)


@given(st.lists(seed_evidence(), min_size=5, max_size=12))
def test_a_subgoal_whose_removal_speeds_learning_in_every_seed_is_harmful(
    seeds: list[SeedEvidence],
) -> None:
    """With 5 or more seeds all faster without the subgoal, the sign test's p is at most
    1/32 < 0.05: the verdict is harmful whatever d, the share and the detours say."""
    faster = [replace(e, with_optimal=HORIZON, without_optimal=HORIZON - 1) for e in seeds]
    assert rule.combined_verdict(faster, COMBINED) == "harmful"


@given(evidence_lists, st.integers(0, 11), st.sampled_from(["d", "share", "detour", "effect"]))
def test_more_harm_evidence_never_makes_the_verdict_milder(
    seeds: list[SeedEvidence], k: int, kind: str
) -> None:
    before = rule.combined_verdict(seeds, COMBINED)
    e = seeds[k % len(seeds)]
    if kind == "d":
        worse = replace(e, d=e.d / 1e6)
    elif kind == "share":
        worse = replace(e, harm_share=1.0)
    elif kind == "detour":
        worse = replace(e, detour=None if e.detour is None else max(e.detour, 0) + 2)
    else:
        worse = replace(e, without_optimal=1, with_optimal=e.with_optimal or HORIZON)
    after = rule.combined_verdict(
        [*seeds[: k % len(seeds)], worse, *seeds[k % len(seeds) + 1 :]], COMBINED
    )
    assert SEVERITY[after] >= SEVERITY[before]


@given(evidence_lists)
def test_the_combined_verdict_ignores_the_order_of_the_seeds(seeds: list[SeedEvidence]) -> None:
    assert rule.combined_verdict(seeds, COMBINED) == rule.combined_verdict(seeds[::-1], COMBINED)


def test_sign_test_values_and_errors() -> None:
    assert rule.sign_test(0, 0) == 1.0
    assert rule.sign_test(5, 0) == 1 / 32
    assert rule.sign_test(9, 1) == 11 / 1024
    assert rule.sign_test(0, 3) == 1.0
    with pytest.raises(ParameterError):
        rule.sign_test(-1, 2)


def test_votes_that_contradict_each_other_disagree() -> None:
    votes = rule.Votes(effect="harm", detour="clear", share=None, d="clear", witnessed=True)
    assert votes.disagree
    assert not rule.Votes("harm", "harm", None, "harm", False).disagree
    assert not rule.Votes(None, None, None, "clear", False).disagree


def test_the_level_is_checked() -> None:
    with pytest.raises(ParameterError, match="level"):
        Thresholds(level=1.0).checked()
    with pytest.raises(ParameterError, match="level"):
        Thresholds(level=0.0).checked()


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
    from subgoal_rl.audit.validation import TABLE2, markdown, render, validate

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
    assert report.verdicts()["key2"] == "harmful"
    assert report.verdicts()["key1"] != "harmful"
