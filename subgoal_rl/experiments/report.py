"""The tables as text beside the paper's numbers, and the per-seed results as JSON and CSV."""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from subgoal_rl import records
from subgoal_rl.experiments.claims import FULL_SEEDS
from subgoal_rl.experiments.reproduce import RowResult, TableResult, seed_counts
from subgoal_rl.experiments.stats import Stat


def _num(x: float | None, digits: int = 1) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def _sci(x: float | None) -> str:
    return "-" if x is None else f"{x:.2e}"


def _episodes(stat: Stat) -> str:
    if stat.mean is None:
        return f"{'never':>8} {'':>7} {'':>17} {stat.reached:>2}/{stat.n}"
    ci = f"[{_num(stat.low)}, {_num(stat.high)}]"
    return f"{_num(stat.mean):>8} {_num(stat.median):>7} {ci:>17} {stat.reached:>2}/{stat.n}"


def render_table(result: TableResult) -> str:
    """The table as text: the paper's number beside our mean, median and 95% interval."""
    t = result.table
    n = len(result.rows[0].seeds) if result.rows else 0
    lines = [
        f"{t.title}  [world {t.world}, control {t.control}, {n} seeds, d read after episode "
        f"{t.horizon}, runs go on to the optimal path]"
    ]
    head = f"{'paper':>8} {'mean':>8} {'median':>7} {'95% CI of mean':>17} {'runs':>5}"
    lines.append(f"{'':<26} {'first arrival at the goal':^49}   {'finding an optimal path':^49}")
    lines.append(f"{'subgoals used':<26} {head}   {head}")
    for row in result.rows:
        arrival, optimal = row.stat("arrival"), row.stat("optimal")
        lines.append(
            f"{row.row.label:<26} {_num(row.row.paper_first_arrival):>8} {_episodes(arrival)}   "
            f"{_num(row.row.paper_optimal):>8} {_episodes(optimal)}"
        )
        if row.row.paper_note:
            lines.append(f"{'':<26} paper (Section 3.2, prose): {row.row.paper_note}")
    lines.extend(_coefficient_lines(result))
    return "\n".join(lines)


def _coefficient_lines(result: TableResult) -> list[str]:
    a, b = result.table.role_names
    rows = [r for r in result.rows if r.row.roles]
    if not rows or result.table.name == "table1":
        return []
    lines = [
        "",
        f"{'':<26} {f'd {a} after episode {result.table.horizon}':^29}   "
        f"{f'd {b}':^29}   {f'd {a} / d {b}':^20}",
        f"{'subgoals used':<26} "
        + "   ".join([f"{'paper':>9} {'mean':>9} {'median':>9}"] * 2)
        + f"   {'paper':>9} {'mean':>10} {'ratios':>6}",
    ]
    for row in rows:
        paper_d = dict(row.row.paper_d)
        cells = []
        for role in (a, b):
            stat = row.stat(f"d:{role}")
            cells.append(
                f"{_sci(paper_d.get(role)):>9} {_sci(stat.mean):>9} {_sci(stat.median):>9}"
            )
        ratio = result.ratio_stat(row)
        lines.append(
            f"{row.row.label:<26} {'   '.join(cells)}   {_sci(row.row.paper_ratio):>9} "
            f"{_sci(ratio.mean):>10} {_count(row, ratio):>6}".rstrip()
        )
    lines.extend(_end_lines(result, rows))
    return lines


def _count(row: RowResult, stat: Stat) -> str:
    """``with a ratio/seeds`` for a row with both roles, '' for a row with one subgoal.

    A seed has no ratio when its d of the second role is 0 (the mean leaves it out).
    """
    return f"{stat.reached}/{stat.n}" if len(row.row.roles) == 2 else ""


def _differs(row: RowResult) -> int:
    """How many seeds of a row have another d after the last episode than after the horizon."""
    return sum(s.at("d", row.horizon) != s.at("d", s.episodes) for s in row.summaries)


def _end_lines(result: TableResult, rows: Sequence[RowResult]) -> list[str]:
    """d after the last episode run (I-19), for the rows where it differs from the horizon."""
    a, b = result.table.role_names
    changed = [r for r in rows if _differs(r)]
    if not changed:
        return []
    lines = [
        "",
        f"{'':<26} d after the last episode run (I-19), rows where it differs from the horizon",
        f"{'subgoals used':<26} {'seeds':>6}   "
        + "   ".join([f"{f'd {role} mean':>14} {'median':>9}" for role in (a, b)])
        + f"   {'ratio mean':>10} {'ratios':>6}",
    ]
    for row in changed:
        cells = []
        for role in (a, b):
            stat = row.stat(f"d_end:{role}")
            cells.append(f"{_sci(stat.mean):>14} {_sci(stat.median):>9}")
        ratio = result.ratio_stat(row, end=True)
        lines.append(
            f"{row.row.label:<26} {f'{_differs(row)}/{len(row.summaries)}':>6}   "
            f"{'   '.join(cells)}   {_sci(ratio.mean):>10} {_count(row, ratio):>6}".rstrip()
        )
    return lines


def _stat_json(stat: Stat) -> dict[str, Any]:
    return {
        "n": stat.n,
        "reached": stat.reached,
        "mean": stat.mean,
        "median": stat.median,
        "ci95": [stat.low, stat.high],
        "left_out": stat.left_out,
    }


def _row_json(result: TableResult, row: RowResult) -> dict[str, Any]:
    a, b = result.table.role_names
    return {
        "label": row.row.label,
        "subgoals": row.row.subgoals,
        "delta": list(row.row.delta),
        "roles": dict(row.row.roles),
        "paper": {
            "first_arrival": row.row.paper_first_arrival,
            "first_optimal": row.row.paper_optimal,
            "d": dict(row.row.paper_d),
            "ratio": row.row.paper_ratio,
            "note": row.row.paper_note,
        },
        "ours": {
            "first_arrival": _stat_json(row.stat("arrival")),
            "first_optimal": _stat_json(row.stat("optimal")),
            "d": {role: _stat_json(row.stat(f"d:{role}")) for role in (a, b)},
            "ratio": _stat_json(result.ratio_stat(row)),
            "d_end": {role: _stat_json(row.stat(f"d_end:{role}")) for role in (a, b)},
            "ratio_end": _stat_json(result.ratio_stat(row, end=True)),
            "seeds_whose_d_end_differs": _differs(row),
        },
        "seeds": [
            {"seed": seed, **summary.to_json()}
            for seed, summary in zip(row.seeds, row.summaries, strict=True)
        ],
    }


def table_json(result: TableResult, provenance: dict[str, Any]) -> dict[str, Any]:
    """The table's statistics and per-seed results (with histories) as a JSON-able dict."""
    t = result.table
    return {
        "provenance": provenance,
        "table": t.name,
        "title": t.title,
        "world": t.world,
        "control": t.control,
        "horizon": t.horizon,
        "rows": [_row_json(result, row) for row in result.rows],
    }


CSV_COLUMNS = (
    "table",
    "row",
    "subgoals",
    "seed",
    "first_arrival",
    "first_optimal",
    "optimal_length",
    "episodes",
    "steps",
    "d_role_a",
    "d_a",
    "d_role_b",
    "d_b",
)


def table_csv(result: TableResult) -> str:
    """One CSV line per (row, seed), header first: ``pandas.read_csv`` loads it as it is.

    The provenance (code version, parameters, ...) is in the table's JSON file beside it.
    """
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    a, b = result.table.role_names
    for row in result.rows:
        da, db = row.d_of(a), row.d_of(b)
        for k, (seed, s) in enumerate(zip(row.seeds, row.summaries, strict=True)):
            writer.writerow(
                [
                    result.table.name,
                    row.row.label,
                    row.row.subgoals,
                    seed,
                    s.first_arrival,
                    s.first_optimal,
                    s.optimal_length,
                    s.episodes,
                    s.steps,
                    a,
                    "" if da[k] is None else repr(da[k]),
                    b,
                    "" if db[k] is None else repr(db[k]),
                ]
            )
    return out.getvalue()


LONG_COLUMNS = ("table", "row", "subgoals", "seed", "measure", "role", "subgoal", "value")
"""The columns of the tidy long-format CSV (one line per table row x seed x measure)."""

LONG_MEASURES = ("first_arrival", "first_optimal", "optimal_length", "episodes", "steps")
"""The per-seed measures of every row; rows with subgoals add ``d`` once per role."""


def table_long_csv(result: TableResult) -> str:
    """The table in tidy long format: one line per (row, seed, measure).

    ``measure`` is one of :data:`LONG_MEASURES` or ``d`` (d_i after the horizon, with its
    ``role`` and ``subgoal``); an empty ``value`` means never reached within the bound.

    Args:
        result: the table as run.

    Returns:
        The CSV text, header first (it loads with a plain ``pandas.read_csv``).
    """
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(LONG_COLUMNS)
    for *head, value in table_long_rows(result):
        shown = "" if value is None else repr(value) if head[4] == "d" else value
        writer.writerow([*head, shown])
    return out.getvalue()


def table_long_rows(result: TableResult) -> list[tuple[Any, ...]]:
    """The rows of :func:`table_long_csv` as values (None where never reached), its columns
    :data:`LONG_COLUMNS`; ``role`` and ``subgoal`` are ``""`` but for ``d``."""
    rows: list[tuple[Any, ...]] = []
    t = result.table
    for row in result.rows:
        roles = dict(row.row.roles)
        d_values = {role: row.d_of(role) for role in t.role_names if role in roles}
        for k, (seed, s) in enumerate(zip(row.seeds, row.summaries, strict=True)):
            head = (t.name, row.row.label, row.row.subgoals, seed)
            rows += [(*head, measure, "", "", getattr(s, measure)) for measure in LONG_MEASURES]
            rows += [(*head, "d", role, roles[role], v[k]) for role, v in d_values.items()]
    return rows


def table_frame(result: TableResult) -> Any:
    """The table in tidy long format as a pandas DataFrame (:func:`table_long_rows`).

    Raises:
        ModuleNotFoundError: pandas is not installed (it is optional).
    """
    return records.data_frame(
        "table_frame",
        table_long_rows(result),
        LONG_COLUMNS,
        instead="table_long_rows() gives the same rows as tuples",
    )


def smoke_note(seeds: int) -> str:
    """A warning that fewer than :data:`FULL_SEEDS` seeds is a smoke run ('' for a full run)."""
    if seeds >= FULL_SEEDS:
        return ""
    return (
        f"{seeds} seeds is a smoke run: the intervals are wide and a claim may not hold by "
        f"chance; `subgoal-rl reproduce all --seeds {FULL_SEEDS}` is the run of "
        "docs/reproduction.md."
    )


def seeds_line(results: Sequence[TableResult]) -> str:
    """The seeds of the tables: one range for all, or each table's when they differ.

    Args:
        results: the tables (each row of a table runs the same seeds).

    Returns:
        A sentence for the report.
    """
    ranges = {r.table.name: r.rows[0].seeds for r in results if r.rows}
    if len(set(ranges.values())) <= 1:
        seeds = next(iter(ranges.values()), ())
        span = f"Seeds {seeds[0]}..{seeds[-1]}" if seeds else "No seeds"
        return f"{span} ({len(seeds)} runs a row); the paper averaged 5 runs."
    each = ", ".join(f"{name} {len(seeds)}" for name, seeds in ranges.items())
    return (
        f"The tables ran different numbers of seeds ({each} runs a row): each table is the "
        "last run that wrote it to this folder; the paper averaged 5 runs."
    )


def earlier_line(earlier: Mapping[str, str]) -> str:
    """The tables that earlier runs left in the folder, with their commands ('' for none)."""
    if not earlier:
        return ""
    return "Read back from earlier runs in this folder (not run by this command): " + "; ".join(
        f"{name} ({written})" for name, written in earlier.items()
    )


def markdown(
    results: Sequence[TableResult],
    texts: list[str],
    figures: Mapping[str, Sequence[str]] | None = None,
    earlier: Mapping[str, str] | None = None,
) -> str:
    """A markdown report: each table's text block followed by its plots, then the claims.

    Args:
        results: the tables.
        texts: each table's text, then the claims' text.
        figures: the PNG file names per table name; a table not in it gets a line saying
            that no figure was written (default: none written).
        earlier: the tables read back from earlier runs (:func:`earlier_line`).

    Returns:
        The markdown text.
    """
    lines = ["# Reproduction of Murata's Tables 1-5 and ablation", "", seeds_line(results), ""]
    if earlier:
        lines += [earlier_line(earlier), ""]
    fewest = min(seed_counts(results).values(), default=FULL_SEEDS)
    note = smoke_note(fewest)
    if note:
        lines += [note, ""]
    figures = figures or {}
    for result, text in zip(results, texts, strict=False):
        name = result.table.name
        lines += [f"## {result.table.title}", "", "```", text, "```", ""]
        files = figures.get(name, ())
        if files:
            lines += [f"![{name} {Path(f).stem.split('_')[-1]}]({f})" for f in files]
        else:
            lines.append("(no figures written: --no-plots, or matplotlib not installed)")
        lines.append("")
    lines += ["## Claims", "", "```", texts[-1], "```", ""]
    return "\n".join(lines)
