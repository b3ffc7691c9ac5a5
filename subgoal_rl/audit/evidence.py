"""From the outcomes of a plan's trials to the report: the rule applied to each subgoal.

:class:`FullTrials` is what the full-graph trials measured over the seeds; :func:`assemble`
reads it and the leave-one-out trials and applies the audit rule
(:mod:`subgoal_rl.audit.rule`) to each subgoal.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, TypeVar

import numpy as np

from subgoal_rl import validate
from subgoal_rl.audit.plan import AuditPlan
from subgoal_rl.audit.report import AuditReport, SubgoalAudit
from subgoal_rl.audit.rule import (
    SeedEvidence,
    Thresholds,
    agreement,
    bootstrap_median,
    censored,
    combine,
    combined_finding,
    decayed,
    faster_without,
    log10_d,
    off_shortest,
    on_shortest,
    seed_finding,
    votes,
)
from subgoal_rl.audit.trials import TrialOutcome, TrialRequest
from subgoal_rl.errors import ParameterError
from subgoal_rl.extensions import harm_share
from subgoal_rl.trials.bootstrap import BOOTSTRAP_RESAMPLES
from subgoal_rl.trials.jobs import encode_runs
from subgoal_rl.validate import FloatArray, IntArray

_T = TypeVar("_T")


def _d_at(outcome: TrialOutcome, horizon: int, n: int) -> FloatArray:
    """The d history of a full trial, checked to hold ``horizon`` episodes of n columns."""
    hist = np.asarray(outcome.history("d"), dtype=np.float64)
    if hist.ndim != 2 or hist.shape[0] < horizon or hist.shape[1] != n:
        raise ParameterError(
            f"a full trial must return a d history of shape ({horizon}, {n}), got {hist.shape}"
        )
    return hist[:horizon]


def _verdict_counts(outcome: TrialOutcome, n: int) -> IntArray | None:
    """The (redundant, harmful) counts of a full trial, shape (n, 2), or None if it kept none.

    Raises:
        ParameterError: counts of another shape, or negative.
    """
    raw = getattr(outcome, "verdicts", None)
    counts = None if raw is None else np.asarray(raw)
    if counts is None or counts.size == 0:
        return None
    if counts.shape != (n, 2) or counts.dtype.kind not in "iu" or (counts < 0).any():
        raise ParameterError(
            f"a full trial's verdicts must be {n} pairs of counts >= 0, got {validate.shown(raw)}"
        )
    return counts.astype(np.int64)


def _walks(outcome: TrialOutcome, n: int) -> Sequence[int | None] | None:
    """The steps of the walk through each subgoal in a full trial (None where it failed), or
    None if the trial measured no walks.

    Raises:
        ParameterError: walks of another length.
    """
    walks: Sequence[int | None] | None = getattr(outcome, "walks", None)
    if walks is None or (not walks and n):
        return None
    if len(walks) != n:
        raise ParameterError(f"a full trial's walks must be {n} lengths, got {len(walks)}")
    return walks


def _detours(outcome: TrialOutcome, n: int) -> tuple[int | None, ...] | None:
    """The learnt detour of each subgoal in a full trial: the walk through it minus the greedy
    walk on Q_A (None where either failed); None if the trial measured no walks.

    Raises:
        ParameterError: walks of another length.
    """
    walks = _walks(outcome, n)
    if walks is None:
        return None
    final = getattr(outcome, "final_length", None)
    lengths = getattr(outcome, "greedy_lengths", None)
    if final is None and lengths is not None:
        final = lengths()[-1]
    return tuple(None if w is None or final is None else int(w) - int(final) for w in walks)


def _excesses(outcome: TrialOutcome, n: int) -> tuple[int | None, ...] | None:
    """The walk through each subgoal in a full trial minus a shortest path (None where the
    walk failed); None if the trial measured no walks or no shortest length.

    Raises:
        ParameterError: walks of another length.
    """
    walks = _walks(outcome, n)
    shortest = getattr(outcome, "optimal_length", None)
    if walks is None or shortest is None:
        return None
    return tuple(None if w is None else int(w) - int(shortest) for w in walks)


def _walked(outcome: TrialOutcome, n: int) -> tuple[bool, ...] | None:
    """Whether the walk through each subgoal in a full trial reached the end; None if the
    trial measured no walks.

    Raises:
        ParameterError: walks of another length.
    """
    walks = _walks(outcome, n)
    return None if walks is None else tuple(w is not None for w in walks)


@dataclass(frozen=True)
class FullTrials:
    """What the full-graph trials of an audit measured, one entry per seed.

    Attributes:
        horizon: the episodes of each trial (d_i is read after the last).
        finals: d at the horizon, shape (seeds, n).
        histories: d after each episode, shape (horizon, n) per seed.
        optimal_with: the first optimal episode (None: not within the horizon).
        counts: the (redundant, harmful) verdict counts, shape (n, 2) per seed, or None if
            some trial kept none.
        walks: the learnt detour of each subgoal per seed (:func:`_detours`), or None if some
            trial measured no walks.
        excess: the walk through each subgoal minus a shortest path, per seed
            (:func:`_excesses`), or None if some trial measured no walks or shortest length.
        walked: whether the walk through each subgoal reached the end, per seed
            (:func:`_walked`), or None if some trial measured no walks.
    """

    horizon: int
    finals: FloatArray
    histories: tuple[FloatArray, ...]
    optimal_with: tuple[int | None, ...]
    counts: tuple[IntArray, ...] | None
    walks: tuple[tuple[int | None, ...], ...] | None
    excess: tuple[tuple[int | None, ...], ...] | None = None
    walked: tuple[tuple[bool, ...], ...] | None = None

    @classmethod
    def of(cls, outcomes: Sequence[TrialOutcome], horizon: int, n: int) -> FullTrials:
        """The measurements of the full-graph outcomes, checked.

        Raises:
            ParameterError: an outcome of the wrong shape.
        """
        histories = tuple(_d_at(o, horizon, n) for o in outcomes)
        tallies = [_verdict_counts(o, n) for o in outcomes]
        measured = [_detours(o, n) for o in outcomes]
        return cls(
            horizon=horizon,
            finals=np.array([h[-1] for h in histories]).reshape(len(histories), n),
            histories=histories,
            optimal_with=tuple(o.first_optimal for o in outcomes),
            counts=_all_or_none(tallies),
            walks=_all_or_none(measured),
            excess=_all_or_none([_excesses(o, n) for o in outcomes]),
            walked=_all_or_none([_walked(o, n) for o in outcomes]),
        )


def _all_or_none(values: Sequence[_T | None]) -> tuple[_T, ...] | None:
    """The values, or None if any of them is None."""
    kept = tuple(v for v in values if v is not None)
    return kept if len(kept) == len(values) else None


def best_length(outcome: TrialOutcome) -> int | None:
    """The shortest greedy walk of a trial over its episodes (its last one when the outcome
    keeps no history; None: no walk reached the goal)."""
    lengths = getattr(outcome, "greedy_lengths", None)
    if lengths is None:
        final: int | None = getattr(outcome, "final_length", None)
        return final
    reached = [int(x) for x in lengths() if x is not None]
    return min(reached) if reached else None


def avoided_optimal(avoiding: TrialOutcome, without: TrialOutcome) -> bool:
    """Whether the avoidance trial learnt a shortest path of the world while the trial without
    the subgoal never did: the latter's greedy path never became optimal, and the former's
    shortest walk is as short as the world's shortest path (the ``optimal_length`` of the
    trial without the subgoal; False when that is not known)."""
    shortest = getattr(without, "optimal_length", None)
    return (
        shortest is not None
        and without.first_optimal is None
        and best_length(avoiding) == shortest
    )


def _seed_evidence(
    i: int,
    without: Sequence[TrialOutcome],
    full: FullTrials,
    avoiding: Sequence[TrialOutcome] | None = None,
) -> list[SeedEvidence]:
    """Each seed's evidence on subgoal i: the full trials' measurements (column i), the
    trials without it and, if run, the avoidance trials."""
    finals, counts, walks, excess = full.finals, full.counts, full.walks, full.excess
    others = [[float(x) for k, x in enumerate(row) if k != i] for row in finals]
    shares = () if counts is None else tuple(harm_share(int(c[i, 0]), int(c[i, 1])) for c in counts)
    return [
        SeedEvidence(
            float(finals[s, i]),
            tuple(others[s]),
            full.optimal_with[s],
            w.first_optimal,
            full.horizon,
            shares[s] if shares else None,
            None if walks is None else walks[s][i],
            None if excess is None else excess[s][i],
            None if full.walked is None else full.walked[s][i],
            None if avoiding is None else avoided_optimal(avoiding[s], w),
        )
        for s, w in enumerate(without)
    ]


def rivals(evidence: Sequence[Sequence[SeedEvidence]], i: int) -> tuple[int, ...]:
    """The rivals of subgoal i for the blame (:class:`~subgoal_rl.audit.rule.Votes`):
    :func:`~subgoal_rl.audit.rule.faster_without` of every other subgoal for which
    :func:`~subgoal_rl.audit.rule.off_shortest` holds.

    Args:
        evidence: each subgoal's seed evidence, in subgoal order.
        i: the subgoal's index.

    Returns:
        The rivals' counts, in subgoal order.
    """
    return tuple(faster_without(e) for k, e in enumerate(evidence) if k != i and off_shortest(e))


def others_on_shortest(evidence: Sequence[Sequence[SeedEvidence]], i: int) -> bool:
    """Whether :func:`~subgoal_rl.audit.rule.on_shortest` holds for every subgoal but i (True
    for a graph of one subgoal): what the excess vote of subgoal i needs
    (:class:`~subgoal_rl.audit.rule.Votes`).

    Args:
        evidence: each subgoal's seed evidence, in subgoal order.
        i: the subgoal's index.
    """
    return all(on_shortest(e) for k, e in enumerate(evidence) if k != i)


def _subgoal_audit(
    name: str,
    i: int,
    requests: Sequence[TrialRequest],
    without: Sequence[TrialOutcome],
    graph_evidence: Sequence[Sequence[SeedEvidence]],
    full: FullTrials,
    rule: Thresholds,
    bootstrap: Mapping[str, int],
) -> SubgoalAudit:
    """The rule applied to subgoal i: the seed evidence of every subgoal of the graph (its
    own, and the others' for the blame and the excess vote), the full trials and the trials
    without it."""
    evidence = graph_evidence[i]
    rival, on_paths = rivals(graph_evidence, i), others_on_shortest(graph_evidence, i)
    finals, horizon, counts, walks = full.finals, full.horizon, full.counts, full.walks
    n = finals.shape[1]
    others = [e.d_others for e in evidence]
    shares = tuple(e.harm_share for e in evidence) if counts is not None else ()
    labels = tuple(seed_finding(e, rule) for e in evidence)
    paper = replace(rule, evidence="d")
    d_finding = combine([seed_finding(e, paper) for e in evidence])
    counted = counts is not None
    tally = votes(evidence, rule, counted=counted, rivals=rival, others_on_shortest=on_paths)
    finding = (
        combined_finding(evidence, rule, counted=counted, rivals=rival, others_on_shortest=on_paths)
        if rule.evidence == "combined"
        else None
    )
    d_final = tuple(float(x) for x in finals[:, i])
    effect = tuple(
        censored(e.without_optimal, horizon) - censored(e.with_optimal, horizon) for e in evidence
    )
    q25, _, q75 = (
        statistics.quantiles(d_final, n=4, method="inclusive")
        if len(d_final) > 1
        else (d_final[0],) * 3
    )
    seed, resamples = bootstrap["seed"], bootstrap["resamples"]
    log_low, log_high = bootstrap_median(
        [log10_d(d) for d in d_final], seed=seed, resamples=resamples
    )
    eff_low, eff_high = bootstrap_median([float(e) for e in effect], seed=seed, resamples=resamples)
    return SubgoalAudit(
        name=name,
        without=requests[0].subgoals,
        d_final=d_final,
        d_history=tuple(encode_runs(h[:, i].tolist()) for h in full.histories),
        d_median=float(statistics.median(d_final)),
        d_q25=float(q25),
        d_q75=float(q75),
        d_min=min(d_final),
        d_max=max(d_final),
        log10_median_low=log_low,
        log10_median_high=log_high,
        relative_log10=None
        if n == 1
        else tuple(log10_d(d) - log10_d(max(o)) for d, o in zip(d_final, others, strict=True)),
        decayed=tuple(decayed(e.d, e.d_others, rule) for e in evidence),
        arrival_without=tuple(w.first_arrival for w in without),
        optimal_without=tuple(w.first_optimal for w in without),
        effect=effect,
        effect_median=float(statistics.median(effect)),
        effect_low=eff_low,
        effect_high=eff_high,
        labels=labels,
        agreement=agreement(labels, seed=seed, resamples=resamples, finding=finding),
        votes=tally,
        judged=() if counts is None else tuple(int(c[i].sum()) for c in counts),
        harm_share=shares,
        detour=() if walks is None else tuple(w[i] for w in walks),
        d_finding=d_finding,
    )


MAX_RESAMPLES = 1_000_000
"""The most bootstrap resamples of an audit (each draws one mean per seed)."""


def check_arguments(thresholds: object, seed: object, resamples: object) -> None:
    """Check the arguments of :func:`assemble` that are not the trials: ``thresholds`` None or
    a :class:`Thresholds`, the bootstrap's seed an integer >= 0 (as numpy's SeedSequence
    takes) and its resamples 1..:data:`MAX_RESAMPLES`. :func:`subgoal_rl.api.audit_subgoals`
    calls it before any trial runs.

    Raises:
        ParameterError: one outside its domain.
    """
    if thresholds is not None and not isinstance(thresholds, Thresholds):
        raise ParameterError(
            "thresholds must be a Thresholds (subgoal_rl.audit.rule), got "
            f"{type(thresholds).__name__}"
        )
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ParameterError(f"bootstrap_seed must be an integer >= 0, got {validate.shown(seed)}")
    if (
        isinstance(resamples, bool)
        or not isinstance(resamples, int | np.integer)
        or not 1 <= resamples <= MAX_RESAMPLES
    ):
        raise ParameterError(
            f"resamples must be an integer 1..{MAX_RESAMPLES}, got {validate.shown(resamples)}"
        )


def assemble(
    plan: AuditPlan,
    outcome: Callable[[TrialRequest], TrialOutcome],
    *,
    thresholds: Thresholds | None = None,
    bootstrap_seed: int = 0,
    resamples: int = BOOTSTRAP_RESAMPLES,
    provenance: Mapping[str, Any] | None = None,
) -> AuditReport:
    """Apply the audit rule to the outcomes of a plan's trials.

    Args:
        plan: the audit's trials.
        outcome: the outcome of each request of the plan (see :func:`execute`).
        thresholds: the thresholds of the rule (default :class:`Thresholds`).
        bootstrap_seed: the seed of the bootstrap's numpy Generator.
        resamples: the bootstrap resamples.
        provenance: where the trials came from.

    Returns:
        The report.

    Raises:
        ParameterError: invalid thresholds, a bootstrap seed that is not an integer >= 0,
            resamples outside 1..:data:`MAX_RESAMPLES`, or an outcome of the wrong shape.
    """
    check_arguments(thresholds, bootstrap_seed, resamples)
    rule = (thresholds or Thresholds()).checked()
    full_outcomes = [outcome(r) for r in plan.full]
    full = FullTrials.of(full_outcomes, plan.horizon, plan.graph.n)
    if rule.evidence == "share" and full.counts is None:
        raise ParameterError(
            "the rule's evidence 'share' needs the verdict counts of every full-graph trial "
            "(an outcome's verdicts, shape (n, 2)); these trials kept none"
        )
    bootstrap = {"seed": bootstrap_seed, "resamples": resamples}
    without = [[outcome(r) for r in plan.without[i]] for i in range(plan.graph.n)]
    avoiding = [[outcome(r) for r in requests] for requests in plan.avoiding] or None
    evidence = [
        _seed_evidence(i, w, full, None if avoiding is None else avoiding[i])
        for i, w in enumerate(without)
    ]
    audits = [
        _subgoal_audit(
            name,
            i,
            plan.without[i],
            without[i],
            evidence,
            full,
            rule,
            bootstrap,
        )
        for i, name in enumerate(plan.graph.subgoals)
    ]
    none = [outcome(r) for r in plan.none]
    return AuditReport(
        world=plan.world,
        subgoals=plan.subgoals,
        seeds=plan.seeds,
        horizon=plan.horizon,
        config=plan.config,
        thresholds=rule,
        bootstrap_seed=bootstrap_seed,
        resamples=resamples,
        arrival_with=tuple(o.first_arrival for o in full_outcomes),
        optimal_with=full.optimal_with,
        arrival_none=tuple(o.first_arrival for o in none),
        optimal_none=tuple(o.first_optimal for o in none),
        subgoal_audits=tuple(audits),
        provenance=dict(provenance or {}),
    )
