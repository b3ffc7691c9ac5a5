"""subgoal_rl: the reference implementation of Murata's controlled use of subgoals in RL.

The API in two functions: :func:`learn` runs one trial and :func:`audit` tells which subgoals
of a graph are harmful, redundant or helpful (both in :mod:`subgoal_rl.api`)::

    import subgoal_rl
    trial = subgoal_rl.learn("gw2", "key1 -> key2 -> F", seed=3, episodes=200)
    trial.final("d")  # {'key1': ..., 'key2': ...}

The equations (3)-(16) are in :mod:`subgoal_rl.equations`, the subgoal DAG in
:mod:`subgoal_rl.graph`, one control step (Fig. 3) in :mod:`subgoal_rl.control`, the learner in
:mod:`subgoal_rl.learner` and the grid worlds in :mod:`subgoal_rl.worlds`.
"""

from __future__ import annotations

import importlib.util as _importlib_util
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"
SPEC_VERSION = "0.5.0"
"""The version of ``spec/`` that this code implements; test vectors carry it."""

if _importlib_util.find_spec("gymnasium") is not None:
    # The extra "gym": register subgoal_rl/GW1-v0 ... with Gymnasium, so that gymnasium.make
    # works after `import subgoal_rl`. Gymnasium 1.x has no plugin hook to do it instead: the
    # `gymnasium.envs` entry-point group of Gym 0.23 and Gymnasium 0.26-0.29 was removed in 1.0.0.
    import subgoal_rl.gym  # noqa: F401


if TYPE_CHECKING:
    from collections.abc import Sequence
    from pathlib import Path

    from subgoal_rl.api import Subgoals, Trial, World
    from subgoal_rl.audit.core import AuditReport

__all__ = ["SPEC_VERSION", "__version__", "audit", "learn"]


def learn(world: World, subgoals: Subgoals = "none", **params: Any) -> Trial:
    """Run one learning trial: :func:`subgoal_rl.api.learn` (imported on first use).

    Args:
        world: a built-in name (``"gw2"``), a map path, or a Dynamics.
        subgoals: graph text (``"key1 -> F"``), a preset of the paper, or a SubgoalGraph.
        **params: the fields of :class:`subgoal_rl.config.LearnConfig` (``seed=``,
            ``episodes=`` ...), and ``engine=`` and ``progress=``.

    Returns:
        The trial (:class:`subgoal_rl.api.Trial`), with the subgoal names of its columns.
    """
    from subgoal_rl import api

    return api.learn(world, subgoals, **params)


def audit(
    world: str | Path, subgoals: Subgoals, seeds: int | Sequence[int] = 10, **options: Any
) -> AuditReport:
    """Audit a graph's subgoals: :func:`subgoal_rl.api.audit` (imported on first use).

    Importing the sub-package ``subgoal_rl.audit`` rebinds this name to it; the sub-package
    is callable with the same arguments, so ``subgoal_rl.audit(...)`` works either way.

    Args:
        world: a built-in name or a map path.
        subgoals: graph text, a preset of the paper, or a SubgoalGraph.
        seeds: N (seeds 0..N-1) or the seeds.
        **options: ``episodes=`` and the options of :func:`subgoal_rl.audit.core.audit`.

    Returns:
        The report (:class:`subgoal_rl.audit.core.AuditReport`).
    """
    from subgoal_rl import api

    return api.audit(world, subgoals, seeds, **options)
