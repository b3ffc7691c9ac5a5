"""The subgoal audit: which subgoals are harmful, redundant or helpful, with a confidence.

:func:`audit` runs a graph over seeds, with each subgoal left out and without subgoals, and
applies the verdict rule of :mod:`subgoal_rl.audit.rule` (``docs/audit.md``);
:func:`subgoal_rl.audit.validation.validate` checks the rule against Tables 2-5 of the paper.
"""

import sys
import types
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from subgoal_rl.audit.core import (
    DEFAULT_SEEDS,
    ArrayOutcome,
    AuditPlan,
    AuditReport,
    SubgoalAudit,
    TrialOutcome,
    TrialRequest,
    Trials,
    audit,
    default_horizon,
    grid_trials,
    leave_one_out,
    plan_audit,
)
from subgoal_rl.audit.rule import VERDICTS, Agreement, AuditVerdict, Thresholds
from subgoal_rl.graph import PRESETS, SubgoalGraph

__all__ = [
    "VERDICTS",
    "Agreement",
    "ArrayOutcome",
    "AuditPlan",
    "AuditReport",
    "AuditVerdict",
    "SubgoalAudit",
    "Thresholds",
    "TrialOutcome",
    "TrialRequest",
    "Trials",
    "audit",
    "default_horizon",
    "grid_trials",
    "leave_one_out",
    "plan_audit",
    "subgoals_text",
]


def subgoals_text(subgoals: str | SubgoalGraph) -> str:
    """The graph text of graph text, a preset name of the paper, or a SubgoalGraph."""
    if isinstance(subgoals, SubgoalGraph):
        return subgoals.to_text()
    return PRESETS.get(subgoals, subgoals)


class _CallablePackage(types.ModuleType):
    """This sub-package, callable as the function :func:`subgoal_rl.audit`.

    Importing ``subgoal_rl.audit`` rebinds the name ``audit`` of the top-level package (the
    function :func:`subgoal_rl.audit`) to this sub-package; calling it does the same.
    """

    def __call__(
        self,
        world: str | Path,
        subgoals: str | SubgoalGraph,
        seeds: int | Sequence[int] = DEFAULT_SEEDS,
        episodes: int | None = None,
        **options: Any,
    ) -> AuditReport:
        """:func:`subgoal_rl.audit.core.audit` of ``world`` (a name or path) and ``subgoals``."""
        return audit(str(world), subgoals_text(subgoals), seeds, episodes, **options)


sys.modules[__name__].__class__ = _CallablePackage
