"""Property checks (samples) of the control step at s_t (Fig. 3, ``spec/coefficients.md``,
``spec/order.md``).

The central property: every decision of ``control_step`` is what the equations say about
Q~_i computed from the coefficients as they are AFTER the step. That is the sequential rule
I-6, because Q~_i reads only c_j, d_j of j in R_i, which are all decided before i, and each
coefficient is changed at most once per step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import equations as eq
from subgoal_rl.control import ControlResult, Verdict, control_step
from subgoal_rl.errors import ArrayError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.validate import FloatArray

from .. import strategies as strat


def _expected_verdict(q_i: FloatArray, qt: FloatArray) -> Verdict:
    if not eq.preconditions_hold(q_i, qt):
        return Verdict.PRECONDITIONS_FAILED
    return Verdict.REDUNDANT if eq.is_redundant(q_i, qt) else Verdict.HARMFUL


@given(
    strat.control_cases(),
    st.sampled_from([(True, True), (True, False), (False, True), (False, False)]),
)
def test_each_decision_is_the_equations_on_the_updated_coefficients(
    case: tuple[FloatArray, FloatArray, FloatArray, FloatArray, SubgoalGraph, float, list[float]],
    modes: tuple[bool, bool],
) -> None:
    """Eqs. (9)(10)(11)(12)(15)(16): c_i falls only when redundant, d_i only when harmful.

    Each decision uses Q~_i of (6) from the coefficients already updated in this step (I-6);
    c_i follows (11), d_i follows (15)(16); update_c / update_d off keeps them fixed.
    """
    q, q_sub, c, d, graph, beta, delta = case
    update_c, update_d = modes
    result = control_step(q, q_sub, c, d, graph, beta, delta, update_c=update_c, update_d=update_d)
    assert [dec.subgoal for dec in result.decisions] == list(graph.update_order())
    for dec in result.decisions:
        i = dec.subgoal
        qt = eq.q_tilde(q, q_sub, result.c, result.d, graph.downstream(i))
        assert dec.verdict == _expected_verdict(q_sub[i], qt)
        want_c, want_d = c[i], d[i]
        if dec.verdict is Verdict.REDUNDANT and update_c:
            want_c = eq.reduce_c(float(c[i]), beta)
        if dec.verdict is Verdict.HARMFUL:
            dc = eq.d_circ(q_sub[i], qt, float(c[i]))
            assert dec.d_circ == dc
            if update_d:
                want_d = eq.update_d(float(d[i]), dc, delta[i])
        else:
            assert dec.d_circ is None
        assert result.c[i] == want_c
        assert result.d[i] == want_d
        if result.c[i] != c[i]:
            assert dec.verdict is Verdict.REDUNDANT
        if result.d[i] != d[i]:
            assert dec.verdict is Verdict.HARMFUL


@given(strat.control_cases())
def test_control_step_does_not_modify_its_inputs(
    case: tuple[FloatArray, FloatArray, FloatArray, FloatArray, SubgoalGraph, float, list[float]],
) -> None:
    """Fig. 3: control_step is pure: read-only inputs work, and the result holds fresh arrays."""
    q, q_sub, c, d, graph, beta, delta = case
    copies = [x.copy() for x in (q, q_sub, c, d)]
    for x in (q, q_sub, c, d):
        x.setflags(write=False)
    first = control_step(q, q_sub, c, d, graph, beta, delta)
    second = control_step(q, q_sub, c, d, graph, beta, delta)
    for before, after in zip(copies, (q, q_sub, c, d), strict=True):
        assert np.array_equal(before, after)
    assert first.c.tolist() == second.c.tolist() and first.d.tolist() == second.d.tolist()
    assert first.decisions == second.decisions
    assert not np.shares_memory(first.c, c) and not np.shares_memory(first.d, d)


def _series_case() -> tuple[FloatArray, FloatArray, SubgoalGraph]:
    """key1 -> key2 -> F at one state where updating d_2 first changes the verdict on key1.

    Subgoal 1 (key2, downstream): Q~_1 = Q = [1, 0], Q_2 = [0, 2] -> harmful, d° = 0.5.
    With delta_2 = 1, d_2 becomes 0.5, so Q~_0 = Q + 0.5 Q_2 = [1, 1] and a~*_0 = 0, where
    Q_1 = [0.5, 0.2] peaks: key1 is redundant. With the stale d_2 = 1, Q~_0 = [1, 2],
    a~*_0 = 1 and key1 would be harmful.
    """
    q = np.array([1.0, 0.0])
    q_sub = np.array([[0.5, 0.2], [0.0, 2.0]])
    return q, q_sub, SubgoalGraph.parse("key1 -> key2 -> F")


def test_the_upstream_decision_uses_the_already_updated_downstream_coefficients() -> None:
    """Eqs. (6)(16): the order matters: key1's verdict flips between updated and stale d_2 (I-6)."""
    q, q_sub, graph = _series_case()
    c, d = np.ones(2), np.ones(2)
    result: ControlResult = control_step(q, q_sub, c, d, graph, 0.99, [1.0, 1.0])
    assert [dec.subgoal for dec in result.decisions] == [1, 0]
    assert result.decisions[0].verdict is Verdict.HARMFUL
    assert result.decisions[0].d_circ == 0.5
    assert result.d.tolist() == [1.0, 0.5]
    assert result.decisions[1].verdict is Verdict.REDUNDANT
    assert result.c.tolist() == [0.99, 1.0]
    stale = eq.q_tilde(q, q_sub, c, d, graph.downstream(0))
    assert eq.is_harmful(q_sub[0], stale)
    updated = eq.q_tilde(q, q_sub, result.c, result.d, graph.downstream(0))
    assert eq.is_redundant(q_sub[0], updated)


def test_preconditions_failing_change_nothing() -> None:
    """Eq. (9): with no positive Q_i entry (subgoal never reached) c and d stay as they were."""
    graph = SubgoalGraph.parse("key1 -> F")
    result = control_step(
        np.array([1.0, 0.0]), np.array([[0.0, -0.1]]), np.ones(1), np.ones(1), graph, 0.5, [0.5]
    )
    assert result.decisions[0].verdict is Verdict.PRECONDITIONS_FAILED
    assert result.c.tolist() == [1.0] and result.d.tolist() == [1.0]


def test_harmful_subgoal_with_zero_c_keeps_d() -> None:
    """Eqs. (15)(16): c_i = 0 makes d° = +inf, so a harmful subgoal's d_i is unchanged (I-4)."""
    graph = SubgoalGraph.parse("key1 -> F")
    result = control_step(
        np.array([1.0, 0.0]), np.array([[0.0, 1.0]]), np.zeros(1), np.ones(1), graph, 0.5, [1.0]
    )
    assert result.decisions[0].verdict is Verdict.HARMFUL
    assert result.decisions[0].d_circ == math.inf
    assert result.d.tolist() == [1.0]


def test_no_subgoals_is_a_no_op() -> None:
    """Fig. 3 with n = 0: nothing to decide."""
    result = control_step(np.zeros(4), np.zeros((0, 4)), (), (), SubgoalGraph.parse(""), 0.5, [])
    assert result.decisions == ()
    assert result.c.shape == (0,) and result.d.shape == (0,)


Z2, Z22, ONE2 = np.zeros(2), np.zeros((2, 2)), [1.0, 1.0]
BAD_CALLS = [
    (ArrayError, r"^q_sub_s has 1 rows ", (Z2, np.zeros((1, 2)), [1.0], [1.0], 0.5, [0.1])),
    (ParameterError, r"^beta must ", (Z2, Z22, ONE2, ONE2, 1.0, [0.1, 0.1])),
    (ParameterError, r"^delta must have one value ", (Z2, Z22, ONE2, ONE2, 0.5, [0.1])),
    (ParameterError, r"^delta\[1\] must ", (Z2, Z22, ONE2, ONE2, 0.5, [0.1, 0.0])),
    (ParameterError, r"^c must ", (Z2, Z22, [1.0, -1.0], ONE2, 0.5, [0.1, 0.1])),
    (ArrayError, r"^q_s must ", (np.array([0.0, math.nan]), Z22, ONE2, ONE2, 0.5, [0.1, 0.1])),
]


@pytest.mark.parametrize(("error", "name", "args"), BAD_CALLS)
def test_invalid_arguments_raise_typed_errors(error: type, name: str, args: tuple) -> None:
    """Rows that do not match the graph, beta or delta outside their domains: typed errors.

    Each message begins with the argument it blames (``^c must`` cannot match the message of d).
    """
    q, q_sub, c, d, beta, delta = args
    with pytest.raises(error, match=name):
        control_step(q, q_sub, c, d, SubgoalGraph.parse("key1 -> key2 -> F"), beta, delta)
