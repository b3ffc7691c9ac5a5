"""``subgoal-rl audit``: which subgoals are harmful, redundant or helpful, with a confidence.

``subgoal-rl audit --world W --subgoals "..."`` audits one graph; ``subgoal-rl audit validate``
audits every subgoal row of the paper's Tables 2-5 and compares the findings with the paper.
Both print a short table and write JSON and PNG plots into ``--out``.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from dataclasses import replace
from pathlib import Path

from subgoal_rl import validate
from subgoal_rl.api import ENGINE_PATHS
from subgoal_rl.audit import bench, core, paper_validation, plan, render, rule
from subgoal_rl.commands.options import (
    MAX_WORKERS,
    SubParsers,
    add_dask,
    add_engine,
    add_env,
    add_extension,
    add_jobs,
    add_results,
    add_seed_range,
    check_at_least,
    check_counts,
    env_options_of,
    extensions_of,
    plots_wanted,
    seed_range,
)
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.trials import store
from subgoal_rl.trials.pools import Backend, dask_backend
from subgoal_rl.trials.progress import ProgressLine

MODES = ("run", "validate", "bench")


def register(sub: SubParsers) -> None:
    """Add the ``audit`` subcommand."""
    p = sub.add_parser(
        "audit",
        help="audit the subgoals of a graph: harmful, redundant or helpful, with a confidence",
        description=(
            "Audit a subgoal graph over seeds (mode run, the default), validate the finding "
            "rule on the paper's Tables 2-5 (mode validate), or score every rule on the audit "
            "benchmark of generated tasks with a known answer (mode bench). The rule is in "
            "docs/audit.md. The trials of a grid world or map file (every mode) run in local "
            "worker processes (--jobs) or as Dask tasks (--scheduler or --dask-workers; extra "
            "'dask'); the reports are identical wherever they run."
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
    add_env(where, p)
    p.add_argument("--subgoals", help='subgoal graph, e.g. "key1 -> key2 -> F" (mode run)')
    add_seed_range(p, None, "the seeds (default 10 for run and validate, the split's for bench)")
    p.add_argument(
        "--episodes", type=int, help="the horizon: d is read after it (default 1000, gw1 10000)"
    )
    p.add_argument(
        "--split",
        choices=tuple(bench.SPLITS),
        default="test-6",
        help="mode bench: the tasks and trial seeds (default test-6, fixed before the current "
        "rule ran on it; docs/audit.md)",
    )
    p.add_argument(
        "--horizons",
        default=",".join(str(h) for h in bench.HORIZONS),
        help="mode bench: comma-separated horizons (default 200,500,1000,2000)",
    )
    p.add_argument(
        "--gym",
        action="store_true",
        help="mode bench: also audit the structures of the Gymnasium problems taxi, doorkey5 "
        "and doorkey6 (family gym; needs the gym extra with minigrid; their trials are not "
        "cached; docs/audit.md)",
    )
    p.add_argument("--out", default="audit", help="output folder (audit)")
    place = p.add_mutually_exclusive_group()
    add_jobs(place)
    add_dask(place)
    add_engine(p)
    add_extension(p)
    p.add_argument(
        "--evidence",
        choices=rule.EVIDENCE,
        default="combined",
        help="what the rule reads: every measurement (combined, the default), d at the "
        "horizon (the paper's signal) or the harm share of the control's verdicts (E-3); "
        "docs/audit.md",
    )
    p.add_argument("--bootstrap-seed", type=int, default=0, help="seed of the bootstrap (0)")
    add_results(p)
    p.set_defaults(func=run)


def _seeds(args: argparse.Namespace) -> tuple[int, ...] | None:
    """The seeds of ``--seeds`` / ``--first-seed``, or None for the mode's default."""
    if args.seeds is None:
        if args.mode == "bench":
            return None
        return tuple(seed_range(str(plan.DEFAULT_SEEDS), args.first_seed))
    return tuple(seed_range(args.seeds, args.first_seed))


def _horizons(text: str) -> tuple[int, ...]:
    """The horizons of ``--horizons``: comma-separated counts >= 1."""
    parts = text.split(",")
    if not all(p.strip().isascii() and p.strip().isdigit() for p in parts):
        raise ParameterError(f"--horizons must be comma-separated counts, got {text!r}")
    values = tuple(int(p) for p in parts)
    if min(values) < 1 or max(values) > validate.MAX_COUNT:
        raise ParameterError(f"--horizons must be in 1..{validate.MAX_COUNT}, got {text!r}")
    return values


def _check_args(args: argparse.Namespace) -> None:
    check_at_least(args, 1, "jobs", "dask_workers", at_most=MAX_WORKERS)
    args.seed_list = _seeds(args)
    check_counts(args, "episodes")
    check_at_least(args, 0, "bootstrap_seed")
    if args.gym and args.mode != "bench":
        raise ParameterError("--gym adds the Gymnasium problems to the mode bench only")
    if args.mode == "run":
        if args.world is None and args.problem is None and args.env is None:
            raise ParameterError("audit needs --world, --problem or --env (or the mode validate)")
        if args.subgoals is None:
            raise ParameterError("audit needs --subgoals (or the mode validate)")
        if _on_dask(args) and args.world is None:
            raise ParameterError(
                "--scheduler and --dask-workers run the trials of a grid world (--world), "
                "not of --problem or --env"
            )


def _on_dask(args: argparse.Namespace) -> bool:
    return args.scheduler is not None or args.dask_workers is not None


def _backend(args: argparse.Namespace) -> Backend | None:
    """Where the grid trials run: Dask for ``--scheduler`` / ``--dask-workers``, else None."""
    if not _on_dask(args):
        return None
    return dask_backend(scheduler=args.scheduler, workers=args.dask_workers)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "-", text).strip("-").lower()


def run(args: argparse.Namespace) -> int:
    """Run the audit (or the validation), print the table, write JSON and plots."""
    _check_args(args)
    out = store.ensure_writable(args.out)
    with store.output_lock(out, store.command_line()):
        cache = store.ResultCache(out / "cache", read=not args.fresh)
        start = time.monotonic()
        if args.mode == "validate":
            _validate(args, out, cache)
        elif args.mode == "bench":
            _bench(args, out, cache)
        else:
            _audit(args, out, cache)
    print(f"\nwritten to {out}/ in {time.monotonic() - start:.1f} s", file=sys.stderr)
    return 0


def _audit(args: argparse.Namespace, out: Path, cache: store.ResultCache) -> None:
    from subgoal_rl.audit.plots import write_plots

    config = LearnConfig(**extensions_of(args))
    env_options = env_options_of(args)
    trials = None
    if args.problem is not None:
        from subgoal_rl.audit.gym_trials import problem_trials

        trials = problem_trials(args.problem, args.jobs)
    elif args.env is not None:
        from subgoal_rl.audit.env_trials import EnvTask, env_trials

        task = EnvTask(args.env, env_options.detectors or {}, env_options.state_key,
                       path=ENGINE_PATHS[args.engine])  # fmt: skip
        trials = env_trials(task, workers=args.jobs or 1, progress=ProgressLine("audit"))
    report = core.audit(
        args.world or args.problem or args.env,
        args.subgoals,
        args.seed_list,
        args.episodes,
        config=config,
        trials=trials,
        engine=args.engine,
        workers=args.jobs,
        cache=cache,
        progress=ProgressLine("audit"),
        backend=_backend(args),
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

    report = paper_validation.validate(
        args.seed_list,
        horizon=args.episodes,
        engine=args.engine,
        workers=args.jobs,
        cache=cache,
        progress=progress,
        backend=_backend(args),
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
    command = f"subgoal-rl audit validate --seeds {_span(args.seed_list)}"
    if args.episodes is not None:
        command += f" --episodes {args.episodes}"
    if args.evidence != "combined":
        command += f" --evidence {args.evidence}"
    store.atomic_write_text(
        out / "validation.md", paper_validation.markdown(report, command) + "\n"
    )
    text = paper_validation.render(report)
    store.atomic_write_text(out / "validation.txt", text + "\n")
    print(text)


def _span(seeds: tuple[int, ...]) -> str:
    """The ``--seeds`` text of consecutive seeds: ``N`` from 0, else ``A..B``."""
    return str(len(seeds)) if seeds[0] == 0 else f"{seeds[0]}..{seeds[-1]}"


def _bench(args: argparse.Namespace, out: Path, cache: store.ResultCache) -> None:
    split = bench.SPLITS[args.split]
    if args.seed_list is not None:
        split = replace(split, trial_seeds=args.seed_list)
    horizons = _horizons(args.horizons)
    audited = bench.run_split(
        split,
        out / "maps",
        horizons=horizons,
        config=LearnConfig(**extensions_of(args)),
        engine=args.engine,
        workers=args.jobs,
        cache=cache,
        progress=ProgressLine(f"audit bench {split.name}"),
        bootstrap_seed=args.bootstrap_seed,
        backend=_backend(args),
    )
    if args.gym:
        audited += bench.run_gym(
            split,
            horizons=horizons,
            config=LearnConfig(**extensions_of(args)),
            workers=args.jobs,
            bootstrap_seed=args.bootstrap_seed,
        )
    items = bench.score(audited)
    command = f"subgoal-rl audit bench --split {split.name}"
    if args.seeds is not None:
        command += f" --seeds {_span(split.trial_seeds)}"
    if horizons != bench.HORIZONS:
        command += f" --horizons {args.horizons}"
    if args.gym:
        command += " --gym"
    text = bench.markdown(items, split, command)
    store.write_json(out / "bench.json", bench.to_json(items, split))
    store.atomic_write_text(out / "bench.md", text + "\n")
    print(text)
