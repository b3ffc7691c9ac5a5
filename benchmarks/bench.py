"""Benchmark the learning engines: ``python benchmarks/bench.py [options]``.

The same as ``subgoal-rl bench`` (the code is the package ``subgoal_rl/benchmark/``; the figures
are in ``docs/performance.md``): env steps per second of the reference engine, the compiled
engine and the C loop (``subgoal_rl/benchmark/trial_loop.c``) side by side (medians), the JIT
compile time cold and from cache, the peak memory, optionally the scaling study and the wall
time of ``reproduce``.
"""

from __future__ import annotations

import sys

from subgoal_rl.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
