"""The C loop: the learning loop in plain C, the speed yardstick of the compiled engine.

``trial_loop.c`` (package data of :mod:`subgoal_rl.benchmark`; its header comment has the
input layout) does the engines' arithmetic in the same order. It is compiled with ``gcc -O2``
at bench time into a temporary directory, fed an input file written by :func:`write_c_input`,
and its tables are compared bit for bit with an engine's by :func:`same_as_c`.
"""

from __future__ import annotations

import json
import shutil
import struct
import subprocess
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import numpy as np

from subgoal_rl.config import LearnConfig, TrialConfig
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult, subgoal_keys
from subgoal_rl.worlds.dynamics import Dynamics

C_SOURCE: Traversable = resources.files("subgoal_rl.benchmark").joinpath("trial_loop.c")
"""The C loop's source, installed with the package."""


def write_c_input(
    path: Path, dynamics: Dynamics, graph: SubgoalGraph, config: LearnConfig | TrialConfig
) -> None:
    """Write the input file of ``trial_loop.c`` (its header comment has the layout)."""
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
        cfg.max_episodes,
        cfg.seed & ((1 << 64) - 1),
        cfg.selector == "softmax",
        cfg.update_c,
        cfg.update_d,
        n > 0 and cfg.controlled,
        len(idx),
    ]
    with path.open("wb") as f:
        f.write(struct.pack("<8qQ5q", *header))
        f.write(struct.pack("<5d", cfg.alpha, cfg.gamma, cfg.temperature, cfg.beta, cfg.epsilon))
        f.write(np.array(cfg.delta, dtype="<f8").tobytes())
        f.write(np.array(subgoal_keys(graph, dynamics), dtype="<i8").tobytes())
        f.write(np.array(graph.update_order(), dtype="<i8").tobytes())
        f.write(ptr.astype("<i8").tobytes())
        f.write(idx.astype("<i8").tobytes())
        f.write(dynamics.next_state.astype("<i8").tobytes())
        f.write(dynamics.reward.astype("<f8").tobytes())
        f.write(dynamics.terminal.astype(np.uint8).tobytes())
        f.write(dynamics.picked.astype("<i8").tobytes())


def build_c_loop(workdir: Path, source: Traversable = C_SOURCE) -> Path | None:
    """Compile the C loop with ``gcc -O2`` into ``workdir``.

    Args:
        workdir: the directory of the binary.
        source: the C source (default: the one installed with the package).

    Returns:
        The binary, or None when gcc or the source is missing.
    """
    gcc = shutil.which("gcc")
    if gcc is None or not source.is_file():
        return None
    binary = workdir / "trial_loop"
    with resources.as_file(source) as path:
        subprocess.run(
            [gcc, "-O2", "-std=c11", "-o", str(binary), str(path), "-lm"],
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
