"""The scaling study: cost per step against the subgoals, the grid size and the episode count.

The worlds are :func:`subgoal_rl.worlds.builders.corridor_world` (K keys in series) and
:func:`subgoal_rl.worlds.builders.open_map` (an empty room); ``docs/performance.md`` has the
figures.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence
from typing import Any

from subgoal_rl.benchmark.timing import timed_trial
from subgoal_rl.config import LearnConfig
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.worlds import build_dynamics, load_world, parse_map
from subgoal_rl.worlds.builders import corridor_world, open_map
from subgoal_rl.worlds.dynamics import Dynamics


def time_per_step(
    dynamics: Dynamics,
    graph: SubgoalGraph,
    config: LearnConfig,
    engine_names: Sequence[str],
    repeats: int,
) -> dict[str, float]:
    """Median CPU nanoseconds per learning step of each engine (alternating per repeat)."""
    per: dict[str, list[float]] = {name: [] for name in engine_names}
    for _ in range(repeats):
        for name in engine_names:
            _, cpu, result = timed_trial(dynamics, graph, config, name)
            per[name].append(1e9 * cpu / max(result.steps, 1))
    return {name: statistics.median(v) for name, v in per.items()}


def scaling_subgoals(max_keys: int, repeats: int, episodes: int) -> list[dict[str, Any]]:
    """CPU ns per step against the number of subgoals n = K keys in series along a corridor.

    The chain g1 -> ... -> gK -> F, subgoal gk achieved by picking key k, against the same
    world without subgoals (compiled engine, :func:`subgoal_rl.fast.run_with_keys`).
    """
    from subgoal_rl import fast

    rows = []
    for k in range(1, max_keys + 1):
        dynamics = build_dynamics(corridor_world(k), max_states=1 << 26)
        chain = SubgoalGraph.parse(" -> ".join(f"g{j}" for j in range(1, k + 1)) + " -> F")
        cfg = LearnConfig(episodes=episodes, seed=0)
        per: dict[str, list[float]] = {"with": [], "without": []}
        for _ in range(repeats):
            for label, graph, keys in (
                ("with", chain, tuple(range(1, k + 1))),
                ("without", SubgoalGraph.parse("none"), ()),
            ):
                c0 = time.process_time()
                result = fast.run_with_keys(dynamics, graph, cfg, keys)
                per[label].append(1e9 * (time.process_time() - c0) / result.steps)
        rows.append(
            {
                "keys": k,
                "states": dynamics.n_states,
                "table_mib": (k + 1) * dynamics.n_states * dynamics.n_actions * 8 / 2**20,
                "with_subgoals_ns": statistics.median(per["with"]),
                "without_subgoals_ns": statistics.median(per["without"]),
            }
        )
    return rows


def scaling_grid(sizes: Sequence[int], repeats: int, episodes: int) -> list[dict[str, Any]]:
    """Cost per step against the grid size (open rooms, no keys, no subgoals)."""
    rows = []
    for size in sizes:
        dynamics = build_dynamics(parse_map(open_map(size), f"room{size}"))
        cfg = LearnConfig(episodes=episodes, seed=0)
        ns = time_per_step(dynamics, SubgoalGraph.parse("none"), cfg, ["fast"], repeats)
        rows.append({"size": size, "states": dynamics.n_states, "fast_ns": ns["fast"]})
    return rows


def scaling_episodes(counts: Sequence[int], repeats: int) -> list[dict[str, Any]]:
    """Wall time of one trial against its episode count (GW2 correct->wrong and GW1 none)."""
    rows = []
    for world, text in (("gw2", "key1 -> key2 -> F"), ("gw1", "none")):
        dynamics = load_world(world)
        graph = SubgoalGraph.parse(text)
        for count in counts:
            secs, cpus, steps = [], [], 0
            for _ in range(repeats):
                seconds, cpu, result = timed_trial(
                    dynamics, graph, LearnConfig(episodes=count, seed=0), "fast"
                )
                secs.append(seconds)
                cpus.append(cpu)
                steps = result.steps
            rows.append(
                {
                    "world": world,
                    "subgoals": text,
                    "episodes": count,
                    "steps": steps,
                    "median_seconds": statistics.median(secs),
                    "median_cpu_seconds": statistics.median(cpus),
                }
            )
    return rows
