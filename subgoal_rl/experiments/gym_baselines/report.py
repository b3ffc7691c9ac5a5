"""Tables and plots of the baseline and example runs (for ``docs/ecosystem.md``).

Matplotlib (the extra ``plot``) is imported only by :func:`write_plots`.
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from subgoal_rl.experiments.gym_baselines.baselines import (
    METHODS,
    Record,
    Row,
    Task,
    aggregate,
    markdown_table,
    run_tasks,
)
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym.adapter import shortest_episode
from subgoal_rl.gym.problems import PROBLEMS
from subgoal_rl.trials.progress import ProgressLine

EXAMPLES = ("taxi", "taxi-paper", "doorkey5", "doorkey6")
"""The problems with an example section of their own."""


def detours(problem_name: str, seed: int) -> dict[str, int | None]:
    """For each wrong subgoal: the shortest episode through it minus the shortest episode.

    0 means the "wrong" subgoal lies on a shortest path of this seed's layout after all.
    """
    problem = PROBLEMS[problem_name]()
    env = problem.make_env()
    kw: dict[str, Any] = {"state_key": problem.state_key, "actions": problem.actions}
    best = shortest_episode(env, seed, **kw)
    out: dict[str, int | None] = {}
    for name in problem.wrong:
        via = shortest_episode(env, seed, via=problem.detectors[name], **kw)
        out[name] = None if via is None or best is None else via - best
    env.close()
    return out


def _fmt(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _g(value: float | None) -> str:
    return "-" if value is None else f"{value:.2g}"


def summary_table(rows: Sequence[Row]) -> str:
    """One line per problem: speed with correct subgoals, survival of wrong ones, the tell."""
    by = {(r.problem, r.method, r.structure): r for r in rows}
    problems = list(dict.fromkeys(r.problem for r in rows))
    head = (
        "| problem | none | naive, correct | shaping, correct | controlled, correct "
        "| optimal found with wrong subgoals: naive / shaping / controlled "
        "| controlled d_wrong, wrong alone | controlled d: wrong vs correct, wrong-correct |"
    )
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    for p in problems:

        def speed(method: str, structure: str, p: str = p) -> str:
            r = by.get((p, method, structure))
            if r is None:
                return "-"
            return f"{_fmt(r.mean_optimal)} ({r.optimal}/{r.seeds})"

        def survive(method: str, p: str = p) -> str:
            mine = [by[k] for k in by if k[0] == p and k[1] == method and k[2] != "correct"]
            if not mine:
                return "-"
            return f"{sum(r.optimal for r in mine)}/{sum(r.seeds for r in mine)}"

        alone = by.get((p, "controlled", "wrong"))
        wc = by.get((p, "controlled", "wrong-correct"))
        lines.append(
            f"| {p} | {speed('none', '-')} | {speed('naive', 'correct')} "
            f"| {speed('shaping', 'correct')} | {speed('controlled', 'correct')} "
            f"| {survive('naive')} / {survive('shaping')} / {survive('controlled')} "
            f"| {'-' if alone is None else _g(alone.d_wrong)} "
            f"| {'-' if wc is None else f'{_g(wc.d_wrong)} vs {_g(wc.d_correct)}'} |"
        )
    return "\n".join(lines)


def baseline_tables(records: Sequence[Record]) -> str:
    """The summary table and one detailed table per problem, as Markdown."""
    rows = aggregate(records)
    parts = ["## Summary (mean first optimal episode, seeds that found it)", summary_table(rows)]
    for p in dict.fromkeys(r.problem for r in rows):
        parts += [f"### {PROBLEMS[p]().title}", markdown_table(rows, p)]
    return "\n\n".join(parts) + "\n"


def example_sections(records: Sequence[Record]) -> str:
    """Per-seed tables of the controlled method (and none) on the example problems."""
    parts = []
    for p in EXAMPLES:
        mine = [
            r for r in records if r.task.problem == p and r.task.method in ("none", "controlled")
        ]
        if not mine:
            continue
        seeds = sorted({r.task.seed for r in mine})
        problem = PROBLEMS[p]()
        wrong = {s: detours(p, s) for s in seeds}
        parts.append(f"### {problem.title}: controlled method, per seed")
        optimum = {r.task.seed: r.optimal_length for r in mine}
        lines = [
            "| subgoals | " + " | ".join(f"seed {s}" for s in seeds) + " | final d_i (mean) |",
            "|---|" + "---|" * len(seeds) + "---|",
            "| (optimum; detour of the wrong subgoal) | "
            + " | ".join(
                f"{optimum[s]}; " + ", ".join(f"+{wrong[s][n]}" for n in problem.wrong)
                for s in seeds
            )
            + " | |",
        ]
        for structure in ("-", *problem.structures):
            row = {r.task.seed: r for r in mine if r.task.structure == structure}
            if not row:
                continue
            label = "none" if structure == "-" else problem.structures[structure]
            cells = [
                f"{_fmt_ep(row[s].first_arrival)} / {_fmt_ep(row[s].first_optimal)}" for s in seeds
            ]
            names = SubgoalGraph.parse(label).subgoals
            d_mean = ", ".join(
                f"{n} {statistics.fmean(row[s].d[n] for s in seeds):.3g}" for n in names
            )
            lines.append(f"| {label} | " + " | ".join(cells) + f" | {d_mean or '-'} |")
        parts.append("\n".join(lines))
        parts.append(
            "Cells: first greedy success / first optimal episode (-: not within "
            f"{problem.max_episodes} episodes); d_i after episode {problem.episodes}; the first "
            "row: the optimal episode length of the seed's layout and how many steps longer the "
            "shortest episode through the wrong subgoal is."
        )
    return "\n\n".join(parts) + "\n"


def _optimal_at(record: Record, episode: int) -> float:
    """1.0 if the greedy path after 0-based ``episode`` was optimal (past the run's end: its
    last greedy path, since a run stops only at the cap or once optimal), else 0.0."""
    lengths = record.lengths
    length = lengths[episode] if episode < len(lengths) else lengths[-1]
    return 1.0 if length == record.optimal_length else 0.0


def _fmt_ep(value: int | None) -> str:
    return "-" if value is None else str(value)


def write_plots(records: Sequence[Record], out: Path) -> list[Path]:
    """One PNG per example problem: fraction of seeds optimal per episode, and mean d_i.

    Returns:
        The paths written.
    """
    matplotlib: Any = importlib.import_module("matplotlib")
    matplotlib.use("Agg")
    plt: Any = importlib.import_module("matplotlib.pyplot")
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for p in EXAMPLES:
        mine = [r for r in records if r.task.problem == p]
        if not mine:
            continue
        problem = PROBLEMS[p]()
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
        horizon = max(r.episodes for r in mine)
        for structure in ("-", *problem.structures):
            runs = [
                r
                for r in mine
                if r.task.structure == structure and r.task.method in ("none", "controlled")
            ]
            if not runs:
                continue
            label = "none" if structure == "-" else problem.structures[structure]
            frac = [statistics.fmean(_optimal_at(r, e) for r in runs) for e in range(horizon)]
            ax1.plot(range(1, horizon + 1), frac, label=label)
        ax1.set_xscale("log")
        ax1.set_xlabel("episode")
        ax1.set_ylabel("fraction of seeds with an optimal greedy path")
        ax1.set_title(f"{problem.title}: controlled method")
        ax1.legend(fontsize=8)
        runs = [
            r for r in mine if r.task.method == "controlled" and r.task.structure == "wrong-correct"
        ]
        names = SubgoalGraph.parse(problem.structures["wrong-correct"]).subgoals
        for k, name in enumerate(names):
            for j, r in enumerate(runs):
                xs = [e for e, _, _ in r.history[name]]
                ys = [d for _, _, d in r.history[name]]
                ax2.plot(xs, ys, color=f"C{k}", lw=0.8, label=f"d_{name}" if j == 0 else None)
        ax2.set_xscale("log")
        ax2.set_xlabel("episode")
        ax2.set_ylabel("d_i (one line per seed)")
        ax2.set_title(problem.structures["wrong-correct"])
        ax2.legend(fontsize=8)
        fig.tight_layout()
        path = out / f"{p}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


__all__ = ["METHODS", "baseline_tables", "detours", "example_sections", "write_plots"]


def example_main(
    problems: Sequence[str], demo: Callable[[int], None], description: str, plots: str
) -> int:
    """The command line of an example script: a demo on seed 0, then every structure and seed.

    Args:
        problems: the names of the problems to run (keys of
            :data:`subgoal_rl.gym.problems.PROBLEMS`).
        demo: shows the adapter in full on one seed.
        description: the script's one-line description.
        plots: the names of the PNG files that ``--plots`` writes (for the help text).

    Returns:
        The exit code.
    """
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default 5)")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    parser.add_argument("--plots", type=Path, help=f"write {plots} here")
    args = parser.parse_args()
    print("demo on seed 0 ...", file=sys.stderr, flush=True)
    demo(0)
    todo = [
        Task(p, method, structure, seed)
        for p in problems
        for method, structures in (
            ("none", ["-"]),
            ("controlled", ["correct", "wrong", "wrong-correct"]),
        )
        for structure in structures
        for seed in range(args.seeds)
    ]
    print(f"{len(todo)} trials, {args.jobs} worker(s); progress below", file=sys.stderr)
    records = run_tasks(todo, jobs=args.jobs, progress=ProgressLine(parser.prog))
    print(example_sections(records))
    if args.plots is not None:
        for path in write_plots(records, args.plots):
            print(f"wrote {path}", file=sys.stderr)
    return 0
