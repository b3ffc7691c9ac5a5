"""``subgoal-rl audit``: which subgoals are harmful, redundant or helpful, with a confidence.

``subgoal-rl audit --world W --subgoals "..."`` audits one graph; ``subgoal-rl audit validate``
audits every subgoal row of the paper's Tables 2-5 and compares the verdicts with the paper.
Both print a short table and write JSON and PNG plots into ``--out``.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

from subgoal_rl.audit import core, render, rule, validation
from subgoal_rl.commands.options import (
    SubParsers,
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
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.experiments import store
from subgoal_rl.experiments.progress import ProgressLine

MODES = ("run", "validate")


def register(sub: SubParsers) -> None:
    """Add the ``audit`` subcommand."""
    p = sub.add_parser(
        "audit",
        help="audit the subgoals of a graph: harmful, redundant or helpful, with a confidence",
        description=(
            "Audit a subgoal graph over seeds (mode run, the default), or validate the verdict "
            "rule on the paper's Tables 2-5 (mode validate). The rule is in docs/audit.md."
        ),
    )
    p.add_argument("mode", nargs="?", default="run", choices=MODES)
    where = p.add_mutually_exclusive_group()
    where.add_argument("--world", help="built-in world name or map file (mode run)")
    where.add_argument(
        "--problem",
        help="a Gymnasium problem of the baseline study instead of a world, e.g. taxi "
        "(mode run; needs the gym extra; see docs/ecosystem.md)",
    )
    p.add_argument("--subgoals", help='subgoal graph, e.g. "key1 -> key2 -> F" (mode run)')
    p.add_argument(
        "--seeds", type=int, default=core.DEFAULT_SEEDS, help="seeds 0..N-1 (default 10)"
    )
    p.add_argument(
        "--episodes", type=int, help="the horizon: d is read after it (default 1000, gw1 10000)"
    )
    p.add_argument("--out", default="audit", help="output folder (audit)")
    add_jobs(p)
    add_engine(p)
    add_extension(p)
    p.add_argument(
        "--evidence",
        choices=rule.EVIDENCE,
        default="d",
        help="what the harm test reads: d at the horizon (default, the paper's) or the harm "
        "share of the control's verdicts (E-3; docs/audit.md)",
    )
    p.add_argument("--bootstrap-seed", type=int, default=0, help="seed of the bootstrap (0)")
    add_results(p)
    p.set_defaults(func=run)


def _check_args(args: argparse.Namespace) -> None:
    check_at_least(args, 1, "jobs")
    check_seeds(args.seeds)
    check_counts(args, "episodes")
    check_at_least(args, 0, "bootstrap_seed")
    if args.mode == "run":
        if args.world is None and args.problem is None:
            raise ParameterError("audit needs --world or --problem (or the mode validate)")
        if args.subgoals is None:
            raise ParameterError("audit needs --subgoals (or the mode validate)")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "-", text).strip("-").lower()


def run(args: argparse.Namespace) -> int:
    """Run the audit (or the validation), print the table, write JSON and plots."""
    _check_args(args)
    out = store.ensure_writable(args.out)
    cache = store.ResultCache(out / "cache", read=not args.fresh)
    start = time.monotonic()
    if args.mode == "validate":
        _validate(args, out, cache)
    else:
        _audit(args, out, cache)
    print(f"\nwritten to {out}/ in {time.monotonic() - start:.1f} s", file=sys.stderr)
    return 0


def _audit(args: argparse.Namespace, out: Path, cache: store.ResultCache) -> None:
    from subgoal_rl.audit.plots import write_plots

    config = LearnConfig(**extensions_of(args))
    trials = None
    if args.problem is not None:
        from subgoal_rl.experiments.gym_baselines.audit import problem_trials

        trials = problem_trials(args.problem, args.jobs)
    report = core.audit(
        args.world or args.problem,
        args.subgoals,
        args.seeds,
        args.episodes,
        config=config,
        trials=trials,
        engine=args.engine,
        workers=args.jobs,
        cache=cache,
        progress=ProgressLine("audit"),
        thresholds=rule.Thresholds(evidence=args.evidence),
        bootstrap_seed=args.bootstrap_seed,
    )
    store.write_json(out / "audit.json", report.to_json())
    text = render.render(report)
    store.atomic_write_text(out / "audit.txt", text + "\n")
    print(text)
    if plots_wanted(args):
        write_plots(report, out)


def _validate(args: argparse.Namespace, out: Path, cache: store.ResultCache) -> None:
    from subgoal_rl.audit.plots import write_plots

    bars: dict[str, ProgressLine] = {}

    def progress(table: str, done: int, total: int) -> None:
        bars.setdefault(table, ProgressLine(f"audit validate {table}"))(done, total)

    report = validation.validate(
        args.seeds,
        horizon=args.episodes,
        engine=args.engine,
        workers=args.jobs,
        cache=cache,
        progress=progress,
        thresholds=rule.Thresholds(evidence=args.evidence),
        bootstrap_seed=args.bootstrap_seed,
    )
    want_plots = plots_wanted(args)
    for table, audits in report.audits.items():
        for a in audits:
            name = f"{table}-{_slug(a.subgoals)}"
            store.write_json(out / f"{name}.json", a.to_json())
            if want_plots:
                write_plots(a, out, prefix=f"{name}-")
    store.write_json(out / "validation.json", report.to_json())
    command = f"subgoal-rl audit validate --seeds {args.seeds}"
    if args.episodes is not None:
        command += f" --episodes {args.episodes}"
    if args.evidence != "d":
        command += f" --evidence {args.evidence}"
    store.atomic_write_text(out / "validation.md", validation.markdown(report, command) + "\n")
    text = validation.render(report)
    store.atomic_write_text(out / "validation.txt", text + "\n")
    print(text)
