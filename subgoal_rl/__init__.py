"""subgoal_rl: the reference implementation of Murata's controlled use of subgoals in RL.

The API in two functions: :func:`learn` runs one trial and :func:`audit_subgoals` tells which
subgoals of a graph are harmful, redundant or helpful (both in :mod:`subgoal_rl.api`)::

    import subgoal_rl
    trial = subgoal_rl.learn("gw2", "key1 -> key2 -> F", seed=3, episodes=200)
    trial.final("d")  # {'key1': ..., 'key2': ...}
    report = subgoal_rl.audit_subgoals("gw2", "key1 -> key2 -> F", seeds=3, episodes=100)

``__all__`` is the curated public API; each name is imported from its home module on first
use, so that ``import subgoal_rl`` imports neither the engines nor the studies (nor numba,
matplotlib or Gymnasium). The audit's types and rule are the package :mod:`subgoal_rl.audit`,
the equations (3)-(16) are in :mod:`subgoal_rl.equations`, the subgoal DAG in
:mod:`subgoal_rl.graph`, one control step (Fig. 3) in :mod:`subgoal_rl.control`, the learner
in :mod:`subgoal_rl.learner` and the grid worlds in :mod:`subgoal_rl.worlds`.
"""

import importlib as _importlib
import typing as _typing

from subgoal_rl._version import SPEC_VERSION, __version__

if _typing.TYPE_CHECKING:
    from subgoal_rl.api import Reading, Trial, audit_subgoals, learn
    from subgoal_rl.audit.report import AuditReport, SubgoalAudit
    from subgoal_rl.audit.rule import Thresholds
    from subgoal_rl.config import LearnConfig
    from subgoal_rl.errors import GraphError, MapError, ParameterError, SubgoalRLError
    from subgoal_rl.graph import SubgoalGraph
    from subgoal_rl.learner import TrialResult
    from subgoal_rl.worlds import Dynamics, load_world

__all__ = [
    "SPEC_VERSION",
    "AuditReport",
    "Dynamics",
    "GraphError",
    "LearnConfig",
    "MapError",
    "ParameterError",
    "Reading",
    "SubgoalAudit",
    "SubgoalGraph",
    "SubgoalRLError",
    "Thresholds",
    "Trial",
    "TrialResult",
    "__version__",
    "audit_subgoals",
    "learn",
    "load_world",
]

_HOMES: dict[str, str] = {
    "learn": "subgoal_rl.api",
    "audit_subgoals": "subgoal_rl.api",
    "Trial": "subgoal_rl.api",
    "Reading": "subgoal_rl.api",
    "AuditReport": "subgoal_rl.audit.report",
    "SubgoalAudit": "subgoal_rl.audit.report",
    "Thresholds": "subgoal_rl.audit.rule",
    "LearnConfig": "subgoal_rl.config",
    "SubgoalGraph": "subgoal_rl.graph",
    "TrialResult": "subgoal_rl.learner",
    "Dynamics": "subgoal_rl.worlds",
    "load_world": "subgoal_rl.worlds",
    "SubgoalRLError": "subgoal_rl.errors",
    "ParameterError": "subgoal_rl.errors",
    "GraphError": "subgoal_rl.errors",
    "MapError": "subgoal_rl.errors",
}
"""The module each lazily imported public name comes from (the imports above, for checkers)."""


def __getattr__(name: str) -> object:
    """A public name, imported from its home module on first use (PEP 562).

    Args:
        name: the attribute asked for.

    Returns:
        The object of that name in its home module (then kept in this module).

    Raises:
        AttributeError: ``name`` is not a public name of the package.
    """
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(_importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The module's names with the public ones not imported yet."""
    return sorted({*globals(), *__all__})
