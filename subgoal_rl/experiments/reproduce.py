"""Run the paper's tables over seeds and collect the per-seed results and their statistics.

Protocol (``spec/protocol.md``): seeds 0..N-1 for the N runs of every row, the paper's
parameters, ``horizon`` episodes and then on until the greedy path is optimal (at most
200000 episodes); d_i "after learning" is d_i after episode ``horizon`` (I-19), and d_i at the
end of learning is d_i after the last episode run.
"""

from __future__ import annotations

import json
import shlex
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.experiments.stats import Stat, describe
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.paper import MAX_EPISODES, TABLES, PaperRow, PaperTable, ablation_tables
from subgoal_rl.trials.jobs import Job, Summary
from subgoal_rl.trials.pools import Backend, Cache, run_jobs
from subgoal_rl.worlds.dynamics import DEFAULT_READING, with_reading

TARGETS = (*TABLES, "tables", "ablation", "all")


@dataclass(frozen=True)
class RowResult:
    """The per-seed summaries of one row."""

    row: PaperRow
    seeds: tuple[int, ...]
    summaries: tuple[Summary, ...]
    horizon: int

    def first_arrivals(self) -> list[int | None]:
        """First arrival episode per seed (None: never within the bound)."""
        return [s.first_arrival for s in self.summaries]

    def first_optimals(self) -> list[int | None]:
        """First optimal episode per seed (None: never within the bound)."""
        return [s.first_optimal for s in self.summaries]

    def d_of(self, role: str) -> list[float | None]:
        """d_i of the subgoal playing ``role``, after episode ``horizon``, per seed."""
        roles = dict(self.row.roles)
        if role not in roles:
            return [None] * len(self.summaries)
        i = SubgoalGraph.parse(self.row.subgoals).index(roles[role])
        return [s.at("d", self.horizon)[i] for s in self.summaries]

    def d_end_of(self, role: str) -> list[float | None]:
        """d_i of the subgoal playing ``role`` after the last episode run, per seed (I-19)."""
        roles = dict(self.row.roles)
        if role not in roles:
            return [None] * len(self.summaries)
        i = SubgoalGraph.parse(self.row.subgoals).index(roles[role])
        return [s.at("d", s.episodes)[i] for s in self.summaries]

    def ratios(self, a: str, b: str, *, end: bool = False) -> list[float | None]:
        """d_a / d_b per seed (None where either is missing or d_b is 0).

        Args:
            a, b: the roles.
            end: read d after the last episode run instead of after the horizon.

        Returns:
            One ratio per seed.
        """
        d_of = self.d_end_of if end else self.d_of
        return [
            x / y if x is not None and y is not None and y > 0.0 else None
            for x, y in zip(d_of(a), d_of(b), strict=True)
        ]

    def zero_d(self, role: str) -> int:
        """How many seeds end the horizon with d = 0 for ``role`` (their ratio is left out)."""
        return sum(x == 0.0 for x in self.d_of(role))

    def stat(self, quantity: str) -> Stat:
        """Statistics of "arrival", "optimal", "d:<role>" or "d_end:<role>" over the seeds."""
        if quantity == "arrival":
            return describe(self.first_arrivals())
        if quantity == "optimal":
            return describe(self.first_optimals())
        if quantity.startswith("d:"):
            return describe(self.d_of(quantity[2:]))
        if quantity.startswith("d_end:"):
            return describe(self.d_end_of(quantity[6:]))
        raise ValueError(f"unknown quantity {quantity!r}")


@dataclass(frozen=True)
class TableResult:
    """A table's rows as run here."""

    table: PaperTable
    rows: tuple[RowResult, ...]

    def ratio_stat(self, row: RowResult, *, end: bool = False) -> Stat:
        """Statistics of d_{role 0} / d_{role 1} of a row (the paper's last column).

        ``reached`` counts the seeds with a ratio; a seed whose d_{role 1} is 0 has none.
        ``end`` reads d after the last episode run instead of after the horizon (I-19).
        """
        return describe(row.ratios(*self.table.role_names, end=end))


def selected_tables(
    target: str, horizon: int | None = None, reading: str = DEFAULT_READING
) -> tuple[PaperTable, ...]:
    """The tables a ``reproduce`` target names.

    ``table1`` .. ``table5``, ``tables`` (Tables 1-5), ``ablation`` (the Section 3.2 ablation)
    or ``all`` (both).

    Args:
        target: the target name.
        horizon: if given, replaces every table's horizon (for quick runs).
        reading: the reading of I-10 every table's world is run under (``spec/worlds.md``);
            the default leaves the tables as they are.

    Raises:
        ParameterError: an unknown target or reading.
    """
    if target == "all":
        tables: tuple[PaperTable, ...] = (*TABLES.values(), *ablation_tables())
    elif target == "tables":
        tables = tuple(TABLES.values())
    elif target == "ablation":
        tables = ablation_tables()
    elif target in TABLES:
        tables = (TABLES[target],)
    else:
        raise ParameterError(f"unknown table {target!r}; choose one of {', '.join(TARGETS)}")
    if reading != DEFAULT_READING:
        tables = tuple(replace(t, world=with_reading(t.world, reading)) for t in tables)
    if horizon is None:
        return tables
    return tuple(replace(t, horizon=horizon) for t in tables)


def row_jobs(
    table: PaperTable,
    row: PaperRow,
    seeds: Sequence[int],
    engine: str,
    max_episodes: int = MAX_EPISODES,
    extensions: tuple[str, ...] = (),
    slip: float = 0.0,
) -> list[Job]:
    """The jobs of one row: one per seed, with the paper's parameters (and the extensions)."""
    return [
        Job(
            table.world,
            row.subgoals,
            LearnConfig(
                episodes=table.horizon,
                seed=seed,
                delta=row.delta,
                control=table.control,
                max_episodes=max(max_episodes, table.horizon),
                extensions=extensions,
                slip=slip,
            ),
            engine,
        )
        for seed in seeds
    ]


def table_jobs(
    tables: Sequence[PaperTable],
    seeds: Sequence[int],
    engine: str,
    max_episodes: int = MAX_EPISODES,
    extensions: tuple[str, ...] = (),
    slip: float = 0.0,
) -> list[Job]:
    """Every job of the tables, in table, row, seed order."""
    jobs: list[Job] = []
    for table in tables:
        for row in table.rows:
            jobs.extend(row_jobs(table, row, seeds, engine, max_episodes, extensions, slip))
    return jobs


def run_tables(
    tables: Sequence[PaperTable],
    seeds: Sequence[int],
    *,
    engine: str = "auto",
    max_episodes: int = MAX_EPISODES,
    workers: int | None = None,
    cache: Cache | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: Backend | None = None,
    extensions: tuple[str, ...] = (),
    slip: float = 0.0,
) -> list[TableResult]:
    """Run every row of every table for every seed (in parallel) and collect the results.

    Jobs shared by several tables (the same world, graph and parameters) run once.
    ``backend`` says where they run (default: local worker processes, see ``run_jobs``).
    ``extensions`` and ``slip`` are those of every trial (``spec/extensions.md``).
    """
    planned = [
        [
            (row, row_jobs(table, row, seeds, engine, max_episodes, extensions, slip))
            for row in table.rows
        ]
        for table in tables
    ]
    unique = list(dict.fromkeys(job for rows in planned for _, jobs in rows for job in jobs))
    summaries = dict(
        zip(
            unique,
            run_jobs(unique, workers=workers, cache=cache, progress=progress, backend=backend),
            strict=True,
        )
    )
    return [
        TableResult(
            table,
            tuple(
                RowResult(row, tuple(seeds), tuple(summaries[j] for j in jobs), table.horizon)
                for row, jobs in rows
            ),
        )
        for table, rows in zip(tables, planned, strict=True)
    ]


def all_tables() -> dict[str, PaperTable]:
    """Every table a target can name, by name, in the order of the report (``all``)."""
    return {t.name: t for t in selected_tables("all")}


def table_from_json(data: Mapping[str, Any]) -> TableResult:
    """A table's results rebuilt from its JSON file (:func:`report.table_json`).

    The table keeps the world and horizon it was run with; its rows must be the paper's.

    Args:
        data: the file's content.

    Returns:
        The results, with each seed's summary.

    Raises:
        KeyError, TypeError, ValueError: not a table file of this version.
    """
    table = all_tables()[data["table"]]
    table = replace(table, world=str(data["world"]), horizon=int(data["horizon"]))
    rows = data["rows"]
    if [r["subgoals"] for r in rows] != [r.subgoals for r in table.rows]:
        raise ValueError(f"the rows of {table.name} are not the paper's")
    return TableResult(
        table,
        tuple(
            RowResult(
                row,
                tuple(int(s["seed"]) for s in saved["seeds"]),
                tuple(Summary.from_json(s) for s in saved["seeds"]),
                table.horizon,
            )
            for row, saved in zip(table.rows, rows, strict=True)
        ),
    )


@dataclass(frozen=True)
class FolderTables:
    """The tables of an output folder: those run now and those earlier runs left there.

    Attributes:
        results: every table, in report order.
        earlier: per table read back from the folder, the command that wrote it
            (``subgoal-rl reproduce ...``, from its provenance) and when.
        problems: one line per table file that could not be read back (left out).
    """

    results: tuple[TableResult, ...]
    earlier: dict[str, str]
    problems: tuple[str, ...]


def _written_by(data: Mapping[str, Any]) -> str:
    """The command and time that wrote a table file, from its provenance."""
    provenance = data.get("provenance") or {}
    argv = [str(a) for a in provenance.get("command", [])[1:]]
    command = shlex.join(["subgoal-rl", *argv]) if argv else "an unknown command"
    return f"`{command}`, {provenance.get('time_utc', 'at an unknown time')}"


def with_earlier_results(folder: Path, results: Sequence[TableResult]) -> FolderTables:
    """``results`` and the tables that earlier runs left in ``folder``, in report order.

    A table run now replaces its file; a table not run now is read back from
    ``<folder>/<table>.json``, so that the summary, the report and the claims cover every
    table in the folder.

    Args:
        folder: the output folder.
        results: the tables run now.

    Returns:
        The folder's tables, where the earlier ones came from, and the files left out.
    """
    by_name = {r.table.name: r for r in results}
    earlier: dict[str, str] = {}
    problems = []
    for name in all_tables():
        path = folder / f"{name}.json"
        if name in by_name or not path.is_file():
            continue
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            by_name[name] = table_from_json(data)
            earlier[name] = _written_by(data)
        except (OSError, AttributeError, KeyError, TypeError, ValueError) as exc:
            problems.append(f"{path} cannot be read back ({type(exc).__name__}: {exc}); left out")
    ordered = tuple(by_name[name] for name in all_tables() if name in by_name)
    return FolderTables(ordered, earlier, tuple(problems))


def seed_counts(results: Sequence[TableResult]) -> dict[str, int]:
    """The seeds a row of each table ran (its first row's), by table name."""
    return {r.table.name: len(r.rows[0].seeds) if r.rows else 0 for r in results}
