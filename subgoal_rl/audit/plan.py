"""The plan of an audit: the trials it needs, with the same seeds and parameters.

- the full graph, for the horizon (d_i is read at the last episode);
- for each subgoal, the graph without it (:func:`leave_one_out`), until the greedy path is
  optimal (at most the horizon: only the episodes to first arrival and to the optimal path
  are needed, and they are those of a full-length run);
- no subgoal at all, likewise;
- on a grid world, for each subgoal, the graph without it on the map with the subgoal out of
  reach (the avoidance trial: its key's cell a wall), likewise.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from subgoal_rl import validate
from subgoal_rl.audit.trials import TrialRequest, request_job
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.trials.jobs import Job

DEFAULT_HORIZON = 1000
HORIZONS: dict[str, int] = {"gw1": 10_000}
"""The horizon at which d_i is read, per built-in world (default :data:`DEFAULT_HORIZON`)."""

DEFAULT_SEEDS = 10


def default_horizon(world: str | None) -> int:
    """The default horizon of a world: 10000 episodes for gw1, else 1000 (``spec/protocol.md``)."""
    return HORIZONS.get(world or "", DEFAULT_HORIZON)


def leave_one_out(graph: SubgoalGraph, name: str) -> SubgoalGraph:
    """The graph without subgoal ``name``: its upstream subgoals lead to its downstream ones.

    Args:
        graph: the subgoal graph.
        name: the subgoal to remove.

    Returns:
        The graph on the other subgoals (index order kept) where every direct predecessor of
        ``name`` has an edge to every direct successor of it (a subgoal or F).

    Raises:
        GraphError: ``name`` is not a subgoal of the graph.
    """
    graph.index(name)
    g = graph.digraph
    upstream, downstream = list(g.predecessors(name)), list(g.successors(name))
    g.remove_node(name)
    g.add_edges_from((u, v) for u in upstream for v in downstream)
    return SubgoalGraph([n for n in graph.subgoals if n != name], list(g.edges))


@dataclass(frozen=True)
class AuditPlan:
    """The trials of one audit.

    Attributes:
        world: the world's name or path (a label only when the trials are not a grid's).
        subgoals: the graph text as given.
        graph: the parsed graph.
        seeds: the seeds.
        horizon: the episodes of the full-graph trials.
        config: the base parameters (seed, episodes and delta are set per trial).
        full: the full-graph trial of each seed.
        without: per subgoal (graph order), the leave-one-out trial of each seed.
        none: the trial without subgoals of each seed.
        avoiding: per subgoal (graph order), the avoidance trial of each seed: the graph
            without it, with the subgoal out of reach; empty when not planned (a trials
            function that cannot wall a subgoal, such as an environment's).
    """

    world: str
    subgoals: str
    graph: SubgoalGraph
    seeds: tuple[int, ...]
    horizon: int
    config: LearnConfig
    full: tuple[TrialRequest, ...]
    without: tuple[tuple[TrialRequest, ...], ...]
    none: tuple[TrialRequest, ...]
    avoiding: tuple[tuple[TrialRequest, ...], ...] = ()

    def requests(self) -> list[TrialRequest]:
        """Every request of the plan (full, then leave-one-out per subgoal, then none, then
        the avoidance trials per subgoal)."""
        out = list(self.full)
        for requests in self.without:
            out.extend(requests)
        out.extend(self.none)
        for requests in self.avoiding:
            out.extend(requests)
        return out


def _delta_for(
    graph: SubgoalGraph, by_name: Mapping[str, float] | None
) -> tuple[float, ...] | None:
    return None if by_name is None else tuple(by_name[name] for name in graph.subgoals)


def plan_audit(
    world: str,
    subgoals: str,
    seeds: int | Sequence[int] = DEFAULT_SEEDS,
    episodes: int | None = None,
    config: LearnConfig | None = None,
    *,
    avoid: bool = True,
) -> AuditPlan:
    """Plan the trials of an audit.

    ``config.delta``, if given, is per subgoal of the full graph and each leave-one-out graph
    keeps the values of its subgoals; None takes the default of I-9 for each graph.

    Args:
        world: the world (its default horizon is used when ``episodes`` is None).
        subgoals: the graph text.
        seeds: N (seeds 0..N-1) or the seeds.
        episodes: the horizon.
        config: the base parameters (default: the paper's).
        avoid: plan the avoidance trials (a grid world's trials can run them; an
            environment's cannot).

    Returns:
        The plan.

    Raises:
        GraphError: an invalid or empty graph.
        ParameterError: invalid seeds, horizon or parameters, or ``config`` not a LearnConfig.
    """
    graph = SubgoalGraph.parse(subgoals)
    validate.require_subgoals(graph.n, "the audit")
    if config is not None and not isinstance(config, LearnConfig):
        raise ParameterError(
            f"config must be a LearnConfig (subgoal_rl.config), got {type(config).__name__}"
        )
    seed_list = validate.seeds(seeds)
    horizon = default_horizon(world) if episodes is None else episodes
    base = replace(config or LearnConfig(), episodes=horizon, max_episodes=None)
    checked = base.checked(graph)
    by_name = None if base.delta is None else dict(zip(graph.subgoals, checked.delta, strict=True))

    def trials(
        g: SubgoalGraph, text: str, until_optimal: bool, avoided: str | None = None
    ) -> tuple[TrialRequest, ...]:
        cfg = replace(base, delta=_delta_for(g, by_name))
        if until_optimal:
            cfg = replace(cfg, episodes=1, max_episodes=horizon)
        return tuple(
            TrialRequest(text, replace(cfg, seed=s), until_optimal, avoided) for s in seed_list
        )

    without, avoiding = [], []
    for name in graph.subgoals:
        g = leave_one_out(graph, name)
        without.append(trials(g, g.to_text(), True))
        if avoid:
            avoiding.append(trials(g, g.to_text(), True, name))
    empty = SubgoalGraph.parse("none")
    return AuditPlan(
        world=world,
        subgoals=subgoals,
        graph=graph,
        seeds=seed_list,
        horizon=horizon,
        config=base,
        full=trials(graph, subgoals, False),
        without=tuple(without),
        none=trials(empty, "none", True),
        avoiding=tuple(avoiding),
    )


def plan_jobs(plan: AuditPlan, engine: str) -> list[Job]:
    """The runner jobs of a grid-world plan (for provenance)."""
    return [request_job(plan.world, r, engine) for r in plan.requests()]
