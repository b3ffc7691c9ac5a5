"""The user's own Gymnasium environment in one call: :func:`learn_env`.

It takes an env object or a registered id, the subgoal graph (text or a graph) and a mapping
of detectors that may name more subgoals than the graph has (the others are ignored, so one
mapping serves every graph of a task), and runs one trial on the tabulated path
(:mod:`subgoal_rl.gym.compiled`) or on the adapter (:mod:`subgoal_rl.gym.adapter`): the two
give the same result, bit for bit, on a deterministic environment.

``path="auto"`` takes the tabulated path, except for a config that only the adapter runs
(slip, extension E-2) or only the reference engine judges (the rejected E-1 candidates),
which go to the adapter. An environment that cannot be tabulated raises the tabulator's
one-line :class:`~subgoal_rl.errors.ParameterError`; it never falls back silently: pass
``path="adapter"`` to run it there. :func:`load_detectors` reads the detectors from
``module:object`` or ``file.py:object``, for a command line.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Literal

import gymnasium

from subgoal_rl import engine
from subgoal_rl.config import LearnConfig, TrialConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import adapter
from subgoal_rl.gym.adapter import AdapterResult, Detector, Env, StateKey
from subgoal_rl.gym.tabulate import DEFAULT_MAX_STATES
from subgoal_rl.validate import FloatArray

Route = Literal["auto", "tabulated", "adapter"]
"""Which path a trial runs on (``"auto"``: chosen by :func:`choose_path`)."""
ROUTES: tuple[Route, ...] = ("auto", "tabulated", "adapter")


@dataclass(frozen=True)
class EnvTrial:
    """One trial on a Gymnasium environment, with the names of its subgoals and the path run.

    Attributes:
        graph: the subgoal graph (the columns of c and d are its subgoals, in order).
        path: ``"tabulated"`` or ``"adapter"``, the path that ran.
        result: the full result (:class:`~subgoal_rl.gym.adapter.AdapterResult`).
    """

    graph: SubgoalGraph
    path: Route
    result: AdapterResult

    @property
    def subgoals(self) -> tuple[str, ...]:
        """The subgoal names: the column order of c and d."""
        return self.graph.subgoals

    def final(self, which: Literal["c", "d"]) -> dict[str, float]:
        """c or d of each subgoal after the last episode, by name."""
        values: FloatArray = self.result.c if which == "c" else self.result.d
        return {name: float(values[-1, i]) for i, name in enumerate(self.subgoals)}


def make_env(env_or_id: Env | str) -> Env:
    """The env itself, or ``gymnasium.make(id)`` (``subgoal_rl.gym`` registers its worlds).

    Raises:
        ParameterError: an id Gymnasium does not know.
    """
    if not isinstance(env_or_id, str):
        return env_or_id
    try:
        env: Env = gymnasium.make(env_or_id)
    except gymnasium.error.Error as err:
        raise ParameterError(f"no Gymnasium environment {env_or_id!r}: {err}") from None
    return env


def load_detectors(spec: str) -> Mapping[str, Detector]:
    """The mapping of detectors named by ``spec``: ``module:object`` or ``path/file.py:object``.

    For a command line's ``--detectors``: the module is imported (the file run as a module),
    and its ``object`` must be a mapping of subgoal names to callables.

    Raises:
        ParameterError: a spec without ``:``, a module or file that cannot be loaded (or has a
            syntax error), or an object that is missing or not a mapping of names to callables.
    """
    where, sep, name = spec.rpartition(":")
    if not sep or not where or not name:
        raise ParameterError(
            f"detectors must be given as module:object or file.py:object, got {spec!r}"
        )
    try:
        if where.endswith(".py"):
            module = _module_of_file(Path(where))
        else:
            module = importlib.import_module(where)
    except (ImportError, OSError, SyntaxError) as err:
        raise ParameterError(f"cannot load the detectors' module {where!r}: {err}") from None
    found = getattr(module, name, None)
    if not isinstance(found, Mapping) or not all(
        isinstance(k, str) and callable(v) for k, v in found.items()
    ):
        raise ParameterError(
            f"{spec!r} must name a mapping of subgoal names to detectors, "
            f"got {type(found).__name__}"
        )
    return found


def _module_of_file(path: Path) -> ModuleType:
    """Run a Python file as a module (not added to ``sys.modules``).

    Raises:
        OSError: the file cannot be read.
        ImportError: it is not a Python file.
    """
    spec = importlib.util.spec_from_file_location(path.stem, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"not a Python file: {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def graph_detectors(graph: SubgoalGraph, detectors: Mapping[str, Detector]) -> dict[str, Detector]:
    """The detectors of the graph's subgoals; detectors of other subgoals are left out.

    Raises:
        GraphError: a subgoal of the graph without a detector.
    """
    missing = [name for name in graph.subgoals if name not in detectors]
    if missing:
        raise GraphError(
            f"no detector for subgoal(s) {missing} of the graph; detectors given for "
            f"{sorted(detectors)}"
        )
    return {name: detectors[name] for name in graph.subgoals}


def choose_path(path: str, config: TrialConfig) -> Route:
    """The path a trial runs on: ``path``, or for ``"auto"`` what :func:`learn_env` says.

    Raises:
        ParameterError: an unknown path, ``"tabulated"`` for a config it cannot run, or the
            tabulated path without numba.
    """
    if path not in ROUTES:
        raise ParameterError(f"path must be one of {list(ROUTES)}, got {path!r}")
    adapter_only = bool(config.slip) or config.judgement not in ("paper", "goal")
    if path == "tabulated" and adapter_only:
        raise ParameterError(
            "the tabulated path runs neither slip (E-2) nor the rejected E-1 candidates: "
            'use path="adapter"'
        )
    chosen: Route = "adapter" if path == "adapter" or adapter_only else "tabulated"
    if chosen == "tabulated" and not engine.fast_available():
        raise ParameterError(
            'the tabulated path needs numba (the extra fast: pip install ".[fast]"); '
            'or use path="adapter"'
        )
    return chosen


def learn_env(
    env_or_id: Env | str,
    subgoals: str | SubgoalGraph,
    detectors: Mapping[str, Detector],
    config: LearnConfig | None = None,
    *,
    state_key: StateKey | None = None,
    actions: Sequence[int] | None = None,
    reset_seed: int | None = None,
    optimal_length: int | Literal["shortest"] | None = None,
    path: Route = "auto",
    max_states: int = DEFAULT_MAX_STATES,
) -> EnvTrial:
    """Run one trial of controlled subgoal use on a Gymnasium environment.

    Args:
        env_or_id: the environment, or its registered id.
        subgoals: the subgoal graph, as text (``"key -> door -> F"``) or a graph.
        detectors: a detector per subgoal name (:mod:`subgoal_rl.gym.detectors` has the
            common ones); names not in the graph are ignored.
        config: the parameters (default: the paper's, ``LearnConfig()``).
        state_key: ``(obs, env) -> x``; needed when the observation space is not Discrete.
        actions: the env actions to learn over (default: all of a Discrete space).
        reset_seed: the seed of every reset (default: ``config.seed``).
        optimal_length: the shortest episode length, when known (enables ``first_optimal``);
            ``"shortest"`` finds it: on the tables, or by the adapter's breadth-first
            :func:`~subgoal_rl.gym.adapter.shortest_episode` (deterministic envs only).
        path: ``"auto"``, ``"tabulated"`` or ``"adapter"`` (see the module's text).
        max_states: the tabulated path's cap on states (x, mask).

    Returns:
        The trial, with the path it ran on.

    Raises:
        ParameterError: bad parameters, an unknown env id, or an env that cannot be tabulated
            on the tabulated path (the message names why).
        GraphError: a bad graph, or a subgoal without a detector.
    """
    cfg = LearnConfig() if config is None else config
    graph = subgoals if isinstance(subgoals, SubgoalGraph) else SubgoalGraph.parse(subgoals)
    chosen = choose_path(path, cfg.checked(graph))
    env = make_env(env_or_id)
    given = graph_detectors(graph, detectors)
    if chosen == "adapter":
        if optimal_length == "shortest":
            seed = cfg.seed if reset_seed is None else reset_seed
            optimal_length = adapter.shortest_episode(env, seed, state_key=state_key,
                                                      actions=actions)  # fmt: skip
        result = adapter.learn(env, graph, given, cfg, state_key=state_key, actions=actions,
                               reset_seed=reset_seed, optimal_length=optimal_length)  # fmt: skip
    else:
        from subgoal_rl.gym import compiled  # imports numba

        result = compiled.learn(env, graph, given, cfg, state_key=state_key, actions=actions,
                                reset_seed=reset_seed, optimal_length=optimal_length,
                                max_states=max_states)  # fmt: skip
    return EnvTrial(graph, chosen, result)
