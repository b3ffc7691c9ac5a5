"""The whole benchmark of ``subgoal-rl bench``: what it runs, in which order, and its text.

Reported: env (learning) steps per second of the reference engine, the compiled engine and the
C loop (:mod:`subgoal_rl.benchmark.c_loop`, when gcc is found) side by side; the tabulated
Gymnasium path beside the compiled engine and the cost of tabulating Taxi
(:mod:`subgoal_rl.benchmark.tabulated`, when Gymnasium is installed); the JIT compile
time cold and from cache; the peak resident memory (``ru_maxrss``); optionally the scaling
study and the wall time of ``subgoal-rl reproduce``. Each figure is printed as soon as it is
measured, and all of them are returned as one JSON-able report.
"""

from __future__ import annotations

import importlib.util
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from subgoal_rl import engine, validate
from subgoal_rl.benchmark.c_loop import build_c_loop
from subgoal_rl.benchmark.scaling import scaling_episodes, scaling_grid, scaling_subgoals
from subgoal_rl.benchmark.system import machine, peak_rss_mib, time_reproduce
from subgoal_rl.benchmark.timing import CASES, bench_case, compile_times, quick_cases
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.worlds import load_world

Out = Callable[[str], None]
"""Where the report's lines go, one call per line."""

GRID_SIZES = (10, 20, 50, 100, 200)
"""The sides of the open rooms of the scaling study."""

MAX_REPEATS = 100
"""The most runs per figure (``--repeats``): a median over more adds nothing measurable."""

MAX_SCALING_KEYS = 12
"""The longest corridor of the scaling study (``--max-keys``): K = 12 takes 447 MiB of tables,
and each key more doubles them (docs/performance.md)."""


@dataclass(frozen=True)
class Plan:
    """What one benchmark run measures (the options of ``subgoal-rl bench``).

    Attributes:
        repeats: runs per figure (the median is reported).
        quick: a tenth of the episodes (a smoke run).
        c_loop: also time the C loop.
        compile: also time the JIT compile, cold and from cache.
        scaling: also run the scaling study, with up to ``max_keys`` keys.
        max_keys: the longest corridor of the scaling study.
        reproduce: time ``reproduce all --seeds N`` for each N.
    """

    repeats: int = 5
    quick: bool = False
    c_loop: bool = True
    compile: bool = False
    scaling: bool = False
    max_keys: int = 10
    reproduce: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        """Check the counts, before anything is measured.

        Raises:
            ParameterError: ``repeats`` outside 1..:data:`MAX_REPEATS`, ``max_keys`` outside
                1..:data:`MAX_SCALING_KEYS`, or a ``reproduce`` seed count outside
                1..:data:`subgoal_rl.validate.MAX_SEEDS`.
        """
        for name, value, most in (
            ("repeats", self.repeats, MAX_REPEATS),
            ("max_keys", self.max_keys, MAX_SCALING_KEYS),
            *(("reproduce", n, validate.MAX_SEEDS) for n in self.reproduce),
        ):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError(f"{name} must be an integer >= 1, got {value!r}")
            if value > most:
                raise ParameterError(f"{name} must be <= {most}, got {value}")


def run_suite(plan: Plan, out: Out) -> dict[str, Any]:
    """Run the benchmark, printing each figure as it comes.

    Args:
        plan: what to measure.
        out: receives the report's lines.

    Returns:
        Every figure: ``machine``, ``cases`` and, as asked, ``compile``, ``scaling_*``,
        ``reproduce``; then ``peak_rss_mib``.
    """
    report: dict[str, Any] = {"machine": machine()}
    out(f"machine: {report['machine']}")
    names = ["reference", "fast"] if engine.fast_available() else ["reference"]
    if "fast" not in names:
        out("numba is not installed: the compiled engine is not benchmarked")
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        report["cases"] = _engine_cases(plan, names, workdir, out)
        if "fast" in names and importlib.util.find_spec("gymnasium") is not None:
            report["tabulated"] = _tabulated(plan, out)
        else:
            out("Gymnasium or numba is not installed: the tabulated path is not benchmarked")
        if plan.compile and "fast" in names:
            report["compile"] = _compile(plan, out)
        if plan.scaling and "fast" in names:
            report.update(_scaling(plan, out))
        if plan.reproduce:
            report["reproduce"] = _reproduce(plan, workdir, out)
    report["peak_rss_mib"] = peak_rss_mib()
    out(f"peak memory of this process: {report['peak_rss_mib']:.0f} MiB (ru_maxrss)")
    return report


def _engine_cases(
    plan: Plan, names: Sequence[str], workdir: Path, out: Out
) -> list[dict[str, Any]]:
    """Time the engines (and the C loop) on every workload; print each case."""
    binary = build_c_loop(workdir) if plan.c_loop else None
    if binary is None and plan.c_loop:
        out("gcc or the C loop's source (trial_loop.c) not found: the C loop is not benchmarked")
    if "fast" in names:  # compile (or load from cache) outside the timings
        world, graph = load_world("gw2"), SubgoalGraph.parse("none")
        engine.run(world, graph, LearnConfig(episodes=1), engine="fast")
    records = []
    for case in quick_cases() if plan.quick else CASES:
        record = bench_case(case, plan.repeats, binary, workdir, names)
        records.append(record)
        print_case(record, out)
    return records


def _tabulated(plan: Plan, out: Out) -> dict[str, Any]:
    """Time the tabulated Gymnasium path beside the compiled engine, and tabulating Taxi."""
    from subgoal_rl.benchmark import tabulated  # imports Gymnasium

    gw2 = tabulated.bench_gw2(2000 if plan.quick else 20000, plan.repeats)
    taxi = tabulated.bench_taxi(1 if plan.quick else max(1, min(plan.repeats, 3)))
    tabulated.print_tabulated(gw2, taxi, out)
    return {"gw2": gw2, "taxi": taxi}


def _compile(plan: Plan, out: Out) -> dict[str, Any]:
    """Time the JIT compile cold and from cache; print the medians."""
    cmp = compile_times(max(1, min(plan.repeats, 3)))
    out(
        f"JIT: cold {cmp['median_cold']:.2f} s, from cache {cmp['median_cached']:.3f} s "
        f"(import {cmp['median_import']:.2f} s)"
    )
    return cmp


def _scaling(plan: Plan, out: Out) -> dict[str, list[dict[str, Any]]]:
    """Run the scaling study (subgoals, grid size, episodes); print each row."""
    episodes = 50 if plan.quick else 1000
    subgoals = scaling_subgoals(plan.max_keys, plan.repeats, episodes)
    for row in subgoals:
        out(f"  keys {row['keys']:>2} states {row['states']:>8} "
            f"(tables {row['table_mib']:.1f} MiB): "
            f"{row['with_subgoals_ns']:.1f} ns/step with subgoals, "
            f"{row['without_subgoals_ns']:.1f} without")  # fmt: skip
    grid = scaling_grid(GRID_SIZES, plan.repeats, episodes)
    for row in grid:
        out(f"  grid {row['size']:>3}x{row['size']:<3} states {row['states']:>6}: "
            f"{row['fast_ns']:.1f} ns/step")  # fmt: skip
    counts = (1000, 10000) if plan.quick else (1000, 10000, 50000, 200000)
    lengths = scaling_episodes(counts, max(1, min(plan.repeats, 3)))
    for row in lengths:
        out(f"  {row['world']} {row['subgoals']}: {row['episodes']:>6} episodes, "
            f"{row['steps']} steps, {row['median_seconds']:.3f} s")  # fmt: skip
    return {"scaling_subgoals": subgoals, "scaling_grid": grid, "scaling_episodes": lengths}


def _reproduce(plan: Plan, workdir: Path, out: Out) -> list[dict[str, Any]]:
    """Time ``reproduce all --seeds N`` for each N of the plan; print each run."""
    rows = [time_reproduce(n, workdir) for n in plan.reproduce]
    for row in rows:
        out(f"reproduce all --seeds {row['seeds']}: {row['seconds']:.1f} s wall, "
            f"{row['cpu_seconds']:.1f} s CPU (exit {row['returncode']}, peak memory "
            f"of the process tree {row['peak_tree_rss_mib']:.0f} MiB)")  # fmt: skip
    return rows


def _fmt_rate(timings: dict[str, Any], key: str, which: str) -> str:
    """A rate of ``timings[key]`` in millions, or ``-`` when that engine did not run."""
    t = timings.get(key)
    return "-" if t is None else f"{t[which] / 1e6:.3f}"


def print_case(record: dict[str, Any], out: Out) -> None:
    """Print one case's medians (million steps per CPU second and per wall second) and ratios."""
    t = record["timings"]
    out(f"{record['case']}  ({record['world']}, {record['subgoals']})")
    for label, episodes in (("short", record["ref_episodes"]), ("long", record["long_episodes"])):
        for which, unit in (("steps_per_cpu_second", "CPU"), ("steps_per_second", "wall")):
            out(
                f"  {episodes:>6} episodes, Msteps per {unit} s: reference "
                f"{_fmt_rate(t, 'reference ' + label, which)}  fast "
                f"{_fmt_rate(t, 'fast ' + label, which)}  C {_fmt_rate(t, 'c ' + label, which)}"
            )
        fast, c = t.get(f"fast {label}"), t.get(f"c {label}")
        ref = t.get(f"reference {label}")
        if fast and c:
            out(
                f"    fast / C CPU time: {fast['median_cpu_seconds'] / c['median_cpu_seconds']:.3f}"
                f" (wall: {fast['median_seconds'] / c['median_seconds']:.3f}; median of the "
                f"paired repeats: {record['fast_over_c_cpu_paired'][label]:.3f})"
            )
        if fast and ref:
            speedup = ref["median_cpu_seconds"] / fast["median_cpu_seconds"]
            out(f"    reference / fast CPU time: {speedup:.1f}")
    out(f"  bit-identical: {record['bit_identical']}")
