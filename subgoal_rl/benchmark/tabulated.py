"""The tabulated Gymnasium path beside the compiled engine, and the cost of tabulating.

Two measurements, each a median over repeats in one process, the paths alternating within
each repeat (CPU seconds, as every ratio of :mod:`subgoal_rl.benchmark.timing`):

- ``gw2``: steps per CPU second of :func:`subgoal_rl.gym.compiled.run_tables` on the tables
  of ``GridWorldEnv("gw2")`` beside the compiled engine (:func:`subgoal_rl.fast.run_trial`) on
  the same world, graph and config (tabulating is timed apart); the two give the same c, d
  and greedy lengths (the adapter equals the reference engine on the built-in worlds).
- ``taxi``: the CPU time of tabulating Taxi-v4 (``pickup -> F``) beside one trial of the
  problem's 300 episodes, on the adapter and on the tables.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from functools import partial
from typing import Any, TypeVar

from subgoal_rl import fast
from subgoal_rl.benchmark.timing import Timing
from subgoal_rl.config import LearnConfig
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import GridWorldEnv, adapter
from subgoal_rl.gym.adapter import action_list, ordered_detectors, tabular_key
from subgoal_rl.gym.compiled import run_tables
from subgoal_rl.gym.envs import key_detectors
from subgoal_rl.gym.problems import PROBLEMS
from subgoal_rl.gym.tabulate import EnvTables, tabulate
from subgoal_rl.worlds import load_world

_T = TypeVar("_T")

GW2_SUBGOALS = "key1 -> key2 -> F"
"""The graph of the gw2 comparison (as the first case of ``benchmark.timing.CASES``)."""
TAXI_STRUCTURE = "correct"
"""Taxi's subgoal structure of the tabulation cost (``pickup -> F``)."""


def _timed(run: Callable[[], _T]) -> tuple[float, float, _T]:
    """(wall seconds, CPU seconds, result) of one call."""
    t0, c0 = time.perf_counter(), time.process_time()
    result = run()
    return time.perf_counter() - t0, time.process_time() - c0, result


def gw2_tables(graph: SubgoalGraph, max_steps: int) -> EnvTables:
    """The tables of ``GridWorldEnv("gw2")`` with the key detectors of ``graph``."""
    env = GridWorldEnv("gw2")
    detectors = ordered_detectors(graph, key_detectors(graph, load_world("gw2")))
    return tabulate(
        env, graph.subgoals, detectors, tabular_key(env, None), action_list(env, None), 0, max_steps
    )


def bench_gw2(episodes: int, repeats: int) -> dict[str, Any]:
    """Steps per CPU second of the tabulated path and of the compiled engine on gw2.

    Args:
        episodes: the episodes of each trial (seed 0, the paper's parameters).
        repeats: the runs per figure (median).

    Returns:
        A JSON-able record: both timings, the tabulating time, the median of the per-repeat
        CPU ratios tabulated / fast of steps per second, and whether c, d and lengths agree.
    """
    graph = SubgoalGraph.parse(GW2_SUBGOALS)
    cfg = LearnConfig(episodes=episodes, seed=0)
    world = load_world("gw2")
    wall, cpu, tables = _timed(lambda: gw2_tables(graph, cfg.max_steps))
    run_tables(tables, graph, LearnConfig(episodes=1))  # compile (or load) outside the timings
    fast.run_trial(world, graph, LearnConfig(episodes=1))
    timings = {"fast": Timing(), "tabulated": Timing()}
    ratios, agree = [], True
    for _ in range(repeats):
        s1, c1, ref = _timed(lambda: fast.run_trial(world, graph, cfg))
        s2, c2, got = _timed(lambda: run_tables(tables, graph, cfg))
        timings["fast"].add(s1, c1, ref.steps)
        timings["tabulated"].add(s2, c2, got.steps)
        ratios.append((got.steps / c2) / (ref.steps / c1))
        agree = agree and (
            ref.c.tobytes() == got.c.tobytes()
            and ref.d.tobytes() == got.d.tobytes()
            and ref.greedy_lengths == got.greedy_lengths
        )
    return {
        "episodes": episodes,
        "tabulate_seconds": wall,
        "tabulate_cpu_seconds": cpu,
        "states": tables.n_states,
        "timings": {k: t.to_json() for k, t in timings.items()},
        "tabulated_over_fast_paired": statistics.median(ratios),
        "same_as_fast": agree,
    }


def bench_taxi(repeats: int) -> dict[str, Any]:
    """The CPU time of tabulating Taxi beside one 300-episode trial, adapter and tabulated.

    Args:
        repeats: the runs per figure (median).

    Returns:
        A JSON-able record of the three timings (seconds) and the two ratios of medians.
    """
    problem = PROBLEMS["taxi"]()
    graph = SubgoalGraph.parse(problem.structures[TAXI_STRUCTURE])
    detect_map = {name: problem.detectors[name] for name in graph.subgoals}
    detectors = ordered_detectors(graph, detect_map)
    cfg = LearnConfig(episodes=problem.episodes, seed=0)
    env = problem.make_env()
    key, acts = tabular_key(env, None), action_list(env, None)

    def make_tables() -> EnvTables:
        return tabulate(env, graph.subgoals, detectors, key, acts, 0, cfg.max_steps)

    run_tables(make_tables(), graph, LearnConfig(episodes=1))  # compile outside the timings
    cpu: dict[str, list[float]] = {"tabulate": [], "adapter": [], "tabulated": []}
    for _ in range(repeats):
        _, c0, tables = _timed(make_tables)
        _, c1, ref = _timed(lambda: adapter.learn(env, graph, detect_map, cfg))
        _, c2, got = _timed(partial(run_tables, tables, graph, cfg))
        cpu["tabulate"].append(c0)
        cpu["adapter"].append(c1)
        cpu["tabulated"].append(c2)
        if ref.c.tobytes() != got.c.tobytes() or ref.greedy_lengths != got.greedy_lengths:
            raise AssertionError("the tabulated path differs from the adapter on Taxi")
    med = {k: statistics.median(v) for k, v in cpu.items()}
    return {
        "episodes": cfg.episodes,
        "states": tables.n_states,
        "cpu_seconds": cpu,
        "median_cpu_seconds": med,
        "tabulate_over_adapter_trial": med["tabulate"] / med["adapter"],
        "tabulate_over_tabulated_trial": med["tabulate"] / med["tabulated"],
    }


def print_tabulated(gw2: dict[str, Any], taxi: dict[str, Any], out: Callable[[str], None]) -> None:
    """Print the two records of this module."""
    t = gw2["timings"]
    out(f"tabulated Gymnasium path, gw2 through GridWorldEnv ({GW2_SUBGOALS}), "
        f"{gw2['episodes']} episodes, {gw2['states']} states tabulated in "
        f"{gw2['tabulate_cpu_seconds']:.3f} CPU s")  # fmt: skip
    out(f"  Msteps per CPU s: fast {t['fast']['steps_per_cpu_second'] / 1e6:.3f}  "
        f"tabulated {t['tabulated']['steps_per_cpu_second'] / 1e6:.3f}  "
        f"(tabulated / fast: {gw2['tabulated_over_fast_paired']:.3f}, median of the paired "
        f"repeats; same c, d and lengths: {gw2['same_as_fast']})")  # fmt: skip
    m = taxi["median_cpu_seconds"]
    out(f"tabulating Taxi-v4 ({taxi['states']} states): {m['tabulate']:.3f} CPU s; one "
        f"{taxi['episodes']}-episode trial: adapter {m['adapter']:.3f} s, tabulated "
        f"{m['tabulated']:.4f} s (tabulating / adapter trial: "
        f"{taxi['tabulate_over_adapter_trial']:.3f})")  # fmt: skip
