"""``subgoal-rl reproduce``: the paper's tables beside ours, with claims, JSON, CSV and plots."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from subgoal_rl.commands.options import (
    MAX_WORKERS,
    SubParsers,
    add_dask,
    add_engine,
    add_extension,
    add_jobs,
    add_results,
    check_at_least,
    check_counts,
    check_seeds,
    extensions_of,
    plots_wanted,
)
from subgoal_rl.experiments import plots, report
from subgoal_rl.experiments.claims import check_claims, claim_tables, render_claims
from subgoal_rl.experiments.reproduce import (
    TARGETS,
    TableResult,
    run_tables,
    seed_counts,
    selected_tables,
    table_jobs,
    with_earlier_results,
)
from subgoal_rl.paper import MAX_EPISODES
from subgoal_rl.trials import store
from subgoal_rl.trials.pools import dask_backend
from subgoal_rl.trials.progress import ProgressLine
from subgoal_rl.worlds.dynamics import DEFAULT_READING, READINGS

DEFAULT_TARGET = "all"
DEFAULT_SEEDS = 3


def register(sub: SubParsers) -> None:
    """Add the ``reproduce`` subcommand."""
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's Tables 1-5 and the ablation beside the paper's numbers",
        description="With no arguments: every table and the ablation with 3 seeds.",
    )
    p.add_argument(
        "target",
        nargs="?",
        default=DEFAULT_TARGET,
        choices=TARGETS,
        help="what to run: one table, tables (Tables 1-5), ablation (Section 3.2's) or all "
        f"(both; default {DEFAULT_TARGET})",
    )
    p.add_argument(
        "--seeds",
        type=int,
        default=DEFAULT_SEEDS,
        help=f"runs per row: seeds 0..N-1 (default {DEFAULT_SEEDS}, a smoke run; the full run "
        "is --seeds 20)",
    )
    p.add_argument("--out", default="results", help="output folder (default results)")
    add_jobs(p)
    add_engine(p)
    p.add_argument(
        "--horizon", type=int, help="episodes before d_i is read, for every table (quick runs)"
    )
    p.add_argument(
        "--reading",
        default=DEFAULT_READING,
        choices=READINGS,
        help=f"reading of I-10 for every table's world (default {DEFAULT_READING}; spec/worlds.md)",
    )
    p.add_argument(
        "--max-episodes",
        type=int,
        default=MAX_EPISODES,
        help=f"bound on episodes while the optimal path is not found (default {MAX_EPISODES})",
    )
    add_extension(p)
    add_dask(p)
    add_results(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the experiments, print the tables and claims, write the result files."""
    check_at_least(args, 1, "jobs", "dask_workers", at_most=MAX_WORKERS)
    check_counts(args, "horizon", "max_episodes")
    seeds = list(check_seeds(args.seeds))
    out = store.ensure_writable(args.out)
    with store.output_lock(out, store.command_line()):
        return _run(args, seeds, out)


def _run(args: argparse.Namespace, seeds: list[int], out: Path) -> int:
    """:func:`run` holding the lock of ``out``."""
    tables = selected_tables(args.target, args.horizon, args.reading)
    cache = store.ResultCache(out / "cache", read=not args.fresh)
    backend = None
    if args.scheduler is not None or args.dask_workers is not None:
        backend = dask_backend(scheduler=args.scheduler, workers=args.dask_workers)
    progress = ProgressLine(f"reproduce {args.target}")
    results = run_tables(
        tables,
        seeds,
        engine=args.engine,
        max_episodes=args.max_episodes,
        workers=args.jobs,
        cache=cache,
        progress=progress,
        backend=backend,
        **extensions_of(args),
    )
    files = _table_files(results, out, seeds, args)
    folder = with_earlier_results(out, results)
    for line in folder.problems:
        print(f"subgoal-rl: warning: {line}", file=sys.stderr)
    every = list(folder.results)
    texts = [report.render_table(result) for result in every]
    by_name = {r.table.name: r for r in every}
    claims = check_claims(by_name)
    counts = seed_counts(every)
    read_by = claim_tables(by_name)
    texts.append(render_claims(claims, counts, read_by))
    files[out / "claims.json"] = store.json_bytes(
        [{**c.__dict__, "seeds": {t: counts[t] for t in read_by[c.id]}} for c in claims]
    )
    summary = "\n\n".join(filter(None, [report.earlier_line(folder.earlier), *texts]))
    files[out / "summary.txt"] = (summary + "\n").encode("utf-8")
    files[out / "report.md"] = report.markdown(every, texts, earlier=folder.earlier).encode()
    try:
        store.atomic_write_many(files)
    except OSError as exc:
        raise store.cannot_write(out, exc) from None
    print(summary)
    figures = {
        r.table.name: [p.name for p in plots.figure_paths(r.table.name, out) if p.exists()]
        for r in every
    }
    if plots_wanted(args):
        for result in results:
            figures[result.table.name] = [p.name for p in plots.plot_table(result, out)]
    store.atomic_write_text(
        out / "report.md", report.markdown(every, texts, figures, folder.earlier)
    )
    written = "JSON, CSV, long CSV, summary.txt, report.md, claims.json" + (
        ", PNGs" if plots_wanted(args) else ""
    )
    if folder.earlier:
        written += f"; the summary also covers {', '.join(folder.earlier)} of earlier runs"
    print(f"\nresults written to {out}/ ({written})", file=sys.stderr)
    return 0


def _table_files(
    results: list[TableResult], out: Path, seeds: list[int], args: argparse.Namespace
) -> dict[Path, bytes]:
    """The JSON, CSV and long CSV files of the tables run now, by path."""
    files: dict[Path, bytes] = {}
    for result in results:
        prov = store.provenance(
            table_jobs([result.table], seeds, args.engine, args.max_episodes, **extensions_of(args))
        )
        files[out / f"{result.table.name}.json"] = store.json_bytes(report.table_json(result, prov))
        files[out / f"{result.table.name}.csv"] = report.table_csv(result).encode("utf-8")
        files[out / f"{result.table.name}_long.csv"] = report.table_long_csv(result).encode()
    return files
