"""``subgoal-rl conformance``: run the test vectors, or random cases, against a program."""

from __future__ import annotations

import argparse
import fnmatch
import sys
from pathlib import Path
from typing import Any

from subgoal_rl.commands.options import SubParsers
from subgoal_rl.commands.vectors import vectors_dir
from subgoal_rl.conformance import fuzz, harness, transport
from subgoal_rl.conformance.cases import FUNCTIONS, SUITES
from subgoal_rl.errors import ParameterError

MAX_RANDOM = 100_000
"""The largest --random count (inputs per function)."""


def register(sub: SubParsers) -> None:
    """Add the ``conformance`` subcommand."""
    p = sub.add_parser(
        "conformance",
        help="check a program (a port) against the test vectors",
        description="Start PROGRAM once, send it every selected case as one JSON line and "
        "compare its answers (protocol: spec/vectors/README.md). With --random N, send N "
        "random inputs per function instead, answered by the reference in this process.",
    )
    p.add_argument("--program", required=True, help='the command, e.g. "node ports/js/main.js"')
    p.add_argument("--suite", action="append", default=[], choices=SUITES, help="repeatable")
    p.add_argument("--case", action="append", default=[], help="case name or glob; repeatable")
    p.add_argument("--rel-tol", type=float, default=0.0, help="relative float tolerance (0: exact)")
    p.add_argument(
        "--vectors", type=Path, default=None, help="directory (default: the package's vectors)"
    )
    p.add_argument(
        "--timeout", type=float, default=600.0, help="seconds one case may take, judging included"
    )
    p.add_argument("--verbose", action="store_true", help="also list the cases that pass")
    p.add_argument(
        "--random", type=int, default=None, metavar="N", help="N random inputs per function"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of --random (default 0)")
    p.set_defaults(func=run)


def _random_records(args: argparse.Namespace) -> list[dict[str, Any]]:
    """The records of ``--random N --seed S`` for the selected suites and cases.

    Raises:
        ParameterError: N outside 1 .. MAX_RANDOM, or --vectors given with --random.
        VectorError: the selection matches no case.
    """
    if not 1 <= args.random <= MAX_RANDOM:
        raise ParameterError(f"--random must be in 1 .. {MAX_RANDOM}, got {args.random}")
    if args.vectors is not None:
        raise ParameterError("--random draws its own cases: it takes no --vectors")
    functions = [f for f, info in FUNCTIONS.items() if not args.suite or info.suite in args.suite]
    records = fuzz.random_records(args.random, args.seed, functions)
    if args.case:
        records = [
            r
            for r in records
            if any(fnmatch.fnmatchcase(r["manifest"]["case"], c) for c in args.case)
        ]
    if not records:
        raise harness.VectorError(f"no random case matches cases {args.case}")
    return records


def run(args: argparse.Namespace) -> int:
    """Run the harness; exit code 1 if any case fails, 2 for a usage error."""
    if not args.rel_tol >= 0.0:
        raise ParameterError(f"--rel-tol must be >= 0, got {args.rel_tol!r}")
    if not args.timeout > 0.0:
        raise ParameterError(f"--timeout must be > 0, got {args.timeout!r}")
    if args.random is not None:
        records = _random_records(args)
    else:
        records = harness.load(args.vectors or vectors_dir(), args.suite, args.case)
    program = transport.Subprocess(args.program, args.timeout)
    try:
        outcomes = harness.run(records, program, args.rel_tol, args.timeout)
    finally:
        program.close()
    return 1 if harness.report(outcomes, sys.stdout, verbose=args.verbose) else 0
