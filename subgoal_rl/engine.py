"""One API over the learning engines: ``run(dynamics, graph, config, engine=...)``.

``reference`` is :func:`subgoal_rl.learner.run_trial`, the readable composition of the spec's
functions. Every engine returns identical results (float64 bits) for identical inputs.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import LearnConfig, TrialResult, run_trial
from subgoal_rl.worlds.dynamics import Dynamics

EngineName = Literal["reference", "fast", "auto"]
ENGINES: tuple[str, ...] = ("reference", "fast", "auto")


def resolve(engine: str) -> str:
    """The concrete engine for a name: ``auto`` is ``reference`` until a fast engine exists.

    Raises:
        ParameterError: an unknown engine name.
    """
    if engine not in ENGINES:
        raise ParameterError(f"engine must be one of {ENGINES}, got {engine!r}")
    if engine in ("auto", "fast"):
        if engine == "fast":
            raise ParameterError("engine 'fast' is not available in this build")
        return "reference"
    return engine


def run(
    dynamics: Dynamics,
    graph: SubgoalGraph,
    config: LearnConfig,
    *,
    engine: str = "auto",
    progress: Callable[[int], None] | None = None,
) -> TrialResult:
    """Run one learning trial on the chosen engine (see :func:`subgoal_rl.learner.run_trial`).

    Raises:
        ParameterError: an unknown engine, or invalid parameters.
        GraphError: a subgoal that is not a key on the map.
    """
    resolve(engine)
    return run_trial(dynamics, graph, config, progress=progress)
