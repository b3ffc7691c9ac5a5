"""The top-level Python API: :func:`learn` one trial and :func:`audit` a graph's subgoals.

Both take a world as a built-in name (``"gw2"``), a map path, or (``learn`` only) a
:class:`~subgoal_rl.worlds.dynamics.Dynamics`, and subgoals as graph text
(``"key1 -> key2 -> F"``), a preset of the paper (``"correct-wrong"``) or a
:class:`~subgoal_rl.graph.SubgoalGraph`. ``subgoal_rl.learn`` and ``subgoal_rl.audit`` call
them (importing this module only when called, so that ``import subgoal_rl`` stays cheap).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import PRESETS, SubgoalGraph
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds.dynamics import Dynamics, load_world

if TYPE_CHECKING:
    from subgoal_rl.audit.core import AuditReport
    from subgoal_rl.learner import TrialResult

World = str | Path | Dynamics
"""A world: a built-in name, a map file, or its tabulated dynamics."""

Subgoals = str | SubgoalGraph
"""Subgoals: graph text, a preset name of the paper, or a parsed graph."""


@dataclass(frozen=True)
class Trial:
    """One trial's result with the names of its subgoals (what :func:`learn` returns).

    The columns of :attr:`c` and :attr:`d` are the subgoals in the order of :attr:`subgoals`;
    :meth:`d_of` and :meth:`c_of` give one column by name.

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
        history = self.result.c if kind == "c" else self.result.d
        if history.shape[0] == 0:
            return dict.fromkeys(self.subgoals, 1.0)
        return {name: float(history[-1, i]) for i, name in enumerate(self.subgoals)}


def as_graph(subgoals: Subgoals) -> SubgoalGraph:
    """A graph from text, a preset name of the paper, or a graph (returned as it is).

    Raises:
        GraphError: invalid graph text.
    """
    if isinstance(subgoals, SubgoalGraph):
        return subgoals
    return SubgoalGraph.parse(PRESETS.get(subgoals, subgoals))


def as_dynamics(world: World) -> Dynamics:
    """The dynamics of a built-in name, a map path, or dynamics (returned as they are).

    Raises:
        MapError: an unknown world or an invalid map file.
    """
    if isinstance(world, Dynamics):
        return world
    return load_world(str(world))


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
    from subgoal_rl import engine as engines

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


def audit(
    world: str | Path,
    subgoals: Subgoals,
    seeds: int | Sequence[int] = 10,
    episodes: int | None = None,
    **options: Any,
) -> AuditReport:
    """Audit the subgoals of a graph (:func:`subgoal_rl.audit.core.audit`, docs/audit.md).

    Args:
        world: a built-in name or a map path.
        subgoals: graph text, a preset of the paper, or a SubgoalGraph.
        seeds: N (seeds 0..N-1) or the seeds.
        episodes: the horizon (default: the world's, 10000 on gw1, else 1000).
        **options: the keyword options of :func:`subgoal_rl.audit.core.audit` (``config=``,
            ``engine=``, ``workers=``, ``progress=``, ``thresholds=`` ...).

    Returns:
        The report; ``subgoal_rl.audit.render.render(report)`` is its text table.

    Raises:
        GraphError: an invalid or empty graph, or a subgoal not on the map.
        ParameterError: invalid seeds, horizon, parameters or thresholds.
        MapError: an invalid map file.
    """
    from subgoal_rl.audit import subgoals_text
    from subgoal_rl.audit.core import audit as run_audit

    return run_audit(str(world), subgoals_text(subgoals), seeds, episodes, **options)
