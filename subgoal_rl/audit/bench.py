"""The audit benchmark: audits of tasks whose answer is known, scored per rule and horizon.

Each split holds generated tasks (:mod:`subgoal_rl.audit.tasks`, one per family and generator
seed) and the subgoal rows of the paper's Tables 2-5 on the built-in worlds; every subgoal of
every graph is audited with the split's trial seeds at each horizon, and its finding under each
rule compared with the ground truth of :mod:`subgoal_rl.audit.truth` (wrong: on no shortest
path, so "harmful" is right; otherwise "harmful" is a false alarm). The calibration split and
the test split differ in both the generator seeds and the trial seeds (:data:`SPLITS`).

The family :data:`GYM` (:func:`run_gym`, extra ``gym`` with Minigrid) adds the structures of the
deterministic Gymnasium problems :data:`GYM_PROBLEMS`, audited with the split's trial seeds;
their truth is the problem's list of wrong subgoals (:func:`~subgoal_rl.audit.truth.named_truth`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from subgoal_rl import records
from subgoal_rl.audit.evidence import assemble
from subgoal_rl.audit.paper_validation import seed_span
from subgoal_rl.audit.plan import AuditPlan, plan_audit
from subgoal_rl.audit.report import AuditReport, SubgoalAudit
from subgoal_rl.audit.rule import EVIDENCE, Thresholds
from subgoal_rl.audit.tasks import FAMILIES, Task, generate_split
from subgoal_rl.audit.trials import Distinct, TrialOutcome, TrialRequest, execute, run_grid
from subgoal_rl.audit.truth import Truth, graph_truth, named_truth
from subgoal_rl.config import LearnConfig
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.paper import TABLE2, TABLE3, TABLE4, TABLE5
from subgoal_rl.trials.bootstrap import BOOTSTRAP_RESAMPLES
from subgoal_rl.trials.pools import Backend, Cache
from subgoal_rl.worlds import load_world

HORIZONS: tuple[int, ...] = (200, 500, 1000, 2000)
"""The horizons the benchmark audits at."""

PAPER = "paper"
"""The family name of the Tables 2-5 rows."""

STEP_COST = "step-cost"
"""The family name of the Tables 2-5 rows on the worlds with a step cost (``gw2-cost`` ...:
the same maps with ``!cost 0.01``, so the same shortest paths and the same truth)."""

GYM = "gym"
"""The family name of the structures of the Gymnasium problems :data:`GYM_PROBLEMS`."""

GYM_PROBLEMS: tuple[str, ...] = ("taxi", "doorkey5", "doorkey6")
"""The problems of the family :data:`GYM` (:data:`subgoal_rl.gym.problems.PROBLEMS`): the
deterministic ones with a wrong subgoal. FrozenLake 8x8 is left out: stochastic, each of its
trials runs the whole horizon on the adapter (``docs/audit.md``)."""

RULES: tuple[str, ...] = (*EVIDENCE, "never")
"""The rules scored: the audit's evidences (:data:`subgoal_rl.audit.rule.EVIDENCE`) and the
trivial baseline that never says harmful."""


@dataclass(frozen=True)
class Split:
    """A part of the benchmark: which generated tasks, and which trial seeds.

    Attributes:
        name: ``calibration``, ``test-1``, ``test``, ``test-2`` .. ``test-6``.
        task_seeds: the generator seeds (one task per family and seed).
        trial_seeds: the seeds of the learning trials of every audit.
    """

    name: str
    task_seeds: tuple[int, ...]
    trial_seeds: tuple[int, ...]


SPLITS: dict[str, Split] = {
    "calibration": Split("calibration", tuple(range(0, 5)), tuple(range(0, 10))),
    "test-1": Split("test-1", tuple(range(1000, 1005)), tuple(range(100, 110))),
    "test": Split("test", tuple(range(2000, 2005)), tuple(range(200, 210))),
    "test-2": Split("test-2", tuple(range(3200, 3205)), tuple(range(300, 310))),
    "test-3": Split("test-3", tuple(range(4303, 4308)), tuple(range(400, 410))),
    "test-4": Split("test-4", tuple(range(5400, 5405)), tuple(range(500, 510))),
    "test-5": Split("test-5", tuple(range(6504, 6509)), tuple(range(600, 610))),
    "test-6": Split("test-6", tuple(range(7602, 7607)), tuple(range(700, 710))),
}
"""The splits (``docs/audit.md``, "The audit benchmark"): the rule is chosen on ``calibration``;
``test-1`` was first run with the rule's first version and ``test`` with its second, and both
have been seen since; ``test-2`` was fixed before the blame was run on it, ``test-3`` before the
unused vote and ``test-4`` before the excess vote, and all three have been seen since; ``test-5``
was fixed before the rule with the confidence bin "no optimal path" was run on it, and seen
since; ``test-6`` was fixed before the avoidance vote was run on it."""


@dataclass(frozen=True)
class Audited:
    """One graph audited on one world at one horizon, with the truth of its subgoals.

    Attributes:
        task: the task's name (``table2``... for the paper's rows).
        family: the task's family (a generated one, :data:`PAPER`, :data:`STEP_COST` or
            :data:`GYM`).
        world: the world's name or map path, or the Gymnasium problem's name.
        graph: the graph text.
        horizon: the horizon.
        truth: the ground truth of each subgoal, by name.
        reports: the audit under each rule of :data:`RULES` but ``never``, by rule name.
    """

    task: str
    family: str
    world: str
    graph: str
    horizon: int
    truth: Mapping[str, Truth]
    reports: Mapping[str, AuditReport]


def paper_units() -> list[tuple[str, str, str]]:
    """(task, world, graph) of every subgoal row of Tables 2-5 with a subgoal."""
    out = []
    for table in (TABLE2, TABLE3, TABLE4, TABLE5):
        for row in table.rows:
            if SubgoalGraph.parse(row.subgoals).n:
                out.append((table.name, table.world, row.subgoals))
    return out


def write_maps(tasks: Sequence[Task], folder: Path) -> dict[str, str]:
    """Write each task's map to ``folder/NAME.txt``; return the paths by task name."""
    from subgoal_rl.trials import store

    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    for task in tasks:
        path = folder / f"{task.name}.txt"
        if not path.exists() or path.read_text(encoding="utf-8") != task.text:
            store.atomic_write_text(path, task.text)
        paths[task.name] = str(path)
    return paths


@dataclass(frozen=True)
class _Unit:
    task: str
    family: str
    world: str
    graph: str


def _units(split: Split, maps: Path) -> list[_Unit]:
    tasks = generate_split(split.task_seeds)
    paths = write_maps(tasks, maps)
    units = [_Unit(t.name, t.family, paths[t.name], g) for t in tasks for g in t.graphs]
    units += [_Unit(name, PAPER, world, g) for name, world, g in paper_units()]
    units += [_Unit(f"{name}-cost", STEP_COST, f"{w}-cost", g) for name, w, g in paper_units()]
    return units


def _run_plans(
    plans: Sequence[AuditPlan],
    engine: str,
    workers: int | None,
    cache: Cache | None,
    progress: Callable[[int, int], None] | None,
    backend: Backend | None = None,
) -> list[Callable[[TrialRequest], TrialOutcome]]:
    """Run the trials of every plan in one pool, each distinct trial of a world once."""
    by_world: dict[str, list[int]] = {}
    for k, plan in enumerate(plans):
        by_world.setdefault(plan.world, []).append(k)
    distinct = {
        world: Distinct.of([r for k in ks for r in plans[k].requests()])
        for world, ks in by_world.items()
    }
    pairs = [(w, r) for w, d in distinct.items() for r in d.todo]
    summaries = run_grid(
        pairs, engine=engine, workers=workers, cache=cache, progress=progress, backend=backend
    )
    lookups, start = {}, 0
    for world, d in distinct.items():
        lookups[world] = d.lookup(summaries[start : start + len(d.todo)])
        start += len(d.todo)
    return [lookups[plan.world] for plan in plans]


def run_split(
    split: Split,
    maps: Path,
    *,
    horizons: Sequence[int] = HORIZONS,
    config: LearnConfig | None = None,
    engine: str = "auto",
    workers: int | None = None,
    cache: Cache | None = None,
    progress: Callable[[int, int], None] | None = None,
    bootstrap_seed: int = 0,
    resamples: int = BOOTSTRAP_RESAMPLES,
    backend: Backend | None = None,
) -> list[Audited]:
    """Audit every graph of a split at every horizon.

    Args:
        split: the tasks and trial seeds.
        maps: the folder the generated maps are written to.
        horizons: the horizons.
        config: the base parameters (default: the paper's).
        engine, workers, cache, progress, backend: as for :func:`subgoal_rl.audit.core.audit`.
        bootstrap_seed, resamples: the bootstrap of every audit.

    Returns:
        One :class:`Audited` per (graph, horizon), in unit-major order.
    """
    units = _units(split, maps)
    keyed = [(u, h) for u in units for h in horizons]
    plans = [plan_audit(u.world, u.graph, split.trial_seeds, h, config) for u, h in keyed]
    lookups = _run_plans(plans, engine, workers, cache, progress, backend)
    worlds = {u.world: load_world(u.world) for u in units}
    truths = [graph_truth(worlds[plan.world], plan.graph) for plan in plans]
    return _audited(keyed, plans, lookups, truths, bootstrap_seed, resamples)


def _audited(
    keyed: Sequence[tuple[_Unit, int]],
    plans: Sequence[AuditPlan],
    lookups: Sequence[Callable[[TrialRequest], TrialOutcome]],
    truths: Sequence[Mapping[str, Truth]],
    bootstrap_seed: int,
    resamples: int,
) -> list[Audited]:
    """Apply every rule of :data:`EVIDENCE` to each plan's trials, beside its truth."""
    out = []
    for (unit, horizon), plan, lookup, truth in zip(keyed, plans, lookups, truths, strict=True):
        reports: dict[str, AuditReport] = {
            rule: assemble(
                plan,
                lookup,
                thresholds=Thresholds(evidence=rule),
                bootstrap_seed=bootstrap_seed,
                resamples=resamples,
            )
            for rule in EVIDENCE
        }
        out.append(Audited(unit.task, unit.family, unit.world, unit.graph, horizon, truth, reports))
    return out


def gym_units() -> list[tuple[str, str, str, tuple[str, ...]]]:
    """(task, problem, graph, wrong subgoals) of every structure of :data:`GYM_PROBLEMS`.

    Raises:
        ImportError: Gymnasium or Minigrid is not installed (extra ``gym``).
    """
    from subgoal_rl.gym.problems import PROBLEMS

    out = []
    for name in GYM_PROBLEMS:
        problem = PROBLEMS[name]()
        out += [(name, name, graph, problem.wrong) for graph in problem.structures.values()]
    return out


def run_gym(
    split: Split,
    *,
    horizons: Sequence[int] = HORIZONS,
    config: LearnConfig | None = None,
    workers: int | None = None,
    bootstrap_seed: int = 0,
    resamples: int = BOOTSTRAP_RESAMPLES,
) -> list[Audited]:
    """Audit every structure of :data:`GYM_PROBLEMS` at every horizon (family :data:`GYM`).

    The trials of a problem run in one pool of
    :func:`~subgoal_rl.audit.gym_trials.problem_trials`, each distinct trial once (they are
    not cached: the result cache holds trials of a map).

    Args:
        split: its trial seeds are those of every audit.
        horizons: the horizons.
        config: the base parameters (default: the paper's).
        workers: worker processes (default: all cores; 1 runs in this process).
        bootstrap_seed, resamples: the bootstrap of every audit.

    Returns:
        One :class:`Audited` per (graph, horizon), in unit-major order.

    Raises:
        ImportError: Gymnasium or Minigrid is not installed (extra ``gym``).
    """
    from subgoal_rl.audit.gym_trials import problem_trials

    units = gym_units()
    keyed = [(_Unit(task, GYM, name, graph), h) for task, name, graph, _ in units for h in horizons]
    plans = [
        plan_audit(u.world, u.graph, split.trial_seeds, h, config, avoid=False) for u, h in keyed
    ]
    by_problem = {
        name: execute(
            [r for p in plans if p.world == name for r in p.requests()],
            problem_trials(name, workers),
        )
        for name in GYM_PROBLEMS
    }
    wrong = {name: w for _, name, _, w in units}
    truths = [named_truth(plan.graph, wrong[plan.world]) for plan in plans]
    lookups = [by_problem[plan.world] for plan in plans]
    return _audited(keyed, plans, lookups, truths, bootstrap_seed, resamples)


def wilson(successes: int, trials: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of a proportion (95% by default); (0, 1) for no trials.

    Args:
        successes: the count of successes, 0 <= successes <= trials.
        trials: the count of trials.
        z: the standard normal quantile of the level.

    Returns:
        (low, high), within [0, 1].
    """
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    centre = p + z * z / (2 * trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials))
    scale = 1 + z * z / trials
    return max(0.0, (centre - half) / scale), min(1.0, (centre + half) / scale)


FAMILY_ORDER: tuple[str, ...] = (*FAMILIES, PAPER, STEP_COST, GYM)
"""The families in report order: the generated ones, then the paper's rows, then those rows
with a step cost, then the Gymnasium problems."""


@dataclass(frozen=True)
class Scored:
    """One subgoal of one audited graph at one horizon, with each rule's answer.

    Attributes:
        task, family, graph, subgoal, horizon: where it comes from.
        wrong: the ground truth: on no shortest path (``harmful`` is the right answer).
        detour: its detour in steps (inf: the key cannot be picked up on the way; nan:
            unknown, as for the family :data:`GYM`).
        harmful: per rule of :data:`RULES`, whether the rule called it harmful.
        finding: the combined rule's finding.
        confidence: the combined finding's confidence bin (:func:`confidence_bin`).
        optimal_found: whether some seed's trial, with the subgoal or without it, found an
            optimal path (not :func:`~subgoal_rl.audit.rule.no_optimal_path`; the avoidance
            trials are not read).
    """

    task: str
    family: str
    graph: str
    subgoal: str
    horizon: int
    wrong: bool
    detour: float
    harmful: Mapping[str, bool]
    finding: str
    confidence: str
    optimal_found: bool

    @property
    def right(self) -> bool:
        """Whether the combined rule's harm answer matches the truth."""
        return self.harmful["combined"] == self.wrong


CONFIDENCE_BINS: tuple[str, ...] = (
    "confident",
    "evidence disagrees",
    "no optimal path",
    "seeds split",
)
"""The confidence bins of a finding, the confident one first."""


def confidence_bin(audit: SubgoalAudit) -> str:
    """``evidence disagrees`` if two pieces of evidence disagree, else ``no optimal path`` if
    no trial found one (:attr:`~subgoal_rl.audit.rule.Votes.no_optimal_path`), else
    ``confident`` if the bootstrap interval of the seeds agreeing lies above one half, else
    ``seeds split``."""
    if audit.votes.disagree:
        return "evidence disagrees"
    if audit.votes.no_optimal_path:
        return "no optimal path"
    return "confident" if audit.agreement.confident else "seeds split"


def _optimal_found(report: AuditReport, audit: SubgoalAudit) -> bool:
    """Whether some seed's full-graph trial, or trial without the subgoal, found an optimal
    path (:func:`~subgoal_rl.audit.rule.no_optimal_path` does not hold; the avoidance trials
    are not read)."""
    trials = (*report.optimal_with, *audit.optimal_without)
    return any(episode is not None for episode in trials)


def score(audited: Sequence[Audited]) -> list[Scored]:
    """Every subgoal of every audit, with each rule's answer and the truth."""
    out = []
    for a in audited:
        combined = a.reports["combined"]
        for k, audit in enumerate(combined.subgoal_audits):
            harmful = {
                rule: rule != "never" and a.reports[rule].subgoal_audits[k].finding == "harmful"
                for rule in RULES
            }
            truth = a.truth[audit.name]
            out.append(
                Scored(
                    a.task,
                    a.family,
                    a.graph,
                    audit.name,
                    a.horizon,
                    truth.wrong,
                    truth.detour,
                    harmful,
                    audit.finding,
                    confidence_bin(audit),
                    _optimal_found(combined, audit),
                )
            )
    return out


@dataclass(frozen=True)
class Rate:
    """A count of successes out of trials, with its 95% Wilson interval."""

    hits: int
    trials: int

    def text(self) -> str:
        """``k/n (p%) [low, high]``, or ``-`` for no trials."""
        if not self.trials:
            return "-"
        low, high = wilson(self.hits, self.trials)
        return f"{self.hits}/{self.trials} [{low:.2f}, {high:.2f}]"


def rates(items: Sequence[Scored], rule: str) -> tuple[Rate, Rate]:
    """(detection, false alarms) of a rule: wrong subgoals called harmful, and correct ones."""
    wrong = [s for s in items if s.wrong]
    right = [s for s in items if not s.wrong]
    return (
        Rate(sum(s.harmful[rule] for s in wrong), len(wrong)),
        Rate(sum(s.harmful[rule] for s in right), len(right)),
    )


def _rule_header(*first: str) -> list[str]:
    """The header and rule lines of a table with ``first`` columns, then each rule's detection
    and false alarms."""
    names = [*first, *(f"{r}: {k}" for r in RULES for k in ("detected", "false alarms"))]
    return ["| " + " | ".join(names) + " |", "|---" * len(names) + "|"]


def _rule_cells(rows: Sequence[Scored]) -> list[str]:
    """Each rule's detection and false alarms over ``rows``, in the order of :data:`RULES`."""
    return [rate.text() for rule in RULES for rate in rates(rows, rule)]


def rate_table(items: Sequence[Scored], horizon: int) -> list[str]:
    """The Markdown table of detection and false alarms per family and rule at a horizon."""
    at = [s for s in items if s.horizon == horizon]
    lines = _rule_header("family")
    for family in (*FAMILY_ORDER, "all"):
        rows = at if family == "all" else [s for s in at if s.family == family]
        if not rows:
            continue
        name = f"**{family}**" if family == "all" else family
        lines.append(f"| {name} | " + " | ".join(_rule_cells(rows)) + " |")
    return lines


def found_table(items: Sequence[Scored]) -> list[str]:
    """The Markdown table of detection and false alarms per horizon and rule over the findings
    where some trial found an optimal path (:attr:`Scored.optimal_found`), with the number of
    findings left out."""
    lines = _rule_header("horizon", "left out")
    for h in sorted({s.horizon for s in items}):
        at = [s for s in items if s.horizon == h]
        kept = [s for s in at if s.optimal_found]
        cells = [str(h), str(len(at) - len(kept)), *_rule_cells(kept)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def reliability_table(items: Sequence[Scored]) -> list[str]:
    """The Markdown table of the combined rule's findings right, per horizon and confidence."""
    horizons = sorted({s.horizon for s in items})
    lines = ["| horizon | " + " | ".join(CONFIDENCE_BINS) + " |"]
    lines.append("|---" * (1 + len(CONFIDENCE_BINS)) + "|")
    for h in horizons:
        cells = []
        for b in CONFIDENCE_BINS:
            rows = [s for s in items if s.horizon == h and s.confidence == b]
            cells.append(Rate(sum(s.right for s in rows), len(rows)).text())
        lines.append(f"| {h} | " + " | ".join(cells) + " |")
    return lines


def _detour_text(detour: float) -> str:
    """A detour in steps (``inf`` for no path through it), or ``unknown`` for nan."""
    return "unknown" if math.isnan(detour) else f"{detour:g}"


def misses(items: Sequence[Scored], horizon: int) -> list[str]:
    """The combined rule's wrong answers at a horizon, one line each."""
    return [
        f"- {s.task} `{s.graph}` {s.subgoal}: "
        + (
            f"wrong (detour {_detour_text(s.detour)}), called {s.finding}"
            if s.wrong
            else "correct, called harmful"
        )
        + f" ({s.confidence})"
        for s in items
        if s.horizon == horizon and not s.right
    ]


FOUND_NOTE = (
    "Left out: the findings of audits where no seed's trial, with the subgoal or without it, "
    "found an optimal path within the horizon, where every leave-one-out effect is 0 (the "
    "avoidance trials are not read; the reliability table bins these findings `no optimal "
    "path` unless their evidence disagrees or the avoid vote says harmful)."
)
"""The sentence above :func:`found_table` in the report."""


def markdown(items: Sequence[Scored], split: Split, command: str) -> str:
    """The benchmark's report: the tables of every horizon, the rates where some trial found an
    optimal path, reliability, and the misses."""
    seeds = split.trial_seeds
    lines = [
        f"Split `{split.name}`: generator seeds {seed_span(split.task_seeds)}, trial seeds "
        f"{seed_span(seeds)} ({len(seeds)} per audit); command: `{command}`.",
        "",
        "Detected: wrong subgoals (on no shortest path) called harmful; false alarms: correct "
        "subgoals called harmful; counts with 95% Wilson intervals.",
    ]
    for h in sorted({s.horizon for s in items}):
        lines += ["", f"### Horizon {h}", "", *rate_table(items, h)]
    lines += ["", "### Where some trial found an optimal path", "", FOUND_NOTE, ""]
    lines += found_table(items)
    lines += ["", "### Reliability of the combined finding", "", *reliability_table(items)]
    for h in sorted({s.horizon for s in items}):
        wrong = misses(items, h)
        lines += ["", f"Wrong answers of the combined rule at horizon {h}: {len(wrong)}", ""]
        lines += wrong
    return "\n".join(lines)


def to_json(items: Sequence[Scored], split: Split) -> dict[str, Any]:
    """The benchmark's items as JSON: the split and one record per scored subgoal (an unknown
    detour is null)."""
    return {
        "split": {
            "name": split.name,
            "task_seeds": list(split.task_seeds),
            "trial_seeds": list(split.trial_seeds),
        },
        "items": [_item_json(s) for s in items],
    }


def _item_json(item: Scored) -> dict[str, Any]:
    """A scored subgoal as JSON; an unknown detour (nan, which JSON lacks) is null."""
    data: dict[str, Any] = records.to_json(item)
    if math.isnan(item.detour):
        data["detour"] = None
    return data
