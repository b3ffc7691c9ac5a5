"""The combined audit rule of the audit (``docs/audit.md``, "The combined rule").

A subgoal whose removal clearly speeds learning is harmful; more harm evidence never makes a
finding milder; the sign test; contradicting evidence disagrees; the documented defaults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from subgoal_rl.audit import rule
from subgoal_rl.audit.rule import SeedEvidence, Thresholds
from subgoal_rl.errors import ParameterError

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
        excess=draw(st.none() | st.integers(-2, 6)),
        walked=draw(st.none() | st.booleans()),
        avoided_optimal=draw(st.none() | st.booleans()),
    )


evidence_lists = st.lists(seed_evidence(), min_size=1, max_size=12)
rival_counts = st.lists(st.integers(0, 12), max_size=2)
contexts = st.one_of(
    st.tuples(rival_counts, st.sampled_from([None, False])),
    st.just(([], True)),
)
"""What the other subgoals of a graph say, as :func:`evidence.rivals` and
:func:`evidence.others_on_shortest` can give it: rivals are off a shortest path, so when every
other subgoal is on one there is no rival."""


@given(st.lists(seed_evidence(), min_size=5, max_size=12))
def test_a_subgoal_whose_removal_speeds_learning_in_every_seed_is_harmful(
    seeds: list[SeedEvidence],
) -> None:
    """With 5 or more seeds all faster without the subgoal, the sign test's p is at most
    1/32 < 0.05: the finding is harmful whatever d, the share and the detours say."""
    faster = [replace(e, with_optimal=HORIZON, without_optimal=HORIZON - 1) for e in seeds]
    assert rule.combined_finding(faster, COMBINED) == "harmful"


@given(
    evidence_lists,
    st.integers(0, 11),
    st.sampled_from(["d", "share", "detour", "effect", "excess", "walked", "avoided"]),
    contexts,
)
def test_more_harm_evidence_never_makes_the_finding_milder(
    seeds: list[SeedEvidence], k: int, kind: str, context: tuple[list[int], bool | None]
) -> None:
    rivals, on_paths = context
    before = rule.combined_finding(seeds, COMBINED, rivals=rivals, others_on_shortest=on_paths)
    e = seeds[k % len(seeds)]
    if kind == "d":
        worse = replace(e, d=e.d / 1e6)
    elif kind == "share":
        worse = replace(e, harm_share=1.0)
    elif kind == "detour":
        worse = replace(e, detour=None if e.detour is None else max(e.detour, 0) + 2)
    elif kind == "excess":
        worse = replace(e, excess=max(e.excess or 0, 0) + 2)
    elif kind == "walked":
        worse = replace(e, walked=False)
    elif kind == "avoided":
        worse = replace(e, avoided_optimal=True)
    else:
        worse = replace(e, without_optimal=1, with_optimal=e.with_optimal or HORIZON)
    after = rule.combined_finding(
        [*seeds[: k % len(seeds)], worse, *seeds[k % len(seeds) + 1 :]],
        COMBINED,
        rivals=rivals,
        others_on_shortest=on_paths,
    )
    assert SEVERITY[after] >= SEVERITY[before]


@given(evidence_lists, rival_counts, st.integers(0, 12))
def test_a_stronger_rival_never_makes_the_finding_harsher(
    seeds: list[SeedEvidence], rivals: list[int], extra: int
) -> None:
    """The rivals only take the blame away: another rival, or a rival faster without it in
    more seeds, never turns a finding harsher."""
    before = rule.combined_finding(seeds, COMBINED, rivals=rivals)
    for stronger in ([*rivals, extra], [r + extra for r in rivals]):
        after = rule.combined_finding(seeds, COMBINED, rivals=stronger)
        assert SEVERITY[after] <= SEVERITY[before]


@given(
    st.integers(1, 6).flatmap(
        lambda n: st.lists(
            st.lists(seed_evidence(), min_size=n, max_size=n), min_size=1, max_size=4
        )
    )
)
def test_the_blame_goes_to_at_most_one_subgoal_of_a_graph(
    graph: list[list[SeedEvidence]],
) -> None:
    """Of a graph's subgoals whose walk is longer than a shortest path, the blame goes only to
    one faster without it in strictly more seeds than every other (evidence.rivals)."""
    from subgoal_rl.audit.evidence import rivals

    blamed = [
        k
        for k, seeds in enumerate(graph)
        if rule.votes(seeds, COMBINED, rivals=rivals(graph, k)).blame == "harm"
    ]
    assert len(blamed) <= 1
    for k in blamed:
        assert rule.off_shortest(graph[k])
        assert rule.faster_without(graph[k]) > sum(rule.effect(e) > 0 for e in graph[k])


@given(evidence_lists)
def test_the_combined_finding_ignores_the_order_of_the_seeds(seeds: list[SeedEvidence]) -> None:
    assert rule.combined_finding(seeds, COMBINED) == rule.combined_finding(seeds[::-1], COMBINED)


def test_sign_test_values_and_errors() -> None:
    assert rule.sign_test(0, 0) == 1.0
    assert rule.sign_test(5, 0) == 1 / 32
    assert rule.sign_test(9, 1) == 11 / 1024
    assert rule.sign_test(0, 3) == 1.0
    with pytest.raises(ParameterError):
        rule.sign_test(-1, 2)


@pytest.mark.parametrize(
    "rivals, blame", [((), "harm"), ((1,), "harm"), ((2,), None), ((0, 3), None)]
)
def test_the_blame_needs_strictly_more_faster_seeds_than_every_rival(
    rivals: tuple[int, ...], blame: str | None
) -> None:
    """OFF_SHORTEST is faster without the subgoal in 2 seeds: a rival with 2 or more keeps
    the blame from it, and with it the harmful finding (its other votes say nothing)."""
    v = rule.votes(OFF_SHORTEST, COMBINED, rivals=rivals)
    assert v.blame == blame
    finding = rule.combined_finding(OFF_SHORTEST, COMBINED, rivals=rivals)
    assert finding == ("harmful" if blame else "redundant-but-harmless")


def test_off_shortest_is_a_strict_majority_of_positive_excesses() -> None:
    """rule.off_shortest: excess > 0 (not >= 0) in more than half of the seeds (not half)."""
    assert rule.off_shortest([_seed(excess=1)])
    assert not rule.off_shortest([_seed(excess=0)])
    assert not rule.off_shortest([_seed(excess=None)])
    assert not rule.off_shortest([_seed(excess=1), _seed(excess=0)])
    assert rule.off_shortest([_seed(excess=1), _seed(excess=3), _seed(excess=None)])
    assert rule.faster_without([_seed(-1), _seed(0), _seed(1), _seed(-5)]) == 2


def test_votes_that_contradict_each_other_disagree() -> None:
    votes = rule.Votes(effect="harm", detour="clear", share=None, d="clear", witnessed=True)
    assert votes.disagree
    assert not rule.Votes("harm", "harm", None, "harm", False).disagree
    assert not rule.Votes(None, None, None, "clear", False).disagree
    assert rule.Votes(None, None, None, "clear", False, blame="harm").disagree
    assert rule.Votes(None, "clear", None, None, True, excess="harm").disagree
    assert not rule.Votes(None, None, None, None, True, excess="harm").disagree
    assert not rule.Votes(None, None, None, None, False, blame="harm").disagree


def test_the_level_is_checked() -> None:
    with pytest.raises(ParameterError, match="level"):
        Thresholds(level=1.0).checked()
    with pytest.raises(ParameterError, match="level"):
        Thresholds(level=0.0).checked()


# --- the documented defaults and checks (docs/audit.md) ----------------------------------------


def test_the_documented_defaults() -> None:
    t = Thresholds()
    assert (t.decayed, t.soft, t.gap) == (1e-3, 1e-2, 1e2)
    assert (t.evidence, t.share, t.level) == ("combined", 1 / 3, 0.05)
    assert rule.BOOTSTRAP_RESAMPLES == 2000
    assert rule.CONFIDENCE_LEVEL == 0.95


@pytest.mark.parametrize(
    "value",
    [
        Thresholds(),
        SeedEvidence(1.0, (), 1, 1, 1),
        rule.Votes(None, None, None, None, False),
        rule.Agreement("helpful", 1, 1, 1.0, 1.0, 1.0, 1, 1.0, 1.0),
    ],
)
def test_the_rules_records_are_frozen(value: object) -> None:
    import dataclasses

    field = dataclasses.fields(value)[0].name  # type: ignore[arg-type]
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(value, field, None)


def test_the_intervals_are_the_2_5_and_97_5_percentiles_of_the_resamples() -> None:
    import numpy as np

    labels = ["harmful"] * 6 + ["helpful"] * 4
    a = rule.agreement(labels, seed=3, resamples=500)
    codes = np.array([rule.FINDINGS.index(v) for v in labels])
    draws = codes[np.random.default_rng(3).integers(0, 10, size=(500, 10))]
    fractions = (draws == 0).sum(axis=1) / 10
    assert (a.low, a.high) == tuple(np.percentile(fractions, [2.5, 97.5]))
    values = [float(k) for k in range(7)]
    xs = np.asarray(values)
    medians = np.median(xs[np.random.default_rng(1).integers(0, 7, size=(300, 7))], axis=1)
    assert rule.bootstrap_median(values, seed=1, resamples=300) == tuple(
        np.percentile(medians, [2.5, 97.5])
    )


def test_agreement_and_bootstrap_median_check_their_arguments() -> None:
    with pytest.raises(ParameterError, match="resamples"):
        rule.agreement(["harmful"], resamples=0)
    with pytest.raises(ParameterError, match="at least one"):
        rule.agreement([])
    with pytest.raises(ParameterError, match="resamples"):
        rule.bootstrap_median([1.0], resamples=0)
    with pytest.raises(ParameterError, match="at least one"):
        rule.bootstrap_median([])
    with pytest.raises(ParameterError, match="at least one"):
        rule.votes([], COMBINED)


def test_the_default_agreement_uses_2000_resamples() -> None:
    """The default resample count changes the draws: pinned against an explicit 2000."""
    labels = ["harmful", "helpful", "harmful", "redundant-but-harmless", "harmful"]
    assert rule.agreement(labels) == rule.agreement(labels, resamples=2000)
    assert rule.agreement(labels) != rule.agreement(labels, resamples=1999)


# --- the tests written for the survivors of the mutation run (docs/mutation.md) ----------------


def _seed(
    effect: int = 0,
    *,
    d: float = 1.0,
    share: float | None = None,
    detour: int | None = None,
    excess: int | None = None,
    walked: bool | None = None,
) -> SeedEvidence:
    """A seed whose optimal path comes ``effect`` episodes later without the subgoal."""
    return SeedEvidence(
        d=d,
        d_others=(),
        with_optimal=20,
        without_optimal=20 + effect,
        horizon=HORIZON,
        harm_share=share,
        detour=detour,
        excess=excess,
        walked=walked,
    )


def test_the_thresholds_accept_the_closed_ends_of_their_domains() -> None:
    """Thresholds.checked: 0 < decayed <= soft <= 1 and gap >= 1, each end included."""
    for t in (Thresholds(1.0, 1.0, 1.0), Thresholds(1e-3, 1e-3, 1.0)):
        assert t.checked() == t


def test_each_threshold_outside_its_domain_is_refused_with_the_domain() -> None:
    """Each message names the threshold and its domain as Thresholds.checked documents it."""
    with pytest.raises(ParameterError, match=r"^decayed must lie in \(0\.0, 1\.0\], got 1\.5$"):
        Thresholds(decayed=1.5, soft=1.0).checked()
    with pytest.raises(ParameterError, match=r"^soft must lie in \[0\.001, 1\.0\], got 1\.5$"):
        Thresholds(soft=1.5).checked()
    with pytest.raises(ParameterError, match=r"^gap must lie in \[1\.0, inf\), got 0\.5$"):
        Thresholds(gap=0.5).checked()


def test_d_equal_to_soft_decays_when_gap_times_below_another() -> None:
    """rule.decayed: ``d <= soft`` and ``d * gap <= max(d_others)``, both inclusive."""
    t = Thresholds(evidence="d")
    assert rule.decayed(t.soft, [t.soft * t.gap], t)
    assert not rule.decayed(t.soft, [t.soft * t.gap * (1 - 1e-9)], t)


def test_the_rules_records_round_trip_through_the_audits_json() -> None:
    """records.from_json rebuilds the rule's records from their field types (the audit's JSON
    holds the thresholds and the votes), so every type their annotations name must resolve."""
    from subgoal_rl import records

    values: list[object] = [
        Thresholds(decayed=1e-4, soft=1e-2, gap=10.0, evidence="share", share=0.25, level=0.01),
        rule.Votes(effect="harm", detour=None, share="clear", d="clear", witnessed=True),
        rule.Votes(None, "clear", None, "clear", witnessed=True, blame="harm"),
        SeedEvidence(0.5, (0.1, 0.2), 3, None, 10, 0.25, -1),
        SeedEvidence(0.5, (), None, 4, 10, None, 0, 2),
        SeedEvidence(0.5, (), None, None, 10, avoided_optimal=True),
        rule.Votes(None, "clear", None, "clear", witnessed=True, avoided="harm"),
    ]
    for value in values:
        assert records.from_json(type(value), records.to_json(value)) == value


def test_votes_recorded_without_the_no_optimal_path_flag_read_as_an_optimum_found() -> None:
    """The flag is omitted from the JSON when False, so the audits recorded before it (and any
    record without it) read back as "some trial found an optimal path"."""
    from subgoal_rl import records

    plain = rule.Votes(None, "clear", None, "clear", witnessed=True)
    assert plain.no_optimal_path is False
    assert "no_optimal_path" not in records.to_json(plain)
    flagged = replace(plain, no_optimal_path=True)
    assert records.to_json(flagged)["no_optimal_path"] is True
    assert records.from_json(rule.Votes, records.to_json(flagged)) == flagged


@given(seed_evidence())
@example(_seed(0, detour=3))
def test_the_combined_seed_finding_is_the_combined_rule_on_that_seed_alone(
    evidence: SeedEvidence,
) -> None:
    """seed_finding with the default evidence: what combined_finding says of this seed alone
    (a seed whose walk is longer than the learnt path is harmful, rule 2, whatever its d)."""
    assert rule.seed_finding(evidence, COMBINED) == rule.combined_finding([evidence], COMBINED)
    if evidence.detour is not None and evidence.detour > 0:
        assert rule.seed_finding(evidence, COMBINED) == "harmful"


@pytest.mark.parametrize("n", range(1, 11))
def test_the_effect_vote_needs_the_documented_counts_of_seeds(n: int) -> None:
    """docs/audit.md: of the seeds with a nonzero effect, all of 5, 6 or 7, 7 of 8, 8 of 9 or
    9 of 10 must share the sign; fewer than 5 never suffice; seeds with effect 0 (here 20 of
    them) are left out. Faster without the subgoal votes harm, slower votes clear."""
    needed = {5: 5, 6: 6, 7: 7, 8: 7, 9: 8, 10: 9}.get(n)
    ties = [_seed(0)] * 20
    for k in range(n + 1):
        for sign, vote in ((-1, "harm"), (1, "clear")):
            seeds = [_seed(sign)] * k + [_seed(-sign)] * (n - k) + ties
            other = "clear" if vote == "harm" else "harm"
            expected = (
                vote
                if needed is not None and k >= needed
                else other
                if needed is not None and n - k >= needed
                else None
            )
            assert rule.votes(seeds, COMBINED).effect == expected, (n, k, sign)
            assert rule.votes(seeds[::-1], COMBINED).effect == expected


def test_the_sign_test_rejects_at_its_level() -> None:
    """A one-sided test at level alpha rejects when p <= alpha: five seeds of five (p = 1/32)
    suffice at level 1/32, not below it, for either sign."""
    for sign, vote in ((-1, "harm"), (1, "clear")):
        five = [_seed(sign)] * 5
        assert rule.votes(five, Thresholds(level=1 / 32).checked()).effect == vote
        assert rule.votes(five, Thresholds(level=1 / 33).checked()).effect is None


@given(st.lists(st.tuples(st.booleans(), st.booleans()), min_size=1, max_size=12))
@example([(True, True), (False, False)])
@example([(True, True), (True, True), (False, False)])
@example([(True, True), (False, False), (False, False)])
def test_the_share_and_d_votes_are_strict_majorities(flags: list[tuple[bool, bool]]) -> None:
    """docs/audit.md: the share votes harm if the share reaches 1/3 in more than half of the
    seeds, d if d decayed in more than half, else each votes clear; no share vote when the
    trials kept no verdict counts (``counted=False``; counted is the default)."""
    seeds = [_seed(0, d=1e-4 if low else 1.0, share=0.5 if high else 0.1) for low, high in flags]
    n = len(flags)
    decays, shares = sum(low for low, _ in flags), sum(high for _, high in flags)
    v = rule.votes(seeds, COMBINED)
    assert v.d == ("harm" if decays > n / 2 else "clear")
    assert v.share == ("harm" if shares > n / 2 else "clear")
    assert v == rule.votes(seeds, COMBINED, counted=True)
    assert rule.votes(seeds, COMBINED, counted=False).share is None


@given(st.lists(st.none() | st.integers(-2, 2), min_size=1, max_size=12))
@example([0])
@example([1])
@example([1, 0])
@example([None, None])
@example([2, 1, 0, -1, 0])  # 2 longer of 5: clear (more than a third is not enough)
def test_the_walk_vote_counts_positive_detours_against_the_others(
    detours: list[int | None],
) -> None:
    """docs/audit.md: the walk votes harm if more seeds have a positive learnt detour than a
    detour <= 0, clear if fewer, nothing on a tie or when no walk succeeded (None); a seed with
    detour <= 0 witnesses the subgoal."""
    seeds = [_seed(0, detour=x) for x in detours]
    longer = sum(x is not None and x > 0 for x in detours)
    shorter = sum(x is not None and x <= 0 for x in detours)
    v = rule.votes(seeds, COMBINED)
    assert v.detour == ("harm" if longer > shorter else "clear" if longer < shorter else None)
    assert v.witnessed == (shorter > 0)


WALK_LONGER = [_seed(0, detour=2), _seed(0, detour=2), _seed(0, detour=0)]
DECAYED_UNWITNESSED = [_seed(0, d=1e-4)] * 3
DECAYED_WITNESSED = [_seed(0, d=1e-4, detour=0)] * 3
SHARE_UNWITNESSED = [_seed(0, share=0.5)] * 3
# Walks 2 steps longer than a shortest path and on the learnt path (detour 0, a witness); 2 of
# 3 seeds faster without the subgoal, 1 slower: too few for the sign test, enough for blame.
OFF_SHORTEST = [_seed(-1, detour=0, excess=2), _seed(-1, detour=0, excess=2), _seed(1, excess=2)]
# The walk through the subgoal fails, the optimal path is found, and removing the subgoal does
# not delay it, in 2 of 3 seeds: the agent found the optimal path without using the subgoal.
UNUSED = [_seed(0, walked=False), _seed(-1, walked=False), _seed(0, walked=True)]


@pytest.mark.parametrize(
    "seeds, counted, finding",
    [
        (WALK_LONGER, True, "harmful"),  # 2. the walk votes harm (a seed witnesses: no matter)
        (DECAYED_UNWITNESSED, True, "harmful"),  # 3. no witness, d votes harm
        (DECAYED_WITNESSED, True, "redundant-but-harmless"),  # 3. a witness: d does not decide
        (SHARE_UNWITNESSED, True, "harmful"),  # 3. no witness, the share votes harm
        (SHARE_UNWITNESSED, False, "redundant-but-harmless"),  # no counts: no share vote
        ([_seed(1), _seed(1), _seed(0)], True, "helpful"),  # 4. helps in 2 of 3 seeds
        ([_seed(1), _seed(0)], True, "redundant-but-harmless"),  # 4. 1 of 2 is not more than half
        ([_seed(1)], True, "helpful"),  # removing it delays learning by one episode
        ([_seed(0)], True, "redundant-but-harmless"),  # no delay: no help
        ([_seed(-1)], True, "redundant-but-harmless"),  # faster without, one seed: no vote
        (OFF_SHORTEST, True, "harmful"),  # 3. blame: off the shortest path, faster without
        ([*OFF_SHORTEST[:2], _seed(1, excess=0)], True, "harmful"),  # excess in 2 of 3 seeds
        ([OFF_SHORTEST[0], _seed(-1, excess=0), _seed(1)], True, "redundant-but-harmless"),
        ([_seed(-1, excess=1), _seed(1, excess=1)], True, "redundant-but-harmless"),  # 1 vs 1
        (UNUSED, True, "harmful"),  # 4. optimal without using it, in 2 of 3 seeds
        ([*UNUSED[:1], _seed(0, walked=True), _seed(0)], True, "redundant-but-harmless"),
        ([_seed(1, walked=False)] * 3, True, "helpful"),  # its removal delays: it is used
    ],
)
def test_the_combined_finding_takes_the_documented_steps(
    seeds: list[SeedEvidence], counted: bool, finding: str
) -> None:
    """docs/audit.md, "The combined rule": 1. harmful if the effect votes harm; 2. harmful if
    the walk votes harm; 3. harmful if blamed; 4. harmful if unused in most seeds; 5. the
    excess vote (its own tests below; without ``others_on_shortest`` it says nothing); 6.
    harmful if no seed witnesses the subgoal and the share or d votes harm; 7. else helpful if
    removing it delays learning in more than half of the seeds, else redundant-but-harmless.
    The trials keep their verdict counts by default."""
    assert rule.combined_finding(seeds, COMBINED, counted=counted) == finding
    if counted:
        assert rule.combined_finding(seeds, COMBINED) == finding


@given(
    st.lists(st.sampled_from(rule.FINDINGS), min_size=1, max_size=9),
    st.integers(0, 2**32 - 1),
    st.none() | st.sampled_from(rule.FINDINGS),
)
@example(["harmful", "harmful", "helpful", "redundant-but-harmless"], 0, None)
def test_agreement_is_that_of_combine_on_each_resample(
    labels: list[rule.Finding], seed: int, given_finding: rule.Finding | None
) -> None:
    """rule.agreement against an independent computation: the seeds are resampled by
    ``default_rng(seed).integers(0, n, (resamples, n))``; the stability is the fraction of
    resamples whose :func:`combine` is the finding; the intervals are the 2.5 and 97.5
    percentiles of the fractions agreeing (with the finding, and with "harmful or not")."""
    import numpy as np

    resamples, n = 60, len(labels)
    finding = rule.combine(labels) if given_finding is None else given_finding
    a = rule.agreement(labels, seed=seed, resamples=resamples, finding=given_finding)
    picks = np.random.default_rng(seed).integers(0, n, size=(resamples, n))
    resampled = [[labels[k] for k in row] for row in picks]
    same = [rule.combine(r) == finding for r in resampled]
    agree = [r.count(finding) / n for r in resampled]
    harm = [
        (r.count("harmful") if finding == "harmful" else n - r.count("harmful")) / n
        for r in resampled
    ]
    assert a.finding == finding and a.seeds == n and a.agree == labels.count(finding)
    assert a.stability == sum(same) / resamples
    assert (a.low, a.high) == pytest.approx(np.percentile(agree, [2.5, 97.5]), abs=1e-12)
    harmful = labels.count("harmful")
    assert a.harm_agree == (harmful if finding == "harmful" else n - harmful)
    assert (a.harm_low, a.harm_high) == pytest.approx(np.percentile(harm, [2.5, 97.5]), abs=1e-12)


def test_the_interval_is_the_2_5_and_97_5_percentiles() -> None:
    """On 0, 1, ..., 1000 the 2.5 and 97.5 percentiles are 25 and 975 (values without ties,
    which the resampled fractions of the other tests always have; (1 - 0.95) / 2 * 100 is
    2.5 only up to rounding)."""
    import numpy as np

    assert rule._interval(np.arange(1001.0)) == pytest.approx((25.0, 975.0), abs=1e-9)


def test_one_resample_is_enough_and_the_default_seed_is_0() -> None:
    """resamples >= 1 (ParameterError below it); the default seed of the resamples is 0."""
    labels = ["harmful", "helpful", "harmful", "redundant-but-harmless", "harmful"]
    assert rule.agreement(labels, resamples=1).seeds == 5
    low, high = rule.bootstrap_median([1.0, 2.0, 4.0], resamples=1)
    assert low == high
    assert rule.agreement(labels) == rule.agreement(labels, seed=0)
    assert rule.agreement(labels) != rule.agreement(labels, seed=1)
    values = [math.sqrt(k) for k in range(101)]  # enough distinct medians for seeds to differ
    assert rule.bootstrap_median(values) == rule.bootstrap_median(values, seed=0)
    assert rule.bootstrap_median(values) != rule.bootstrap_median(values, seed=1)


def test_confidence_needs_a_lower_end_strictly_above_one_half() -> None:
    """Agreement.confident and harm_confident: the lower end of the interval is above 1/2."""
    a = rule.Agreement("harmful", 3, 5, 0.5, 0.9, 0.8, 3, 0.5, 0.9)
    assert not a.confident and not a.harm_confident
    b = replace(a, low=0.5000001, harm_low=0.5000001)
    assert b.confident and b.harm_confident


# --- the evidence of the blame: the walk against a shortest path ----------------------------


def test_the_excess_is_the_walk_minus_a_shortest_path_and_needs_both() -> None:
    """evidence.FullTrials: per seed and subgoal, the walk through it minus the trial's shortest
    length (optimal_length); a failed walk gives None, and a trial without a shortest length
    (as the Gymnasium adapter's ArrayOutcome) gives no excess at all, only detours."""
    from subgoal_rl.audit.evidence import FullTrials
    from subgoal_rl.audit.trials import ArrayOutcome

    d = np.ones((HORIZON, 2))
    plain = ArrayOutcome(1, None, d, walks=(14, None), final_length=13)

    @dataclass(frozen=True)
    class Measured:
        first_arrival: int | None
        first_optimal: int | None
        walks: tuple[int | None, ...]
        final_length: int | None
        optimal_length: int

        def history(self, kind: str) -> np.ndarray:
            return d

    full = FullTrials.of([Measured(1, None, (14, None), 13, 12)], HORIZON, 2)
    assert full.excess == ((2, None),)
    assert full.walks == ((1, None),)
    assert FullTrials.of([plain], HORIZON, 2).excess is None
    assert FullTrials.of([plain], HORIZON, 2).walks == ((1, None),)


def test_the_rivals_are_the_other_subgoals_off_the_shortest_path() -> None:
    """evidence.rivals: faster_without of each other subgoal whose walk is longer than a
    shortest path in most seeds, in subgoal order; the subgoal itself is never its own rival."""
    from subgoal_rl.audit.evidence import rivals

    a = [_seed(-1, excess=2)] * 3  # off, faster without in 3 seeds
    b = [_seed(-1, excess=2), _seed(1, excess=2), _seed(0, excess=2)]  # off, 1 faster seed
    c = [_seed(-1, excess=0)] * 3  # on a shortest path: no rival
    graph = [a, b, c]
    assert rivals(graph, 0) == (1,)
    assert rivals(graph, 1) == (3,)
    assert rivals(graph, 2) == (3, 1)
    assert rule.votes(a, COMBINED, rivals=rivals(graph, 0)).blame == "harm"
    assert rule.votes(b, COMBINED, rivals=rivals(graph, 1)).blame is None


def test_each_seeds_evidence_carries_its_walks_excess_and_detour() -> None:
    """evidence._seed_evidence reads column i of the full trials' walks and excesses."""
    from subgoal_rl.audit import evidence
    from subgoal_rl.audit.trials import ArrayOutcome

    d = np.full((HORIZON, 2), 0.5)
    full = evidence.FullTrials(
        horizon=HORIZON,
        finals=d[-1:],
        histories=(d,),
        optimal_with=(7,),
        counts=None,
        walks=((1, None),),
        excess=((3, None),),
    )
    without = [ArrayOutcome(1, 5, np.zeros((1, 1)))]
    first, second = (evidence._seed_evidence(i, without, full)[0] for i in (0, 1))
    assert (first.detour, first.excess, first.with_optimal, first.without_optimal) == (1, 3, 7, 5)
    assert (second.detour, second.excess) == (None, None)


# --- the unused vote: an optimal path found without the subgoal -------------------------------


@given(st.lists(seed_evidence(), min_size=1, max_size=12))
def test_the_unused_vote_counts_the_seeds_optimal_without_using_the_subgoal(
    seeds: list[SeedEvidence],
) -> None:
    """``Votes.unused`` is harm exactly when more than half of the seeds have a failed walk
    through the subgoal, an optimal path with it, and no delay without it (docs/audit.md)."""
    unused = [
        e.walked is False and e.with_optimal is not None and rule.effect(e) <= 0 for e in seeds
    ]
    expected = "harm" if 2 * sum(unused) > len(seeds) else None
    assert rule.votes(seeds, COMBINED).unused == expected
    if expected:
        assert rule.combined_finding(seeds, COMBINED) == "harmful"


@pytest.mark.parametrize(
    "seed, unused",
    [
        (SeedEvidence(1.0, (), 20, 20, HORIZON, walked=False), True),  # effect 0
        (SeedEvidence(1.0, (), 20, 19, HORIZON, walked=False), True),  # faster without
        (SeedEvidence(1.0, (), 20, 21, HORIZON, walked=False), False),  # delayed without it
        (SeedEvidence(1.0, (), None, None, HORIZON, walked=False), False),  # never optimal
        (SeedEvidence(1.0, (), 20, 20, HORIZON, walked=True), False),  # the walk succeeded
        (SeedEvidence(1.0, (), 20, 20, HORIZON, walked=None), False),  # no walks measured
    ],
)
def test_a_seed_is_unused_only_when_all_three_conditions_hold(
    seed: SeedEvidence, unused: bool
) -> None:
    assert rule.unused(seed) is unused
    assert (rule.seed_finding(seed, COMBINED) == "harmful") is unused


# --- the excess vote: off a shortest path, and removing it changes nothing ----------------------


@given(evidence_lists, st.sampled_from([None, False, True]))
def test_the_excess_vote_is_harm_exactly_when_its_three_conditions_hold(
    seeds: list[SeedEvidence], on_paths: bool | None
) -> None:
    """``Votes.excess`` (docs/audit.md, step 5): harm iff the walk through the subgoal is longer
    than a shortest path in more than half of the seeds, every seed's effect is 0, and every
    other subgoal is on a shortest path (``others_on_shortest`` True); None when that is not
    known. When it votes harm the finding is harmful."""
    longer = sum(e.excess is not None and e.excess > 0 for e in seeds)
    silent = all(rule.effect(e) == 0 for e in seeds)
    expected = "harm" if on_paths is True and 2 * longer > len(seeds) and silent else None
    assert rule.votes(seeds, COMBINED, others_on_shortest=on_paths).excess == expected
    assert rule.silent(seeds) is silent
    if expected:
        assert rule.combined_finding(seeds, COMBINED, others_on_shortest=on_paths) == "harmful"


@given(st.lists(st.integers(-3, 3).flatmap(lambda x: st.just(_seed(x, excess=2))), min_size=1))
def test_the_excess_vote_fires_only_on_a_silent_subgoal_of_a_lone_or_on_path_graph(
    seeds: list[SeedEvidence],
) -> None:
    """The same walk, longer than a shortest path in every seed: the vote fires iff no seed's
    effect differs from 0, and never without ``others_on_shortest`` (a seed's own finding
    never reads it: ``seed_finding`` on a silent seed off a shortest path is not harmful)."""
    fired = rule.votes(seeds, COMBINED, others_on_shortest=True).excess == "harm"
    assert fired is all(rule.effect(e) == 0 for e in seeds)
    assert rule.votes(seeds, COMBINED).excess is None
    assert rule.votes(seeds, COMBINED, others_on_shortest=False).excess is None
    assert rule.seed_finding(_seed(0, excess=2), COMBINED) == "redundant-but-harmless"


def test_on_shortest_is_a_strict_majority_of_walks_no_longer_than_a_shortest_path() -> None:
    """rule.on_shortest: excess <= 0 in more than half of the seeds; a failed or unmeasured
    walk (excess None) is not on one, so on_shortest and off_shortest never both hold."""
    assert rule.on_shortest([_seed(excess=0)])
    assert rule.on_shortest([_seed(excess=-1), _seed(excess=0), _seed(excess=3)])
    assert not rule.on_shortest([_seed(excess=None)])
    assert not rule.on_shortest([_seed(excess=0), _seed(excess=1)])
    assert not rule.on_shortest([_seed(excess=0), _seed(excess=None)])
    assert not rule.on_shortest([])
    assert rule.silent([_seed(0), _seed(0)]) and not rule.silent([_seed(0), _seed(1)])


@given(st.lists(seed_evidence(), min_size=1, max_size=12))
def test_on_shortest_and_off_shortest_exclude_each_other(seeds: list[SeedEvidence]) -> None:
    assert not (rule.on_shortest(seeds) and rule.off_shortest(seeds))


def test_others_on_shortest_reads_every_other_subgoal() -> None:
    """evidence.others_on_shortest: on_shortest of every subgoal but i; True for one subgoal."""
    from subgoal_rl.audit.evidence import others_on_shortest

    off = [_seed(0, excess=2)] * 3
    on = [_seed(0, excess=0)] * 3
    failed = [_seed(0, excess=None)] * 3
    assert others_on_shortest([off], 0)
    assert others_on_shortest([off, on], 0) and not others_on_shortest([off, on], 1)
    assert not others_on_shortest([off, failed], 0)
    assert others_on_shortest([off, on, on], 0) and not others_on_shortest([on, off, on], 0)
    assert rule.votes(off, COMBINED, others_on_shortest=others_on_shortest([off, on], 0)).excess
    assert rule.combined_finding(off, COMBINED, others_on_shortest=True) == "harmful"
    assert rule.combined_finding(off, COMBINED, others_on_shortest=False) != "harmful"


# --- no optimal path: not a vote, but no confidence ---------------------------------------------


@given(evidence_lists, st.booleans(), contexts)
def test_no_optimal_path_holds_exactly_when_no_trial_of_any_seed_became_optimal(
    seeds: list[SeedEvidence], never: bool, context: tuple[list[int], bool | None]
) -> None:
    """``rule.no_optimal_path`` (docs/audit.md, "Confidence"): True iff in every seed neither
    the full-graph trial nor the trial without the subgoal found an optimal path; the flag of
    the votes is that unless the avoidance trials vote harm. ``never`` makes that so in half
    the examples (the strategy alone seldom does). It is not a vote: it never makes two
    pieces of evidence disagree."""
    if never:
        seeds = [replace(e, with_optimal=None, without_optimal=None) for e in seeds]
    expected = all(e.with_optimal is None and e.without_optimal is None for e in seeds)
    assert expected or not never
    rivals, on_paths = context
    said = rule.votes(seeds, COMBINED, rivals=rivals, others_on_shortest=on_paths)
    assert rule.no_optimal_path(seeds) is expected
    assert said.no_optimal_path is (expected and said.avoided is None)
    assert said.disagree is replace(said, no_optimal_path=not said.no_optimal_path).disagree


def test_one_optimal_trial_in_one_seed_is_enough_to_clear_no_optimal_path() -> None:
    never = SeedEvidence(1.0, (), None, None, HORIZON)
    assert rule.no_optimal_path([never, never])
    assert not rule.no_optimal_path([never, replace(never, with_optimal=HORIZON)])
    assert not rule.no_optimal_path([replace(never, without_optimal=1), never])


# --- the avoidance vote -------------------------------------------------------------------------


@given(st.lists(st.none() | st.booleans(), min_size=1, max_size=12), contexts)
@example([True, False], ([], True))
@example([True, True, None], ([], True))
@example([None], ([], True))
def test_the_avoidance_vote_is_a_strict_majority_of_seeds_optimal_only_when_avoiding(
    flags: list[bool | None], context: tuple[list[int], bool | None]
) -> None:
    """``Votes.avoided`` (rule 6): harm iff in more than half of the seeds the agent learnt a
    shortest path with the subgoal out of reach and none without it in the graph (a seed
    without an avoidance trial counts as no);
    the other evidence of these seeds says nothing, so the finding is harmful exactly then,
    and "no optimal path" holds exactly when it is not. (That the vote makes a finding
    harmful whatever else is said is the monotonicity property above.)"""
    seeds = [replace(_seed(0), with_optimal=None, without_optimal=None, avoided_optimal=f)
             for f in flags]  # fmt: skip
    rivals, on_paths = context
    said = rule.votes(seeds, COMBINED, rivals=rivals, others_on_shortest=on_paths)
    harm = 2 * flags.count(True) > len(flags)
    assert rule.optimal_avoiding(seeds) is harm
    assert said.avoided == ("harm" if harm else None)
    assert said.no_optimal_path is not harm
    found = rule.combined_finding(seeds, COMBINED, rivals=rivals, others_on_shortest=on_paths)
    assert (found == "harmful") is harm
