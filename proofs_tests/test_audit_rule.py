"""The combined verdict rule of the audit (``docs/audit.md``, "The combined rule").

A subgoal whose removal clearly speeds learning is harmful; more harm evidence never makes a
verdict milder; the sign test; contradicting evidence disagrees; the documented defaults.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given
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


# --- the documented defaults and checks (docs/audit.md) ----------------------------------------


def test_the_documented_defaults() -> None:
    t = Thresholds()
    assert (t.decayed, t.soft, t.gap) == (1e-3, 1e-2, 1e2)
    assert (t.evidence, t.share, t.level) == ("combined", 1 / 3, 0.05)
    assert rule.BOOTSTRAP_RESAMPLES == 2000
    assert rule.CONFIDENCE_LEVEL == 0.95


@pytest.mark.parametrize(
    "value",
    [Thresholds(), SeedEvidence(1.0, (), 1, 1, 1), rule.Votes(None, None, None, None, False)],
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
    codes = np.array([rule.VERDICTS.index(v) for v in labels])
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
