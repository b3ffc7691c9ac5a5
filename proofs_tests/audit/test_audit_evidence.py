"""The audit's evidence (``subgoal_rl/audit/evidence.py``): what the full-graph trials measured
(:class:`FullTrials`), each seed's evidence, and the report that :func:`assemble` builds from a
plan's outcomes, all on outcomes built by hand (no trial runs).

The constructed task has three parallel subgoals a, b and c, three seeds and a horizon of 10
episodes; its tables (below) give every number the report reads, so each field is checked
against a value worked out by hand or against the rule's functions applied to seed evidence
built from the tables (not by the module under test).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from subgoal_rl.audit import evidence, rule
from subgoal_rl.audit.evidence import MAX_RESAMPLES, FullTrials, assemble, check_arguments
from subgoal_rl.audit.plan import AuditPlan, leave_one_out, plan_audit
from subgoal_rl.audit.report import AuditReport
from subgoal_rl.audit.rule import SeedEvidence, Thresholds
from subgoal_rl.audit.trials import ArrayOutcome, TrialRequest
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.trials.bootstrap import BOOTSTRAP_RESAMPLES
from subgoal_rl.trials.jobs import Summary, encode_runs

H = 10
"""The horizon of the constructed task."""
NAMES = ("a", "b", "c")
GRAPH = "a -> F; b -> F; c -> F"
SEEDS = 3

# d_i at the horizon, per seed (rows) and subgoal (columns): a decays, b and c stay large;
# every value is a binary fraction, so the quartiles below are exact.
FINALS = np.array(
    [
        [2.0**-20, 0.25, 0.125],
        [2.0**-18, 0.5, 0.0625],
        [2.0**-16, 0.75, 0.03125],
    ]
)
AFTER = 0.77
"""d in the rows after the horizon (a full trial may return more): never read."""
ARRIVAL_WITH = (4, 5, 6)
OPTIMAL_WITH = (6, 7, 8)
# Without a subgoal (per seed): a's removal brings the optimal path 3 episodes sooner, b's
# delays it (never within the horizon for seed 0, so 11 - 6 = 5), c's changes nothing.
OPTIMAL_WITHOUT = {"a": (3, 4, 5), "b": (None, 10, 11), "c": (6, 7, 8)}
ARRIVAL_WITHOUT = {"a": (2, 3, 4), "b": (9, 8, 9), "c": (5, 6, 7)}
ARRIVAL_NONE = (7, 8, 9)
OPTIMAL_NONE = (8, 9, None)
FINAL_LENGTH = 12
"""The greedy walk on Q_A after each full trial; a shortest path has SHORTEST steps."""
SHORTEST = 11


def _walks(seed: int) -> tuple[int | None, ...]:
    """The walk through a, b and c after the full trial of ``seed`` (b's fails for seed 1)."""
    return (15 + seed, None if seed == 1 else FINAL_LENGTH, FINAL_LENGTH)


def _counts(seed: int) -> np.ndarray:
    """The control's (redundant, harmful) verdicts on a, b and c (c never judged)."""
    return np.array([[1, 3 + seed], [3, 1], [0, 0]], dtype=np.int64)


@dataclass(frozen=True)
class Outcome:
    """A trial outcome with every optional measurement the evidence reads."""

    first_arrival: int | None
    first_optimal: int | None
    d: np.ndarray
    verdicts: np.ndarray | None = None
    walks: tuple[int | None, ...] | None = None
    final_length: int | None = None
    optimal_length: int | None = None

    def history(self, kind: str) -> np.ndarray:
        assert kind == "d"
        return self.d


def _full(seed: int, *, counts: bool = True, walks: bool = True) -> Outcome:
    d = np.ones((H + 2, len(NAMES)))
    d[H - 1] = FINALS[seed]
    d[H:] = AFTER
    return Outcome(
        ARRIVAL_WITH[seed],
        OPTIMAL_WITH[seed],
        d,
        _counts(seed) if counts else None,
        _walks(seed) if walks else None,
        FINAL_LENGTH if walks else None,
        SHORTEST,
    )


def _trials(counts: bool = True, walks: bool = True) -> Any:
    """The outcome of each request of the constructed plan."""

    def outcome(request: TrialRequest) -> Outcome:
        names = SubgoalGraph.parse(request.subgoals).subgoals
        seed = request.config.seed
        if not request.until_optimal:
            return _full(seed, counts=counts, walks=walks)
        d = np.full((1, len(names)), 0.5)
        if not names:
            return Outcome(ARRIVAL_NONE[seed], OPTIMAL_NONE[seed], d)
        (gone,) = set(NAMES) - set(names)
        return Outcome(ARRIVAL_WITHOUT[gone][seed], OPTIMAL_WITHOUT[gone][seed], d)

    return outcome


def _plan(seeds: int = SEEDS) -> AuditPlan:
    return plan_audit("constructed", GRAPH, seeds, H)


def _report(**kwargs: Any) -> AuditReport:
    counts, walks = kwargs.pop("counts", True), kwargs.pop("walks", True)
    return assemble(_plan(kwargs.pop("seeds", SEEDS)), _trials(counts, walks), **kwargs)


def _evidence(i: int, seeds: int = SEEDS, counts: bool = True) -> list[SeedEvidence]:
    """Each seed's evidence on subgoal i, from the tables."""
    name = NAMES[i]
    out = []
    for s in range(seeds):
        r, h = _counts(s)[i]
        walk = _walks(s)[i]
        out.append(
            SeedEvidence(
                d=float(FINALS[s, i]),
                d_others=tuple(float(FINALS[s, k]) for k in range(3) if k != i),
                with_optimal=OPTIMAL_WITH[s],
                without_optimal=OPTIMAL_WITHOUT[name][s],
                horizon=H,
                harm_share=(h / (r + h) if r + h else None) if counts else None,
                detour=None if walk is None else walk - FINAL_LENGTH,
                excess=None if walk is None else walk - SHORTEST,
                walked=walk is not None,
            )
        )
    return out


# --- the report's numbers, worked out by hand --------------------------------------------------


def test_the_report_reads_d_at_the_horizon_and_its_statistics() -> None:
    """d_final is row H of each full trial's history (the rows after it are not read); the
    median, inclusive quartiles and extremes are those of the three seeds."""
    report = _report()
    a, b, c = report.subgoal_audits
    assert b.d_final == (0.25, 0.5, 0.75)
    assert (b.d_median, b.d_q25, b.d_q75, b.d_min, b.d_max) == (0.5, 0.375, 0.625, 0.25, 0.75)
    assert (c.d_min, c.d_max, c.d_median) == (0.03125, 0.125, 0.0625)
    assert a.d_final == (2.0**-20, 2.0**-18, 2.0**-16)
    for k, sub in enumerate(report.subgoal_audits):
        expected = np.ones((SEEDS, H))
        expected[:, -1] = FINALS[:, k]
        assert np.array_equal(sub.history(), expected)


def test_the_relative_log10_is_against_the_largest_other_d() -> None:
    """log10 d_i minus log10 of the largest d_j of the other subgoals, per seed."""
    a, _, c = _report().subgoal_audits
    assert a.relative_log10 == pytest.approx(
        [math.log10(FINALS[s, 0]) - math.log10(FINALS[s, 1]) for s in range(SEEDS)], abs=1e-12
    )
    assert c.relative_log10 == pytest.approx(
        [math.log10(FINALS[s, 2] / FINALS[s, 1]) for s in range(SEEDS)], abs=1e-12
    )


def test_the_report_reads_the_leave_one_out_and_no_subgoal_trials() -> None:
    """Per subgoal: its leave-one-out graph, the episodes without it and the effect (without
    minus with, "never" counting as H + 1); per report: the trials with and without any
    subgoal."""
    report = _report()
    a, b, c = report.subgoal_audits
    graph = SubgoalGraph.parse(GRAPH)
    for sub in report.subgoal_audits:
        assert sub.without == leave_one_out(graph, sub.name).to_text()
        assert sub.optimal_without == OPTIMAL_WITHOUT[sub.name]
        assert sub.arrival_without == ARRIVAL_WITHOUT[sub.name]
    assert a.effect == (-3, -3, -3) and a.effect_median == -3.0
    assert b.effect == (H + 1 - 6, 3, 3) and b.effect_median == 3.0
    assert c.effect == (0, 0, 0)
    assert (a.effect_low, a.effect_high) == (-3.0, -3.0)
    assert report.arrival_with == ARRIVAL_WITH and report.optimal_with == OPTIMAL_WITH
    assert report.arrival_none == ARRIVAL_NONE and report.optimal_none == OPTIMAL_NONE
    assert (report.world, report.subgoals, report.seeds, report.horizon) == (
        "constructed",
        GRAPH,
        (0, 1, 2),
        H,
    )
    assert report.config == _plan().config


def test_the_report_reads_the_counts_the_shares_and_the_detours() -> None:
    """judged = R + H per seed, the harm share H / (R + H) (None: never judged), the detour =
    the walk through the subgoal minus the greedy walk (None: the walk failed)."""
    a, b, c = _report().subgoal_audits
    assert a.judged == (4, 5, 6) and b.judged == (4, 4, 4) and c.judged == (0, 0, 0)
    assert a.harm_share == (3 / 4, 4 / 5, 5 / 6)
    assert b.harm_share == (0.25, 0.25, 0.25)
    assert c.harm_share == (None, None, None)
    assert a.detour == (3, 4, 5) and b.detour == (0, None, 0) and c.detour == (0, 0, 0)
    assert a.decayed == (True,) * SEEDS and b.decayed == c.decayed == (False,) * SEEDS


def test_without_counts_or_walks_the_report_keeps_none() -> None:
    """Trials that kept no verdict counts give no judged counts or shares (and no share vote);
    trials that measured no walks give no detours."""
    report = _report(counts=False, walks=False)
    for sub in report.subgoal_audits:
        assert (sub.judged, sub.harm_share, sub.detour) == ((), (), ())
        assert sub.votes.share is None and sub.votes.detour is None
    assert _report().subgoal_audits[1].votes.share == "clear"


def test_a_single_seed_and_a_single_subgoal() -> None:
    """One seed: the quartiles are its d; two seeds: the inclusive quartiles of two values;
    one subgoal: no relative log10."""
    (_, two, _) = _report(seeds=2).subgoal_audits
    assert (two.d_q25, two.d_median, two.d_q75) == (0.3125, 0.375, 0.4375)
    report = _report(seeds=1)
    for k, sub in enumerate(report.subgoal_audits):
        d = float(FINALS[0, k])
        assert (sub.d_median, sub.d_q25, sub.d_q75, sub.d_min, sub.d_max) == (d,) * 5
        assert sub.without == leave_one_out(SubgoalGraph.parse(GRAPH), sub.name).to_text()
    plan = plan_audit("constructed", "a -> F", 2, 3)

    def one(request: TrialRequest) -> ArrayOutcome:
        return ArrayOutcome(1, 2, np.full((3, 1), 0.5))

    (alone,) = assemble(plan, one).subgoal_audits
    assert alone.relative_log10 is None
    assert alone.d_final == (0.5, 0.5)


# --- the report against the rule applied to the tables' evidence ------------------------------


@pytest.mark.parametrize(
    "kind, counts",
    # share without counts is refused: test_the_share_evidence_needs_the_counts_of_every_...
    [("combined", True), ("combined", False), ("d", True), ("d", False), ("share", True)],
)
def test_each_subgoal_is_judged_by_the_rule_on_its_seed_evidence(kind: str, counts: bool) -> None:
    """labels, votes (with the rivals and the others' walks), agreement, d_finding and the
    bootstrap intervals are the rule's functions on the seed evidence of the tables, with the
    bootstrap seed and resamples given; the combined rule's own finding (over the seeds) is the
    agreement's."""
    thresholds = Thresholds(evidence=kind)  # type: ignore[arg-type]
    report = _report(thresholds=thresholds, bootstrap_seed=3, resamples=40, counts=counts)
    graph = [_evidence(i, counts=counts) for i in range(3)]
    for i, sub in enumerate(report.subgoal_audits):
        seeds = graph[i]
        siblings = {
            "counted": counts,
            "rivals": evidence.rivals(graph, i),
            "others_on_shortest": evidence.others_on_shortest(graph, i),
        }
        labels = tuple(rule.seed_finding(e, thresholds) for e in seeds)
        assert sub.labels == labels
        assert sub.votes == rule.votes(seeds, thresholds, **siblings)  # type: ignore[arg-type]
        finding = (
            rule.combined_finding(seeds, thresholds, **siblings)  # type: ignore[arg-type]
            if kind == "combined"
            else None
        )
        assert sub.agreement == rule.agreement(labels, seed=3, resamples=40, finding=finding)
        paper = Thresholds(evidence="d")
        assert sub.d_finding == rule.combine([rule.seed_finding(e, paper) for e in seeds])
        logs = [rule.log10_d(e.d) for e in seeds]
        assert (sub.log10_median_low, sub.log10_median_high) == rule.bootstrap_median(
            logs, seed=3, resamples=40
        )
        effects = [float(rule.effect(e)) for e in seeds]
        assert (sub.effect_low, sub.effect_high) == rule.bootstrap_median(
            effects, seed=3, resamples=40
        )
    assert report.thresholds == thresholds
    assert (report.bootstrap_seed, report.resamples) == (3, 40)


FASTER = 5
"""Seeds of the task below: removing its subgoal brings the optimal path 1 episode sooner."""


def _faster_without(request: TrialRequest) -> ArrayOutcome:
    """Subgoal s never decays and no walk is measured; without it learning is 1 episode
    faster in every seed: no seed alone says harmful, the sign test over 5 seeds does."""
    optimal = 5 if request.until_optimal else 6
    return ArrayOutcome(optimal, optimal, np.full((H, 1), 0.5))


@pytest.mark.parametrize(
    "kind, finding", [("combined", "harmful"), ("d", "redundant-but-harmless")]
)
def test_the_combined_rule_judges_over_the_seeds_and_the_others_by_seed(
    kind: str, finding: str
) -> None:
    """The combined rule's finding is its rule over all the seeds (here the sign test on the
    effects, rule 1), not the majority of the seeds' own findings; the paper's rule combines
    the seeds' findings (docs/audit.md)."""
    plan = plan_audit("constructed", "s -> F", FASTER, H)
    thresholds = Thresholds(evidence=kind)  # type: ignore[arg-type]
    (sub,) = assemble(plan, _faster_without, thresholds=thresholds).subgoal_audits
    assert sub.labels == ("redundant-but-harmless",) * FASTER
    assert sub.finding == finding
    assert sub.votes.effect == "harm"
    assert sub.d_finding == "redundant-but-harmless"


def test_the_defaults_of_assemble() -> None:
    """Default thresholds Thresholds() (checked), bootstrap seed 0, BOOTSTRAP_RESAMPLES
    resamples (2000), no provenance ({})."""
    report = _report()
    assert report.thresholds == Thresholds()
    assert (report.bootstrap_seed, report.resamples) == (0, BOOTSTRAP_RESAMPLES)
    assert BOOTSTRAP_RESAMPLES == 2000
    assert report.provenance == {}
    assert report == _report(thresholds=Thresholds(), bootstrap_seed=0, resamples=2000)
    given = {"engine": "reference", "command": "constructed"}
    assert _report(provenance=given).provenance == given


# --- the checks ----------------------------------------------------------------------------------


def test_the_arguments_are_checked_at_the_ends_of_their_domains() -> None:
    """thresholds None or a Thresholds; the bootstrap seed an integer >= 0 (numpy integers
    too, bools not); resamples an integer 1..1000000."""
    for thresholds in (None, Thresholds(), Thresholds(evidence="share")):
        check_arguments(thresholds, 0, 1)
    for seed in (0, 1, 2**64, np.int64(7), np.uint8(0)):
        check_arguments(None, seed, 2000)
    for resamples in (1, 2, 1_000_000, np.int32(5)):
        check_arguments(None, 0, resamples)
    assert MAX_RESAMPLES == 1_000_000
    refused = [
        ({"x": 1}, 0, 1, "thresholds must be a Thresholds"),
        (None, -1, 1, "bootstrap_seed must be an integer >= 0, got -1"),
        (None, True, 1, "bootstrap_seed"),
        (None, False, 1, "bootstrap_seed"),
        (None, 1.0, 1, "bootstrap_seed"),
        (None, np.int64(-1), 1, "bootstrap_seed"),
        (None, 0, 0, r"resamples must be an integer 1\.\.1000000, got 0"),
        (None, 0, 1_000_001, "resamples"),
        (None, 0, -1, "resamples"),
        (None, 0, True, "resamples"),
        (None, 0, 2.0, "resamples"),
    ]
    for thresholds, seed, resamples, message in refused:
        with pytest.raises(ParameterError, match=message):
            check_arguments(thresholds, seed, resamples)


def test_assemble_checks_its_arguments_and_thresholds() -> None:
    """assemble refuses a bad bootstrap seed, bad resamples and thresholds outside their
    domains (Thresholds.checked)."""
    with pytest.raises(ParameterError, match="bootstrap_seed"):
        _report(bootstrap_seed=-1)
    with pytest.raises(ParameterError, match="resamples"):
        _report(resamples=0)
    with pytest.raises(ParameterError, match="gap"):
        _report(thresholds=Thresholds(gap=0.5))


def test_the_share_evidence_needs_the_counts_of_every_full_trial() -> None:
    """evidence="share" with trials that kept no counts is refused; with counts it runs, and
    the other evidences run without them."""
    share = Thresholds(evidence="share")
    with pytest.raises(ParameterError, match="verdict counts"):
        _report(thresholds=share, counts=False)
    assert _report(thresholds=share).subgoal_audits[0].finding == "harmful"
    for kind in ("combined", "d"):
        _report(thresholds=Thresholds(evidence=kind), counts=False)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "shape",
    [(H - 1, 3), (H, 2), (H, 4), (H,), (H, 3, 1), (0, 3)],
)
def test_a_d_history_of_another_shape_is_refused(shape: tuple[int, ...]) -> None:
    """A full trial's d history has at least H rows of n columns (two dimensions)."""
    bad = Outcome(1, 1, np.ones(shape))
    with pytest.raises(ParameterError, match=r"d history of shape \(10, 3\)"):
        FullTrials.of([bad], H, 3)


def test_a_d_history_of_exactly_the_horizon_is_read() -> None:
    d = np.arange(2.0 * H).reshape(H, 2)
    full = FullTrials.of([Outcome(1, 1, d)], H, 2)
    assert np.array_equal(full.finals, [[2.0 * H - 2, 2.0 * H - 1]])
    assert np.array_equal(full.histories[0], d)


@pytest.mark.parametrize(
    "tally",
    [
        np.ones((3, 3), dtype=np.int64),
        np.ones((2, 2), dtype=np.int64),
        np.ones(6, dtype=np.int64),
        np.ones((3, 2)),
        np.array([[0, 0], [1, -1], [2, 2]]),
        np.array([[True, False]] * 3),
    ],
)
def test_verdict_counts_of_another_shape_type_or_sign_are_refused(tally: np.ndarray) -> None:
    """A full trial's verdicts: n pairs of integers >= 0."""
    bad = Outcome(1, 1, np.ones((H, 3)), tally)
    with pytest.raises(ParameterError, match="3 pairs of counts >= 0"):
        FullTrials.of([bad], H, 3)


def test_verdict_counts_are_kept_as_int64_and_only_when_every_trial_has_them() -> None:
    """Counts of any integer type (zeros included) are kept as int64; an empty tally (a
    Summary of a trial that kept none) or a trial without counts leaves the counts out."""
    d = np.ones((H, 2))
    tally = np.array([[0, 0], [2, 1]], dtype=np.uint16)
    full = FullTrials.of([Outcome(1, 1, d, tally), Outcome(1, 1, d, tally.astype(np.int8))], H, 2)
    assert full.counts is not None
    for kept in full.counts:
        assert kept.dtype == np.int64 and kept.tolist() == [[0, 0], [2, 1]]
    for missing in (None, np.zeros((0, 2), dtype=np.int64), ()):
        other = Outcome(1, 1, d, missing)  # type: ignore[arg-type]
        assert FullTrials.of([Outcome(1, 1, d, tally), other], H, 2).counts is None
        assert FullTrials.of([other], H, 2).counts is None


def _summary(walks: tuple[int | None, ...], lengths: Sequence[int | None]) -> Summary:
    """A runner Summary of a 2-subgoal trial of H episodes (greedy lengths, no final)."""
    d = tuple(encode_runs([0.5] * H) for _ in range(2))
    return Summary(
        first_arrival=1,
        first_optimal=2,
        optimal_length=SHORTEST,
        steps=100,
        episodes=H,
        lengths=encode_runs(list(lengths)),
        c=d,
        d=d,
        path=(),
        verdicts=(),
        walks=walks,
    )


def test_a_summarys_detours_are_against_its_last_greedy_length() -> None:
    """A runner Summary has no final_length: the greedy walk is its last greedy rollout; its
    empty walks and verdicts (not measured) leave out the walks, excesses and counts."""
    lengths = [None, 20, 14] + [13] * (H - 4) + [FINAL_LENGTH]  # the last one counts
    full = FullTrials.of([_summary((15, None), lengths)], H, 2)
    assert full.walks == ((3, None),)
    assert full.excess == ((4, None),)
    assert full.counts is None
    bare = FullTrials.of([_summary((), lengths)], H, 2)
    assert (bare.walks, bare.excess, bare.counts) == (None, None, None)
    failed = FullTrials.of([_summary((15, 16), [*lengths[:-1], None])], H, 2)
    assert failed.walks == ((None, None),)
    assert failed.excess == ((4, 5),)


def test_walks_are_kept_only_when_every_trial_measured_them() -> None:
    d = np.ones((H, 2))
    measured = Outcome(1, 1, d, walks=(13, 12), final_length=12, optimal_length=SHORTEST)
    unmeasured = Outcome(1, 1, d, optimal_length=SHORTEST)
    full = FullTrials.of([measured, measured], H, 2)
    assert full.walks == ((1, 0), (1, 0)) and full.excess == ((2, 1), (2, 1))
    for trials in ([measured, unmeasured], [unmeasured, measured]):
        assert FullTrials.of(trials, H, 2).walks is None
        assert FullTrials.of(trials, H, 2).excess is None
    no_shortest = Outcome(1, 1, d, walks=(13, 12), final_length=12)
    full = FullTrials.of([measured, no_shortest], H, 2)
    assert full.walks == ((1, 0), (1, 0)) and full.excess is None


def test_walks_of_another_length_are_refused() -> None:
    """One walk per subgoal, for the detours and for the excesses."""
    d = np.ones((H, 2))
    for walks in ((13,), (13, 12, 11)):
        message = f"walks must be 2 lengths, got {len(walks)}"
        for shortest in (SHORTEST, None):  # None: no excess (the adapter's outcomes)
            bad = Outcome(1, 1, d, walks=walks, final_length=12, optimal_length=shortest)
            with pytest.raises(ParameterError, match=message):
                FullTrials.of([bad], H, 2)
            with pytest.raises(ParameterError, match=message):
                evidence._detours(bad, 2)
        measured = Outcome(1, 1, d, walks=walks, optimal_length=SHORTEST)
        with pytest.raises(ParameterError, match=message):
            evidence._excesses(measured, 2)
    empty = Outcome(1, 1, d, walks=(), final_length=12, optimal_length=SHORTEST)
    assert FullTrials.of([empty], H, 2).walks is None  # no walks: not measured
    assert evidence._excesses(empty, 2) is None


def test_each_seeds_evidence_on_a_subgoal() -> None:
    """_seed_evidence: d_i and the other subgoals' d (in order, without d_i), the optimal
    episodes with and without, the horizon, the harm share, the detour, the excess and whether
    the walk reached the end."""
    full = FullTrials.of([_full(s) for s in range(SEEDS)], H, 3)
    for i, name in enumerate(NAMES):
        without = [_trials()(r) for r in _plan().without[i]]
        assert evidence._seed_evidence(i, without, full) == _evidence(i)
        assert OPTIMAL_WITHOUT[name] == tuple(w.first_optimal for w in without)
    nothing = FullTrials.of([_full(s, counts=False, walks=False) for s in range(SEEDS)], H, 3)
    without = [_trials()(r) for r in _plan().without[0]]
    for e in evidence._seed_evidence(0, without, nothing):
        assert (e.harm_share, e.detour, e.excess, e.walked) == (None, None, None, None)


def test_full_trials_is_frozen() -> None:
    full = FullTrials.of([_full(0)], H, 3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        full.horizon = 1  # type: ignore[misc]


def test_the_excess_vote_reads_the_other_subgoals_walks() -> None:
    """assemble passes each subgoal the others' walks (evidence.others_on_shortest): with a
    shortest path of 12 steps, a's and b's walks (12) are on one and c's (15 to 17) is not;
    c's removal changes no seed's optimal episode, so its excess vote says harm and c is
    harmful. With the table's own walks (a's the long one, b's and c's 12 against 11) no
    other subgoal is on a shortest path and c is not harmful."""
    base = _trials()

    def outcome(request: TrialRequest) -> Any:
        o = base(request)
        if request.until_optimal:
            return o
        seed = request.config.seed
        walks = (FINAL_LENGTH, None if seed == 1 else FINAL_LENGTH, 15 + seed)
        return dataclasses.replace(o, walks=walks, optimal_length=FINAL_LENGTH)

    moved = assemble(_plan(), outcome)
    assert [s.votes.excess for s in moved.subgoal_audits] == [None, None, "harm"]
    assert moved.subgoal("c").finding == "harmful"
    plain = _report()
    assert [s.votes.excess for s in plain.subgoal_audits] == [None, None, None]
    assert plain.subgoal("c").finding != "harmful"


def test_a_report_without_any_optimal_trial_is_not_confident_and_says_why() -> None:
    """docs/audit.md, "Confidence": when no trial of any seed, with the subgoal or without
    it, found an optimal path, every finding is not confident, binned ``no optimal path`` by
    the benchmark, and the table says so; one optimal trial anywhere clears it."""
    from subgoal_rl.audit import bench, render

    trials = _trials()

    def never(request: TrialRequest) -> Outcome:
        return dataclasses.replace(trials(request), first_optimal=None)

    plain = _report().subgoal_audits
    assert not any(s.votes.no_optimal_path for s in plain)
    for audit in assemble(_plan(SEEDS), never).subgoal_audits:
        assert audit.votes.no_optimal_path and not audit.confident
        assert bench.confidence_bin(audit) == "no optimal path"
        assert "no trial found an optimal path" in render._doubt(audit)
    c = plain[2]  # c: unanimous seeds, the votes agree
    assert c.confident and bench.confidence_bin(c) == "confident" and render._doubt(c) == ""
    flagged = dataclasses.replace(c, votes=dataclasses.replace(c.votes, no_optimal_path=True))
    assert not flagged.confident and bench.confidence_bin(flagged) == "no optimal path"
    assert render._doubt(flagged) == (
        "  (not confident: no trial found an optimal path, so removing it showed nothing)"
    )


def test_the_benchmark_scores_whether_some_trial_found_an_optimal_path() -> None:
    """bench.score: ``optimal_found`` says whether some seed's full-graph trial or trial
    without the subgoal found an optimal path (``rule.no_optimal_path`` negated), per subgoal,
    whatever the avoid vote says; found_table leaves out exactly the findings without one."""
    from subgoal_rl.audit import bench
    from subgoal_rl.audit.truth import NamedTruth

    trials = _trials()

    def never(request: TrialRequest) -> Outcome:
        return dataclasses.replace(trials(request), first_optimal=None)

    def audited(report: AuditReport) -> bench.Audited:
        truth = {a.name: NamedTruth(a.name == "c") for a in report.subgoal_audits}
        reports = dict.fromkeys(("combined", "d", "share"), report)
        return bench.Audited("t", bench.PAPER, "w", report.subgoals, H, truth, reports)

    none_optimal = assemble(_plan(SEEDS), never)
    items = bench.score([audited(_report()), audited(none_optimal)])
    assert [s.optimal_found for s in items] == [True] * 3 + [False] * 3
    voted = dataclasses.replace(
        none_optimal,
        subgoal_audits=tuple(
            dataclasses.replace(
                a, votes=dataclasses.replace(a.votes, no_optimal_path=False, avoided="harm")
            )
            for a in none_optimal.subgoal_audits
        ),
    )
    assert [s.optimal_found for s in bench.score([audited(voted)])] == [False] * 3
    lines = bench.found_table(items)
    row = lines[2].split(" | ")
    assert row[:2] == [f"| {H}", "3"]  # the three subgoals of the never-optimal report
    kept = items[:3]
    assert row[2:4] == [r.text() for r in bench.rates(kept, "combined")]
    text = bench.markdown(items, bench.SPLITS["test-5"], "c").splitlines()
    at = text.index("### Where some trial found an optimal path")
    assert text[at + 2] == bench.FOUND_NOTE and text[at + 4 : at + 4 + len(lines)] == lines
