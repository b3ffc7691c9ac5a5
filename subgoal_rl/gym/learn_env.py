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

import functools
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
from subgoal_rl.loop import Progress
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


def env_name(env: Env) -> str:
    """The name of an environment for labels: its registered id, else its class's name."""
    spec = env.spec
    return spec.id if spec is not None else type(env.unwrapped).__name__


def load_detectors(spec: str) -> Mapping[str, Detector]:
    """The mapping of detectors named by ``spec``: ``module:object`` or ``path/file.py:object``.

    For a command line's ``--detectors``: the module is imported (a file is run as a module,
    once however many objects are loaded from it), and its ``object`` must be a mapping of
    subgoal names to callables.

    Args:
        spec: ``module:object`` or ``path/file.py:object``.

    Returns:
        The mapping, as the module holds it.

    Raises:
        ParameterError: a spec without ``:``, a module or file that cannot be loaded (or has a
            syntax error), or an object that is missing or not a mapping of names to callables.
    """
    found = _loaded(spec, "detectors", "detectors'")
    if not isinstance(found, Mapping) or not all(
        isinstance(k, str) and callable(v) for k, v in found.items()
    ):
        raise ParameterError(
            f"{spec!r} must name a mapping of subgoal names to detectors, "
            f"got {type(found).__name__}"
        )
    return found


def load_state_key(spec: str) -> StateKey:
    """The state key named by ``spec`` (``module:object`` or ``path/file.py:object``).

    For a command line's ``--state-key``: the object must be a callable ``(obs, env) -> x``.

    Args:
        spec: ``module:object`` or ``path/file.py:object``.

    Returns:
        The callable.

    Raises:
        ParameterError: as :func:`load_detectors`, or an object that is not callable.
    """
    found = _loaded(spec, "a state key", "state key's")
    if not callable(found):
        raise ParameterError(
            f"{spec!r} must name a state key (obs, env) -> x, got {type(found).__name__}"
        )
    key: StateKey = found
    return key


def _loaded(spec: str, what: str, whose: str) -> object:
    """The object ``spec`` names (None if the module has no such name); ``what`` and
    ``whose`` name it in the messages.

    Raises:
        ParameterError: a spec without ``:``, or a module or file that cannot be loaded.
    """
    where, sep, name = spec.rpartition(":")
    if not sep or not where or not name:
        raise ParameterError(
            f"{what} must be given as module:object or file.py:object, got {spec!r}"
        )
    try:
        if where.endswith(".py"):
            path = Path(where).resolve()
            module = _module_of_file(str(path), path.stat().st_mtime_ns)
        else:
            module = importlib.import_module(where)
    except (ImportError, OSError, SyntaxError) as err:
        raise ParameterError(f"cannot load the {whose} module {where!r}: {err}") from None
    return getattr(module, name, None)


@functools.cache
def _module_of_file(path: str, mtime_ns: int) -> ModuleType:
    """Run a Python file as a module, once per version of the file (not in ``sys.modules``).

    Once, so that a file that registers its environment with Gymnasium and holds its
    detectors and state key is run once when all three are loaded from it; a file changed
    since (another ``mtime_ns``) is run again.

    Raises:
        OSError: the file cannot be read.
        ImportError: it is not a Python file.
    """
    spec = importlib.util.spec_from_file_location(Path(path).stem, path)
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
    progress: Progress | None = None,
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
        progress: called with the 1-based episode number after each episode.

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
                               reset_seed=reset_seed, optimal_length=optimal_length,
                               progress=progress)  # fmt: skip
    else:
        from subgoal_rl.gym import compiled  # imports numba

        result = compiled.learn(env, graph, given, cfg, state_key=state_key, actions=actions,
                                reset_seed=reset_seed, optimal_length=optimal_length,
                                max_states=max_states, progress=progress)  # fmt: skip
    return EnvTrial(graph, chosen, result)
