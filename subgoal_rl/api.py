"""The top-level Python API: :func:`learn` one trial, :func:`audit_subgoals` a graph's subgoals.

Both take a world as a built-in name (``"gw2"``), a map path, or (``learn`` only) a
:class:`~subgoal_rl.worlds.dynamics.Dynamics`, and subgoals as graph text
(``"key1 -> key2 -> F"``), a preset of the paper (``"correct-wrong"``) or a
:class:`~subgoal_rl.graph.SubgoalGraph`. They are ``subgoal_rl.learn`` and
``subgoal_rl.audit_subgoals`` (the package imports this module on first use, so that
``import subgoal_rl`` stays light).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from subgoal_rl import engine as engines
from subgoal_rl.config import LearnConfig
from subgoal_rl.engine import Subgoals, World, as_dynamics, as_graph
from subgoal_rl.errors import ParameterError
from subgoal_rl.extensions import harm_share
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.validate import FloatArray

if TYPE_CHECKING:
    from subgoal_rl.audit.report import AuditReport
    from subgoal_rl.audit.rule import Evidence, Thresholds
    from subgoal_rl.learner import TrialResult

__all__ = [
    "Reading",
    "Subgoals",
    "Trial",
    "World",
    "as_dynamics",
    "as_graph",
    "audit_subgoals",
    "learn",
]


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

    Attributes:
        world: the world's name.
        graph: the subgoal graph.
        config: the parameters as given.
        result: the engine's :class:`~subgoal_rl.learner.TrialResult` (every field).
    """

    world: str
    graph: SubgoalGraph
    config: LearnConfig
    result: TrialResult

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
        """The world's shortest path length."""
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
            "optimal": [length == self.optimal_length for length in lengths],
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
        try:
            pandas = importlib.import_module("pandas")
        except ModuleNotFoundError:
            raise ModuleNotFoundError(
                "Trial.to_frame needs pandas, which is not installed: pip install pandas "
                "(or the extra test); Trial.episode_columns() gives the same columns as lists"
            ) from None
        frame = pandas.DataFrame(self.episode_columns())
        return frame.astype({"greedy_length": "Int64"})

    def __str__(self) -> str:
        """The trial as ``subgoal-rl learn`` prints it."""
        r = self.result
        lines = [
            f"world {self.world}, subgoals {self.graph.to_text()}, seed {self.config.seed}",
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
            f"Trial(world={self.world!r}, subgoals={self.graph.to_text()!r}, "
            f"seed={self.config.seed}, episodes={self.episodes}, "
            f"first_arrival={self.first_arrival}, first_optimal={self.first_optimal})"
        )


def learn(
    world: World,
    subgoals: Subgoals = "none",
    *,
    engine: str = "auto",
    progress: Callable[[int], None] | None = None,
    **params: Any,
) -> Trial:
    """Run one learning trial; the parameters are those of :class:`~subgoal_rl.config.LearnConfig`.

    Args:
        world: a built-in name (``"gw2"``), a map path, or a Dynamics.
        subgoals: graph text (``"key1 -> F"``), a preset of the paper, or a SubgoalGraph.
        engine: ``reference``, ``fast`` or ``auto`` (:func:`subgoal_rl.engine.resolve`).
        progress: called with the 1-based episode number after each episode.
        **params: ``seed=``, ``episodes=``, ``max_episodes=``, ``alpha=``, ``delta=`` ... as
            in LearnConfig, with its defaults (1000 episodes; ``max_episodes`` set past
            ``episodes`` goes on until the greedy path is optimal, as ``reproduce`` does).

    Returns:
        The trial, with the subgoal names of the columns of ``c`` and ``d``.

    Raises:
        ParameterError: an unknown parameter or a value outside its domain.
        GraphError: invalid graph text, or a subgoal that is not a key on the map.
        MapError: an unknown world or an invalid map file.
    """
    config = _config(params)
    dynamics = as_dynamics(world)
    graph = as_graph(subgoals)
    result = engines.run(dynamics, graph, config, engine=engine, progress=progress)
    return Trial(dynamics.grid.name, graph, config, result)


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
    world: str | Path,
    subgoals: Subgoals,
    seeds: int | Sequence[int] = 10,
    episodes: int | None = None,
    *,
    evidence: Evidence | None = None,
    thresholds: Thresholds | None = None,
    **options: Any,
) -> AuditReport:
    """Audit the subgoals of a graph (:func:`subgoal_rl.audit.core.audit`, docs/audit.md).

    Args:
        world: a built-in name or a map path.
        subgoals: graph text, a preset of the paper, or a SubgoalGraph.
        seeds: N (seeds 0..N-1) or the seeds.
        episodes: the horizon (default: the world's, 10000 on gw1, else 1000).
        evidence: what the harm test reads (``subgoal_rl.audit.rule.EVIDENCE``):
            ``"combined"`` (the default), ``"d"`` or ``"share"``, as ``--evidence``; it sets
            the ``evidence`` of ``thresholds`` (default: the rule's thresholds).
        thresholds: the thresholds of the rule (:class:`subgoal_rl.audit.rule.Thresholds`).
        **options: the other keyword options of :func:`subgoal_rl.audit.core.audit`
            (``config=``, ``engine=``, ``workers=``, ``progress=`` ...).

    Returns:
        The report; ``subgoal_rl.audit.render.render(report)`` is its text table.

    Raises:
        GraphError: an invalid or empty graph, or a subgoal not on the map.
        ParameterError: invalid seeds, horizon, parameters, thresholds or evidence.
        MapError: an invalid map file.
    """
    from subgoal_rl.audit import subgoals_text
    from subgoal_rl.audit.core import audit
    from subgoal_rl.audit.rule import Thresholds

    if evidence is not None:
        thresholds = replace(thresholds or Thresholds(), evidence=evidence).checked()
    text = subgoals_text(subgoals)
    return audit(str(world), text, seeds, episodes, thresholds=thresholds, **options)
