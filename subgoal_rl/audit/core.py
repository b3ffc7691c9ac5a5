"""The subgoal audit: which subgoals of a graph are harmful, redundant or helpful, and how sure.

For a graph and N seeds the audit runs, with the same seeds and parameters:

- the full graph, for the horizon (d_i is read at the last episode);
- for each subgoal, the graph without it (:func:`leave_one_out`), until the greedy path is
  optimal (at most the horizon: only the episodes to first arrival and to the optimal path
  are needed, and they are those of a full-length run);
- no subgoal at all, likewise.

The trials are run by a :data:`Trials` function: :func:`grid_trials` runs them on a grid world
with :func:`subgoal_rl.experiments.backends.run_jobs`; any callable with the same contract (for
example one built on the Gymnasium adapter) can be passed to :func:`audit` instead.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from subgoal_rl import records, validate
from subgoal_rl._version import SPEC_VERSION, __version__
from subgoal_rl.audit.rule import (
    BOOTSTRAP_RESAMPLES,
    Agreement,
    AuditVerdict,
    SeedEvidence,
    Thresholds,
    Votes,
    agreement,
    bootstrap_median,
    censored,
    combine,
    combined_verdict,
    decayed,
    log10_d,
    seed_verdict,
    votes,
)
from subgoal_rl.config import OMIT_WHEN_DEFAULT, LearnConfig
from subgoal_rl.engine import resolve
from subgoal_rl.errors import ParameterError
from subgoal_rl.experiments import store
from subgoal_rl.experiments.backends import Cache, Job, Runs, decode_runs, encode_runs, run_jobs
from subgoal_rl.extensions import harm_share
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import subgoal_keys
from subgoal_rl.loop import Episodes
from subgoal_rl.validate import FloatArray, IntArray
from subgoal_rl.worlds import load_world

DEFAULT_HORIZON = 1000
HORIZONS: dict[str, int] = {"gw1": 10_000}
"""The horizon at which d_i is read, per built-in world (default :data:`DEFAULT_HORIZON`)."""

DEFAULT_SEEDS = 10


def default_horizon(world: str | None) -> int:
    """The default horizon of a world: 10000 episodes for gw1, else 1000 (``spec/protocol.md``)."""
    return HORIZONS.get(world or "", DEFAULT_HORIZON)


@dataclass(frozen=True)
class TrialRequest:
    """One trial the audit needs.

    Attributes:
        subgoals: the graph text; the d columns of the outcome follow the subgoal order of
            ``SubgoalGraph.parse(subgoals)``.
        config: the full parameters (seed, delta, ...). For a trial ``until_optimal``,
            ``episodes`` is 1 and ``max_episodes`` the horizon: learning may stop at the first
            optimal greedy path.
        until_optimal: only ``first_arrival`` and ``first_optimal`` are used.
    """

    subgoals: str
    config: LearnConfig
    until_optimal: bool


class TrialOutcome(Protocol):
    """What the audit reads of a trial (:class:`subgoal_rl.experiments.backends.Summary` is one).

    A full-graph outcome may also have ``verdicts``: the (redundant, harmful) verdict counts
    per subgoal, shape (n, 2) (``TrialResult.verdicts``); the rule's ``evidence="share"``
    needs them, and the report carries the harm shares when every full trial has them.
    """

    @property
    def first_arrival(self) -> int | None:
        """The first (1-based) episode whose greedy rollout reached the goal, or None."""

    @property
    def first_optimal(self) -> int | None:
        """The first (1-based) episode whose greedy rollout was optimal, or None."""

    def history(self, kind: str) -> FloatArray:
        """The history of ``"d"``: d after each episode, shape (episodes, n)."""


Trials = Callable[[Sequence[TrialRequest]], Sequence[TrialOutcome]]
"""Runs trials and returns one outcome per request, in order."""


@dataclass(frozen=True)
class ArrayOutcome:
    """A :class:`TrialOutcome` from plain values, e.g. of the Gymnasium adapter's result.

    Attributes:
        first_arrival: the first episode reaching the goal, or None.
        first_optimal: the first episode on an optimal path, or None.
        d: d after each episode, shape (episodes, n).
        verdicts: the (redundant, harmful) verdict counts per subgoal, shape (n, 2), or None
            (needed by the rule's ``evidence="share"``).
        walks: the steps of the walk through each subgoal after the trial
            (:func:`~subgoal_rl.loop.subgoal_walk`; None: failed), or None if not measured.
        final_length: the steps of the greedy walk on Q_A after the trial (None: failed).
    """

    first_arrival: int | None
    first_optimal: int | None
    d: FloatArray = field(repr=False, compare=False)
    verdicts: IntArray | None = field(default=None, repr=False, compare=False)
    walks: tuple[int | None, ...] | None = field(default=None, repr=False, compare=False)
    final_length: int | None = field(default=None, repr=False, compare=False)

    @classmethod
    def of(cls, result: Episodes) -> ArrayOutcome:
        """The outcome of a trial result with the fields of
        :class:`~subgoal_rl.loop.Episodes` (the Gymnasium adapter's :class:`AdapterResult`):
        its walks, if it has them, and the last greedy length."""
        walks = getattr(result, "walks", None)
        lengths = result.greedy_lengths
        return cls(
            result.first_arrival,
            result.first_optimal,
            result.d,
            result.verdicts,
            None if walks is None else tuple(walks),
            lengths[-1] if lengths else None,
        )

    def history(self, kind: str) -> FloatArray:
        """The d history (``kind`` must be ``"d"``).

        Raises:
            ParameterError: another kind.
        """
        if kind != "d":
            raise ParameterError(f"an ArrayOutcome keeps only the d history, not {kind!r}")
        return np.asarray(self.d, dtype=np.float64)


def grid_trials(
    world: str,
    *,
    engine: str = "auto",
    workers: int | None = None,
    cache: Cache | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Trials:
    """The trials function of a grid world: each request becomes a runner :class:`Job`.

    Args:
        world: a built-in world name or a map path.
        engine: the learning engine.
        workers: worker processes (default: all cores).
        cache: where finished trials are looked up and kept.
        progress: called with (finished, total).

    Returns:
        A :data:`Trials` function running the requests with :func:`run_jobs`.
    """

    def run(requests: Sequence[TrialRequest]) -> Sequence[TrialOutcome]:
        jobs = [Job(world, r.subgoals, r.config, engine) for r in requests]
        return run_jobs(jobs, workers=workers, progress=progress, cache=cache)

    return run


def leave_one_out(graph: SubgoalGraph, name: str) -> SubgoalGraph:
    """The graph without subgoal ``name``: its upstream subgoals lead to its downstream ones.

    Args:
        graph: the subgoal graph.
        name: the subgoal to remove.

    Returns:
        The graph on the other subgoals (index order kept) where every direct predecessor of
        ``name`` has an edge to every direct successor of it (a subgoal or F).

    Raises:
        GraphError: ``name`` is not a subgoal of the graph.
    """
    graph.index(name)
    g = graph.digraph
    upstream, downstream = list(g.predecessors(name)), list(g.successors(name))
    g.remove_node(name)
    g.add_edges_from((u, v) for u in upstream for v in downstream)
    return SubgoalGraph([n for n in graph.subgoals if n != name], list(g.edges))


@dataclass(frozen=True)
class AuditPlan:
    """The trials of one audit.

    Attributes:
        world: the world's name or path (a label only when the trials are not a grid's).
        subgoals: the graph text as given.
        graph: the parsed graph.
        seeds: the seeds.
        horizon: the episodes of the full-graph trials.
        config: the base parameters (seed, episodes and delta are set per trial).
        full: the full-graph trial of each seed.
        without: per subgoal (graph order), the leave-one-out trial of each seed.
        none: the trial without subgoals of each seed.
    """

    world: str
    subgoals: str
    graph: SubgoalGraph
    seeds: tuple[int, ...]
    horizon: int
    config: LearnConfig
    full: tuple[TrialRequest, ...]
    without: tuple[tuple[TrialRequest, ...], ...]
    none: tuple[TrialRequest, ...]

    def requests(self) -> list[TrialRequest]:
        """Every request of the plan (full, then leave-one-out per subgoal, then none)."""
        out = list(self.full)
        for requests in self.without:
            out.extend(requests)
        out.extend(self.none)
        return out


def _delta_for(
    graph: SubgoalGraph, by_name: Mapping[str, float] | None
) -> tuple[float, ...] | None:
    return None if by_name is None else tuple(by_name[name] for name in graph.subgoals)


def plan_audit(
    world: str,
    subgoals: str,
    seeds: int | Sequence[int] = DEFAULT_SEEDS,
    episodes: int | None = None,
    config: LearnConfig | None = None,
) -> AuditPlan:
    """Plan the trials of an audit.

    ``config.delta``, if given, is per subgoal of the full graph and each leave-one-out graph
    keeps the values of its subgoals; None takes the default of I-9 for each graph.

    Args:
        world: the world (its default horizon is used when ``episodes`` is None).
        subgoals: the graph text.
        seeds: N (seeds 0..N-1) or the seeds.
        episodes: the horizon.
        config: the base parameters (default: the paper's).

    Returns:
        The plan.

    Raises:
        GraphError: an invalid or empty graph.
        ParameterError: invalid seeds, horizon or parameters.
    """
    graph = SubgoalGraph.parse(subgoals)
    validate.require_subgoals(graph.n, "the audit")
    seed_list = validate.seeds(seeds)
    horizon = default_horizon(world) if episodes is None else episodes
    base = replace(config or LearnConfig(), episodes=horizon, max_episodes=None)
    checked = base.checked(graph)
    by_name = None if base.delta is None else dict(zip(graph.subgoals, checked.delta, strict=True))

    def trials(g: SubgoalGraph, text: str, until_optimal: bool) -> tuple[TrialRequest, ...]:
        cfg = replace(base, delta=_delta_for(g, by_name))
        if until_optimal:
            cfg = replace(cfg, episodes=1, max_episodes=horizon)
        return tuple(TrialRequest(text, replace(cfg, seed=s), until_optimal) for s in seed_list)

    without = []
    for name in graph.subgoals:
        g = leave_one_out(graph, name)
        without.append(trials(g, g.to_text(), True))
    empty = SubgoalGraph.parse("none")
    return AuditPlan(
        world=world,
        subgoals=subgoals,
        graph=graph,
        seeds=seed_list,
        horizon=horizon,
        config=base,
        full=trials(graph, subgoals, False),
        without=tuple(without),
        none=trials(empty, "none", True),
    )


def _full_key(request: TrialRequest) -> tuple[SubgoalGraph, LearnConfig]:
    """The identity of the full-length trial whose measurements a request needs."""
    graph = SubgoalGraph.parse(request.subgoals)
    cfg = request.config
    if request.until_optimal:
        cfg = replace(cfg, episodes=cfg.checked(graph).max_episodes, max_episodes=None)
    return graph, cfg


@dataclass(frozen=True)
class Distinct:
    """The distinct trials of some requests, and which of them answers each request.

    An ``until_optimal`` request is answered by the full-length trial of the same graph and
    parameters when one is requested too (its first arrival and first optimal episodes are
    the same: learning is deterministic given the seed).

    Attributes:
        todo: the trials to run, each once.
        full: the identities of the full-length trials among the requests.
    """

    todo: tuple[TrialRequest, ...]
    full: frozenset[tuple[SubgoalGraph, LearnConfig]]

    @classmethod
    def of(cls, requests: Sequence[TrialRequest]) -> Distinct:
        """The distinct trials of ``requests``."""
        full = frozenset(_full_key(r) for r in requests if not r.until_optimal)
        unique: dict[tuple[SubgoalGraph, LearnConfig, bool], TrialRequest] = {}
        # Full-length requests first: a trial that answers both kinds must run full length.
        for r in sorted(requests, key=lambda r: r.until_optimal):
            unique.setdefault(_identity(r, full), r)
        return cls(tuple(unique.values()), full)

    def lookup(self, outcomes: Sequence[TrialOutcome]) -> Callable[[TrialRequest], TrialOutcome]:
        """The outcome of each request, given one outcome per trial of ``todo``, in order.

        Raises:
            ParameterError: not one outcome per trial.
        """
        if len(outcomes) != len(self.todo):
            raise ParameterError(
                f"the trials function returned {len(outcomes)} outcomes for "
                f"{len(self.todo)} requests"
            )
        by_key = {_identity(r, self.full): o for r, o in zip(self.todo, outcomes, strict=True)}
        return lambda request: by_key[_identity(request, self.full)]


def _identity(
    request: TrialRequest, full: frozenset[tuple[SubgoalGraph, LearnConfig]]
) -> tuple[SubgoalGraph, LearnConfig, bool]:
    """The trial that answers a request: its full-length identity, and whether it is short."""
    key = _full_key(request)
    return (*key, request.until_optimal and key not in full)


def execute(
    requests: Sequence[TrialRequest], trials: Trials
) -> Callable[[TrialRequest], TrialOutcome]:
    """Run each distinct trial once (:class:`Distinct`) and return the lookup of a request's
    outcome.

    Args:
        requests: the requests of one or several plans.
        trials: the function that runs trials.

    Returns:
        A function from a request (one of ``requests``) to its outcome.

    Raises:
        ParameterError: the trials function returned the wrong number of outcomes.
    """
    distinct = Distinct.of(requests)
    return distinct.lookup(list(trials(distinct.todo)))


@dataclass(frozen=True)
class SubgoalAudit:
    """The audit of one subgoal over the seeds.

    Attributes:
        name: the subgoal's name.
        without: the leave-one-out graph text.
        d_final: d_i at the horizon, per seed.
        d_history: d_i after each episode, per seed, run-length encoded.
        d_median, d_q25, d_q75, d_min, d_max: statistics of ``d_final``.
        log10_median_low, log10_median_high: 95% bootstrap interval of the median log10 d_i.
        relative_log10: per seed, log10 d_i minus log10 of the largest other d_j (None with
            a single subgoal).
        decayed: per seed, whether d_i decayed (the rule's first test).
        arrival_without, optimal_without: per seed, the first arrival and first optimal
            episodes without this subgoal (None: not within the horizon).
        effect: per seed, episodes to the optimal path without it minus with it (None counts
            as horizon + 1); positive: the subgoal speeds learning up.
        effect_median, effect_low, effect_high: its median and 95% bootstrap interval.
        labels: the verdict of each seed.
        agreement: the verdict over seeds and its confidence.
        votes: what each piece of evidence says over the seeds (:class:`Votes`).
        judged: per seed, the control's verdicts on this subgoal in the full-graph trial
            (redundant + harmful; empty when the trials keep no counts).
        harm_share: per seed, the harm share of (E-3.1) (None: never judged; empty as
            ``judged``).
        detour: per seed, the learnt detour: the steps of the walk through the subgoal minus
            those of the greedy walk on Q_A after the full trial (None: a walk failed; empty
            when the trials measure no walks).
        d_verdict: the verdict of the paper's signal alone (the rule with ``evidence="d"``),
            printed beside the report's own.
    """

    name: str
    without: str
    d_final: tuple[float, ...]
    d_history: tuple[Runs, ...] = field(repr=False)
    d_median: float
    d_q25: float
    d_q75: float
    d_min: float
    d_max: float
    log10_median_low: float
    log10_median_high: float
    relative_log10: tuple[float, ...] | None
    decayed: tuple[bool, ...]
    arrival_without: tuple[int | None, ...]
    optimal_without: tuple[int | None, ...]
    effect: tuple[int, ...]
    effect_median: float
    effect_low: float
    effect_high: float
    labels: tuple[AuditVerdict, ...]
    agreement: Agreement
    votes: Votes
    judged: tuple[int, ...] = field(default=(), metadata=OMIT_WHEN_DEFAULT)
    harm_share: tuple[float | None, ...] = field(default=(), metadata=OMIT_WHEN_DEFAULT)
    detour: tuple[int | None, ...] = field(default=(), metadata=OMIT_WHEN_DEFAULT)
    d_verdict: AuditVerdict | None = field(default=None, metadata=OMIT_WHEN_DEFAULT)

    @property
    def verdict(self) -> AuditVerdict:
        """The verdict over seeds."""
        return self.agreement.verdict

    @property
    def confident(self) -> bool:
        """Whether the verdict is confident: most bootstrap resamples of the seeds agree
        (:attr:`Agreement.confident`) and no piece of evidence contradicts another."""
        return self.agreement.confident and not self.votes.disagree

    def history(self) -> FloatArray:
        """d_i after each episode, shape (seeds, episodes)."""
        return np.array([decode_runs(runs) for runs in self.d_history], dtype=np.float64)

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (floats round-trip exactly; derived values added for readers)."""
        data: dict[str, Any] = records.to_json(self)
        data["agreement"] |= {
            "fraction": self.agreement.fraction,
            "confident": self.agreement.confident,
            "evidence_agrees": not self.votes.disagree,
            "harm_confident": self.agreement.harm_confident,
        }
        data["verdict"] = self.verdict
        return data

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> SubgoalAudit:
        """The inverse of :meth:`to_json` (the derived values are dropped)."""
        return records.from_json(cls, data)


@dataclass(frozen=True)
class AuditReport:
    """The result of an audit (JSON-able through :meth:`to_json` / :meth:`from_json`).

    Attributes:
        world: the world's name or path (or the label of a non-grid environment).
        subgoals: the graph text as given.
        seeds: the seeds.
        horizon: the episodes of the full-graph trials (d_i is read after the last).
        config: the base parameters.
        thresholds: the thresholds of the rule.
        bootstrap_seed, resamples: the bootstrap's Generator seed and resample count.
        arrival_with, optimal_with: per seed, first arrival and first optimal, full graph.
        arrival_none, optimal_none: the same without any subgoal.
        subgoal_audits: one per subgoal, in graph order.
        provenance: versions, engine, world hash, command, time.
    """

    world: str
    subgoals: str
    seeds: tuple[int, ...]
    horizon: int
    config: LearnConfig
    thresholds: Thresholds
    bootstrap_seed: int
    resamples: int
    arrival_with: tuple[int | None, ...]
    optimal_with: tuple[int | None, ...]
    arrival_none: tuple[int | None, ...]
    optimal_none: tuple[int | None, ...]
    subgoal_audits: tuple[SubgoalAudit, ...]
    provenance: dict[str, Any] = field(compare=False)

    def __str__(self) -> str:
        """The report as ``subgoal-rl audit`` prints it."""
        from subgoal_rl.audit.render import render

        return render(self)

    def verdicts(self) -> dict[str, AuditVerdict]:
        """The verdict of each subgoal by name."""
        return {s.name: s.verdict for s in self.subgoal_audits}

    def subgoal(self, name: str) -> SubgoalAudit:
        """The audit of subgoal ``name``.

        Raises:
            ParameterError: no such subgoal in the report.
        """
        for s in self.subgoal_audits:
            if s.name == name:
                return s
        raise ParameterError(f"no subgoal {name!r} in the audit of {self.subgoals!r}")

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (floats round-trip exactly)."""
        data: dict[str, Any] = records.to_json(self)
        data["subgoal_audits"] = [s.to_json() for s in self.subgoal_audits]
        return data

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> AuditReport:
        """The inverse of :meth:`to_json`."""
        return records.from_json(cls, data)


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


def _detours(outcome: TrialOutcome, n: int) -> tuple[int | None, ...] | None:
    """The learnt detour of each subgoal in a full trial: the walk through it minus the greedy
    walk on Q_A (None where either failed); None if the trial measured no walks.

    Raises:
        ParameterError: walks of another length.
    """
    walks = getattr(outcome, "walks", None)
    if walks is None or (not walks and n):
        return None
    if len(walks) != n:
        raise ParameterError(f"a full trial's walks must be {n} lengths, got {len(walks)}")
    final = getattr(outcome, "final_length", None)
    lengths = getattr(outcome, "greedy_lengths", None)
    if final is None and lengths is not None:
        final = lengths()[-1]
    return tuple(None if w is None or final is None else int(w) - int(final) for w in walks)


def _subgoal_audit(
    name: str,
    requests: Sequence[TrialRequest],
    without: Sequence[TrialOutcome],
    finals: FloatArray,
    i: int,
    history: Sequence[list[float]],
    optimal_with: Sequence[int | None],
    horizon: int,
    rule: Thresholds,
    bootstrap: Mapping[str, int],
    counts: Sequence[IntArray] | None,
    walks: Sequence[tuple[int | None, ...]] | None,
) -> SubgoalAudit:
    """The rule applied to subgoal i: its final d_i per seed (column i of ``finals``), the
    trials without it, its d history per seed and the full trials' verdict counts."""
    n = finals.shape[1]
    others = [[float(x) for k, x in enumerate(row) if k != i] for row in finals]
    shares = () if counts is None else tuple(harm_share(int(c[i, 0]), int(c[i, 1])) for c in counts)
    evidence = [
        SeedEvidence(
            float(finals[s, i]),
            tuple(others[s]),
            optimal_with[s],
            w.first_optimal,
            horizon,
            shares[s] if shares else None,
            None if walks is None else walks[s][i],
        )
        for s, w in enumerate(without)
    ]
    labels = tuple(seed_verdict(e, rule) for e in evidence)
    paper = replace(rule, evidence="d")
    d_verdict = combine([seed_verdict(e, paper) for e in evidence])
    counted = counts is not None
    tally = votes(evidence, rule, counted=counted)
    verdict = (
        combined_verdict(evidence, rule, counted=counted) if rule.evidence == "combined" else None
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
        d_history=tuple(encode_runs(h) for h in history),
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
        agreement=agreement(labels, seed=seed, resamples=resamples, verdict=verdict),
        votes=tally,
        judged=() if counts is None else tuple(int(c[i].sum()) for c in counts),
        harm_share=shares,
        detour=() if walks is None else tuple(w[i] for w in walks),
        d_verdict=d_verdict,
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
    """Apply the verdict rule to the outcomes of a plan's trials.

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
        ParameterError: invalid thresholds, or an outcome of the wrong shape.
    """
    rule = (thresholds or Thresholds()).checked()
    h, n = plan.horizon, plan.graph.n
    full = [outcome(r) for r in plan.full]
    d_hist = [_d_at(o, h, n) for o in full]
    finals = np.array([hist[-1] for hist in d_hist]).reshape(len(full), n)
    optimal_with = tuple(o.first_optimal for o in full)
    bootstrap = {"seed": bootstrap_seed, "resamples": resamples}
    tallies = [_verdict_counts(o, n) for o in full]
    counts = None if any(t is None for t in tallies) else [t for t in tallies if t is not None]
    measured = [_detours(o, n) for o in full]
    walks = None if any(m is None for m in measured) else [m for m in measured if m is not None]
    if rule.evidence == "share" and counts is None:
        raise ParameterError(
            "the rule's evidence 'share' needs the verdict counts of every full-graph trial "
            "(an outcome's verdicts, shape (n, 2)); these trials kept none"
        )
    audits = [
        _subgoal_audit(
            name,
            plan.without[i],
            [outcome(r) for r in plan.without[i]],
            finals,
            i,
            [hist[:, i].tolist() for hist in d_hist],
            optimal_with,
            h,
            rule,
            bootstrap,
            counts,
            walks,
        )
        for i, name in enumerate(plan.graph.subgoals)
    ]
    none = [outcome(r) for r in plan.none]
    return AuditReport(
        world=plan.world,
        subgoals=plan.subgoals,
        seeds=plan.seeds,
        horizon=h,
        config=plan.config,
        thresholds=rule,
        bootstrap_seed=bootstrap_seed,
        resamples=resamples,
        arrival_with=tuple(o.first_arrival for o in full),
        optimal_with=optimal_with,
        arrival_none=tuple(o.first_arrival for o in none),
        optimal_none=tuple(o.first_optimal for o in none),
        subgoal_audits=tuple(audits),
        provenance=dict(provenance or {}),
    )


def basic_provenance(engine: str | None = None) -> dict[str, Any]:
    """Versions (and the engine) for a report whose trials are not a grid world's."""
    out: dict[str, Any] = {"package_version": __version__, "spec_version": SPEC_VERSION}
    if engine is not None:
        out["engine"] = resolve(engine)
    return out


def plan_jobs(plan: AuditPlan, engine: str) -> list[Job]:
    """The runner jobs of a grid-world plan (for provenance)."""
    return [Job(plan.world, r.subgoals, r.config, engine) for r in plan.requests()]


def audit(
    world: str,
    subgoals: str,
    seeds: int | Sequence[int] = DEFAULT_SEEDS,
    episodes: int | None = None,
    *,
    config: LearnConfig | None = None,
    trials: Trials | None = None,
    engine: str = "auto",
    workers: int | None = None,
    cache: Cache | None = None,
    progress: Callable[[int, int], None] | None = None,
    thresholds: Thresholds | None = None,
    bootstrap_seed: int = 0,
    resamples: int = BOOTSTRAP_RESAMPLES,
) -> AuditReport:
    """Audit the subgoals of a graph over seeds (see the module docstring and docs/audit.md).

    Args:
        world: a built-in world name or a map path; with ``trials``, a label only.
        subgoals: the graph text, e.g. ``"key1 -> key2 -> F"``.
        seeds: N (seeds 0..N-1) or the seeds.
        episodes: the horizon (default :func:`default_horizon` of the world).
        config: the base parameters (default: the paper's; see :func:`plan_audit`).
        trials: the function running the trials (default :func:`grid_trials` of ``world``).
        engine, workers, cache, progress: passed to :func:`grid_trials`.
        thresholds: the thresholds of the rule.
        bootstrap_seed: the seed of the bootstrap's numpy Generator.
        resamples: the bootstrap resamples.

    Returns:
        The report.

    Raises:
        GraphError: an invalid or empty graph, or a subgoal not on the map.
        ParameterError: invalid seeds, horizon, parameters or thresholds.
        MapError: an invalid map file.
    """
    plan = plan_audit(world, subgoals, seeds, episodes, config)
    if trials is None:
        subgoal_keys(SubgoalGraph.parse(subgoals), load_world(world))
        run = grid_trials(world, engine=engine, workers=workers, cache=cache, progress=progress)
        prov = store.provenance(plan_jobs(plan, engine))
    else:
        run, prov = trials, basic_provenance()
    return assemble(
        plan,
        execute(plan.requests(), run),
        thresholds=thresholds,
        bootstrap_seed=bootstrap_seed,
        resamples=resamples,
        provenance=prov,
    )
