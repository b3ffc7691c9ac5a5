"""``subgoal-rl conformance``: run the test vectors against a program over JSON lines."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from subgoal_rl.commands.options import SubParsers
from subgoal_rl.commands.vectors import vectors_dir
from subgoal_rl.conformance import harness
from subgoal_rl.conformance.cases import SUITES
from subgoal_rl.errors import ParameterError


def register(sub: SubParsers) -> None:
    """Add the ``conformance`` subcommand."""
    p = sub.add_parser(
        "conformance",
        help="check a program (a port) against the test vectors",
        description="Start PROGRAM once, send it every selected case as one JSON line and "
        "compare its answers (protocol: spec/vectors/README.md).",
    )
    p.add_argument("--program", required=True, help='the command, e.g. "node ports/js/main.js"')
    p.add_argument("--suite", action="append", default=[], choices=SUITES, help="repeatable")
    p.add_argument("--case", action="append", default=[], help="case name or glob; repeatable")
    p.add_argument("--rel-tol", type=float, default=0.0, help="relative float tolerance (0: exact)")
    p.add_argument("--vectors", type=Path, default=None, help="directory (default spec/vectors)")
    p.add_argument("--timeout", type=float, default=600.0, help="seconds to wait for one answer")
    p.add_argument("--verbose", action="store_true", help="also list the cases that pass")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the harness; exit code 1 if any case fails."""
    if not args.rel_tol >= 0.0:
        raise ParameterError(f"--rel-tol must be >= 0, got {args.rel_tol!r}")
    if not args.timeout > 0.0:
        raise ParameterError(f"--timeout must be > 0, got {args.timeout!r}")
    records = harness.load(args.vectors or vectors_dir(), args.suite, args.case)
    program = harness.Subprocess(args.program, args.timeout)
    try:
        outcomes = harness.run(records, program, args.rel_tol)
    finally:
        program.close()
    return 1 if harness.report(outcomes, sys.stdout, verbose=args.verbose) else 0
