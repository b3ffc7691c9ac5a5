"""Baselines beside the controlled method on the paper's worlds and the Gymnasium examples.

Runs no subgoals, naive virtual rewards (c = d = 1), potential-based shaping and the
controlled method, for every subgoal structure of every problem, on the same seeds, and
writes every run to a JSON file; ``--report`` turns that file into the Markdown tables and
the plots of ``docs/ecosystem.md``.

    python examples/baselines.py --problems gw1 gw2 gw2x gw3 gw2two --seeds 5 --jobs 2 \
        --out docs/ecosystem/worlds.json.gz
    python examples/baselines.py --problems taxi taxi-paper --seeds 5 --jobs 2 \
        --out docs/ecosystem/taxi.json.gz
    python examples/baselines.py --problems doorkey5 doorkey6 --seeds 5 --jobs 2 \
        --out docs/ecosystem/doorkey.json.gz
    python examples/baselines.py --report docs/ecosystem/*.json.gz --plots docs/ecosystem

``--first-seed K`` runs seeds K..K+N-1, so that a study can be extended by new seeds and
reported together with the old file (``--report`` reads several).

Needs the extras ``gym`` (Gymnasium, Minigrid) and, for the plots, ``plot`` (matplotlib).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from subgoal_rl.experiments.gym_baselines.baselines import Record, run_tasks, tasks
from subgoal_rl.experiments.gym_baselines.report import (
    baseline_tables,
    example_sections,
    write_plots,
)
from subgoal_rl.gym.problems import PROBLEMS
from subgoal_rl.trials import store


def main() -> int:
    """Run or report, as the arguments say."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS), choices=list(PROBLEMS))
    parser.add_argument("--seeds", type=int, default=5, help="N seeds (default 5)")
    parser.add_argument("--first-seed", type=int, default=0, help="the first seed (default 0)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--out", type=Path, help="write the records here (JSON)")
    parser.add_argument("--report", type=Path, nargs="+", help="read records from these JSONs")
    parser.add_argument("--plots", type=Path, help="with --report: write the PNG plots here")
    args = parser.parse_args()
    if args.report is not None:
        records = [
            Record.from_json(r) for path in args.report for r in store.read_records(path)["records"]
        ]
        print(baseline_tables(records))
        print(example_sections(records))
        if args.plots is not None:
            for path in write_plots(records, args.plots):
                print(f"wrote {path}", file=sys.stderr)
        return 0
    todo = tasks(args.problems, range(args.first_seed, args.first_seed + args.seeds))
    start = time.perf_counter()

    def progress(done: int, total: int) -> None:
        elapsed = time.perf_counter() - start
        print(f"\r{done}/{total} runs, {elapsed:.0f} s", end="", file=sys.stderr, flush=True)

    records = run_tasks(todo, jobs=args.jobs, progress=progress)
    print(file=sys.stderr)
    seconds = time.perf_counter() - start
    store.write_study(
        args.out, "examples/baselines.py", seconds, [r.to_json() for r in records], "records"
    )
    if args.out is not None:
        print(f"wrote {args.out}", file=sys.stderr)
    print(baseline_tables(records))
    return 0


if __name__ == "__main__":
    sys.exit(main())
