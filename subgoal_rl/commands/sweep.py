"""``subgoal-rl sweep``: a grid of (beta, delta, temperature) times seeds, locally or on Dask."""

from __future__ import annotations

import argparse
import json
import sys

from subgoal_rl.commands.options import (
    MAX_WORKERS,
    SubParsers,
    add_dask,
    add_engine,
    add_jobs,
    add_learning,
    add_world,
    check_at_least,
    check_counts,
    check_seeds,
    parse_floats,
)
from subgoal_rl.config import LearnConfig
from subgoal_rl.experiments.sweep import Sweep, format_table, run_sweep, write_results
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.trials import store
from subgoal_rl.trials.progress import ProgressLine


def parse_delta(text: str) -> tuple[float, ...] | None:
    """One value of the delta axis: ``default`` (I-9) or comma-separated delta_i per subgoal.

    Raises:
        ParameterError: an item that is not a number.
    """
    return None if text == "default" else parse_floats("--delta", text)


def register(sub: SubParsers) -> None:
    """Add the ``sweep`` subcommand."""
    p = sub.add_parser(
        "sweep",
        help="run a grid of parameters times seeds, locally or on Dask",
        description=(
            "Run every (cell, seed) of the grid beta x delta x temperature as one trial: in "
            "local worker processes (--jobs), or as Dask tasks (--scheduler or --dask-workers; "
            "extra 'dask'). Results are identical wherever they run."
        ),
    )
    add_world(p)
    p.add_argument("--subgoals", default="key1 -> F", help="subgoal graph (default 'key1 -> F')")
    p.add_argument("--beta", type=float, nargs="+", default=[0.99], help="beta values")
    p.add_argument(
        "--delta",
        nargs="+",
        default=["default"],
        help="delta values: 'default' (I-9) or comma-separated delta_i per subgoal",
    )
    p.add_argument("--temperature", type=float, nargs="+", default=[0.1], help="T values")
    p.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 per cell (default 5)")
    p.add_argument("--first-seed", type=int, default=0, help="the first seed (default 0)")
    p.add_argument("--episodes", type=int, default=300)
    p.add_argument("--max-episodes", type=int, help="go on to this many episodes until optimal")
    add_learning(p)
    add_engine(p)
    where = p.add_mutually_exclusive_group()
    add_jobs(where)
    add_dask(where)
    p.add_argument(
        "--out",
        help="write sweep.json, sweep.csv and cells.csv here, and keep every finished trial in "
        "OUT/cache, so that a rerun after an interruption resumes",
    )
    p.add_argument("--fresh", action="store_true", help="ignore and overwrite cached trials")
    p.add_argument("--json", action="store_true", help="print the rows as one JSON object")
    p.set_defaults(func=run)


def build_sweep(args: argparse.Namespace) -> Sweep:
    """The sweep described by the parsed arguments."""
    base = LearnConfig(
        episodes=args.episodes,
        max_episodes=args.max_episodes,
        alpha=args.alpha,
        gamma=args.gamma,
        control=args.control,
    )
    return Sweep(
        world=args.world,
        subgoals=args.subgoals,
        betas=tuple(args.beta),
        deltas=tuple(parse_delta(d) for d in args.delta),
        temperatures=tuple(args.temperature),
        seeds=tuple(check_seeds(args.seeds, args.first_seed)),
        base=base,
        engine=args.engine,
    )


def run(args: argparse.Namespace) -> int:
    """Run the sweep, print its table, write the files (``--out`` is checked and locked first)."""
    check_at_least(args, 1, "jobs", "dask_workers", at_most=MAX_WORKERS)
    check_counts(args, "episodes", "max_episodes")
    sweep = build_sweep(args)
    out = None if args.out is None else store.ensure_writable(args.out)
    with store.output_lock(out, store.command_line()):
        cache = None if out is None else store.ResultCache(out / "cache", read=not args.fresh)
        rows = run_sweep(
            sweep,
            jobs=args.jobs,
            scheduler=args.scheduler,
            workers=args.dask_workers,
            progress=None if args.json else ProgressLine("sweep"),
            cache=cache,
        )
        if out is not None:
            for path in write_results(sweep, rows, out):
                print(f"wrote {store.shown_path(path)}", file=sys.stderr)
    if args.json:
        data = {
            "sweep": sweep.describe(),
            "rows": [r.flat(SubgoalGraph.parse(sweep.subgoals).subgoals) for r in rows],
        }
        json.dump(data, sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(f"world {sweep.world}, subgoals {sweep.subgoals}, seeds {list(sweep.seeds)}")
    print(format_table(sweep, rows))
    return 0
