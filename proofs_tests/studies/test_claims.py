"""The claims report: texts, thresholds and tests are data that cannot change silently.

Checks: every claim has its quote, section and one-sentence operationalisation; the thresholds
and operationalisations are the pinned ones below (changing a test means changing this file
too); the paper's side of each claim is computed from ``paper.py``'s numbers, and the same test
on the paper's own means gives the pinned outcomes (several of the paper's sentences are
contradicted by its own tables: C11, C15, C16, C17).
"""

from __future__ import annotations

from dataclasses import replace

from subgoal_rl.experiments import claim_texts, claims
from subgoal_rl.experiments.reproduce import RowResult, TableResult
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.paper import TABLES, PaperTable, ablation_tables
from subgoal_rl.trials.jobs import Summary

PINNED_THRESHOLDS = {
    "SPEEDUP": 10.0,
    "RATIO_BOUND": 1e5,
    "IMPRACTICAL_FACTOR": 10.0,
    "ABLATION_NOT_FOUND": (4, 5),
    "C_ZERO": 1e-2,
    "D_LARGE": 1e-2,
    "D_ZERO": 1e-3,
    "DECAY_LEVEL": 0.5,
    "SIMILAR_SEEDS": (4, 5),
}

PINNED_OPERATIONALISATIONS = {
    "C1": "on gw1, mean episodes without subgoals / mean episodes with them exceeds 10, both to "
    "the first arrival and to the first optimal path",
    "C2": "in each of Tables 2, 3 and 4, the correct row's mean first arrival and mean first "
    "optimal episode are both below the none row's",
    "C3": "every run of the four rows with a wrong (Tables 2-4) or less-preferable (Table 5) "
    "subgoal reaches the goal and finds the optimal path, each within 10 times the mean first "
    "optimal episode of its table's none row",
    "C4": "each of Table 2's four rows with the wrong key has a larger mean first arrival and a "
    "larger mean first optimal episode than the correct row",
    "C5": "in each of Table 2's three rows with both keys, the mean of the per-seed ratios "
    "d_correct / d_wrong after the horizon exceeds 1e+05",
    "C6": "in each row of Tables 2 and 4 with both keys, the mean d_wrong after the horizon is "
    "below the mean d_correct",
    "C7": "on gw2x the wrong row's mean first arrival and mean first optimal episode are below "
    "the none row's, and its mean d_wrong after the horizon is more than ten times the same "
    "row's on gw2",
    "C8": "every c_i of every run of Tables 2-5 is below 1e-02 after the last episode run",
    "C9": "with c = d = 1, in each of the four rows with the wrong key the optimal path is not "
    "found within 200000 episodes in at least 4 of every 5 runs",
    "C10": "with only c or only d controlled: every run of the five rows that finds the optimal "
    "path with both controlled finds it too, and in each row with both keys the coefficient "
    "still controlled (d with d only, c with c only), after the last episode run, is smaller for "
    "the same key as with both controlled (by the row's means) in at least 4 of every 5 seeds "
    "(similar: the same outcome and the same separation of the keys); and the mean first "
    "optimal episode of the four wrong-key rows is at least that with both controlled (delayed)",
    "C11": "after the last episode run, the mean d_i is at least 1e-02 for every subgoal the "
    "paper calls not harmful (the correct keys of Tables 1-4, the wrong key of Table 3) and at "
    "most 1e-03 for every harmful one (the wrong keys of Tables 2 and 4), row by row",
    "C12": "in each row of Table 2 with both keys, the median over seeds of the first episode "
    "after which c_i d_i <= 0.5 is earlier for the correct key than for the wrong key",
    "C13": "in Table 2, the mean (first optimal - first arrival) of each of the four wrong-key "
    "rows is larger than those of the none and the correct rows",
    "C14": "the none row's mean first arrival and mean first optimal episode are larger on gw2x "
    "than on gw2, and the speed-up none / correct (mean first optimal) is larger on gw2x",
    "C15": "the slow-down wrong / none (means) is larger on gw3 than on gw2, both to the first "
    "arrival and to the first optimal path",
    "C16": "each of Table 5's five subgoal rows has a smaller mean first arrival than the none row",
    "C17": "the parallel row has the largest mean first optimal episode of Table 5's six rows",
}

PAPER_OUTCOMES: dict[str, bool | None] = {
    "C1": True,
    "C2": True,
    "C3": True,
    "C4": True,
    "C5": True,
    "C6": True,
    "C7": True,
    "C8": None,
    "C9": None,
    "C10": None,
    "C11": False,
    "C12": None,
    "C13": True,
    "C14": True,
    "C15": False,
    "C16": False,
    "C17": False,
}
"""The operationalisations applied to the paper's own means (None: the paper gives none)."""


def _summary(d: tuple[float, ...]) -> Summary:
    runs = tuple(((v, 1),) for v in d)
    return Summary(50, 60, 16, 100, 1, ((16, 1),), runs, runs, (0,))


def _fake(table: PaperTable) -> TableResult:
    """A table whose every run arrives at 50, is optimal at 60 and ends with d = 0.5, 0.25."""
    rows = []
    for paper_row in table.rows:
        n = SubgoalGraph.parse(paper_row.subgoals).n
        d = (0.5, 0.25)[:n]
        rows.append(RowResult(paper_row, (0, 1), (_summary(d), _summary(d)), 1))
    return TableResult(table, tuple(rows))


def _all_results() -> dict[str, TableResult]:
    tables = (*TABLES.values(), *ablation_tables())
    return {t.name: _fake(t) for t in tables}


def _all_claims() -> list[claims.Claim]:
    return claims.check_claims(_all_results())


def _with_seed(
    results: dict[str, TableResult],
    table: str,
    subgoals: str,
    seed: int,
    *,
    c: tuple[float, ...] | None = None,
    d: tuple[float, ...] | None = None,
    first_optimal: int | None = 60,
) -> dict[str, TableResult]:
    """``results`` with one seed of one row given other final c or d, or first optimal."""
    result = results[table]
    rows = []
    for row in result.rows:
        if row.row.subgoals == subgoals:
            summaries = list(row.summaries)
            old = summaries[seed]
            summaries[seed] = replace(
                old,
                first_optimal=first_optimal,
                c=old.c if c is None else tuple(((v, 1),) for v in c),
                d=old.d if d is None else tuple(((v, 1),) for v in d),
            )
            row = replace(row, summaries=tuple(summaries))
        rows.append(row)
    return {**results, table: replace(result, rows=tuple(rows))}


def _c10(results: dict[str, TableResult]) -> claims.Claim:
    return next(c for c in claims.check_claims(results) if c.id == "C10")


def test_thresholds_are_the_pinned_ones() -> None:
    """A threshold changes only together with this test."""
    for name, value in PINNED_THRESHOLDS.items():
        assert getattr(claim_texts, name) == value, name


def test_every_claim_has_a_quote_a_section_and_the_pinned_operationalisation() -> None:
    """Ids C1..C17 in order; each with its quote, section and the pinned test sentence."""
    ids = [t.id for t in claim_texts.CLAIM_TEXTS]
    assert ids == [f"C{k}" for k in range(1, 18)]
    for text in claim_texts.CLAIM_TEXTS:
        assert text.quote and text.section
        assert text.operationalisation == PINNED_OPERATIONALISATIONS[text.id], text.id


def test_every_claim_is_checked_and_carries_its_texts() -> None:
    """With every table run, each claim is reported once, with the texts of claim_texts."""
    found = _all_claims()
    assert [c.id for c in found] == [t.id for t in claim_texts.CLAIM_TEXTS]
    for c in found:
        t = claim_texts.TEXTS[c.id]
        assert (c.section, c.quote, c.operationalisation) == (
            t.section,
            t.quote,
            t.operationalisation,
        )


def test_the_paper_side_is_the_same_test_on_paper_py() -> None:
    """The outcomes of our tests on paper.py's numbers are the pinned ones."""
    found = {c.id: c for c in _all_claims()}
    assert {k: c.paper_holds for k, c in found.items()} == PAPER_OUTCOMES
    t1 = TABLES["table1"].rows
    arrival = t1[0].paper_first_arrival, t1[1].paper_first_arrival
    assert arrival[0] is not None and arrival[1] is not None
    assert f"{arrival[0] / arrival[1]:.1f}x" in found["C1"].paper
    t2 = {r.subgoals: r for r in TABLES["table2"].rows}
    assert f"{t2['key1 -> F'].paper_first_arrival:.1f}/{t2['key1 -> F'].paper_optimal:.1f}" in (
        found["C4"].paper
    )


def test_render_quotes_each_claim_with_its_test() -> None:
    """The text report quotes the paper, states the test and both sides' numbers."""
    found = _all_claims()
    text = claims.render_claims(found, 20)
    for c in found:
        assert f'"{c.quote}"' in text and c.operationalisation in text
    assert "does not hold on the paper's numbers" in text


def test_c10_similar_is_the_same_outcome_and_the_same_separation() -> None:
    """C10's "similar": the runs that find the optimal path with both controlled find it with
    one coefficient only, and the coefficient still controlled is smaller for the same key as
    with both (in 4 of every 5 seeds); "delayed": the wrong-key rows' mean is not smaller."""
    base = _all_results()
    assert _c10(base).holds  # the fake: identical tables, so similar and not faster
    # In "key1 -> key2 -> F" key 1 is correct: with both controlled its c and d (0.5) exceed
    # key 2's (0.25), so the wrong key's coefficient is the smaller one.
    series = "key1 -> key2 -> F"
    flipped = (0.25, 0.5)
    # The coefficient still controlled ordering the keys the other way in one of 2 seeds fails.
    assert not _c10(_with_seed(base, "ablation-d-only", series, 0, d=flipped)).holds
    assert not _c10(_with_seed(base, "ablation-c-only", series, 1, c=flipped)).holds
    # The coefficient that is fixed is not read.
    assert _c10(_with_seed(base, "ablation-d-only", series, 0, c=flipped)).holds
    assert _c10(_with_seed(base, "ablation-c-only", series, 0, d=flipped)).holds
    # A tie is no separation: equal coefficients in one seed fail.
    assert not _c10(_with_seed(base, "ablation-d-only", series, 0, d=(0.5, 0.5))).holds
    # The same outcome covers the correct row too: one run not finding the optimal path fails.
    assert not _c10(_with_seed(base, "ablation-c-only", "key1 -> F", 0, first_optimal=None)).holds
    # ... unless it does not find it with both controlled either.
    both_miss = _with_seed(base, "ablation-on", "key1 -> F", 0, first_optimal=None)
    assert _c10(_with_seed(both_miss, "ablation-c-only", "key1 -> F", 0, first_optimal=None)).holds
    # Delayed: a wrong-key row faster than with both controlled fails.
    faster = _with_seed(base, "ablation-d-only", "key2 -> F", 0, first_optimal=10)
    assert not _c10(faster).holds
    # Read after the last episode run, not after the horizon (episode 1 of the fake): a seed
    # ordering the keys the other way at the horizon and as with both at its end passes.
    late = _with_seed(base, "ablation-d-only", series, 0)
    row = next(r for r in late["ablation-d-only"].rows if r.row.subgoals == series)
    two = replace(row.summaries[0], episodes=2, d=(((0.25, 1), (0.5, 1)), ((0.5, 1), (0.25, 1))))
    late_rows = tuple(
        replace(r, summaries=(two, *r.summaries[1:])) if r is row else r
        for r in late["ablation-d-only"].rows
    )
    late = {**late, "ablation-d-only": replace(late["ablation-d-only"], rows=late_rows)}
    assert row.horizon == 1 and _c10(late).holds
    text = _c10(base).ours
    assert "c-only (similar: yes, delayed: yes)" in text and "d smaller for the same key" in text
