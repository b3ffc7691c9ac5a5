"""``subgoal-rl reproduce``: the paper's tables beside ours, with claims, JSON, CSV and plots."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from subgoal_rl.engine import ENGINES
from subgoal_rl.errors import ParameterError
from subgoal_rl.experiments import claims as claims_mod
from subgoal_rl.experiments import plots, report, store
from subgoal_rl.experiments.paper import MAX_EPISODES
from subgoal_rl.experiments.progress import ProgressLine
from subgoal_rl.experiments.reproduce import TARGETS, run_tables, selected_tables, table_jobs
from subgoal_rl.sweep import dask_backend

DEFAULT_TARGET = "all"
DEFAULT_SEEDS = 3


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``reproduce`` subcommand."""
    p = sub.add_parser(
        "reproduce",
        help="reproduce the paper's Tables 1-5 and the ablation beside the paper's numbers",
        description="With no arguments: every table and the ablation with 3 seeds.",
    )
    p.add_argument("target", nargs="?", default=DEFAULT_TARGET, choices=TARGETS)
    p.add_argument("--seeds", type=int, default=DEFAULT_SEEDS, help="runs per row: seeds 0..N-1")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (results)")
    p.add_argument("--jobs", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--engine", choices=ENGINES, default="auto")
    p.add_argument(
        "--horizon", type=int, help="episodes before d_i is read, for every table (quick runs)"
    )
    p.add_argument(
        "--max-episodes",
        type=int,
        default=MAX_EPISODES,
        help=f"bound on episodes while the optimal path is not found (default {MAX_EPISODES})",
    )
    p.add_argument("--scheduler", help="run the trials on a Dask scheduler (tcp://HOST:PORT)")
    p.add_argument(
        "--dask-workers", type=int, help="run the trials on a local Dask cluster of N workers"
    )
    p.add_argument("--fresh", action="store_true", help="ignore and overwrite cached trials")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the experiments, print the tables and claims, write the result files."""
    if args.seeds < 1:
        raise ParameterError(f"--seeds must be >= 1, got {args.seeds}")
    if args.jobs is not None and args.jobs < 1:
        raise ParameterError(f"--jobs must be >= 1, got {args.jobs}")
    for name in ("horizon", "max_episodes"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise ParameterError(f"--{name.replace('_', '-')} must be >= 1, got {value}")
    out = store.ensure_writable(args.out)
    tables = selected_tables(args.target, args.horizon)
    seeds = list(range(args.seeds))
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
    )
    by_name = {r.table.name: r for r in results}
    texts = []
    for result in results:
        prov = store.provenance(table_jobs([result.table], seeds, args.engine, args.max_episodes))
        store.write_json(out / f"{result.table.name}.json", report.table_json(result, prov))
        store.atomic_write_text(out / f"{result.table.name}.csv", report.table_csv(result, prov))
        texts.append(report.render_table(result))
    claims = claims_mod.check_claims(by_name)
    texts.append(claims_mod.render_claims(claims))
    store.write_json(out / "claims.json", [c.__dict__ for c in claims])
    summary = "\n\n".join(texts)
    store.atomic_write_text(out / "summary.txt", summary + "\n")
    store.atomic_write_text(out / "report.md", report.markdown(results, texts, seeds))
    print(summary)
    if args.no_plots:
        print("plots skipped (--no-plots)", file=sys.stderr)
    elif plots.plots_available():
        for result in results:
            plots.plot_table(result, out)
    else:
        print(
            "plots skipped: matplotlib is not installed (pip install 'subgoal_rl[plot]')",
            file=sys.stderr,
        )
    print(
        f"\nresults written to {out}/ (JSON, CSV, summary.txt, report.md, claims.json, PNGs)",
        file=sys.stderr,
    )
    return 0
