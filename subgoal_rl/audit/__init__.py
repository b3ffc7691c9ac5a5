"""The subgoal audit: which subgoals are harmful, redundant or helpful, with a confidence.

:func:`audit` runs a graph over seeds, with each subgoal left out and without subgoals, and
applies the audit rule of :mod:`subgoal_rl.audit.rule` (``docs/audit.md``);
:func:`subgoal_rl.audit.paper_validation.validate` checks the rule against Tables 2-5 of the paper.
:func:`subgoal_rl.audit_subgoals` is :func:`audit` with a world and subgoals in any form that
:func:`subgoal_rl.learn` takes, and the evidence as a keyword.
"""

from subgoal_rl.audit.core import audit
from subgoal_rl.audit.plan import AuditPlan, default_horizon, leave_one_out, plan_audit
from subgoal_rl.audit.report import AuditReport, SubgoalAudit
from subgoal_rl.audit.rule import FINDINGS, Agreement, Finding, Thresholds
from subgoal_rl.audit.trials import ArrayOutcome, TrialOutcome, TrialRequest, Trials, grid_trials
from subgoal_rl.graph import PRESETS, SubgoalGraph

__all__ = [
    "FINDINGS",
    "Agreement",
    "ArrayOutcome",
    "AuditPlan",
    "AuditReport",
    "Finding",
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
