"""The top-level Python API: :func:`learn` one trial, :func:`audit_subgoals` a graph's subgoals.

Both take a world as a built-in name (``"gw2"``), a map path, or (``learn`` only) a
:class:`~subgoal_rl.worlds.dynamics.Dynamics`, and subgoals as graph text
(``"key1 -> key2 -> F"``), a preset of the paper (``"correct-wrong"``) or a
:class:`~subgoal_rl.graph.SubgoalGraph`. They are ``subgoal_rl.learn`` and
``subgoal_rl.audit_subgoals`` (the package imports this module on first use, so that
``import subgoal_rl`` stays light).

Both also take the user's own Gymnasium environment, an env object or a registered id, with
``detectors=`` (a detector per subgoal name, :mod:`subgoal_rl.gym.detectors`) and, for an
observation space that is not Discrete, ``state_key=`` (:func:`is_env` says which is which;
Gymnasium is imported only then). The trials run on the tabulated path
(:func:`subgoal_rl.gym.learn_env.learn_env`) and give the same result types as a grid world:
a :class:`Trial` and an :class:`~subgoal_rl.audit.report.AuditReport`.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from subgoal_rl import engine as engines
from subgoal_rl import records
from subgoal_rl.config import LearnConfig
from subgoal_rl.engine import Subgoals, World, as_dynamics, as_graph
from subgoal_rl.errors import ParameterError
from subgoal_rl.extensions import harm_share
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds import BUILTIN_NAMES, Dynamics

if TYPE_CHECKING:
    from subgoal_rl.audit.report import AuditReport
    from subgoal_rl.audit.rule import Evidence, Thresholds
    from subgoal_rl.audit.trials import Trials
    from subgoal_rl.gym.adapter import AdapterResult, Detector, StateKey
    from subgoal_rl.learner import TrialResult

__all__ = [
    "ENGINE_PATHS",
    "EnvOptions",
    "Reading",
    "Subgoals",
    "Trial",
    "World",
    "as_dynamics",
    "as_graph",
    "audit_subgoals",
    "is_env",
    "learn",
    "learn_on_env",
]

ENGINE_PATHS: dict[str, Literal["auto", "tabulated", "adapter"]] = {
    "auto": "auto",
    "fast": "tabulated",
    "reference": "adapter",
}
"""The path of a Gymnasium environment's trials for each ``engine=``: ``fast`` is the
tabulated path (the compiled kernel), ``reference`` the adapter (the reference engine's loop
stepping the env), ``auto`` the tabulated path unless the config needs the adapter."""

_ENV_ID = re.compile(r"(?:[\w.]+:)?(?:[\w:.-]+/)?[\w:.-]+-v\d+")
"""A Gymnasium id with a version (``FrozenLake-v1``, ``subgoal_rl/GW2-v0``,
``module:Name-v0``)."""


@dataclass(frozen=True)
class Reading:
    """c and d of every subgoal after one episode, by subgoal name (:meth:`Trial.at_horizon`).

    Attributes:
        episode: the 1-based episode they were read after (0: before the first, all 1.0).
        c, d: the coefficients by subgoal name.
    """

    episode: int
    c: dict[str, float]
    d: dict[str, float]


@dataclass(frozen=True, repr=False)
class Trial:
    """One trial's result with the names of its subgoals (what :func:`learn` returns).

    The columns of :attr:`c` and :attr:`d` are the subgoals in the order of :attr:`subgoals`;
    :meth:`d_of` and :meth:`c_of` give one column by name. ``print(trial)`` shows what
    ``subgoal-rl learn`` prints; :meth:`to_frame` is one row per episode (pandas).

    On a Gymnasium environment :attr:`world` is its id (or its class's name), :attr:`path`
    the path that ran and :attr:`result` the adapter's
    :class:`~subgoal_rl.gym.adapter.AdapterResult` (the same fields of
    :class:`~subgoal_rl.loop.Episodes`, the tables keyed by the env's states); every reading
    below is the same.

    Attributes:
        world: the world's name (an environment's id or class name).
        graph: the subgoal graph.
        config: the parameters as given.
        result: the engine's :class:`~subgoal_rl.learner.TrialResult` (every field), or on an
            environment the :class:`~subgoal_rl.gym.adapter.AdapterResult`.
        path: on an environment, ``"tabulated"`` or ``"adapter"`` (:data:`ENGINE_PATHS`);
            None on a grid world.
    """

    world: str
    graph: SubgoalGraph
    config: LearnConfig
    result: TrialResult | AdapterResult
    path: str | None = None

    @property
    def subgoals(self) -> tuple[str, ...]:
        """The subgoal names: the column order of :attr:`c` and :attr:`d`."""
        return self.graph.subgoals

    @property
    def first_arrival(self) -> int | None:
        """The first episode whose greedy rollout reached the goal (None: never)."""
        return self.result.first_arrival

    @property
    def first_optimal(self) -> int | None:
        """The first episode whose greedy rollout was a shortest path (None: never)."""
        return self.result.first_optimal

    @property
    def optimal_length(self) -> int | None:
        """The world's shortest path length (an environment's shortest episode; None: unknown)."""
        return self.result.optimal_length

    @property
    def greedy_lengths(self) -> list[int | None]:
        """The greedy rollout length after each episode (None: it failed)."""
        return self.result.greedy_lengths

    @property
    def episodes(self) -> int:
        """The number of episodes run."""
        return self.result.episodes

    @property
    def steps(self) -> int:
        """The learning steps in all."""
        return self.result.steps

    @property
    def c(self) -> FloatArray:
        """c after each episode, shape (episodes, n): column i is ``subgoals[i]``."""
        return self.result.c

    @property
    def d(self) -> FloatArray:
        """d after each episode, shape (episodes, n): column i is ``subgoals[i]``."""
        return self.result.d

    def column(self, name: str) -> int:
        """The column of subgoal ``name`` in :attr:`c` and :attr:`d`.

        Raises:
            GraphError: no subgoal of that name.
        """
        return self.graph.index(name)

    def d_of(self, name: str) -> FloatArray:
        """The history of d of subgoal ``name``, one value per episode."""
        return self.result.d[:, self.column(name)]

    def c_of(self, name: str) -> FloatArray:
        """The history of c of subgoal ``name``, one value per episode."""
        return self.result.c[:, self.column(name)]

    def final(self, kind: str = "d") -> dict[str, float]:
        """``kind`` ("c" or "d") after the last episode, by subgoal name.

        Raises:
            ParameterError: ``kind`` is neither "c" nor "d".
        """
        if kind not in ("c", "d"):
            raise ParameterError(f'kind must be "c" or "d", got {kind!r}')
        reading = self.at_horizon(self.episodes)
        return reading.c if kind == "c" else reading.d

    def at_horizon(self, horizon: int | None = None) -> Reading:
        """c and d after episode ``horizon``, as the tables read them (protocol, I-19).

        Args:
            horizon: the 1-based episode (default: the config's ``episodes``, the horizon
                where ``reproduce`` and ``learn`` read d); past the last episode run it is
                the last, as in the tables; 0 is before the first episode (every value 1.0).

        Returns:
            The episode read and c and d by subgoal name.

        Raises:
            ParameterError: a negative or non-integer horizon.
        """
        if horizon is None:
            horizon = self.config.episodes
        if isinstance(horizon, bool) or not isinstance(horizon, int) or horizon < 0:
            raise ParameterError(f"horizon must be an integer >= 0, got {horizon!r}")
        episode = min(horizon, self.episodes)
        if episode == 0:
            ones = dict.fromkeys(self.subgoals, 1.0)
            return Reading(0, ones, dict(ones))
        c, d = self.result.c[episode - 1], self.result.d[episode - 1]
        return Reading(
            episode,
            {name: float(c[i]) for i, name in enumerate(self.subgoals)},
            {name: float(d[i]) for i, name in enumerate(self.subgoals)},
        )

    def episode_columns(self) -> dict[str, list[Any]]:
        """One column per quantity, one value per episode (the rows of :meth:`to_frame`).

        Returns:
            ``episode`` (1-based), ``greedy_length`` (steps of the greedy rollout after the
            episode; None: it failed), ``arrived`` (it reached the goal), ``optimal`` (it was
            a shortest path), then ``c:<name>`` and ``d:<name>`` of each subgoal.
        """
        lengths = self.greedy_lengths
        columns: dict[str, list[Any]] = {
            "episode": list(range(1, len(lengths) + 1)),
            "greedy_length": list(lengths),
            "arrived": [length is not None for length in lengths],
            "optimal": [length is not None and length == self.optimal_length for length in lengths],
        }
        for kind, history in (("c", self.result.c), ("d", self.result.d)):
            for i, name in enumerate(self.subgoals):
                columns[f"{kind}:{name}"] = history[:, i].tolist()
        return columns

    def to_frame(self) -> Any:
        """The trial as a pandas DataFrame, one row per episode (:meth:`episode_columns`).

        ``greedy_length`` is pandas' nullable ``Int64`` (``<NA>`` where the rollout failed).

        Returns:
            The DataFrame.

        Raises:
            ModuleNotFoundError: pandas is not installed (it is optional).
        """
        frame = records.data_frame(
            "Trial.to_frame",
            self.episode_columns(),
            instead="Trial.episode_columns() gives the same columns as lists",
        )
        return frame.astype({"greedy_length": "Int64"})

    def __str__(self) -> str:
        """The trial as ``subgoal-rl learn`` prints it."""
        r = self.result
        where = f"world {self.world}" if self.path is None else f"env {self.world} ({self.path})"
        lines = [
            f"{where}, subgoals {self.graph.to_text()}, seed {self.config.seed}",
            f"first arrival: {r.first_arrival}, first optimal: {r.first_optimal} "
            f"(optimal length {r.optimal_length}), steps {r.steps}, episodes run {r.episodes}",
        ]
        reading = self.at_horizon()
        if self.graph.n:
            lines.append(f"after episode {reading.episode} (the horizon, where the tables read d):")
        lines += [
            f"  {name}: c = {reading.c[name]:.3e}, d = {reading.d[name]:.3e}"
            for name in self.subgoals
        ]
        if self.graph.n and r.verdicts.any():
            lines.append(f"the control's verdicts over the {r.episodes} episodes (E-3):")
        for name, (redundant, harmful) in zip(self.subgoals, r.verdicts.tolist(), strict=True):
            share = harm_share(int(redundant), int(harmful))
            if share is not None:
                lines.append(
                    f"  {name}: {redundant} redundant, {harmful} harmful (harm share {share:.3f})"
                )
        return "\n".join(lines)

    def __repr__(self) -> str:
        """A one-line summary (the arrays are in :attr:`result`)."""
        return (
            f"Trial(world={self.world!r}, "
            + ("" if self.path is None else f"path={self.path!r}, ")
            + f"subgoals={self.graph.to_text()!r}, "
            f"seed={self.config.seed}, episodes={self.episodes}, "
            f"first_arrival={self.first_arrival}, first_optimal={self.first_optimal})"
        )


@dataclass(frozen=True)
class EnvOptions:
    """What a trial on a Gymnasium environment takes beyond a grid world's arguments.

    Attributes:
        detectors: a detector per subgoal name (names not in the graph are ignored).
        state_key: ``(obs, env) -> x``; needed when the observation space is not Discrete.
        actions: the env actions to learn over (default: all of a Discrete space).
        reset_seed: the seed of every reset (default: the trial's seed).
        optimal_length: the shortest episode length: ``"shortest"`` finds it from the reset
            (deterministic envs), an int gives it, None leaves it unknown (no
            ``first_optimal``; the choice for a stochastic env).
    """

    detectors: Mapping[str, Detector] | None = None
    state_key: StateKey | None = None
    actions: Sequence[int] | None = None
    reset_seed: int | None = None
    optimal_length: int | Literal["shortest"] | None = "shortest"

    def given(self) -> list[str]:
        """The options given (those other than their defaults), for a grid world's error."""
        names = [f"{n}=" for n in ("detectors", "state_key", "actions", "reset_seed")]
        values = [self.detectors, self.state_key, self.actions, self.reset_seed]
        out = [n for n, v in zip(names, values, strict=True) if v is not None]
        return out + (["optimal_length="] if self.optimal_length != "shortest" else [])


def is_env(world: object) -> bool:
    """Whether ``world`` is a Gymnasium environment rather than a grid world.

    An env object (anything with ``reset`` and ``step`` that is not a Dynamics), or a string
    that is neither a built-in world nor an existing file and has the form of a versioned
    Gymnasium id (``FrozenLake-v1``, ``subgoal_rl/GW2-v0``, ``module:Name-v0``). An
    unversioned id is read as a map path: pass ``gymnasium.make(id)`` instead. Nothing is
    imported to decide.

    Args:
        world: the ``world`` argument of :func:`learn` or :func:`audit_subgoals`.

    Returns:
        True for an environment (object or id).
    """
    if isinstance(world, Dynamics | Path):
        return False
    if isinstance(world, str):
        return (
            world not in BUILTIN_NAMES
            and _ENV_ID.fullmatch(world) is not None
            and not Path(world).exists()
        )
    return hasattr(world, "reset") and hasattr(world, "step")


def _env_path(engine: str) -> Literal["auto", "tabulated", "adapter"]:
    """The env path of ``engine=`` (:data:`ENGINE_PATHS`).

    Raises:
        ParameterError: an unknown engine.
    """
    if engine not in ENGINE_PATHS:
        raise ParameterError(f"engine must be one of {list(ENGINE_PATHS)}, got {engine!r}")
    return ENGINE_PATHS[engine]


def _grid_only(world: object, options: EnvOptions) -> None:
    """Refuse a Gymnasium option for a grid world, and a world of no known kind.

    Raises:
        ParameterError: an env option given with a grid world, or a world that is neither a
            name, a path, a Dynamics nor an environment.
    """
    if not isinstance(world, str | Path | Dynamics):
        raise ParameterError(
            'world must be a built-in name such as "gw2", a map file, a Dynamics, a '
            'Gymnasium environment or its registered id such as "FrozenLake-v1", '
            f"got {type(world).__name__}"
        )
    given = options.given()
    if given:
        raise ParameterError(
            f"{', '.join(given)} are for a Gymnasium environment, not the grid world "
            f"{str(world)!r} (its subgoals are its keys)"
        )


def learn(
    world: World | Any,
    subgoals: Subgoals = "none",
    *,
    engine: str = "auto",
    progress: Callable[[int], None] | None = None,
    detectors: Mapping[str, Detector] | None = None,
    state_key: StateKey | None = None,
    actions: Sequence[int] | None = None,
    reset_seed: int | None = None,
    optimal_length: int | Literal["shortest"] | None = "shortest",
    **params: Any,
) -> Trial:
    """Run one learning trial; the parameters are those of :class:`~subgoal_rl.config.LearnConfig`.

    Args:
        world: a built-in name (``"gw2"``), a map path, a Dynamics, or a Gymnasium
            environment: an env object or a registered id (:func:`is_env`).
        subgoals: graph text (``"key1 -> F"``), a preset of the paper, or a SubgoalGraph.
        engine: ``reference``, ``fast`` or ``auto`` (:func:`subgoal_rl.engine.resolve`); on an
            environment the path (:data:`ENGINE_PATHS`).
        progress: called with the 1-based episode number after each episode.
        detectors: an environment only: a detector per subgoal name
            (:mod:`subgoal_rl.gym.detectors`); names not in the graph are ignored.
        state_key: an environment only: ``(obs, env) -> x``, needed when the observation
            space is not Discrete.
        actions: an environment only: the env actions to learn over (default: all).
        reset_seed: an environment only: the seed of every reset (default: ``seed``).
        optimal_length: an environment only: ``"shortest"`` (the default) finds the shortest
            episode from the reset, so that ``first_optimal`` is counted and ``max_episodes``
            works as on a grid world; an int gives it; None leaves it unknown (a stochastic
            env).
        **params: ``seed=``, ``episodes=``, ``max_episodes=``, ``alpha=``, ``delta=`` ... as
            in LearnConfig, with its defaults (1000 episodes; ``max_episodes`` set past
            ``episodes`` goes on until the greedy path is optimal, as ``reproduce`` does).

    Returns:
        The trial, with the subgoal names of the columns of ``c`` and ``d`` (on an
        environment, with the path it ran on in ``path``).

    Raises:
        ParameterError: an unknown parameter or a value outside its domain, an env option
            with a grid world, an unknown env id, or an env that cannot be tabulated (the
            tabulator's one line; ``engine="reference"`` runs it on the adapter).
        GraphError: invalid graph text, a subgoal that is not a key on the map, or (on an
            environment) a subgoal without a detector.
        MapError: an unknown world or an invalid map file.
    """
    _check_progress(progress)
    config = _config(params)
    graph = as_graph(subgoals)
    options = EnvOptions(detectors, state_key, actions, reset_seed, optimal_length)
    if is_env(world):
        return learn_on_env(world, graph, config, engine=engine, options=options, progress=progress)
    _grid_only(world, options)
    dynamics = as_dynamics(world)
    result = engines.run(dynamics, graph, config, engine=engine, progress=progress)
    return Trial(dynamics.grid.name, graph, config, result)


def learn_on_env(
    env_or_id: Any,
    graph: SubgoalGraph,
    config: LearnConfig,
    *,
    engine: str = "auto",
    options: EnvOptions | None = None,
    progress: Callable[[int], None] | None = None,
) -> Trial:
    """One trial on a Gymnasium environment, as :func:`learn` runs it (whatever the id's form).

    Args:
        env_or_id: the environment, or its registered id.
        graph: the subgoal graph.
        config: the parameters.
        engine: the path (:data:`ENGINE_PATHS`).
        options: the detectors, state key ... (default: none, the shortest episode found).
        progress: called with the 1-based episode number after each episode.

    Returns:
        The trial, with :attr:`Trial.path` the path it ran on.

    Raises:
        ParameterError: an unknown engine or env id, bad parameters, or an env that cannot be
            tabulated.
        GraphError: a subgoal without a detector.
    """
    from subgoal_rl.gym.learn_env import env_name, learn_env, make_env  # imports gymnasium

    path = _env_path(engine)
    options = EnvOptions() if options is None else options
    world = env_or_id
    env = make_env(world)
    trial = learn_env(
        env,
        graph,
        options.detectors or {},
        config,
        state_key=options.state_key,
        actions=options.actions,
        reset_seed=options.reset_seed,
        optimal_length=options.optimal_length,
        path=path,
        progress=progress,
    )
    name = world if isinstance(world, str) else env_name(env)
    return Trial(name, graph, config, trial.result, path=trial.path)


def _check_progress(progress: object) -> None:
    """Check a ``progress`` callback: None or callable.

    Raises:
        ParameterError: anything else.
    """
    if progress is not None and not callable(progress):
        raise ParameterError(f"progress must be a callable or None, got {type(progress).__name__}")


def _config(params: dict[str, Any]) -> LearnConfig:
    """LearnConfig(**params), with an unknown name as a ParameterError naming the valid ones."""
    known = LearnConfig.__dataclass_fields__
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {', '.join(unknown)}; LearnConfig has {', '.join(known)}"
        )
    if isinstance(params.get("delta"), Sequence):
        params = {**params, "delta": tuple(params["delta"])}
    return LearnConfig(**params)


def audit_subgoals(
    world: str | Path | Any,
    subgoals: Subgoals,
    seeds: int | Sequence[int] = 10,
    episodes: int | None = None,
    *,
    evidence: Evidence | None = None,
    thresholds: Thresholds | None = None,
    detectors: Mapping[str, Detector] | None = None,
    state_key: StateKey | None = None,
    actions: Sequence[int] | None = None,
    optimal_length: int | Literal["shortest"] | None = "shortest",
    **options: Any,
) -> AuditReport:
    """Audit the subgoals of a graph (:func:`subgoal_rl.audit.core.audit`, docs/audit.md).

    Args:
        world: a built-in name or a map path, or a Gymnasium environment: an env object or
            a registered id (:func:`is_env`).
        subgoals: graph text, a preset of the paper, or a SubgoalGraph.
        seeds: N (seeds 0..N-1) or the seeds.
        episodes: the horizon (default: the world's, 10000 on gw1, else 1000).
        evidence: what the harm test reads (``subgoal_rl.audit.rule.EVIDENCE``):
            ``"combined"`` (the default), ``"d"`` or ``"share"``, as ``--evidence``; it sets
            the ``evidence`` of ``thresholds`` (default: the rule's thresholds).
        thresholds: the thresholds of the rule (:class:`subgoal_rl.audit.rule.Thresholds`).
        detectors, state_key, actions: an environment only, as in :func:`learn`; every
            reset of a trial uses the trial's seed.
        optimal_length: an environment only, as in :func:`learn`; None (a stochastic env)
            runs every trial to its last episode (:mod:`subgoal_rl.audit.env_trials`).
        **options: the other keyword options of :func:`subgoal_rl.audit.core.audit`
            (``config=``, ``engine=``, ``workers=``, ``progress=`` ...). On an environment
            ``engine=`` is the path (:data:`ENGINE_PATHS`), ``workers=`` defaults to 1 (in
            this process; :func:`subgoal_rl.audit.env_trials.env_trials`), and no trial is
            cached (``cache=`` is refused).

    Returns:
        The report; ``subgoal_rl.audit.render.render(report)`` is its text table. On an
        environment its ``world`` is the env's id (or class name).

    Raises:
        GraphError: an invalid or empty graph, a subgoal not on the map, or (on an
            environment) a subgoal without a detector.
        ParameterError: invalid seeds, horizon, parameters, thresholds or evidence; an env
            option with a grid world; an env that cannot be tabulated.
        MapError: an invalid map file.
    """
    import inspect

    from subgoal_rl.audit import subgoals_text
    from subgoal_rl.audit.core import audit
    from subgoal_rl.audit.evidence import check_arguments
    from subgoal_rl.audit.rule import Thresholds
    from subgoal_rl.trials.bootstrap import BOOTSTRAP_RESAMPLES
    from subgoal_rl.trials.pools import check_workers

    known = set(inspect.signature(audit).parameters) - {"world", "subgoals", "seeds", "episodes"}
    unknown = sorted(set(options) - known)
    if unknown:
        raise ParameterError(
            f"unknown option(s) {', '.join(unknown)} of audit_subgoals; it takes "
            f"{', '.join(sorted(known))}"
        )
    check_arguments(
        thresholds,
        options.get("bootstrap_seed", 0),
        options.get("resamples", BOOTSTRAP_RESAMPLES),
    )
    _check_progress(options.get("progress"))
    check_workers(options.get("workers"))
    if evidence is not None:
        thresholds = replace(thresholds or Thresholds(), evidence=evidence).checked()
    text = subgoals_text(subgoals)
    env_options = EnvOptions(detectors, state_key, actions, None, optimal_length)
    if not is_env(world):
        _grid_only(world, env_options)
        return audit(str(world), text, seeds, episodes, thresholds=thresholds, **options)
    label, trials = _env_trials(world, env_options, options)
    return audit(label, text, seeds, episodes, thresholds=thresholds, trials=trials, **options)


def _env_trials(world: Any, env_options: EnvOptions, options: dict[str, Any]) -> tuple[str, Trials]:
    """The label and the trials function of an audit on an environment; takes ``engine``,
    ``workers`` and ``progress`` out of ``options``.

    Raises:
        ParameterError: ``cache=`` or ``trials=`` given, or an unknown engine.
    """
    from subgoal_rl.audit.env_trials import EnvTask, env_trials  # imports gymnasium
    from subgoal_rl.gym.learn_env import env_name, make_env

    refused = sorted({"cache", "trials"} & set(options))
    if refused:
        raise ParameterError(
            f"{', '.join(f'{n}=' for n in refused)} cannot be given with a Gymnasium "
            "environment: its trials are run by subgoal_rl.audit.env_trials and not cached"
        )
    path = _env_path(options.pop("engine", "auto"))
    acts = None if env_options.actions is None else tuple(env_options.actions)
    task = EnvTask(
        world, env_options.detectors or {}, env_options.state_key, acts,
        env_options.optimal_length, path,
    )  # fmt: skip
    trials = env_trials(
        task, workers=options.pop("workers", 1), progress=options.pop("progress", None)
    )
    label = world if isinstance(world, str) else env_name(make_env(world))
    return label, trials
