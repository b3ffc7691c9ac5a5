"""One step of the coefficient control at s_t (the paper's Fig. 3), as a pure function."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np

from subgoal_rl import equations as eq
from subgoal_rl import extensions as ext
from subgoal_rl import validate
from subgoal_rl.config import JUDGEMENTS, Judgement
from subgoal_rl.errors import ArrayError, GraphError, ParameterError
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


def _checked_rows(
    q_s: FloatArray, q_sub_s: FloatArray, c: FloatArray, d: FloatArray, graph: SubgoalGraph
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The rows of a control step, checked against each other and the graph.

    Raises:
        GraphError: ``graph`` is not a :class:`SubgoalGraph`.
        ArrayError: shapes that do not match each other or the graph; non-finite values.
    """
    if not isinstance(graph, SubgoalGraph):
        raise GraphError(
            f"graph must be a SubgoalGraph, got {validate.shown(graph)} of type "
            f"{type(graph).__name__} (build one with SubgoalGraph.parse)"
        )
    q_s, q_sub_s, c, d = validate.rows(q_s, q_sub_s, c, d, ("q_s", "q_sub_s"))
    if q_sub_s.shape[0] != graph.n:
        raise ArrayError(f"q_sub_s has {q_sub_s.shape[0]} rows but the graph {graph.n} subgoals")
    return q_s, q_sub_s, c, d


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
    judgement: Judgement = "paper",
    q_f_s: FloatArray | None = None,
    check: bool = True,
) -> ControlResult:
    """Test every subgoal at s_t, downstream first, and shrink c_i or d_i (Fig. 3).

    For i in ``graph.update_order()``: Q~_i by (6) from the coefficients as already updated
    in this step; if (9) fails nothing changes; if A_i(s) is empty, I_i is redundant and
    c_i := beta c_i (11); otherwise I_i is harmful and d_i moves towards d°_i (15)(16).
    Under extension E-1 (``judgement="goal"``) every one of these uses Q~^F_i (E-1.2) of the
    goal table ``q_f_s`` in place of Q~_i.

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
        judgement: "paper" (Eqs. (9)-(16) as written), or extension E-1 (``spec/extensions.md``):
            "goal" (E-1: the same with Q~^F_i of (E-1.2) in place of Q~_i), "informed" or
            "moved" (the rejected candidates (E-1.3), (E-1.4)).
        q_f_s: Q_F(s_t, .), shape (A,), the goal table of E-1 ("goal" and "informed" only).
        check: validate the arguments (default True).

    Returns:
        The new c and d (fresh arrays) and one :class:`Decision` per subgoal in update order.

    Raises:
        ArrayError: shapes that do not match each other or the graph; non-finite values.
        ParameterError: a parameter outside its domain.
        GraphError: ``graph`` is not a :class:`SubgoalGraph`.
    """
    if check:
        q_s, q_sub_s, c, d = _checked_rows(q_s, q_sub_s, c, d, graph)
        beta = validate.beta(beta)
        delta = validate.deltas(delta, graph.n)
        q_f_s = _checked_goal_row(judgement, q_f_s, q_s)
    c = np.array(c, dtype=np.float64)
    d = np.array(d, dtype=np.float64)
    decisions = []
    for i in graph.update_order():
        q_i = q_sub_s[i]
        down = graph.downstream(i)
        if judgement == "goal":
            qt = ext.goal_q_tilde(_goal_row(q_f_s), q_sub_s, c, d, down, check=False)
        else:
            qt = eq.q_tilde(q_s, q_sub_s, c, d, down, check=False)
        if not _judgeable(judgement, q_i, qt, q_f_s, q_sub_s, c, d, down):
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


def _judgeable(
    judgement: Judgement,
    q_i: FloatArray,
    q_tilde_i: FloatArray,
    q_f_s: FloatArray | None,
    q_sub_s: FloatArray,
    c: FloatArray,
    d: FloatArray,
    downstream: Iterable[int],
) -> bool:
    """Whether the verdicts may be drawn for I_i at s: (9) on the judged row, or a candidate."""
    if judgement in ("paper", "goal"):
        return eq.preconditions_hold(q_i, q_tilde_i, check=False)
    if judgement == "moved":
        return ext.moved_preconditions_hold(q_i, q_tilde_i, check=False)
    q_f_tilde_i = ext.goal_q_tilde(_goal_row(q_f_s), q_sub_s, c, d, downstream, check=False)
    return ext.informed_preconditions_hold(q_i, q_f_tilde_i, check=False)


def _goal_row(q_f_s: FloatArray | None) -> FloatArray:
    """Q_F(s, .), which the judgements "goal" and "informed" need."""
    if q_f_s is None:
        raise ParameterError("the judgements of E-1 need q_f_s, the row Q_F(s, .)")
    return q_f_s


def _checked_goal_row(
    judgement: object, q_f_s: FloatArray | None, q_s: FloatArray
) -> FloatArray | None:
    """``q_f_s`` checked for the judgement: a row like Q(s, .) when Q_F is used, else None."""
    if judgement not in JUDGEMENTS:
        raise ParameterError(
            f"judgement must be one of {JUDGEMENTS}, got {validate.shown(judgement)}"
        )
    if judgement not in ("goal", "informed"):
        if q_f_s is not None:
            raise ParameterError(f"q_f_s is given but the judgement {judgement!r} uses no Q_F")
        return None
    q_f = validate.values("q_f_s", _goal_row(q_f_s), 1)
    validate.same_length("q_s", q_s, "q_f_s", q_f)
    return q_f
