"""The audit's results: :class:`SubgoalAudit` per subgoal and :class:`AuditReport`, both
JSON-able with exact floats."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from subgoal_rl import records
from subgoal_rl.audit.rule import (
    Agreement,
    Finding,
    Thresholds,
    Votes,
)
from subgoal_rl.config import OMIT_WHEN_DEFAULT, LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.trials.jobs import Runs, decode_runs
from subgoal_rl.validate import FloatArray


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
        labels: the finding of each seed.
        agreement: the finding over seeds and its confidence.
        votes: what each piece of evidence says over the seeds (:class:`Votes`).
        judged: per seed, the control's verdicts on this subgoal in the full-graph trial
            (redundant + harmful; empty when the trials keep no counts).
        harm_share: per seed, the harm share of (E-3.1) (None: never judged; empty as
            ``judged``).
        detour: per seed, the learnt detour: the steps of the walk through the subgoal minus
            those of the greedy walk on Q_A after the full trial (None: a walk failed; empty
            when the trials measure no walks).
        d_finding: the finding of the paper's signal alone (the rule with ``evidence="d"``),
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
    labels: tuple[Finding, ...]
    agreement: Agreement
    votes: Votes
    judged: tuple[int, ...] = field(default=(), metadata=OMIT_WHEN_DEFAULT)
    harm_share: tuple[float | None, ...] = field(default=(), metadata=OMIT_WHEN_DEFAULT)
    detour: tuple[int | None, ...] = field(default=(), metadata=OMIT_WHEN_DEFAULT)
    d_finding: Finding | None = field(default=None, metadata=OMIT_WHEN_DEFAULT)

    @property
    def finding(self) -> Finding:
        """The finding over seeds."""
        return self.agreement.finding

    @property
    def confident(self) -> bool:
        """Whether the finding is confident: most bootstrap resamples of the seeds agree
        (:attr:`Agreement.confident`), no piece of evidence contradicts another, and some
        trial found an optimal path (:attr:`Votes.no_optimal_path` is False)."""
        return (
            self.agreement.confident and not self.votes.disagree and not self.votes.no_optimal_path
        )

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
        data["finding"] = self.finding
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

    def findings(self) -> dict[str, Finding]:
        """The finding of each subgoal by name."""
        return {s.name: s.finding for s in self.subgoal_audits}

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

    def seed_rows(self) -> list[dict[str, Any]]:
        """One dict per (subgoal, seed), in graph and seed order: the rows of :meth:`to_frame`.

        Keys: ``subgoal``, ``seed``, ``d`` (d_i at the horizon), ``decayed``,
        ``optimal_without``, ``effect``, ``label`` (the seed's finding), ``harm_share`` and
        ``detour`` (None where not measured), and ``finding``, the finding over the seeds.
        """
        rows = []
        for sub in self.subgoal_audits:
            for k, seed in enumerate(self.seeds):
                rows.append(
                    {
                        "subgoal": sub.name,
                        "seed": seed,
                        "d": sub.d_final[k],
                        "decayed": sub.decayed[k],
                        "optimal_without": sub.optimal_without[k],
                        "effect": sub.effect[k],
                        "label": sub.labels[k],
                        "harm_share": sub.harm_share[k] if sub.harm_share else None,
                        "detour": sub.detour[k] if sub.detour else None,
                        "finding": sub.finding,
                    }
                )
        return rows

    def to_frame(self) -> Any:
        """The audit as a pandas DataFrame, one row per (subgoal, seed) (:meth:`seed_rows`).

        Raises:
            ModuleNotFoundError: pandas is not installed (it is optional).
        """
        return records.data_frame(
            "AuditReport.to_frame",
            self.seed_rows(),
            instead="AuditReport.seed_rows() gives the same rows as dicts",
        )

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> AuditReport:
        """The inverse of :meth:`to_json`."""
        return records.from_json(cls, data)
