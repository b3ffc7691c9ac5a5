"""What the shortcut for certain rows of ``P`` saves: run this file with python.

Tabulating a deterministic toy-text environment that exposes ``P`` (Taxi-v4) first reads every
row of ``P`` to find out whether it is stochastic (``subgoal_rl.gym.tabulate.stochastic_p``).
A row of one outcome of probability 1.0 is taken as it is (``tabulate._certain``); every other
row goes through the full check. This script tabulates Taxi with the shortcut and without it
(the full check on every row), alternating in one process, and prints the medians of the CPU
times and of the per-repeat ratios; both give the same tables (checked on every repeat).
"""

from __future__ import annotations

import pickle
import statistics
import sys
import time
from typing import Any

from subgoal_rl.benchmark import tabulated as bench
from subgoal_rl.config import LearnConfig
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import tabulate as tab


def main(repeats: int = 15) -> None:
    problem = bench.PROBLEMS["taxi"]()
    graph = SubgoalGraph.parse(problem.structures[bench.TAXI_STRUCTURE])
    detectors = bench.ordered_detectors(
        graph, {name: problem.detectors[name] for name in graph.subgoals}
    )
    cfg = LearnConfig(episodes=problem.episodes, seed=0)
    env = problem.make_env()
    key, acts = bench.tabular_key(env, None), bench.action_list(env, None)
    shortcut = tab._certain

    def timed(with_shortcut: bool) -> tuple[float, Any]:
        tab._certain = shortcut if with_shortcut else (lambda outcomes: False)  # type: ignore[assignment]
        try:
            start = time.process_time()
            tables = tab.tabulate(env, graph.subgoals, detectors, key, acts, 0, cfg.max_steps)
            return time.process_time() - start, tables
        finally:
            tab._certain = shortcut  # type: ignore[assignment]

    timed(True)
    full, short, ratios = [], [], []
    for _ in range(repeats):
        a, tables_full = timed(False)
        b, tables_short = timed(True)
        if pickle.dumps(tables_full) != pickle.dumps(tables_short):
            raise AssertionError("the shortcut changed the tables")
        full.append(a)
        short.append(b)
        ratios.append(b / a)
    print(
        f"Taxi-v4, {repeats} repeats: full check {statistics.median(full):.4f} CPU s, with the "
        f"shortcut {statistics.median(short):.4f} CPU s; shortcut / full, median of the "
        f"per-repeat ratios {statistics.median(ratios):.3f} "
        f"(range {min(ratios):.3f} to {max(ratios):.3f})"
    )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 15)
