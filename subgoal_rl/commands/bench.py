"""``subgoal-rl bench``: speed of the engines, side by side, and the scaling study.

Every figure is a median over ``--repeats`` runs taken in one process, the engines alternating
within each repeat so that they share the machine's load. Reported: env (learning) steps per
second of the reference engine, the compiled engine and a C loop of the same arithmetic
(``benchmarks/trial_loop.c``, built with ``gcc -O2`` at bench time when gcc and the source are
found); the JIT compile time cold (a fresh ``NUMBA_CACHE_DIR``, in a subprocess) and from cache;
the peak resident memory (``ru_maxrss``); optionally the scaling study (cost per step against
the number of subgoals, the grid size and the episode count) and the wall time of
``subgoal-rl reproduce``. ``benchmarks/bench.py`` runs the same thing.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from subgoal_rl import engine as engines
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import LearnConfig, TrialResult, subgoal_keys
from subgoal_rl.worlds import GridMap, build_dynamics, load_world, parse_map
from subgoal_rl.worlds.dynamics import Dynamics

C_SOURCE = Path(__file__).resolve().parents[2] / "benchmarks" / "trial_loop.c"
"""The C loop's source, when running from a source tree (it is not installed)."""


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
    dynamics: Dynamics, graph: SubgoalGraph, config: LearnConfig, engine: str
) -> tuple[float, float, TrialResult]:
    """Run one trial through :func:`subgoal_rl.engine.run` and time the whole call.

    Returns:
        (wall seconds, CPU seconds of this process, result).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    result = engines.run(dynamics, graph, config, engine=engine)
    return time.perf_counter() - t0, time.process_time() - c0, result


# --- the C loop -------------------------------------------------------------------------------


def write_c_input(path: Path, dynamics: Dynamics, graph: SubgoalGraph, config: LearnConfig) -> None:
    """Write the input file of ``benchmarks/trial_loop.c`` (its header comment has the layout)."""
    cfg = config.checked(graph)
    n = graph.n
    ds = [sorted(graph.downstream(i)) for i in range(n)]
    ptr = np.cumsum([0] + [len(r) for r in ds], dtype=np.int64)
    idx = np.array([j for r in ds for j in r], dtype=np.int64)
    header = [
        dynamics.n_states,
        dynamics.n_actions,
        n,
        dynamics.start,
        dynamics.optimal_length,
        cfg.max_steps,
        cfg.episodes,
        cfg.max_episodes or cfg.episodes,
        cfg.seed & ((1 << 64) - 1),
        cfg.selector == "softmax",
        cfg.control != "d-only",
        cfg.control != "c-only",
        n > 0 and cfg.control != "off",
        len(idx),
    ]
    with path.open("wb") as f:
        f.write(struct.pack("<8qQ5q", *header))
        f.write(struct.pack("<5d", cfg.alpha, cfg.gamma, cfg.temperature, cfg.beta, cfg.epsilon))
        f.write(np.array(cfg.delta or (), dtype="<f8").tobytes())
        f.write(np.array(subgoal_keys(graph, dynamics), dtype="<i8").tobytes())
        f.write(np.array(graph.update_order(), dtype="<i8").tobytes())
        f.write(ptr.astype("<i8").tobytes())
        f.write(idx.astype("<i8").tobytes())
        f.write(dynamics.next_state.astype("<i8").tobytes())
        f.write(dynamics.reward.astype("<f8").tobytes())
        f.write(dynamics.terminal.astype(np.uint8).tobytes())
        f.write(dynamics.picked.astype("<i8").tobytes())


def build_c_loop(workdir: Path, source: Path = C_SOURCE) -> Path | None:
    """Compile the C loop with ``gcc -O2``; None when gcc or the source is missing."""
    gcc = shutil.which("gcc")
    if gcc is None or not source.is_file():
        return None
    binary = workdir / "trial_loop"
    subprocess.run(
        [gcc, "-O2", "-std=c11", "-o", str(binary), str(source), "-lm"],
        check=True,
        capture_output=True,
    )
    return binary


def run_c_loop(binary: Path, input_path: Path) -> dict[str, Any]:
    """Run the C loop once on an input file; return its JSON line."""
    out = subprocess.run(
        [str(binary), str(input_path)], check=True, capture_output=True, text=True
    ).stdout
    data: dict[str, Any] = json.loads(out.splitlines()[-1])
    return data


def fnv1a(data: bytes) -> str:
    """The FNV-1a 64 hash of ``data`` as 16 hex digits (as the C loop prints it)."""
    h = 0xCBF29CE484222325
    for byte in data:
        h = ((h ^ byte) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def same_as_c(result: TrialResult, c_out: dict[str, Any]) -> bool:
    """Whether the C loop produced the same tables, coefficients and greedy lengths, bit for bit."""
    lengths = np.array([-1 if k is None else k for k in result.greedy_lengths], dtype="<i8")
    c_last = result.c[-1] if result.c.size else np.empty(0)
    d_last = result.d[-1] if result.d.size else np.empty(0)
    mine = {
        "steps": result.steps,
        "episodes": result.episodes,
        "q": fnv1a(result.q.tobytes()),
        "q_sub": fnv1a(result.q_sub.tobytes()),
        "c": fnv1a(np.ascontiguousarray(c_last).tobytes()),
        "d": fnv1a(np.ascontiguousarray(d_last).tobytes()),
        "lengths": fnv1a(lengths.tobytes()),
    }
    return all(c_out[k] == v for k, v in mine.items())


# --- the engines side by side -----------------------------------------------------------------


def bench_case(
    case: Case, repeats: int, binary: Path | None, workdir: Path, engines_run: Sequence[str]
) -> dict[str, Any]:
    """Time the engines on one case, alternating them within each repeat.

    Returns:
        A JSON-able record: the timings per engine and workload, and whether the C loop and the
        compiled engine agree bit for bit with the reference on the shared workload.
    """
    dynamics = load_world(case.world)
    graph = SubgoalGraph.parse(case.subgoals)
    short = LearnConfig(episodes=case.ref_episodes, seed=0)
    long = LearnConfig(episodes=case.long_episodes, seed=0)
    inputs = {}
    if binary is not None:
        for label, cfg in (("short", short), ("long", long)):
            inputs[label] = workdir / f"{case.world}-{len(case.subgoals)}-{label}.bin"
            write_c_input(inputs[label], dynamics, graph, cfg)
    timings: dict[str, Timing] = {}
    agree: dict[str, bool] = {}
    results: dict[str, TrialResult] = {}
    paired: dict[str, list[float]] = {}
    for _ in range(repeats):
        for label, cfg in (("short", short), ("long", long)):
            for name in engines_run:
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
        a, b = results["reference short"], results["fast short"]
        agree["fast short"] = (
            a.q.tobytes() == b.q.tobytes()
            and a.q_sub.tobytes() == b.q_sub.tobytes()
            and a.c.tobytes() == b.c.tobytes()
            and a.d.tobytes() == b.d.tobytes()
            and a.greedy_lengths == b.greedy_lengths
        )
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


# --- compile time -----------------------------------------------------------------------------

_COMPILE_SNIPPET = """
import time
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import LearnConfig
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


# --- scaling study ----------------------------------------------------------------------------


def corridor_world(keys: int, segment: int = 3) -> GridMap:
    """A corridor with ``keys`` keys in series: key k lies in room k, before door k (key k opens).

    Three rows inside the boundary: the start at the left, then for k = 1..K a room of
    ``segment`` columns with key k in its middle row and a wall column whose middle cell is
    door k, then the goal. Built as a :class:`GridMap` directly, because the map format writes
    keys 1-9 only. The state space is 2^K * width * 5 cells, so K is bounded by the memory of
    the K + 1 tables: (K + 1) * 2^K * cells * 4 actions * 8 bytes.
    """
    width = 1 + 3 + keys * (segment + 1) + 2 + 1
    grid = [["#"] * width] + [["#"] + ["."] * (width - 2) + ["#"] for _ in range(3)]
    grid.append(["#"] * width)
    key_cells: dict[int, tuple[int, int]] = {}
    doors: dict[tuple[int, int], frozenset[int]] = {}
    x0 = 4
    for k in range(1, keys + 1):
        key_cells[k] = (x0 + segment // 2, 2)
        wall = x0 + segment
        grid[1][wall] = grid[3][wall] = "#"
        doors[(wall, 2)] = frozenset({k})
        x0 = wall + 1
    return GridMap(
        name=f"corridor{keys}",
        rows=tuple("".join(row) for row in grid),
        start=(2, 2),
        goal=(width - 2, 2),
        keys=key_cells,
        doors=doors,
        text="",
    )


def open_map(size: int) -> str:
    """A size x size room (walls around it), start at the top left, goal at the bottom right."""
    inner = size - 2
    rows = ["#" * size]
    for y in range(inner):
        row = ["."] * inner
        if y == 0:
            row[0] = "S"
        if y == inner - 1:
            row[-1] = "G"
        rows.append("#" + "".join(row) + "#")
    rows.append("#" * size)
    return "\n".join(rows) + "\n"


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


# --- reproduce ----------------------------------------------------------------------------------


def reproduce_available() -> bool:
    """Whether the ``reproduce`` command exists in this build."""
    from subgoal_rl import cli

    return "subgoal_rl.commands.reproduce" in cli.COMMANDS


def _tree_rss_kib(pid: int) -> int:
    """The summed resident memory (KiB) of a process and its descendants (Linux /proc)."""
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            status = Path(f"/proc/{p}/status").read_text()
            total += next(
                int(line.split()[1]) for line in status.splitlines() if line.startswith("VmRSS:")
            )
            for task in Path(f"/proc/{p}/task").iterdir():
                todo.extend(int(c) for c in (task / "children").read_text().split())
        except (OSError, StopIteration, ValueError):
            continue
    return total


def time_reproduce(seeds: int, workdir: Path) -> dict[str, Any]:
    """Wall time, CPU time and peak memory of ``subgoal-rl reproduce all --seeds N``.

    Run in a subprocess writing to a fresh folder (nothing cached). Peak memory: the largest
    sum of the resident memory of the process and its workers, sampled every 0.2 s.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = workdir / f"reproduce-{seeds}"
    proc = subprocess.Popen(
        [sys.executable, "-m", "subgoal_rl", "reproduce", "all", "--seeds", str(seeds),
         "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    peak = 0
    while proc.poll() is None:
        peak = max(peak, _tree_rss_kib(proc.pid))
        time.sleep(0.2)
    seconds = time.perf_counter() - t0
    stderr = proc.stderr.read() if proc.stderr is not None else ""
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {
        "seeds": seeds,
        "seconds": seconds,
        "cpu_seconds": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
        "returncode": proc.returncode,
        "peak_tree_rss_mib": peak / 1024.0,
        "stderr_tail": stderr[-2000:],
    }


# --- machine and report -------------------------------------------------------------------------


def machine() -> dict[str, Any]:
    """The CPU model, the core count, the load average and the Python and numba versions."""
    model = platform.processor()
    try:
        for line in subprocess.run(
            ["lscpu"], capture_output=True, text=True, check=True
        ).stdout.splitlines():
            if line.startswith("Model name:"):
                model = line.split(":", 1)[1].strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    info: dict[str, Any] = {
        "cpu": model,
        "cores": os.cpu_count(),
        "load_average": os.getloadavg(),
        "python": platform.python_version(),
        "numpy": np.__version__,
    }
    if engines.fast_available():
        import numba

        info["numba"] = numba.__version__
    return info


def peak_rss_mib() -> float:
    """The peak resident set size of this process so far, MiB (``ru_maxrss`` is KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _fmt_rate(timings: dict[str, Any], key: str, which: str) -> str:
    t = timings.get(key)
    return "-" if t is None else f"{t[which] / 1e6:.3f}"


def print_case(record: dict[str, Any], out: Callable[[str], None]) -> None:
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


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``bench`` subcommand."""
    p = sub.add_parser("bench", help="benchmark the engines (and the scaling study)")
    p.add_argument("--repeats", type=int, default=5, help="runs per figure (median; default 5)")
    p.add_argument("--quick", action="store_true", help="fewer episodes (a smoke run)")
    p.add_argument("--no-c", action="store_true", help="skip the C loop")
    p.add_argument("--compile", action="store_true", help="also time the JIT compile cold/cached")
    p.add_argument("--scaling", action="store_true", help="also run the scaling study")
    p.add_argument("--max-keys", type=int, default=10, help="scaling: up to K keys (default 10)")
    p.add_argument(
        "--reproduce",
        type=int,
        nargs="*",
        metavar="SEEDS",
        help="also time `reproduce all --seeds N` for each N given (e.g. 5 20)",
    )
    p.add_argument("--json", type=Path, help="write every figure to this JSON file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the benchmark and print its figures."""

    def out(line: str) -> None:
        print(line, flush=True)

    report: dict[str, Any] = {"machine": machine()}
    out(f"machine: {report['machine']}")
    names = ["reference", "fast"] if engines.fast_available() else ["reference"]
    if "fast" not in names:
        out("numba is not installed: the compiled engine is not benchmarked")
    cases = CASES
    if args.quick:
        cases = tuple(
            Case(c.name, c.world, c.subgoals, max(c.ref_episodes // 10, 10), c.long_episodes // 10)
            for c in CASES
        )
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        binary = None if args.no_c else build_c_loop(workdir)
        if binary is None and not args.no_c:
            out("gcc or benchmarks/trial_loop.c not found: the C loop is not benchmarked")
        if "fast" in names:  # compile (or load from cache) outside the timings
            engines.run(load_world("gw2"), SubgoalGraph.parse("none"), LearnConfig(episodes=1),
                        engine="fast")
        report["cases"] = []
        for case in cases:
            record = bench_case(case, args.repeats, binary, workdir, names)
            report["cases"].append(record)
            print_case(record, out)
        if args.compile and "fast" in names:
            report["compile"] = compile_times(max(1, min(args.repeats, 3)))
            cmp = report["compile"]
            out(
                f"JIT: cold {cmp['median_cold']:.2f} s, from cache {cmp['median_cached']:.3f} s "
                f"(import {cmp['median_import']:.2f} s)"
            )
        if args.scaling and "fast" in names:
            episodes = 50 if args.quick else 1000
            report["scaling_subgoals"] = scaling_subgoals(args.max_keys, args.repeats, episodes)
            for row in report["scaling_subgoals"]:
                out(f"  keys {row['keys']:>2} states {row['states']:>8} "
                    f"(tables {row['table_mib']:.1f} MiB): "
                    f"{row['with_subgoals_ns']:.1f} ns/step with subgoals, "
                    f"{row['without_subgoals_ns']:.1f} without")
            sizes = (10, 20, 50, 100, 200)
            report["scaling_grid"] = scaling_grid(sizes, args.repeats, episodes)
            for row in report["scaling_grid"]:
                out(f"  grid {row['size']:>3}x{row['size']:<3} states {row['states']:>6}: "
                    f"{row['fast_ns']:.1f} ns/step")
            counts = (1000, 10000) if args.quick else (1000, 10000, 50000, 200000)
            report["scaling_episodes"] = scaling_episodes(counts, max(1, min(args.repeats, 3)))
            for row in report["scaling_episodes"]:
                out(f"  {row['world']} {row['subgoals']}: {row['episodes']:>6} episodes, "
                    f"{row['steps']} steps, {row['median_seconds']:.3f} s")
        if args.reproduce:
            if reproduce_available():
                report["reproduce"] = [time_reproduce(n, workdir) for n in args.reproduce]
                for row in report["reproduce"]:
                    out(f"reproduce all --seeds {row['seeds']}: {row['seconds']:.1f} s wall, "
                        f"{row['cpu_seconds']:.1f} s CPU (exit {row['returncode']}, peak memory "
                        f"of the process tree {row['peak_tree_rss_mib']:.0f} MiB)")
            else:
                out("the reproduce command does not exist in this build: not timed")
    report["peak_rss_mib"] = peak_rss_mib()
    out(f"peak memory of this process: {report['peak_rss_mib']:.0f} MiB (ru_maxrss)")
    if args.json:
        args.json.write_text(json.dumps(report, indent=2) + "\n")
    return 0
