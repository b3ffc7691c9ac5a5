"""Benchmark the learning engines: ``python benchmarks/bench.py [options]``.

The same as ``subgoal-rl bench`` (see ``subgoal_rl/commands/bench.py`` and
``docs/performance.md``): env steps per second of the reference engine, the compiled engine and
the C loop of ``benchmarks/trial_loop.c`` side by side (medians), the JIT compile time cold and
from cache, the peak memory, optionally the scaling study and the wall time of ``reproduce``.
"""

from __future__ import annotations

import sys

from subgoal_rl.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
