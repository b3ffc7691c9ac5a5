"""The subgoal audit in one call: :func:`audit` plans the trials (:mod:`~subgoal_rl.audit.plan`),
runs them (:mod:`~subgoal_rl.audit.trials`) and applies the rule
(:mod:`~subgoal_rl.audit.evidence`) into an :class:`~subgoal_rl.audit.report.AuditReport`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from subgoal_rl._version import SPEC_VERSION, __version__
from subgoal_rl.audit.evidence import assemble
from subgoal_rl.audit.plan import DEFAULT_SEEDS, plan_audit, plan_jobs
from subgoal_rl.audit.report import AuditReport
from subgoal_rl.audit.rule import (
    Thresholds,
)
from subgoal_rl.audit.trials import Trials, execute, grid_trials
from subgoal_rl.config import LearnConfig
from subgoal_rl.engine import resolve
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import subgoal_keys
from subgoal_rl.trials import store
from subgoal_rl.trials.bootstrap import BOOTSTRAP_RESAMPLES
from subgoal_rl.trials.pools import Backend, Cache
from subgoal_rl.worlds import load_world


def basic_provenance(engine: str | None = None) -> dict[str, Any]:
    """Versions (and the engine) for a report whose trials are not a grid world's."""
    out: dict[str, Any] = {"package_version": __version__, "spec_version": SPEC_VERSION}
    if engine is not None:
        out["engine"] = resolve(engine)
    return out


def audit(
    world: str,
    subgoals: str,
    seeds: int | Sequence[int] = DEFAULT_SEEDS,
    episodes: int | None = None,
    *,
    config: LearnConfig | None = None,
    trials: Trials | None = None,
    engine: str = "auto",
    workers: int | None = None,
    cache: Cache | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: Backend | None = None,
    thresholds: Thresholds | None = None,
    bootstrap_seed: int = 0,
    resamples: int = BOOTSTRAP_RESAMPLES,
) -> AuditReport:
    """Audit the subgoals of a graph over seeds (see the module docstring and docs/audit.md).

    Args:
        world: a built-in world name or a map path; with ``trials``, a label only.
        subgoals: the graph text, e.g. ``"key1 -> key2 -> F"``.
        seeds: N (seeds 0..N-1) or the seeds.
        episodes: the horizon (default :func:`default_horizon` of the world).
        config: the base parameters (default: the paper's; see :func:`plan_audit`).
        trials: the function running the trials (default :func:`grid_trials` of ``world``).
        engine, workers, cache, progress, backend: passed to :func:`grid_trials` (``backend``,
            e.g. :func:`~subgoal_rl.trials.pools.dask_backend`: where the trials run; the
            report is the same wherever they run).
        thresholds: the thresholds of the rule.
        bootstrap_seed: the seed of the bootstrap's numpy Generator.
        resamples: the bootstrap resamples.

    Returns:
        The report.

    Raises:
        GraphError: an invalid or empty graph, or a subgoal not on the map.
        ParameterError: invalid seeds, horizon, parameters or thresholds, or ``backend``
            with ``trials`` (a trials function says itself where it runs).
        MapError: an invalid map file.
    """
    if trials is not None and backend is not None:
        raise ParameterError("give a backend or a trials function, not both")
    plan = plan_audit(world, subgoals, seeds, episodes, config, avoid=trials is None)
    if trials is None:
        subgoal_keys(SubgoalGraph.parse(subgoals), load_world(world))
        run = grid_trials(
            world, engine=engine, workers=workers, cache=cache, progress=progress, backend=backend
        )
        prov = store.provenance(plan_jobs(plan, engine))
    else:
        run, prov = trials, basic_provenance()
    return assemble(
        plan,
        execute(plan.requests(), run),
        thresholds=thresholds,
        bootstrap_seed=bootstrap_seed,
        resamples=resamples,
        provenance=prov,
    )
