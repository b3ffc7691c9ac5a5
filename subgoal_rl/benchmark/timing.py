"""The engines side by side: the workloads, their timings, and the JIT compile time.

Every figure is a median over repeats taken in one process, the engines alternating within
each repeat so that they share the machine's load. The ratios are taken on CPU time (the wall
time of a shared machine includes waiting for a core).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from subgoal_rl import engine
from subgoal_rl.benchmark.c_loop import run_c_loop, same_as_c, write_c_input
from subgoal_rl.config import LearnConfig
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult
from subgoal_rl.worlds import load_world
from subgoal_rl.worlds.dynamics import Dynamics


@dataclass(frozen=True)
class Case:
    """One benchmark workload: a world, a subgoal graph and the episodes per engine.

    ``ref_episodes`` is run by every engine (the ratios are taken on it); ``long_episodes`` by
    the compiled engine and the C loop only (their throughput).
    """

    name: str
    world: str
    subgoals: str
    ref_episodes: int
    long_episodes: int


CASES: tuple[Case, ...] = (
    Case("gw2 correct->wrong", "gw2", "key1 -> key2 -> F", 300, 40000),
    Case("gw1 key1->key2", "gw1", "key1 -> key2 -> F", 100, 20000),
    Case("gw1 no subgoals", "gw1", "none", 100, 15000),
)


def quick_cases(cases: Sequence[Case] = CASES) -> tuple[Case, ...]:
    """The workloads of a smoke run: a tenth of the episodes (at least 10 on the shared one)."""
    return tuple(
        replace(c, ref_episodes=max(c.ref_episodes // 10, 10), long_episodes=c.long_episodes // 10)
        for c in cases
    )


@dataclass
class Timing:
    """Wall and CPU seconds and learning steps of the repeats of one engine on one workload.

    On a machine shared with other jobs the wall time includes waiting for a core; the CPU
    time of the process (``time.process_time``, ``CLOCK_PROCESS_CPUTIME_ID`` in the C loop)
    does not, so the ratios are taken on CPU time.
    """

    seconds: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)
    steps: list[int] = field(default_factory=list)

    def add(self, seconds: float, cpu: float, steps: int) -> None:
        """Record one repeat."""
        self.seconds.append(seconds)
        self.cpu.append(cpu)
        self.steps.append(steps)

    @property
    def median_seconds(self) -> float:
        """The median wall time of one run."""
        return statistics.median(self.seconds)

    @property
    def median_cpu(self) -> float:
        """The median CPU time of one run."""
        return statistics.median(self.cpu)

    @property
    def steps_per_second(self) -> float:
        """The median over repeats of steps / wall seconds."""
        return statistics.median(n / t for n, t in zip(self.steps, self.seconds, strict=True))

    @property
    def steps_per_cpu_second(self) -> float:
        """The median over repeats of steps / CPU seconds."""
        return statistics.median(n / t for n, t in zip(self.steps, self.cpu, strict=True))

    def to_json(self) -> dict[str, Any]:
        """The raw repeats and the medians."""
        return {
            "seconds": self.seconds,
            "cpu_seconds": self.cpu,
            "steps": self.steps,
            "median_seconds": self.median_seconds,
            "median_cpu_seconds": self.median_cpu,
            "steps_per_second": self.steps_per_second,
            "steps_per_cpu_second": self.steps_per_cpu_second,
        }


def timed_trial(
    dynamics: Dynamics, graph: SubgoalGraph, config: LearnConfig, engine_name: str
) -> tuple[float, float, TrialResult]:
    """Run one trial through :func:`subgoal_rl.engine.run` and time the whole call.

    Returns:
        (wall seconds, CPU seconds of this process, result).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    result = engine.run(dynamics, graph, config, engine=engine_name)
    return time.perf_counter() - t0, time.process_time() - c0, result


def _bit_identical(a: TrialResult, b: TrialResult) -> bool:
    """Whether two trials have the same tables, coefficients and greedy lengths, bit for bit."""
    return (
        a.q.tobytes() == b.q.tobytes()
        and a.q_sub.tobytes() == b.q_sub.tobytes()
        and a.c.tobytes() == b.c.tobytes()
        and a.d.tobytes() == b.d.tobytes()
        and a.greedy_lengths == b.greedy_lengths
    )


def bench_case(
    case: Case, repeats: int, binary: Path | None, workdir: Path, engine_names: Sequence[str]
) -> dict[str, Any]:
    """Time the engines on one case, alternating them within each repeat.

    Args:
        case: the workload.
        repeats: the runs per figure.
        binary: the compiled C loop, or None to leave it out.
        workdir: where the C loop's input files are written.
        engine_names: the engines to time (``reference`` runs the shared workload only).

    Returns:
        A JSON-able record: the timings per engine and workload, and whether the C loop and the
        compiled engine agree bit for bit with the reference on the shared workload.
    """
    dynamics = load_world(case.world)
    graph = SubgoalGraph.parse(case.subgoals)
    configs = {
        "short": LearnConfig(episodes=case.ref_episodes, seed=0),
        "long": LearnConfig(episodes=case.long_episodes, seed=0),
    }
    inputs = {}
    if binary is not None:
        for label, cfg in configs.items():
            inputs[label] = workdir / f"{case.world}-{len(case.subgoals)}-{label}.bin"
            write_c_input(inputs[label], dynamics, graph, cfg)
    timings: dict[str, Timing] = {}
    agree: dict[str, bool] = {}
    results: dict[str, TrialResult] = {}
    paired: dict[str, list[float]] = {}
    for _ in range(repeats):
        for label, cfg in configs.items():
            for name in engine_names:
                if name == "reference" and label == "long":
                    continue
                seconds, cpu, result = timed_trial(dynamics, graph, cfg, name)
                timings.setdefault(f"{name} {label}", Timing()).add(seconds, cpu, result.steps)
                results[f"{name} {label}"] = result
            if binary is not None:
                out = run_c_loop(binary, inputs[label])
                timings.setdefault(f"c {label}", Timing()).add(
                    out["seconds"], out["cpu_seconds"], out["steps"]
                )
                ref = results.get(f"fast {label}") or results.get(f"reference {label}")
                if ref is not None:
                    agree[f"c {label}"] = agree.get(f"c {label}", True) and same_as_c(ref, out)
                if f"fast {label}" in timings:  # this repeat's fast run, just before the C run
                    fast_cpu = timings[f"fast {label}"].cpu[-1]
                    paired.setdefault(label, []).append(fast_cpu / out["cpu_seconds"])
    if "reference short" in results and "fast short" in results:
        agree["fast short"] = _bit_identical(results["reference short"], results["fast short"])
    return {
        "case": case.name,
        "world": case.world,
        "subgoals": case.subgoals,
        "ref_episodes": case.ref_episodes,
        "long_episodes": case.long_episodes,
        "timings": {k: t.to_json() for k, t in timings.items()},
        "fast_over_c_cpu_paired": {k: statistics.median(v) for k, v in paired.items()},
        "bit_identical": agree,
    }


_COMPILE_SNIPPET = """
import time
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.config import LearnConfig
from subgoal_rl.worlds import load_world
world, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> key2 -> F")
t0 = time.perf_counter()
from subgoal_rl import fast
t1 = time.perf_counter()
fast.run_trial(world, graph, LearnConfig(episodes=1))
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def compile_times(repeats: int) -> dict[str, Any]:
    """The first-call time of the compiled engine, cold (empty cache) and from the disk cache.

    Each measurement is a fresh Python subprocess with ``NUMBA_CACHE_DIR`` set to a new
    temporary directory: the first run compiles and fills it (cold), the second loads it.
    Timed: ``import subgoal_rl.fast`` (numba's import), then the first one-episode trial on
    GW2 (compiling, or loading the cached machine code, plus the trial itself).

    Returns:
        Medians (seconds) of the import time and of the first one-episode trial, cold and cached.
    """
    cold: list[float] = []
    cached: list[float] = []
    imports: list[float] = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            for sink in (cold, cached):
                out = subprocess.run(
                    [sys.executable, "-c", _COMPILE_SNIPPET],
                    env=env,
                    check=True,
                    capture_output=True,
                    text=True,
                ).stdout.split()
                imports.append(float(out[0]))
                sink.append(float(out[1]))
    return {
        "cold_seconds": cold,
        "cached_seconds": cached,
        "import_seconds": imports,
        "median_cold": statistics.median(cold),
        "median_cached": statistics.median(cached),
        "median_import": statistics.median(imports),
    }
