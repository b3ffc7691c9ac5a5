"""The rule of the subgoal audit: per seed, then over seeds with a confidence.

Per seed, a subgoal I_i is judged from two measurements (``docs/audit.md``):

- whether its d_i has *decayed* by the horizon: ``d_i <= decayed`` (three decades below its
  initial value 1), or ``d_i <= soft`` and at least ``gap`` times below the largest d_j of the
  other subgoals (Section 3.2: "d_i remains large if its corresponding subgoal is not harmful
  while d_i associated with a harmful subgoal decreases to zero");
- whether it *helps*: without it (leave-one-out) the greedy path becomes optimal later than
  with it (episodes to the optimal path, a path never found counting as horizon + 1).

The seed's finding: ``helpful`` if it helps; else ``harmful`` if d_i decayed; else
``redundant-but-harmless``. With ``evidence="share"`` the harm test reads the harm share of
(E-3.1) instead of d_i, and comes first: ``harmful`` if the share reaches the threshold; else
``helpful`` if it helps; else ``redundant-but-harmless``.

Over seeds (:func:`combine`): ``harmful`` if more than half of the seeds say so; else
``helpful`` if more seeds say helpful than redundant-but-harmless; else
``redundant-but-harmless``. The confidence: the fraction of seeds that agree (with the finding,
and with the answer to "harmful or not"), each with a bootstrap interval over the seeds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from subgoal_rl import validate
from subgoal_rl.config import OMIT_WHEN_DEFAULT
from subgoal_rl.equations import SMALLEST_NORMAL
from subgoal_rl.errors import ParameterError
from subgoal_rl.trials.bootstrap import (
    BOOTSTRAP_RESAMPLES,
    percentile_interval,
    resample,
    tails,
)
from subgoal_rl.validate import FloatArray

Finding = Literal["harmful", "redundant-but-harmless", "helpful"]
FINDINGS: tuple[Finding, ...] = ("harmful", "redundant-but-harmless", "helpful")
"""The findings."""

Evidence = Literal["combined", "d", "share"]
EVIDENCE: tuple[Evidence, ...] = ("combined", "d", "share")
"""What the rule reads: every measurement together (the default, :func:`combined_finding`),
d_i at the horizon (the paper's signal) or the harm share (E-3)."""

CONFIDENCE_LEVEL = 0.95
SIGN_LEVEL = 0.05
"""The level of the one-sided sign tests of the combined rule on the leave-one-out effects."""


@dataclass(frozen=True)
class Thresholds:
    """The parameters of the rule: what its harm test reads, and the thresholds.

    Attributes:
        decayed: d_i at or below this has decayed, whatever the other subgoals.
        soft: d_i at or below this has decayed if it is also ``gap`` times below every other.
        gap: the factor between d_i and the largest d_j of the other subgoals (soft case).
        evidence: ``"combined"`` (default: :func:`combined_finding`), ``"d"`` (the tests
            above) or ``"share"``: the harm share of (E-3.1) against ``share``
            (``docs/audit.md``, "The harm share").
        share: a harm share at or above this is harmful.
        level: the level of the combined rule's one-sided sign tests on the effects.
    """

    decayed: float = 1e-3
    soft: float = 1e-2
    gap: float = 1e2
    evidence: Evidence = field(default="combined", metadata=OMIT_WHEN_DEFAULT)
    share: float = field(default=1 / 3, metadata=OMIT_WHEN_DEFAULT)
    level: float = field(default=SIGN_LEVEL, metadata=OMIT_WHEN_DEFAULT)

    def checked(self) -> Thresholds:
        """Return self after checking 0 < decayed <= soft <= 1, gap >= 1, the evidence,
        0 < share <= 1 and 0 < level < 1.

        Raises:
            ParameterError: a parameter outside its domain.
        """
        decayed = validate.in_interval(
            "decayed", self.decayed, 0.0, 1.0, low_open=True, high_open=False
        )
        soft = validate.in_interval(
            "soft", self.soft, decayed, 1.0, low_open=False, high_open=False
        )
        gap = validate.in_interval("gap", self.gap, 1.0, math.inf, low_open=False, high_open=True)
        if self.evidence not in EVIDENCE:
            raise ParameterError(
                f"evidence must be one of {', '.join(EVIDENCE)}, "
                f"got {validate.shown(self.evidence)}"
            )
        share = validate.in_interval("share", self.share, 0.0, 1.0, low_open=True, high_open=False)
        level = validate.in_interval("level", self.level, 0.0, 1.0, low_open=True, high_open=True)
        return Thresholds(decayed, soft, gap, self.evidence, share, level)


def log10_d(d: float) -> float:
    """log10 of a coefficient, with 0.0 (flushed, I-5) read as the smallest normal float.

    Args:
        d: a coefficient >= 0.

    Returns:
        log10(max(d, 2.2250738585072014e-308)), a finite number >= -307.66.
    """
    return math.log10(max(d, SMALLEST_NORMAL))


def censored(episode: int | None, horizon: int) -> int:
    """An episode count with "never within the horizon" (None) read as horizon + 1."""
    return horizon + 1 if episode is None else episode


def decayed(d: float, d_others: Sequence[float], thresholds: Thresholds) -> bool:
    """Whether d_i at the horizon says that the control judged subgoal I_i harmful.

    Args:
        d: d_i at the horizon.
        d_others: d_j at the horizon of every other subgoal of the graph (may be empty).
        thresholds: the thresholds of the rule.

    Returns:
        ``d <= decayed``, or ``d <= soft`` and ``d * gap <= max(d_others)``.
    """
    if d <= thresholds.decayed:
        return True
    return bool(d_others) and d <= thresholds.soft and d * thresholds.gap <= max(d_others)


def shared_harm(share: float | None, thresholds: Thresholds) -> bool:
    """Whether the harm share of (E-3.1) says that the control judged subgoal I_i harmful.

    Args:
        share: H_i / (R_i + H_i) over the trial, None when I_i was never judged.
        thresholds: the thresholds of the rule.

    Returns:
        ``share >= thresholds.share``; False for None.
    """
    return share is not None and share >= thresholds.share


def helps(with_optimal: int | None, without_optimal: int | None, horizon: int) -> bool:
    """Whether removing the subgoal delays the first optimal greedy path (leave-one-out).

    Args:
        with_optimal: the first optimal episode with the full graph (None: not found).
        without_optimal: the same without the subgoal.
        horizon: the episodes run; None counts as horizon + 1.

    Returns:
        True iff the optimal path comes strictly later without the subgoal.
    """
    return censored(without_optimal, horizon) > censored(with_optimal, horizon)


@dataclass(frozen=True)
class SeedEvidence:
    """What one seed says about one subgoal.

    Attributes:
        d: d_i at the horizon.
        d_others: d_j at the horizon of the other subgoals of the graph.
        with_optimal: the first optimal episode with the full graph, or None.
        without_optimal: the first optimal episode without this subgoal, or None.
        horizon: the number of episodes of the trials.
        harm_share: the harm share of (E-3.1) in the full-graph trial (None: never judged,
            or the trial kept no verdict counts).
        detour: the learnt detour in the full-graph trial: the walk through the subgoal minus
            the greedy walk on Q_A (None: a walk failed, or no walks were measured).
        excess: the walk through the subgoal in the full-graph trial minus a shortest path
            (None: the walk failed, or no walk or shortest length was measured).
        walked: whether the walk through the subgoal in the full-graph trial reached the end
            (None: no walks were measured).
        avoided_optimal: whether the avoidance trial (the graph without the subgoal, on the
            world with the subgoal out of reach) learnt a shortest path of the world within the
            horizon while the trial without the subgoal never did (None: no avoidance trial
            was run).
    """

    d: float
    d_others: tuple[float, ...]
    with_optimal: int | None
    without_optimal: int | None
    horizon: int
    harm_share: float | None = None
    detour: int | None = None
    excess: int | None = None
    walked: bool | None = None
    avoided_optimal: bool | None = None


def judged_harmful(evidence: SeedEvidence, thresholds: Thresholds) -> bool:
    """The harm test of one seed: :func:`shared_harm` with ``evidence="share"``, else
    :func:`decayed` (the combined rule judges a seed with :func:`combined_finding`)."""
    if thresholds.evidence == "share":
        return shared_harm(evidence.harm_share, thresholds)
    return decayed(evidence.d, evidence.d_others, thresholds)


def effect(evidence: SeedEvidence) -> int:
    """Episodes to the optimal path without the subgoal minus with it (None: horizon + 1)."""
    h = evidence.horizon
    return censored(evidence.without_optimal, h) - censored(evidence.with_optimal, h)


def faster_without(evidence: Sequence[SeedEvidence]) -> int:
    """The number of seeds whose optimal path comes sooner without the subgoal (effect < 0)."""
    return sum(effect(e) < 0 for e in evidence)


def unused(evidence: SeedEvidence) -> bool:
    """Whether a seed found an optimal path without using the subgoal: the full-graph trial's
    greedy path became optimal, the walk through the subgoal failed (``walked`` is False: the
    agent did not learn to follow it to the end), and removing the subgoal did not delay the
    first optimal episode (effect <= 0)."""
    return evidence.walked is False and evidence.with_optimal is not None and effect(evidence) <= 0


def off_shortest(evidence: Sequence[SeedEvidence]) -> bool:
    """Whether the walk through the subgoal is longer than a shortest path in more than half
    of the seeds (``excess > 0``; an unmeasured excess counts as not longer)."""
    longer = sum(e.excess is not None and e.excess > 0 for e in evidence)
    return 2 * longer > len(evidence)


def on_shortest(evidence: Sequence[SeedEvidence]) -> bool:
    """Whether the walk through the subgoal is no longer than a shortest path in more than
    half of the seeds (``excess <= 0``; a failed or unmeasured walk counts as not on one)."""
    on = sum(e.excess is not None and e.excess <= 0 for e in evidence)
    return 2 * on > len(evidence)


def silent(evidence: Sequence[SeedEvidence]) -> bool:
    """Whether removing the subgoal changed no seed's first optimal episode (every effect 0)."""
    return all(effect(e) == 0 for e in evidence)


def optimal_avoiding(evidence: Sequence[SeedEvidence]) -> bool:
    """Whether, in more than half of the seeds, the agent learnt a shortest path with the
    subgoal out of reach but not with it only left out of the graph (an avoidance trial not
    run counts as no)."""
    return 2 * sum(e.avoided_optimal is True for e in evidence) > len(evidence)


def no_optimal_path(evidence: Sequence[SeedEvidence]) -> bool:
    """Whether no seed's trial, with the subgoal or without it, found an optimal path within
    the horizon: the leave-one-out effect then compares nothing, and a wrong subgoal and a
    correct one can leave the same measurements (``docs/audit.md``, "Confidence")."""
    return all(e.with_optimal is None and e.without_optimal is None for e in evidence)


def seed_finding(evidence: SeedEvidence, thresholds: Thresholds) -> Finding:
    """The finding of one seed.

    With ``evidence="d"``: helpful if it helps, else harmful if d decayed, else redundant.
    With ``evidence="share"``: harmful if the harm share reaches ``share``, else helpful if it
    helps, else redundant (the leave-one-out test does not override the share:
    ``docs/audit.md``, "The harm share"). With ``"combined"``: what
    :func:`combined_finding` says of this seed alone (one seed never makes the sign test).

    Args:
        evidence: the seed's measurements for the subgoal.
        thresholds: the thresholds of the rule.

    Returns:
        One of :data:`FINDINGS`.
    """
    if thresholds.evidence == "combined":
        return combined_finding([evidence], thresholds)
    harmful = judged_harmful(evidence, thresholds)
    if harmful and thresholds.evidence == "share":
        return "harmful"
    if helps(evidence.with_optimal, evidence.without_optimal, evidence.horizon):
        return "helpful"
    return "harmful" if harmful else "redundant-but-harmless"


def combine(labels: Sequence[Finding]) -> Finding:
    """The finding over seeds: harmful by strict majority, else helpful or redundant by count.

    Args:
        labels: one finding per seed.

    Returns:
        ``harmful`` if more than half of the labels are; else ``helpful`` if there are more
        helpful labels than redundant-but-harmless ones; else ``redundant-but-harmless``.

    Raises:
        ParameterError: no labels.
    """
    if not labels:
        raise ParameterError("a finding needs at least one seed")
    if 2 * labels.count("harmful") > len(labels):
        return "harmful"
    if labels.count("helpful") > labels.count("redundant-but-harmless"):
        return "helpful"
    return "redundant-but-harmless"


def sign_test(successes: int, failures: int) -> float:
    """The one-sided sign test: P(X >= successes) for X ~ Binomial(successes + failures, 1/2).

    Args:
        successes, failures: the counts of seeds with the sign tested and the opposite sign
            (ties, effect 0, are left out before).

    Returns:
        The p-value in (0, 1]; 1.0 when there is no seed with a sign.

    Raises:
        ParameterError: a negative count.
    """
    if successes < 0 or failures < 0:
        raise ParameterError(f"counts must be >= 0, got {successes} and {failures}")
    n = successes + failures
    return sum(math.comb(n, k) for k in range(successes, n + 1)) / (1 << n)


Vote = Literal["harm", "clear"] | None
"""What one piece of evidence says over the seeds: harmful, not harmful, or nothing."""


@dataclass(frozen=True)
class Votes:
    """What each piece of evidence says of a subgoal over the seeds (``docs/audit.md``).

    Attributes:
        effect: ``harm`` if removing the subgoal speeds learning (one-sided sign test on the
            seeds' effects at ``level``), ``clear`` if it slows learning (the same test), else
            None.
        detour: ``harm`` if more seeds have a positive learnt detour than not, ``clear`` if
            fewer, None on a tie or when no walk succeeded.
        share: ``harm`` if the harm share reaches the threshold in more than half of the
            seeds, else ``clear``; None without verdict counts.
        d: ``harm`` if d decayed in more than half of the seeds, else ``clear``.
        witnessed: some seed's learnt detour is <= 0: following the subgoal was not longer
            than the learnt policy's own path.
        blame: ``harm`` if the walk through the subgoal is longer than a shortest path in more
            than half of the seeds (:func:`off_shortest`) and removing it brings the optimal
            path sooner in more seeds than later, and in more seeds than removing any other
            subgoal whose walk is longer than a shortest path (the rivals); else None.
        unused: ``harm`` if in more than half of the seeds the agent found an optimal path
            without using the subgoal (:func:`unused`); else None.
        excess: ``harm`` if the walk through the subgoal is longer than a shortest path in more
            than half of the seeds (:func:`off_shortest`), removing it changed no seed's first
            optimal episode (:func:`silent`), and every other subgoal's walk is on a shortest
            path in more than half of the seeds (:func:`on_shortest`); else None.
        avoided: ``harm`` if in more than half of the seeds the agent learnt a shortest path
            with the subgoal out of reach and none with it only left out of the graph
            (:func:`optimal_avoiding`); else None.
        no_optimal_path: no seed's trial, with the subgoal or without it, found an optimal path
            (:func:`no_optimal_path`), and the avoidance trials did not vote: not a vote, but
            the finding is then not confident.
    """

    effect: Vote
    detour: Vote
    share: Vote
    d: Vote
    witnessed: bool
    blame: Vote = field(default=None, metadata=OMIT_WHEN_DEFAULT)
    unused: Vote = field(default=None, metadata=OMIT_WHEN_DEFAULT)
    excess: Vote = field(default=None, metadata=OMIT_WHEN_DEFAULT)
    no_optimal_path: bool = field(default=False, metadata=OMIT_WHEN_DEFAULT)
    avoided: Vote = field(default=None, metadata=OMIT_WHEN_DEFAULT)

    @property
    def harm_votes(self) -> tuple[Vote, ...]:
        """The votes that alone make a subgoal harmful in the combined rule (steps 1-6)."""
        return (self.effect, self.detour, self.blame, self.unused, self.excess, self.avoided)

    @property
    def disagree(self) -> bool:
        """Whether one piece of evidence says harmful and another not harmful."""
        said = {*self.harm_votes, self.share, self.d}
        return len(said - {None}) > 1


def _majority(flags: Sequence[bool]) -> Vote:
    return "harm" if 2 * sum(flags) > len(flags) else "clear"


def votes(
    evidence: Sequence[SeedEvidence],
    thresholds: Thresholds,
    *,
    counted: bool = True,
    rivals: Sequence[int] = (),
    others_on_shortest: bool | None = None,
) -> Votes:
    """Each piece of evidence's vote over the seeds (:class:`Votes`).

    Args:
        evidence: one per seed.
        thresholds: the thresholds of the rule.
        counted: whether the trials kept the control's verdict counts (else no share vote).
        rivals: :func:`faster_without` of each other subgoal of the graph for which
            :func:`off_shortest` holds, over the same seeds.
        others_on_shortest: whether :func:`on_shortest` holds for every other subgoal of the
            graph (True for a graph of one subgoal); None: not known, no excess vote.

    Returns:
        The votes.

    Raises:
        ParameterError: no seeds.
    """
    if not evidence:
        raise ParameterError("a finding needs at least one seed")
    effects = [effect(e) for e in evidence]
    neg, pos = sum(x < 0 for x in effects), sum(x > 0 for x in effects)
    effect_vote: Vote = None
    if sign_test(neg, pos) <= thresholds.level:
        effect_vote = "harm"
    elif sign_test(pos, neg) <= thresholds.level:
        effect_vote = "clear"
    known = [e.detour for e in evidence if e.detour is not None]
    longer = sum(x > 0 for x in known)
    detour_vote: Vote = None
    if 2 * longer != len(known):
        detour_vote = "harm" if 2 * longer > len(known) else "clear"
    blamed = off_shortest(evidence) and neg > max((pos, *rivals))
    avoided: Vote = "harm" if optimal_avoiding(evidence) else None
    return Votes(
        effect=effect_vote,
        detour=detour_vote,
        share=_majority([shared_harm(e.harm_share, thresholds) for e in evidence])
        if counted
        else None,
        d=_majority([decayed(e.d, e.d_others, thresholds) for e in evidence]),
        witnessed=longer < len(known),
        blame="harm" if blamed else None,
        unused="harm" if 2 * sum(unused(e) for e in evidence) > len(evidence) else None,
        excess="harm"
        if others_on_shortest and off_shortest(evidence) and silent(evidence)
        else None,
        no_optimal_path=no_optimal_path(evidence) and avoided is None,
        avoided=avoided,
    )


def combined_finding(
    evidence: Sequence[SeedEvidence],
    thresholds: Thresholds,
    *,
    counted: bool = True,
    rivals: Sequence[int] = (),
    others_on_shortest: bool | None = None,
) -> Finding:
    """The combined rule over seeds: every measurement of the audit, the strongest first.

    1. harmful if removing the subgoal clearly speeds learning (``Votes.effect == "harm"``);
    2. harmful if following it is longer than the learnt policy's path in most seeds with a
       walk (``Votes.detour == "harm"``);
    3. harmful if following it is longer than a shortest path in most seeds and, of the
       subgoals for which that holds, it is the one whose removal brings the optimal path
       sooner in the most seeds, more than it delays it (``Votes.blame == "harm"``);
    4. harmful if in most seeds the agent found an optimal path without using it: its walk
       failed and removing it did not delay the optimal path (``Votes.unused == "harm"``);
    5. harmful if following it is longer than a shortest path in most seeds, removing it
       changed no seed's first optimal episode, and every other subgoal's walk is on a
       shortest path in most seeds (``Votes.excess == "harm"``);
    6. harmful if in most seeds the agent learnt a shortest path with it out of reach but
       none with it only left out of the graph (``Votes.avoided == "harm"``);
    7. harmful if no seed witnessed it on a path no longer than the learnt one and the share
       or d says harmful in most seeds;
    8. else helpful if it helps in more seeds than not, else redundant-but-harmless.

    Args:
        evidence: one per seed.
        thresholds: the thresholds (``share``, ``decayed``, ``soft``, ``gap``, ``level``).
        counted: whether the trials kept the control's verdict counts.
        rivals: as for :func:`votes` (none: no other subgoal competes for the blame).
        others_on_shortest: as for :func:`votes` (None: not known, no excess vote).

    Returns:
        One of :data:`FINDINGS`.

    Raises:
        ParameterError: no seeds.
    """
    v = votes(
        evidence, thresholds, counted=counted, rivals=rivals, others_on_shortest=others_on_shortest
    )
    if "harm" in v.harm_votes:
        return "harmful"
    if not v.witnessed and "harm" in (v.share, v.d):
        return "harmful"
    helped = sum(effect(e) > 0 for e in evidence)
    return "helpful" if 2 * helped > len(evidence) else "redundant-but-harmless"


@dataclass(frozen=True)
class Agreement:
    """A finding over seeds and how sure it is.

    Attributes:
        finding: the finding over seeds (:func:`combine`).
        agree: the number of seeds whose own finding it is.
        seeds: the number of seeds.
        low, high: the 95% percentile bootstrap interval of the fraction agreeing.
        stability: the fraction of bootstrap resamples whose combined finding is the same.
        harm_agree: the number of seeds that give the same answer to "harmful or not".
        harm_low, harm_high: the 95% bootstrap interval of that fraction.
    """

    finding: Finding
    agree: int
    seeds: int
    low: float
    high: float
    stability: float
    harm_agree: int
    harm_low: float
    harm_high: float

    @property
    def fraction(self) -> float:
        """The fraction of seeds that agree with the finding."""
        return self.agree / self.seeds

    @property
    def confident(self) -> bool:
        """Whether the lower end of the finding's interval is above one half."""
        return self.low > 0.5

    @property
    def harm_confident(self) -> bool:
        """Whether the lower end of the "harmful or not" interval is above one half."""
        return self.harm_low > 0.5


def _interval(statistics: FloatArray) -> tuple[float, float]:
    return percentile_interval(statistics, tails(CONFIDENCE_LEVEL))


def agreement(
    labels: Sequence[Finding],
    *,
    seed: int = 0,
    resamples: int = BOOTSTRAP_RESAMPLES,
    finding: Finding | None = None,
) -> Agreement:
    """The finding over seeds, with the fractions agreeing and their bootstrap intervals.

    The seeds are resampled with replacement ``resamples`` times by
    ``numpy.random.default_rng(seed)``; each interval is the 2.5 and 97.5 percentiles.

    Args:
        labels: one finding per seed.
        seed: the seed of the numpy Generator that draws the resamples.
        resamples: the number of bootstrap resamples of the seeds.
        finding: the finding over seeds when a rule other than :func:`combine` gave it (the
            combined rule); the fractions then count the seeds agreeing with it.

    Returns:
        The agreement (deterministic for a given ``seed``).

    Raises:
        ParameterError: no labels, or resamples < 1.
    """
    finding = combine(labels) if finding is None else finding
    n = len(labels)
    codes = np.array([FINDINGS.index(v) for v in labels])
    draws = resample(codes, seed=seed, resamples=resamples)
    harmful, redundant, helpful = ((draws == k).sum(axis=1) for k in range(len(FINDINGS)))
    winners = np.where(2 * harmful > n, 0, np.where(helpful > redundant, 2, 1))
    target = FINDINGS.index(finding)
    counts = (harmful, redundant, helpful)[target]
    low, high = _interval(counts / n)
    harm_counts = harmful if finding == "harmful" else n - harmful
    harm_low, harm_high = _interval(harm_counts / n)
    harm_agree = labels.count("harmful")
    return Agreement(
        finding=finding,
        agree=labels.count(finding),
        seeds=n,
        low=low,
        high=high,
        stability=float(np.mean(winners == target)),
        harm_agree=harm_agree if finding == "harmful" else n - harm_agree,
        harm_low=harm_low,
        harm_high=harm_high,
    )


def bootstrap_median(
    values: Sequence[float], *, seed: int = 0, resamples: int = BOOTSTRAP_RESAMPLES
) -> tuple[float, float]:
    """The 95% percentile bootstrap interval of the median of ``values``.

    Raises:
        ParameterError: no values, or resamples < 1.
    """
    if not values:
        raise ParameterError("a median needs at least one value")
    xs = np.asarray(values, dtype=np.float64)
    return _interval(np.median(resample(xs, seed=seed, resamples=resamples), axis=1))
