"""Measure how the port's exp and Math.exp compare with the C library's on the trial vectors.

Runs every trial of subgoal_rl/conformance/vectors/trials.json with the reference, recording
each softmax draw's exp arguments and how far its threshold u * tot lies from the nearest
cumulative boundary, then asks Node to recompute exp on those arguments. Usage, from the
repository:

    python ports/js/tools/exp_report.py
"""

from __future__ import annotations

import collections
import json
import math
import struct
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from subgoal_rl import learner
from subgoal_rl.conformance import codec, functions
from subgoal_rl.rng import softmax_draw

HERE = Path(__file__).resolve().parent
TRIALS = HERE.parent.parent.parent / "subgoal_rl" / "conformance" / "vectors" / "trials.json"


def _bits(x: float) -> str:
    return f"{struct.unpack('<Q', struct.pack('<d', x))[0]:016x}"


def main() -> int:
    """Print the counts; return 0."""
    calls: collections.Counter[float] = collections.Counter()
    margins: list[float] = []

    def recording_draw(values: Sequence[float], temperature: float, u: float) -> int:
        m = max(values)
        xs = [(v - m) / temperature for v in values]
        calls.update(xs)
        weights = [math.exp(x) for x in xs]
        total = 0.0
        for w in weights:
            total += w
        acc, nearest = 0.0, math.inf
        for w in weights[:-1]:
            acc += w
            nearest = min(nearest, abs(u * total - acc) / total)
        margins.append(nearest)
        return softmax_draw(values, temperature, u)

    learner.softmax_draw = recording_draw  # type: ignore[assignment]
    for record in json.loads(TRIALS.read_text(encoding="utf-8"))["cases"]:
        if "output" in record:
            functions.trial(codec.decode(record["input"]))
    print(f"softmax draws: {len(margins)}; exp calls: {sum(calls.values())} "
          f"({calls[0.0]} of exp(0)); distinct arguments: {len(calls)}")
    print(f"smallest distance of u * tot from a boundary, relative to tot: {min(margins):.3g}")
    with tempfile.NamedTemporaryFile("w", suffix=".txt", delete=False) as f:
        for x, n in calls.items():
            f.write(f"{_bits(x)} {_bits(math.exp(x))} {n}\n")
    subprocess.run(["node", str(HERE / "exp-compare.js"), f.name], check=True)
    Path(f.name).unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
