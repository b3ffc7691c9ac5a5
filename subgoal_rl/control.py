"""One step of the coefficient control at s_t (the paper's Fig. 3), as a pure function."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np

from subgoal_rl import equations as eq
from subgoal_rl import validate
from subgoal_rl.errors import ArrayError, GraphError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.validate import FloatArray


class Verdict(Enum):
    """What the control decided for one subgoal at one state."""

    PRECONDITIONS_FAILED = "preconditions_failed"
    REDUNDANT = "redundant"
    HARMFUL = "harmful"


@dataclass(frozen=True)
class Decision:
    """The control's decision for subgoal ``subgoal`` (d_circ is set only when harmful)."""

    subgoal: int
    verdict: Verdict
    d_circ: float | None = None


@dataclass(frozen=True)
class ControlResult:
    """The coefficients after one control step and the decisions, in update order."""

    c: FloatArray
    d: FloatArray
    decisions: tuple[Decision, ...]


def control_step(
    q_s: FloatArray,
    q_sub_s: FloatArray,
    c: FloatArray,
    d: FloatArray,
    graph: SubgoalGraph,
    beta: float,
    delta: Sequence[float],
    *,
    update_c: bool = True,
    update_d: bool = True,
    check: bool = True,
) -> ControlResult:
    """Test every subgoal at s_t, downstream first, and shrink c_i or d_i (Fig. 3).

    For i in ``graph.update_order()``: Q~_i by (6) from the coefficients as already updated
    in this step; if (9) fails nothing changes; if A_i(s) is empty, I_i is redundant and
    c_i := beta c_i (11); otherwise I_i is harmful and d_i moves towards d°_i (15)(16).

    Args:
        q_s: Q(s_t, .), shape (A,).
        q_sub_s: Q_i(s_t, .), shape (n, A).
        c: coefficients c_i, shape (n,); not modified.
        d: coefficients d_i, shape (n,); not modified.
        graph: the subgoal graph with n subgoals.
        beta: Eq. (11) factor, 0 < beta < 1.
        delta: Eq. (16) rates delta_i, one per subgoal, each in (0, 1].
        update_c: apply (11) (False: the "d only" ablation, c fixed).
        update_d: apply (16) (False: the "c only" ablation, d fixed).
        check: validate the arguments (default True).

    Returns:
        The new c and d (fresh arrays) and one :class:`Decision` per subgoal in update order.

    Raises:
        ArrayError: shapes that do not match each other or the graph; non-finite values.
        ParameterError: a parameter outside its domain.
        GraphError: ``graph`` is not a :class:`SubgoalGraph`.
    """
    if check:
        if not isinstance(graph, SubgoalGraph):
            raise GraphError(
                f"graph must be a SubgoalGraph, got {validate.shown(graph)} of type "
                f"{type(graph).__name__} (build one with SubgoalGraph.parse)"
            )
        q_s, q_sub_s, c, d = validate.rows(q_s, q_sub_s, c, d, ("q_s", "q_sub_s"))
        if q_sub_s.shape[0] != graph.n:
            raise ArrayError(
                f"q_sub_s has {q_sub_s.shape[0]} rows but the graph {graph.n} subgoals"
            )
        beta = validate.beta(beta)
        delta = validate.deltas(delta, graph.n)
    c = np.array(c, dtype=np.float64)
    d = np.array(d, dtype=np.float64)
    decisions = []
    for i in graph.update_order():
        q_i = q_sub_s[i]
        qt = eq.q_tilde(q_s, q_sub_s, c, d, graph.downstream(i), check=False)
        if not eq.preconditions_hold(q_i, qt, check=False):
            decisions.append(Decision(i, Verdict.PRECONDITIONS_FAILED))
        elif not eq.conflict_actions(q_i, qt, check=False):
            if update_c:
                c[i] = eq.reduce_c(float(c[i]), beta, check=False)
            decisions.append(Decision(i, Verdict.REDUNDANT))
        else:
            dc = eq.d_circ(q_i, qt, float(c[i]), check=False)
            if update_d:
                d[i] = eq.update_d(float(d[i]), dc, delta[i], check=False)
            decisions.append(Decision(i, Verdict.HARMFUL, dc))
    return ControlResult(c, d, tuple(decisions))
