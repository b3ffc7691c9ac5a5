"""The subgoal audit: the audit rule branch by branch, leave-one-out graphs, the trial plan,
the report's JSON round trip, the validation rows, and the command line."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.audit import (
    FINDINGS,
    ArrayOutcome,
    AuditReport,
    Thresholds,
    TrialOutcome,
    TrialRequest,
    audit,
    default_horizon,
    grid_trials,
    leave_one_out,
    plan_audit,
)
from subgoal_rl.audit.paper_validation import (
    EXPECTATIONS,
    TABLES,
    validate,
    validation_row,
)
from subgoal_rl.audit.rule import (
    Finding,
    SeedEvidence,
    agreement,
    bootstrap_median,
    censored,
    combine,
    decayed,
    helps,
    log10_d,
    seed_finding,
)
from subgoal_rl.audit.trials import execute
from subgoal_rl.cli import main
from subgoal_rl.config import LearnConfig, default_delta
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.paper import TABLE2, TABLE5

from ..conftest import REPO, budget
from ..strategies import Dag, dags

RULE = Thresholds(evidence="d")
"""The paper's rule (d), whose properties the tests below check; the combined rule has its
own in test_audit_rule.py."""
findings = st.sampled_from(FINDINGS)


# --- the decay test -------------------------------------------------------------------------


@given(st.floats(0.0, 1.0), st.lists(st.floats(0.0, 2.0), max_size=4))
def test_d_at_or_below_the_decay_threshold_has_decayed_whatever_the_others(
    u: float, others: list[float]
) -> None:
    assert decayed(RULE.decayed * u, others, RULE)


@given(st.floats(1.0, 10.0, exclude_min=True))
def test_d_between_the_thresholds_alone_has_not_decayed(k: float) -> None:
    d = min(RULE.decayed * k, RULE.soft)
    assert d > RULE.decayed
    assert not decayed(d, [], RULE)


@given(st.floats(1.0, 10.0, exclude_min=True), st.floats(1.0, 1e3))
def test_d_between_the_thresholds_decays_when_gap_times_below_another(k: float, m: float) -> None:
    d = min(RULE.decayed * k, RULE.soft)
    assert decayed(d, [0.0, d * RULE.gap * m], RULE)


@given(st.floats(1.0, 10.0, exclude_min=True), st.floats(0.0, 1.0, exclude_max=True))
def test_d_between_the_thresholds_stays_when_the_others_are_closer(k: float, m: float) -> None:
    d = min(RULE.decayed * k, RULE.soft)
    assert not decayed(d, [d * RULE.gap * m], RULE)


@given(st.floats(1.0, 100.0, exclude_min=True))
def test_d_above_soft_never_decays_even_far_below_another(k: float) -> None:
    d = min(RULE.soft * k, 1.0)
    assert not decayed(d, [1e300], RULE)


def test_thresholds_are_checked() -> None:
    assert Thresholds(1e-4, 1e-3, 10.0).checked() == Thresholds(1e-4, 1e-3, 10.0)
    # Each message begins with the threshold it blames ("soft must lie in ...").
    with pytest.raises(ParameterError, match=r"^soft must "):
        Thresholds(1e-2, 1e-3).checked()
    with pytest.raises(ParameterError, match=r"^gap must "):
        Thresholds(gap=0.5).checked()
    with pytest.raises(ParameterError, match=r"^decayed must "):
        Thresholds(decayed=0.0).checked()


def test_log10_d_reads_a_flushed_zero_as_the_smallest_normal() -> None:
    assert log10_d(1e-3) == pytest.approx(-3.0)
    assert log10_d(0.0) == log10_d(2.2250738585072014e-308)
    assert np.isfinite(log10_d(0.0))


# --- leave-one-out effect and the per-seed finding ------------------------------------------


@given(st.integers(1, 500), st.integers(1, 500))
def test_helps_iff_the_optimal_path_comes_strictly_later_without(a: int, b: int) -> None:
    horizon = 500
    assert helps(a, b, horizon) == (b > a)
    assert helps(a, None, horizon)
    assert not helps(None, b, horizon)
    assert not helps(None, None, horizon)
    assert censored(None, horizon) == horizon + 1
    assert censored(a, horizon) == a


coefficients_at_horizon = st.one_of(
    st.sampled_from([0.0, 5e-324, RULE.decayed, RULE.soft, 1.0]), st.floats(0.0, 1.0)
)
"""d at the horizon: in [0, 1], the flushed 0.0 and the thresholds often."""
HARM_RANK = {"helpful": 0, "redundant-but-harmless": 1, "harmful": 2}
"""How strongly a seed's finding says harmful: helpful < redundant-but-harmless < harmful."""


@st.composite
def seed_evidence(draw: st.DrawFn, delays: bool | None = None) -> SeedEvidence:
    """One seed's measurements; ``delays``: whether removing the subgoal delays the optimum.

    Episodes to the optimal path lie in 1 .. horizon or are None (not found). A delay is built
    (the optimum without the subgoal strictly later, or never found), or its absence (no later
    than with it); None draws either.
    """
    horizon = draw(st.integers(1, 1000))
    episodes = st.integers(1, horizon)
    if delays is None:
        delays = draw(st.booleans())
    if delays:
        with_optimal = draw(st.integers(1, horizon))
        later = st.integers(with_optimal + 1, horizon) if with_optimal < horizon else st.nothing()
        without_optimal = draw(st.one_of(st.none(), later))
    else:
        without_optimal = draw(st.one_of(st.none(), episodes))
        with_optimal = (
            None if without_optimal is None else draw(st.integers(without_optimal, horizon))
        )
        if without_optimal is not None and draw(st.booleans()):
            with_optimal = None  # found without the subgoal, never with it
    others = draw(st.lists(coefficients_at_horizon, max_size=4))
    d = draw(coefficients_at_horizon)
    return SeedEvidence(d, tuple(others), with_optimal, without_optimal, horizon)


@given(seed_evidence(delays=True))
def test_a_subgoal_whose_removal_delays_learning_is_helpful_whatever_its_d(
    evidence: SeedEvidence,
) -> None:
    """docs/audit.md, rule 3: the leave-one-out test overrides the decay of d.

    Removing the subgoal makes the greedy path optimal strictly later (or never): helpful,
    for every d and every other d_j, a decayed d included.
    """
    assert seed_finding(evidence, RULE) == "helpful"
    assert seed_finding(replace(evidence, d=0.0), RULE) == "helpful"


@given(seed_evidence(delays=False))
def test_a_subgoal_whose_removal_costs_nothing_is_never_helpful(evidence: SeedEvidence) -> None:
    """docs/audit.md, rules 2-3: without a delay the finding rests on d alone.

    Paper, Section 3.2: "d_i remains large if its corresponding subgoal is not harmful while
    d_i associated with a harmful subgoal decreases to zero": d at or below the absolute
    threshold (1e-3) is harmful whatever the other subgoals, d above the soft one (1e-2) never,
    and d = 1 (never reduced) is redundant-but-harmless.
    """
    finding = seed_finding(evidence, RULE)
    assert finding != "helpful"
    if evidence.d <= RULE.decayed:
        assert finding == "harmful"
    if evidence.d > RULE.soft:
        assert finding == "redundant-but-harmless"
    assert seed_finding(replace(evidence, d=1.0), RULE) == "redundant-but-harmless"


@given(seed_evidence(), st.floats(0.0, 1.0), coefficients_at_horizon)
def test_the_seed_finding_is_monotone_in_d_and_in_the_other_subgoals(
    evidence: SeedEvidence, shrink: float, other: float
) -> None:
    """docs/audit.md, rule 1: a smaller d_i, or one more other subgoal, never says less harm.

    Paper, Section 3.2: the harmful subgoal is the one whose d_i decreases (to zero) while the
    others' remain large. Lowering d_i, or adding a subgoal (which can only raise the largest
    other d_j), moves the finding from redundant-but-harmless to harmful or keeps it, never
    back; helpful stays helpful.
    """
    before = HARM_RANK[seed_finding(evidence, RULE)]
    lower = replace(evidence, d=evidence.d * shrink)
    assert HARM_RANK[seed_finding(lower, RULE)] >= before
    more = replace(evidence, d_others=(*evidence.d_others, other))
    assert HARM_RANK[seed_finding(more, RULE)] >= before


# --- the finding over seeds -----------------------------------------------------------------


seed_labels = st.lists(findings, min_size=1, max_size=15)
"""One finding per seed."""
NOT_HARMFUL: tuple[Finding, ...] = ("helpful", "redundant-but-harmless")


@st.composite
def majorities(draw: st.DrawFn) -> tuple[Finding, list[Finding]]:
    """A finding and seeds' labels, in random order, more than half of which are that finding."""
    winner = draw(findings)
    rest = draw(st.lists(findings, max_size=7))
    extra = draw(st.integers(1, 4))
    return winner, draw(st.permutations([winner] * (len(rest) + extra) + rest))


@st.composite
def harmful_minorities(draw: st.DrawFn) -> list[Finding]:
    """Seeds' labels, in random order, at most half of which are harmful (exactly half too)."""
    others = draw(st.lists(st.sampled_from(NOT_HARMFUL), min_size=1, max_size=8))
    harmful = draw(st.integers(0, len(others)))
    return draw(st.permutations(["harmful"] * harmful + others))


@given(seed_labels, st.data())
def test_combine_ignores_the_order_of_the_seeds(labels: list[Finding], data: st.DataObject) -> None:
    """docs/audit.md, the finding over seeds: seeds are exchangeable (any run can be repeated
    alone), so any permutation of their labels gives the same finding."""
    assert combine(data.draw(st.permutations(labels))) == combine(labels)


@given(findings, st.integers(1, 15))
def test_unanimous_seeds_give_their_finding(finding: Finding, n: int) -> None:
    """docs/audit.md: when every seed says the same, so does the audit."""
    assert combine([finding] * n) == finding


@given(majorities())
def test_a_strict_majority_of_seeds_decides(case: tuple[Finding, list[Finding]]) -> None:
    """docs/audit.md: more than half of the seeds saying harmful makes it harmful; a strict
    majority of helpful (or of redundant-but-harmless) seeds wins too, since it outnumbers
    the other two findings together."""
    winner, labels = case
    assert combine(labels) == winner


@given(harmful_minorities())
def test_harmful_needs_a_strict_majority_and_otherwise_does_not_sway(
    labels: list[Finding],
) -> None:
    """docs/audit.md: at most half harmful (a tie included) is not harmful, and the harmful
    seeds then do not decide between helpful and redundant-but-harmless: dropping them changes
    nothing."""
    finding = combine(labels)
    assert finding != "harmful"
    assert finding == combine([v for v in labels if v != "harmful"])


@given(seed_labels, st.data())
def test_a_seed_that_joins_the_finding_keeps_it(labels: list[Finding], data: st.DataObject) -> None:
    """docs/audit.md: the combination is monotone: changing one seed's label to the finding
    over seeds, or repeating every seed k times, leaves that finding unchanged."""
    finding = combine(labels)
    k = data.draw(st.integers(0, len(labels) - 1))
    assert combine([*labels[:k], finding, *labels[k + 1 :]]) == finding
    assert combine(labels * data.draw(st.integers(2, 4))) == finding


def test_combine_ties() -> None:
    assert combine(["harmful", "helpful"]) == "helpful"
    assert combine(["harmful", "redundant-but-harmless"]) == "redundant-but-harmless"
    assert combine(["helpful", "redundant-but-harmless"]) == "redundant-but-harmless"
    assert combine(["harmful", "harmful", "helpful"]) == "harmful"
    with pytest.raises(ParameterError):
        combine([])


@budget(0.5)
@given(st.lists(findings, min_size=1, max_size=12), st.integers(0, 2**32), st.data())
def test_agreement_counts_and_intervals(
    labels: list[Finding], seed: int, data: st.DataObject
) -> None:
    """docs/audit.md, Confidence: the counts of the agreement and their bootstrap intervals.

    The finding is combine's; ``agree`` seeds share it and at least as many give the same
    answer to "harmful or not", which is at least half of them (the harmful answer needs a
    strict majority); the counts do not depend on the order of the seeds; each interval holds
    its fraction; the same bootstrap seed gives the same agreement.
    """
    a = agreement(labels, seed=seed, resamples=300)
    assert a.finding == combine(labels)
    assert a.agree == labels.count(a.finding)
    assert a.seeds == len(labels)
    assert a.agree <= a.harm_agree <= a.seeds
    assert 2 * a.harm_agree >= a.seeds
    if a.finding == "harmful":
        assert a.harm_agree == a.agree
    shuffled = agreement(data.draw(st.permutations(labels)), seed=seed, resamples=300)
    counts = (a.finding, a.agree, a.seeds, a.harm_agree)
    assert (shuffled.finding, shuffled.agree, shuffled.seeds, shuffled.harm_agree) == counts
    assert 0.0 <= a.low <= a.fraction <= a.high <= 1.0
    assert 0.0 <= a.harm_low <= a.harm_agree / a.seeds <= a.harm_high <= 1.0
    assert 0.0 <= a.stability <= 1.0
    assert agreement(labels, seed=seed, resamples=300) == a


@given(findings, st.integers(1, 12))
def test_unanimous_seeds_give_a_degenerate_interval_and_full_stability(
    finding: Finding, n: int
) -> None:
    a = agreement([finding] * n, resamples=200)
    assert (a.finding, a.agree, a.low, a.high, a.stability) == (finding, n, 1.0, 1.0, 1.0)
    assert a.confident and a.harm_confident


def test_a_split_finding_is_not_confident() -> None:
    a = agreement(["helpful"] * 5 + ["redundant-but-harmless"] * 5)
    assert a.finding == "redundant-but-harmless"
    assert not a.confident
    assert a.harm_agree == 10 and a.harm_confident


@given(st.lists(st.floats(-10, 10), min_size=1, max_size=20))
def test_bootstrap_median_interval_brackets_the_sample_range(values: list[float]) -> None:
    low, high = bootstrap_median(values, resamples=200)
    assert min(values) <= low <= high <= max(values)


# --- leave-one-out graphs -------------------------------------------------------------------


def _reach(graph: SubgoalGraph) -> set[tuple[str, str]]:
    g = graph.digraph
    return {(u, v) for u in g.nodes for v in nx.descendants(g, u)}


@given(dags(min_n=1, max_n=6), st.data())
def test_leave_one_out_keeps_reachability_among_the_others(dag: Dag, data: st.DataObject) -> None:
    graph = dag.graph
    name = data.draw(st.sampled_from(graph.subgoals))
    smaller = leave_one_out(graph, name)
    assert smaller.subgoals == tuple(n for n in graph.subgoals if n != name)
    kept = {(u, v) for u, v in _reach(graph) if name not in (u, v)}
    assert _reach(smaller) == kept


def test_leave_one_out_of_the_paper_structures() -> None:
    series = SubgoalGraph.parse("key1 -> key2 -> F")
    assert leave_one_out(series, "key1") == SubgoalGraph.parse("key2 -> F")
    assert leave_one_out(series, "key2") == SubgoalGraph.parse("key1 -> F")
    parallel = SubgoalGraph.parse("key1 -> F; key2 -> F")
    assert leave_one_out(parallel, "key1") == SubgoalGraph.parse("key2 -> F")
    chain = SubgoalGraph.parse("a -> b -> c -> F; a -> d -> F")
    assert leave_one_out(chain, "b") == SubgoalGraph.parse("a -> c -> F; a -> d -> F")
    assert leave_one_out(SubgoalGraph.parse("a -> F"), "a") == SubgoalGraph.parse("none")
    with pytest.raises(GraphError):
        leave_one_out(series, "key3")


# --- planning and running the trials --------------------------------------------------------


def test_plan_of_an_audit() -> None:
    plan = plan_audit("gw2", "key1 -> key2 -> F", 3, 50)
    assert plan.seeds == (0, 1, 2)
    assert [r.config.seed for r in plan.full] == [0, 1, 2]
    assert all(not r.until_optimal and r.config.episodes == 50 for r in plan.full)
    assert [plan.without[0][0].subgoals, plan.without[1][0].subgoals] == [
        "key2 -> F",
        "key1 -> F",
    ]
    for r in [*plan.without[0], *plan.without[1], *plan.none]:
        assert r.until_optimal
        assert (r.config.episodes, r.config.max_episodes) == (1, 50)
    assert len(plan.requests()) == 18  # full, 2 leave-one-out, none, 2 avoidance: 3 seeds each
    assert len(plan_audit("gw2", "key1 -> key2 -> F", 3, 50, avoid=False).requests()) == 12
    assert default_horizon("gw1") == 10_000 and default_horizon("gw2") == 1000


def test_plan_keeps_given_delta_by_name_and_defaults_otherwise() -> None:
    config = LearnConfig(delta=(0.002, 0.02))
    plan = plan_audit("gw2", "key1 -> key2 -> F", 1, 10, config)
    assert plan.full[0].config.delta == (0.002, 0.02)
    assert plan.without[0][0].config.delta == (0.02,)
    assert plan.without[1][0].config.delta == (0.002,)
    default = plan_audit("gw2", "key1 -> key2 -> F", 1, 10)
    assert default.full[0].config.delta is None
    with pytest.raises(ParameterError, match=r"^delta must have one value per subgoal"):
        plan_audit("gw2", "key1 -> key2 -> F", 1, 10, LearnConfig(delta=(0.1,)))


@pytest.mark.parametrize(
    ("seeds", "episodes", "error"),
    [(0, 10, ParameterError), ([1, 1], 10, ParameterError), ([], 10, ParameterError)],
)
def test_plan_rejects_bad_seeds(seeds: object, episodes: int, error: type[Exception]) -> None:
    with pytest.raises(error):
        plan_audit("gw2", "key1 -> F", seeds, episodes)  # type: ignore[arg-type]


def test_plan_rejects_the_empty_graph_and_a_bad_horizon() -> None:
    with pytest.raises(GraphError, match="at least one subgoal"):
        plan_audit("gw2", "none", 2, 10)
    with pytest.raises(ParameterError, match=r"^episodes must "):
        plan_audit("gw2", "key1 -> F", 2, 0)


class _Recorder:
    """A fake trials function: records the requests, answers with constant outcomes."""

    def __init__(self) -> None:
        self.calls: list[list[TrialRequest]] = []

    def __call__(self, requests: Sequence[TrialRequest]) -> list[TrialOutcome]:
        self.calls.append(list(requests))
        out: list[TrialOutcome] = []
        for r in requests:
            n = SubgoalGraph.parse(r.subgoals).n
            rows = r.config.max_episodes if r.until_optimal else r.config.episodes
            out.append(ArrayOutcome(1, 2, np.full((rows or 1, n), 0.5)))
        return out


def test_execute_runs_each_distinct_trial_once_and_reuses_full_runs() -> None:
    single = plan_audit("gw2", "key1 -> F", 2, 40, avoid=False)
    series = plan_audit("gw2", "key1 -> key2 -> F", 2, 40, avoid=False)
    recorder = _Recorder()
    lookup = execute([*single.requests(), *series.requests()], recorder)
    (ran,) = recorder.calls
    # full: key1 -> F, key1 -> key2 -> F; short: key2 -> F, none (key1 -> F is a full run)
    assert sorted((r.subgoals, r.until_optimal) for r in ran[::2]) == [
        ("key1 -> F", False),
        ("key1 -> key2 -> F", False),
        ("key2 -> F", True),
        ("none", True),
    ]
    assert len(ran) == 8
    assert lookup(series.without[1][0]) is lookup(single.full[0])
    assert lookup(single.none[1]) is lookup(series.none[1])


def test_execute_rejects_a_trials_function_returning_too_few() -> None:
    plan = plan_audit("gw2", "key1 -> F", 1, 10)
    with pytest.raises(ParameterError, match="outcomes"):
        execute(plan.requests(), lambda requests: [])


def test_until_optimal_trial_measures_what_the_full_trial_measures() -> None:
    run = grid_trials("gw2", engine="reference", workers=1)
    full = TrialRequest("key1 -> F", LearnConfig(episodes=80, seed=3), False)
    short = TrialRequest("key1 -> F", LearnConfig(episodes=1, max_episodes=80, seed=3), True)
    a, b = run([full, short])
    assert (a.first_arrival, a.first_optimal) == (b.first_arrival, b.first_optimal)
    assert a.history("d").shape == (80, 1)


# --- the whole audit on constructed outcomes ------------------------------------------------

HORIZON = 50
SEEDS = 5
BASE_OPTIMAL = 20
"""Constructed world: with every subgoal the optimal path comes at episode BASE_OPTIMAL."""


def _constructed(requests: Sequence[TrialRequest]) -> list[TrialOutcome]:
    """Trials of a fictitious task with subgoals h (harmful), g (helpful) and r (redundant).

    d at the horizon: h decays to 1e-5, g and r stay at 0.3. Episodes to the optimal path:
    removing h speeds learning up by 5, removing g delays it by 10 (never, for seed 0),
    removing r changes nothing.
    """
    finals = {"h": 1e-5, "g": 0.3, "r": 0.3}
    out: list[TrialOutcome] = []
    for req in requests:
        names = SubgoalGraph.parse(req.subgoals).subgoals
        seed = req.config.seed
        optimal: int | None = BASE_OPTIMAL + seed
        if "h" not in names:
            optimal = BASE_OPTIMAL + seed - 5
        if "g" not in names:
            optimal = None if seed == 0 else BASE_OPTIMAL + seed + 10
        rows = 1 if req.until_optimal else req.config.episodes
        d = np.ones((rows, len(names)))
        d[-1] = [finals[n] for n in names]
        out.append(ArrayOutcome(None if optimal is None else optimal - 1, optimal, d))
    return out


def _constructed_report() -> AuditReport:
    return audit("constructed", "h -> F; g -> F; r -> F", SEEDS, HORIZON, trials=_constructed)


def test_audit_gives_each_branch_of_the_rule_on_constructed_outcomes() -> None:
    report = _constructed_report()
    assert report.findings() == {"h": "harmful", "g": "helpful", "r": "redundant-but-harmless"}
    for s in report.subgoal_audits:
        assert s.agreement.agree == SEEDS and s.agreement.confident
    h, g, r = report.subgoal_audits
    assert h.decayed == (True,) * SEEDS and g.decayed == (False,) * SEEDS
    assert h.effect == (-5,) * SEEDS
    assert g.effect == (HORIZON + 1 - BASE_OPTIMAL, *([10] * (SEEDS - 1)))
    assert r.effect == (0,) * SEEDS
    assert g.optimal_without[0] is None
    assert h.d_median == 1e-5 and h.d_min == h.d_max == 1e-5
    assert h.history().shape == (SEEDS, HORIZON)
    assert h.relative_log10 == (pytest.approx(log10_d(1e-5) - log10_d(0.3)),) * SEEDS
    assert report.optimal_with == tuple(BASE_OPTIMAL + s for s in range(SEEDS))


def test_audit_json_round_trip_is_exact() -> None:
    report = _constructed_report()
    text = json.dumps(report.to_json(), allow_nan=False)
    back = AuditReport.from_json(json.loads(text))
    assert back == report
    assert back.to_json() == report.to_json()
    assert json.loads(text)["subgoal_audits"][0]["finding"] == "harmful"


def test_audit_rejects_a_trial_with_a_short_d_history() -> None:
    def short(requests: Sequence[TrialRequest]) -> list[TrialOutcome]:
        return [ArrayOutcome(1, 1, np.ones((3, 1))) for _ in requests]

    with pytest.raises(ParameterError, match="d history"):
        audit("constructed", "a -> F", 2, 10, trials=short)


def test_audit_checks_subgoals_against_the_map_before_running() -> None:
    with pytest.raises(GraphError, match="key3"):
        audit("gw2", "key3 -> F", 1, 10, engine="reference", workers=1)


def test_array_outcome_keeps_only_d() -> None:
    outcome = ArrayOutcome(1, 2, np.ones((2, 1)))
    assert outcome.history("d").shape == (2, 1)
    with pytest.raises(ParameterError):
        outcome.history("c")


def test_audit_on_gw2_calls_the_wrong_key_harmful_and_the_correct_one_not() -> None:
    report = audit("gw2", "key1 -> key2 -> F", 3, 300, workers=1)
    assert report.subgoal("key2").finding == "harmful"
    assert report.subgoal("key1").finding != "harmful"


# --- validation against the paper -----------------------------------------------------------


def test_every_role_of_tables_2_to_5_has_an_expectation_and_the_paper_delta() -> None:
    for table in TABLES:
        for row in table.rows:
            for role, _ in row.roles:
                assert (table.name, role) in EXPECTATIONS
            if row.roles:
                assert row.delta == default_delta(SubgoalGraph.parse(row.subgoals))
    assert EXPECTATIONS[("table3", "wrong")].allowed.isdisjoint({"harmful"})
    assert EXPECTATIONS[("table2", "wrong")].allowed == {"harmful"}


def _fake_report(subgoals: str, finals: dict[str, float], slower_without: set[str]) -> AuditReport:
    def trials(requests: Sequence[TrialRequest]) -> list[TrialOutcome]:
        out: list[TrialOutcome] = []
        full_names = SubgoalGraph.parse(subgoals).subgoals
        for req in requests:
            names = SubgoalGraph.parse(req.subgoals).subgoals
            missing = set(full_names) - set(names)
            optimal = 30 if missing & slower_without else 10
            rows = 1 if req.until_optimal else req.config.episodes
            d = np.ones((rows, len(names)))
            d[-1] = [finals[n] for n in names]
            out.append(ArrayOutcome(optimal, optimal, d))
        return out

    return audit("gw2", subgoals, 3, 20, trials=trials)


def test_validation_row_matches_and_explains_a_mismatch() -> None:
    row = TABLE2.rows[3]
    assert row.subgoals == "key1 -> key2 -> F"
    good = _fake_report(row.subgoals, {"key1": 0.3, "key2": 1e-5}, {"key1"})
    rows = [validation_row(TABLE2, row, good, role, name) for role, name in row.roles]
    assert [(r.finding, r.match, r.d_only_match) for r in rows] == [
        ("helpful", True, True),
        ("harmful", True, True),
    ]
    assert rows[1].paper_decayed is True and rows[0].paper_decayed is False
    bad = _fake_report(row.subgoals, {"key1": 0.3, "key2": 0.3}, {"key1", "key2"})
    wrong = validation_row(TABLE2, row, bad, "wrong", "key2")
    assert not wrong.match and not wrong.d_only_match
    assert "harmful in 0/3 seeds" in wrong.note and "d decayed in 0/3" in wrong.note


def test_validation_row_checks_the_far_key_is_below_the_near_key() -> None:
    row = TABLE5.rows[5]
    assert dict(row.roles) == {"near": "key1", "far": "key2"}
    below = _fake_report(row.subgoals, {"key1": 0.3, "key2": 1e-3}, set())
    assert validation_row(TABLE5, row, below, "far", "key2").match
    above = _fake_report(row.subgoals, {"key1": 1e-3, "key2": 0.3}, set())
    far = validation_row(TABLE5, row, above, "far", "key2")
    assert not far.match and "not below" in far.note


def test_validate_runs_table_2_on_a_tiny_budget() -> None:
    report = validate(1, horizon=30, tables=(TABLE2,), engine="reference", workers=1)
    assert len(report.rows) == 8
    assert {r.table for r in report.rows} == {"table2"}
    for r in report.rows:
        assert r.match == (r.finding in EXPECTATIONS[(r.table, r.role)].allowed)
    assert len(report.audits["table2"]) == 5
    json.dumps(report.to_json(), allow_nan=False)


# --- the command line -----------------------------------------------------------------------


@pytest.mark.slow
def test_cli_audit_writes_json_table_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    argv = ["audit", "--world", "gw2", "--subgoals", "key1 -> key2 -> F", "--seeds", "2"]
    code = main(
        [*argv, "--episodes", "40", "--out", str(out), "--jobs", "1", "--engine", "reference"]
    )
    assert code == 0
    text = capsys.readouterr().out
    assert "key1" in text and "key2" in text and "finding" in text
    report = AuditReport.from_json(json.loads((out / "audit.json").read_text()))
    assert [s.name for s in report.subgoal_audits] == ["key1", "key2"]
    assert report.seeds == (0, 1) and report.horizon == 40
    for name in ("d_key1.png", "d_key2.png", "episodes.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "audit.txt").read_text().strip() == text.strip()
    assert not list(out.glob("*.tmp"))


@pytest.mark.slow
def test_cli_audit_validate_no_plots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "val"
    argv = ["audit", "validate", "--seeds", "1", "--episodes", "20", "--out", str(out)]
    assert main([*argv, "--jobs", "1", "--engine", "reference", "--no-plots"]) == 0
    assert "findings agree with the paper" in capsys.readouterr().out
    data = json.loads((out / "validation.json").read_text())
    assert len(data["rows"]) == 32
    assert "| table |" in (out / "validation.md").read_text()
    assert not list(out.glob("*.png"))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--world", "gw2"], "needs --subgoals"),
        (["--subgoals", "key1 -> F"], "needs --world"),
        (["--world", "gw2", "--subgoals", "key1 -> F", "--seeds", "0"], "--seeds must be >= 1"),
        (["--world", "gw2", "--subgoals", "none"], "at least one subgoal"),
        (["--world", "gw2", "--subgoals", "key1 -> F", "--jobs", "0"], "--jobs must be >= 1"),
    ],
)
def test_cli_audit_input_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    assert main(["audit", *args, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.slow
def test_a_gymnasium_adapter_trials_function_plugs_in_and_agrees_with_the_grid() -> None:
    pytest.importorskip("gymnasium")
    from subgoal_rl.gym import adapter
    from subgoal_rl.gym.envs import GridWorldEnv, key_detectors
    from subgoal_rl.worlds import load_world

    dynamics = load_world("gw2")

    def trials(requests: Sequence[TrialRequest]) -> list[TrialOutcome]:
        out: list[TrialOutcome] = []
        for r in requests:
            graph = SubgoalGraph.parse(r.subgoals)
            result = adapter.learn(
                GridWorldEnv("gw2"),
                graph,
                key_detectors(graph, dynamics),
                r.config,
                optimal_length=dynamics.optimal_length,
            )
            out.append(ArrayOutcome.of(result))
        return out

    via_gym = audit("gw2", "key1 -> key2 -> F", 2, 40, trials=trials)
    via_grid = audit("gw2", "key1 -> key2 -> F", 2, 40, engine="reference", workers=1)
    assert via_gym == via_grid
    assert all(len(s.harm_share) == 2 for s in via_grid.subgoal_audits)


@pytest.mark.slow
def test_the_gymnasium_snippet_of_docs_audit_runs_as_written() -> None:
    """docs/audit.md, "Another environment": the Python block runs and its equality holds."""
    pytest.importorskip("gymnasium")
    text = (REPO / "docs" / "audit.md").read_text("utf-8")
    section = text[text.index("## Another environment") :]
    block = section[section.index("```python\n") + len("```python\n") :]
    block = block[: block.index("```")]
    assert "assert report == grid" in block
    exec(compile(block, "docs/audit.md", "exec"), {"__name__": "docs_audit"})


def test_the_audit_table_keeps_its_columns_aligned_and_whole() -> None:
    """render.align pads every column to its widest cell: nothing is cut, columns line up."""
    from subgoal_rl.audit.render import align

    rows = [["a", "n"], ["less preferable: d below the near key's", "10/10"], ["b", "1/2"]]
    lines = align(rows, right=(False, True))
    assert lines[1].startswith("less preferable: d below the near key's  10/10")
    assert len({len(line) for line in lines}) == 1  # the right-aligned last column ends evenly
    assert [line.index("n") for line in lines[:1]] == [lines[1].index("10/10") + 4]
