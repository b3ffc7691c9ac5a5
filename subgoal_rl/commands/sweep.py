"""``subgoal-rl sweep``: a grid of (beta, delta, temperature) times seeds, locally or on Dask."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from subgoal_rl import engine as engines
from subgoal_rl.commands.learn import parse_floats
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import CONTROLS, LearnConfig
from subgoal_rl.sweep import Sweep, format_table, run_sweep, write_results


def parse_delta(text: str) -> tuple[float, ...] | None:
    """One value of the delta axis: ``default`` (I-9) or comma-separated delta_i per subgoal.

    Raises:
        ParameterError: an item that is not a number.
    """
    return None if text == "default" else parse_floats("--delta", text)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``sweep`` subcommand."""
    p = sub.add_parser(
        "sweep",
        help="run a grid of parameters times seeds, locally or on Dask",
        description=(
            "Run every (cell, seed) of the grid beta x delta x temperature as one trial: in "
            "local worker processes, or as Dask tasks (--scheduler or --workers; extra 'dask'). "
            "Results are identical wherever they run."
        ),
    )
    p.add_argument("--world", default="gw2", help="built-in world name or map file (default gw2)")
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
    p.add_argument("--control", choices=CONTROLS, default="on")
    p.add_argument("--alpha", type=float, default=0.05)
    p.add_argument("--gamma", type=float, default=0.9)
    p.add_argument("--engine", choices=engines.ENGINES, default="auto")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=int, help="local worker processes (default: all cores)")
    where.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://HOST:8786")
    where.add_argument("--workers", type=int, help="start a local Dask cluster of N workers")
    p.add_argument("--out", type=Path, help="write sweep.json, sweep.csv and cells.csv here")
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
        seeds=tuple(range(args.first_seed, args.first_seed + args.seeds)),
        base=base,
        engine=args.engine,
    )


def run(args: argparse.Namespace) -> int:
    """Run the sweep, print its table, write the files."""
    sweep = build_sweep(args)

    def progress(done: int, total: int) -> None:
        print(f"\r{done}/{total} trials", end="", file=sys.stderr, flush=True)

    rows = run_sweep(
        sweep,
        jobs=args.jobs,
        scheduler=args.scheduler,
        workers=args.workers,
        progress=None if args.json else progress,
    )
    if not args.json:
        print(file=sys.stderr)
    if args.out is not None:
        for path in write_results(sweep, rows, args.out):
            print(f"wrote {path}", file=sys.stderr)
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
