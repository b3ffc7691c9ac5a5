"""The machine a benchmark ran on, its peak memory, and the wall time of ``reproduce``."""

from __future__ import annotations

import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from subgoal_rl import engine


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
    if engine.fast_available():
        import numba

        info["numba"] = numba.__version__
    return info


def peak_rss_mib() -> float:
    """The peak resident set size of this process so far, MiB (``ru_maxrss`` is KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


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
    )  # fmt: skip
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
