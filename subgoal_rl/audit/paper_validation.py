"""The validation of the audit rule against the paper's Tables 2-5.

Every subgoal row of Tables 2-5 is audited on its world with the same seeds; each subgoal's
finding is compared with what the paper says of it (:data:`EXPECTATIONS`): on grid world 2 and
grid world 3 key 2 is wrong and harmful and key 1 correct; on grid world 2 with the keys
exchanged (Table 3) key 2 is "wrong but not harmful"; with two correct keys (Table 5) the far
key is "less preferable" than the near one.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from subgoal_rl.audit.evidence import assemble
from subgoal_rl.audit.plan import plan_audit, plan_jobs
from subgoal_rl.audit.report import AuditReport
from subgoal_rl.audit.rule import (
    FINDINGS,
    Finding,
    Thresholds,
    decayed,
    helps,
)
from subgoal_rl.audit.trials import execute, grid_trials
from subgoal_rl.errors import ParameterError
from subgoal_rl.paper import TABLE2, TABLE3, TABLE4, TABLE5, PaperRow, PaperTable
from subgoal_rl.trials import store
from subgoal_rl.trials.bootstrap import BOOTSTRAP_RESAMPLES
from subgoal_rl.trials.pools import Backend, Cache

TABLES: tuple[PaperTable, ...] = (TABLE2, TABLE3, TABLE4, TABLE5)

NOT_HARMFUL: frozenset[Finding] = frozenset({"redundant-but-harmless", "helpful"})
HARMFUL: frozenset[Finding] = frozenset({"harmful"})


@dataclass(frozen=True)
class Expectation:
    """What the paper says of the subgoal playing a role in a table.

    Attributes:
        allowed: the findings that agree with the paper.
        text: the expectation in words.
        source: where the paper says it.
        below: a role whose median d this role's median d must be below, in the rows that
            have both (None: no such check).
    """

    allowed: frozenset[Finding]
    text: str
    source: str
    below: str | None = None


EXPECTATIONS: dict[tuple[str, str], Expectation] = {
    ("table2", "correct"): Expectation(
        NOT_HARMFUL,
        "not harmful",
        "Sec. 3.2: key 1 is the only correct key; d of the correct subgoals is around 0.1",
    ),
    ("table2", "wrong"): Expectation(
        HARMFUL,
        "harmful",
        "Sec. 3.2: d of the wrong subgoals is around 1e-4; every ratio exceeds 1e5",
    ),
    ("table3", "correct"): Expectation(
        NOT_HARMFUL,
        "not harmful",
        "Sec. 3.3: key 1 is still the only correct key (the paper gives no finding on it)",
    ),
    ("table3", "wrong"): Expectation(
        NOT_HARMFUL,
        "not harmful",
        "Sec. 3.3: wrong but not harmful, even helpful; its d remains large",
    ),
    ("table4", "correct"): Expectation(
        NOT_HARMFUL, "not harmful", "Sec. 3.3: key 1 is the correct key"
    ),
    ("table4", "wrong"): Expectation(
        HARMFUL,
        "harmful",
        "Sec. 3.3: worse effect on learning; d of the wrong subgoals smaller than the correct",
    ),
    ("table5", "near"): Expectation(
        NOT_HARMFUL, "not harmful", "Sec. 3.3: both keys correct, the near one preferable"
    ),
    ("table5", "far"): Expectation(
        frozenset(FINDINGS),
        "less preferable: d below the near key's",
        "Sec. 3.3: no wrong subgoal; the far key is less preferable and survives longer",
        below="near",
    ),
}
"""The paper's statement on each (table, role)."""


@dataclass(frozen=True)
class ValidationRow:
    """One subgoal of one row of a table: the paper's statement against the audit's finding.

    Attributes:
        table, world, structure, subgoals: the paper's table and row.
        subgoal, role: the subgoal and the role the paper gives it.
        expected: the expectation in words.
        paper_d: the paper's mean d after learning (None where not given).
        paper_decayed: the rule's decay test applied to the paper's mean d values.
        finding, agree, seeds, low, high, stability: the audit's finding and confidence.
        d_median: our median d at the horizon.
        decayed: the seeds where d decayed.
        helps: the seeds where the optimal path came later without the subgoal.
        match: whether the finding (and the ranking check) agrees with the paper.
        d_only_match: whether the decay test alone (harmful iff d decayed in more than half
            of the seeds, no leave-one-out) would agree with the paper.
        note: why not, when it does not.
    """

    table: str
    world: str
    structure: str
    subgoals: str
    subgoal: str
    role: str
    expected: str
    paper_d: float | None
    paper_decayed: bool | None
    finding: Finding
    agree: int
    seeds: int
    low: float
    high: float
    stability: float
    d_median: float
    decayed: int
    helps: int
    match: bool
    d_only_match: bool
    note: str


@dataclass(frozen=True)
class ValidationReport:
    """The validation table and the audits behind it.

    Attributes:
        seeds: the seeds of every audit.
        rows: one per (table row, subgoal).
        audits: per table name, the audit of each subgoal row (in table order).
        provenance: versions, engines, worlds, command, time.
    """

    seeds: tuple[int, ...]
    rows: tuple[ValidationRow, ...]
    audits: dict[str, tuple[AuditReport, ...]] = field(repr=False)
    provenance: dict[str, Any] = field(compare=False)

    @property
    def matched(self) -> int:
        """The number of rows that agree with the paper."""
        return sum(r.match for r in self.rows)

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict of the rows and provenance (the audits are written separately)."""
        return {
            "seeds": list(self.seeds),
            "matched": self.matched,
            "rows": [asdict(r) for r in self.rows],
            "provenance": self.provenance,
        }


def _paper_d(row: PaperRow) -> dict[str, float]:
    return dict(row.paper_d)


def validation_row(
    table: PaperTable,
    row: PaperRow,
    report: AuditReport,
    role: str,
    name: str,
) -> ValidationRow:
    """Compare the audit of one subgoal of a paper row with the paper's statement.

    Args:
        table: the paper's table.
        row: the row (its graph was audited).
        report: the audit of that graph.
        role: the role of the subgoal ("correct", "wrong", "near", "far").
        name: the subgoal's name.

    Returns:
        The row of the validation table.
    """
    expectation = EXPECTATIONS[(table.name, role)]
    sub = report.subgoal(name)
    roles = dict(row.roles)
    paper = _paper_d(row)
    paper_d = paper.get(role)
    paper_decayed = (
        None
        if paper_d is None
        else decayed(paper_d, [v for r, v in paper.items() if r != role], report.thresholds)
    )
    notes = []
    ok = sub.finding in expectation.allowed
    d_only: set[Finding] = (
        {"harmful"} if 2 * sum(sub.decayed) > len(sub.decayed) else set(NOT_HARMFUL)
    )
    ranked = True
    if not ok:
        n = len(sub.labels)
        notes.append(
            f"harmful in {sub.labels.count('harmful')}/{n} seeds (more than half needed): "
            f"d decayed in {sum(sub.decayed)}/{n}, helped in {sum(helps_list(report, name))}/{n}"
        )
    if expectation.below is not None and expectation.below in roles:
        other = report.subgoal(roles[expectation.below])
        if not sub.d_median < other.d_median:
            ok = ranked = False
            notes.append(
                f"median d {sub.d_median:.1e} not below {other.name}'s {other.d_median:.1e}"
            )
    a = sub.agreement
    return ValidationRow(
        table=table.name,
        world=table.world,
        structure=row.label,
        subgoals=row.subgoals,
        subgoal=name,
        role=role,
        expected=expectation.text,
        paper_d=paper_d,
        paper_decayed=paper_decayed,
        finding=sub.finding,
        agree=a.agree,
        seeds=a.seeds,
        low=a.low,
        high=a.high,
        stability=a.stability,
        d_median=sub.d_median,
        decayed=sum(sub.decayed),
        helps=sum(helps_list(report, name)),
        match=ok,
        d_only_match=ranked and bool(d_only & expectation.allowed),
        note="; ".join(notes),
    )


def helps_list(report: AuditReport, name: str) -> list[bool]:
    """Per seed, whether the optimal path came later without subgoal ``name``."""
    sub = report.subgoal(name)
    return [
        helps(w, o, report.horizon)
        for w, o in zip(report.optimal_with, sub.optimal_without, strict=True)
    ]


def validate(
    seeds: int | Sequence[int] = 10,
    *,
    horizon: int | None = None,
    tables: Sequence[PaperTable] = TABLES,
    engine: str = "auto",
    workers: int | None = None,
    cache: Cache | None = None,
    progress: Callable[[str, int, int], None] | None = None,
    backend: Backend | None = None,
    thresholds: Thresholds | None = None,
    bootstrap_seed: int = 0,
    resamples: int = BOOTSTRAP_RESAMPLES,
) -> ValidationReport:
    """Audit every subgoal row of Tables 2-5 and compare each finding with the paper.

    Args:
        seeds: N (seeds 0..N-1) or the seeds, for every audit.
        horizon: the horizon (default: each table's, 1000).
        tables: the tables (default Tables 2-5).
        engine, workers, cache, backend: how trials are run (:func:`grid_trials`).
        progress: called with (table name, finished, total).
        thresholds, bootstrap_seed, resamples: as in :func:`subgoal_rl.audit.audit`.

    Returns:
        The validation report.

    Raises:
        ParameterError: a table without an expectation, or invalid seeds or horizon.
    """
    rows: list[ValidationRow] = []
    audits: dict[str, tuple[AuditReport, ...]] = {}
    jobs = []
    seed_list: tuple[int, ...] = ()
    for table in tables:
        paper_rows = [r for r in table.rows if r.roles]
        for row in paper_rows:
            for role, _ in row.roles:
                if (table.name, role) not in EXPECTATIONS:
                    raise ParameterError(f"no expectation for role {role!r} of {table.name}")
        plans = [
            plan_audit(table.world, r.subgoals, seeds, horizon or table.horizon) for r in paper_rows
        ]
        seed_list = plans[0].seeds
        requests = [q for p in plans for q in p.requests()]
        tick = None if progress is None else _tick(progress, table.name)
        run = grid_trials(
            table.world,
            engine=engine,
            workers=workers,
            cache=cache,
            progress=tick,
            backend=backend,
        )
        lookup = execute(requests, run)
        reports = []
        for plan, row in zip(plans, paper_rows, strict=True):
            job_list = plan_jobs(plan, engine)
            jobs.extend(job_list)
            report = assemble(
                plan,
                lookup,
                thresholds=thresholds,
                bootstrap_seed=bootstrap_seed,
                resamples=resamples,
                provenance=store.provenance(job_list),
            )
            reports.append(report)
            rows.extend(validation_row(table, row, report, role, name) for role, name in row.roles)
        audits[table.name] = tuple(reports)
    return ValidationReport(seed_list, tuple(rows), audits, store.provenance(jobs))


def _tick(progress: Callable[[str, int, int], None], name: str) -> Callable[[int, int], None]:
    return lambda done, total: progress(name, done, total)


def seed_span(seeds: Sequence[int]) -> str:
    """The seeds as ``a..b`` when consecutive, else as a comma-separated list."""
    if list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}..{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def _fmt_d(d: float | None) -> str:
    return "-" if d is None else f"{d:.1e}"


def markdown(report: ValidationReport, command: str | None = None) -> str:
    """The validation table in Markdown (as in ``docs/audit.md``)."""
    n = len(report.seeds)
    lines = [
        f"Seeds {seed_span(report.seeds)} ({n} per row)"
        + (f"; command: `{command}`" if command else "")
        + ".",
        "",
        "| table | world | structure | subgoal (role) | paper d | expected | finding "
        "(agree, 95% CI) | our median d | decayed | helped | match | d alone |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in report.rows:
        paper = _fmt_d(r.paper_d)
        if r.paper_decayed is not None:
            paper += " (decayed)" if r.paper_decayed else ""
        lines.append(
            f"| {r.table} | {r.world} | {r.structure} | {r.subgoal} ({r.role}) | "
            f"{paper} | {r.expected} | {r.finding} ({r.agree}/{r.seeds}, "
            f"[{r.low:.2f}, {r.high:.2f}]) | {r.d_median:.1e} | {r.decayed}/{r.seeds} | "
            f"{r.helps}/{r.seeds} | {'yes' if r.match else 'NO: ' + r.note} | "
            f"{'yes' if r.d_only_match else 'no'} |"
        )
    d_only = sum(r.d_only_match for r in report.rows)
    lines += [
        "",
        f"{report.matched} of {len(report.rows)} findings agree with the paper "
        f"(the decay test alone: {d_only} of {len(report.rows)}).",
    ]
    return "\n".join(lines)


def render(report: ValidationReport) -> str:
    """The validation table as short terminal text."""
    from subgoal_rl.audit.render import align

    lines = [
        f"validation of the audit rule on Tables 2-5, seeds {seed_span(report.seeds)} "
        f"({len(report.seeds)} per row)"
    ]
    table = [["table", "structure", "subgoal", "expected", "finding", "agree", "d median", "match"]]
    for r in report.rows:
        table.append(
            [
                r.table,
                r.structure,
                f"{r.subgoal} ({r.role})",
                r.expected,
                r.finding,
                f"{r.agree}/{r.seeds}",
                f"{r.d_median:.1e}",
                "yes" if r.match else f"NO ({r.note})",
            ]
        )
    lines += align(table, right=(False, False, False, False, False, True, True))
    d_only = sum(r.d_only_match for r in report.rows)
    lines.append(
        f"{report.matched} of {len(report.rows)} findings agree with the paper "
        f"(the decay test alone, without leave-one-out: {d_only})"
    )
    return "\n".join(lines)
