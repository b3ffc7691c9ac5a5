"""``subgoal-rl bench``: speed of the engines, side by side, and the scaling study.

The benchmark itself is :mod:`subgoal_rl.benchmark` (``docs/performance.md`` has its figures);
``benchmarks/bench.py`` runs this command.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from subgoal_rl.benchmark.suite import MAX_REPEATS, MAX_SCALING_KEYS, Plan, run_suite
from subgoal_rl.commands.options import MAX_SEEDS, SubParsers, check_at_least
from subgoal_rl.errors import ParameterError
from subgoal_rl.trials.store import shown_path


def register(sub: SubParsers) -> None:
    """Add the ``bench`` subcommand."""
    p = sub.add_parser("bench", help="benchmark the engines (and the scaling study)")
    p.add_argument(
        "--repeats",
        type=int,
        default=5,
        help=f"runs per figure (median; default 5, at most {MAX_REPEATS})",
    )
    p.add_argument("--quick", action="store_true", help="fewer episodes (a smoke run)")
    p.add_argument("--no-c", action="store_true", help="skip the C loop")
    p.add_argument("--compile", action="store_true", help="also time the JIT compile cold/cached")
    p.add_argument("--scaling", action="store_true", help="also run the scaling study")
    p.add_argument(
        "--max-keys",
        type=int,
        default=10,
        help=f"scaling: up to K keys (default 10, at most {MAX_SCALING_KEYS})",
    )
    p.add_argument(
        "--reproduce",
        type=int,
        nargs="*",
        metavar="SEEDS",
        help="also time `reproduce all --seeds N` for each N given (e.g. 5 20)",
    )
    p.add_argument("--json", type=Path, help="write every figure to this JSON file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the benchmark, print its figures, and write them to ``--json`` if given."""
    check_at_least(args, 1, "repeats", at_most=MAX_REPEATS)
    check_at_least(args, 1, "max_keys", at_most=MAX_SCALING_KEYS)
    for count in args.reproduce or ():
        if not 1 <= count <= MAX_SEEDS:
            raise ParameterError(f"--reproduce seed counts must be 1..{MAX_SEEDS}, got {count}")
    plan = Plan(
        repeats=args.repeats,
        quick=args.quick,
        c_loop=not args.no_c,
        compile=args.compile,
        scaling=args.scaling,
        max_keys=args.max_keys,
        reproduce=tuple(args.reproduce or ()),
    )
    if args.json and not args.json.parent.is_dir():
        raise ParameterError(f"--json {shown_path(args.json)}: no such folder")
    report = run_suite(plan, lambda line: print(line, flush=True))
    if args.json:
        try:
            args.json.write_text(json.dumps(report, indent=2) + "\n")
        except OSError as exc:
            raise ParameterError(
                f"--json {shown_path(args.json)}: cannot write there ({exc.strerror})"
            ) from None
    return 0
