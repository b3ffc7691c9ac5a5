"""The control suite: one control step (Fig. 3) at constructed states.

Redundant and harmful subgoals, failing preconditions (9), the downstream-first order, the
coefficient switches; invalid arguments as (field, bad value) rows over one valid step.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from subgoal_rl.config import default_delta
from subgoal_rl.conformance.cases.catalogue import Case
from subgoal_rl.conformance.cases.graph import edges
from subgoal_rl.conformance.cases.table import (
    ARRAY,
    GRAPH,
    NAN,
    PARAMETER,
    PRECONDITIONS,
    RECIPROCAL,
    SN,
    TIES,
    UPSTREAM,
    Bad,
    Row,
    Table,
    build,
)
from subgoal_rl.conformance.cases.witnesses import reciprocal_c
from subgoal_rl.graph import SubgoalGraph

Q = [0.3, 0.1, 0.0, 0.0]
"""Q(s, .) of most rows: action 0 is greedy."""

REDUNDANT = [0.5, 0.1, 0.0, 0.0]
"""A Q_i(s, .) that agrees with :data:`Q`: redundant."""

HARMFUL = [0.1, 0.6, 0.0, 0.0]
"""A Q_i(s, .) that prefers action 1: harmful."""


def step(
    q_s: list[float],
    q_sub_s: list[list[float]],
    text: str,
    *,
    c: Sequence[float] | None = None,
    d: Sequence[float] | None = None,
    beta: float = 0.99,
    delta: Sequence[float] | None = None,
    update_c: bool = True,
    update_d: bool = True,
) -> dict[str, Any]:
    """A ``control_step`` input: c = d = 1 and the default delta unless given."""
    graph = edges(text)
    n = len(graph["subgoals"])
    return {
        "q_s": q_s,
        "q_sub_s": q_sub_s,
        "c": list(c) if c is not None else [1.0] * n,
        "d": list(d) if d is not None else [1.0] * n,
        "graph": graph,
        "beta": beta,
        "delta": list(delta)
        if delta is not None
        else list(default_delta(SubgoalGraph.parse(text))),
        "update_c": update_c,
        "update_d": update_d,
    }


def _judgement_rows() -> list[Row]:
    """One subgoal judged redundant or harmful, or not judged because (9) fails."""
    return [
        Row("redundant", step(Q, [REDUNDANT], "key1 -> F"), "A_0(s) empty: c[0] := beta c[0]"),
        Row("harmful", step(Q, [HARMFUL], "key1 -> F"), "A_0(s) = {1}: d[0] moves towards d°"),
        Row(
            "harmful_below_d_circ",
            step(Q, [HARMFUL], "key1 -> F", d=[0.2]),
            "harmful but d[0] <= d°: unchanged",
        ),
        Row(
            "preconditions_fail_q_i",
            step(Q, [[-0.1, -0.2, 0.0, 0.0]], "key1 -> F"),
            "Q_0 <= 0: (9) fails, nothing changes",
            PRECONDITIONS,
        ),
        Row(
            "preconditions_fail_q_tilde",
            step([-0.3, -0.1, -0.2, -0.4], [HARMFUL], "key1 -> F"),
            "Q~_0 = Q <= 0: (9) fails, nothing changes",
            PRECONDITIONS,
        ),
        Row(
            "initial_zeros",
            step([0.0] * 4, [[0.0] * 4, [0.0] * 4], "key1 -> key2 -> F"),
            "the all-zero start: (9) fails for both",
            PRECONDITIONS,
        ),
    ]


def _order_rows() -> list[Row]:
    """Several subgoals: the downstream-first order and the ties of Q~."""
    return [
        Row(
            "order_changes_d_circ",
            step(Q, [HARMFUL, REDUNDANT], "key1 -> key2 -> F", beta=0.5),
            "key2 (index 1) first: c[1] halves, so Q~_0 uses c[1] = 0.5 and d°_0 = 0.8 "
            "(1.2 with the old c[1])",
            UPSTREAM,
        ),
        Row(
            "order_changes_verdict",
            step(
                [0.5, 0.4, 0.0, 0.0],
                [[0.2, 0.1, 0.0, 0.0], [0.1, 0.3, 0.0, 0.0]],
                "key1 -> key2 -> F",
                delta=[0.01, 1.0],
            ),
            "key2 harmful, delta 1: d[1] := d° (about 0.5), after which a~*_0 = 0 and key1 is "
            "redundant; with the old d[1], a~*_0 = 1 and key1 is harmful",
            ("upstream-first", "highest-index-ties"),
        ),
        Row(
            "chain_of_three",
            step(
                [0.2, 0.1, 0.05, 0.0],
                [[0.1, 0.4, 0.0, 0.0], [0.0, 0.2, 0.5, 0.0], [0.6, 0.1, 0.0, 0.0]],
                "a -> b -> c -> F",
                beta=0.5,
            ),
            "a -> b -> c: updated c, b, a, each Q~ from the coefficients already updated",
            UPSTREAM,
        ),
        Row(
            "parallel",
            step(Q, [REDUNDANT, HARMFUL], "key1 -> F; key2 -> F"),
            "parallel: R_i empty, each judged on Q",
        ),
        Row(
            "ties_in_q_tilde",
            step([1.0, 1.0, 0.0, 0.0], [[0.2, 0.5, 0.1, 0.1]], "key1 -> F"),
            "Q~_0 ties: a~*_0 = 0 (lowest), so key1 is harmful",
            TIES,
        ),
    ]


def _coefficient_rows() -> list[Row]:
    """The coefficients on their edges and the update_c / update_d switches."""
    harm = {"q_i": [0.1, 0.7, 0.2, 0.0], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]}
    c_bit = reciprocal_c(harm["q_i"], harm["q_tilde_i"])
    return [
        Row(
            "reciprocal_differs",
            step(harm["q_tilde_i"], [harm["q_i"]], "key1 -> F", c=[c_bit]),
            "d° = m / c[0], which here differs from (1/c[0]) * m",
            RECIPROCAL,
        ),
        Row(
            "c_zero_harmful",
            step(Q, [HARMFUL], "key1 -> F", c=[0.0]),
            "c[0] = 0: d° = +inf, d[0] unchanged",
        ),
        Row(
            "flush_c",
            step(Q, [REDUNDANT], "key1 -> F", c=[SN]),
            "c[0] = 2^-1022 reduced: flushed to 0.0",
            interpretations=("I-5",),
        ),
        Row(
            "c_only",
            step(Q, [HARMFUL], "key1 -> F", update_d=False),
            "update_d false: harmful recorded, d kept",
        ),
        Row(
            "d_only",
            step(Q, [REDUNDANT], "key1 -> F", update_c=False),
            "update_c false: redundant recorded, c kept",
        ),
        Row("no_subgoals", step(Q, [], "none"), "n = 0: nothing to do"),
    ]


TWO = {"c": [1.0, 1.0], "d": [1.0, 1.0]}
CYCLE = {"subgoals": ["a", "b"], "edges": [["a", "b"], ["b", "a"], ["a", "F"]]}

ERRORS: tuple[Bad, ...] = (
    Bad("rows_mismatch", "q_sub_s", [REDUNDANT, HARMFUL], ARRAY, "2 rows, 1 subgoal", TWO),
    Bad("beta_one", "beta", 1.0, PARAMETER, "beta = 1"),
    Bad("delta_length", "delta", [0.01, 0.01], PARAMETER, "two deltas, one subgoal"),
    Bad("delta_zero", "delta", [0.0], PARAMETER, "delta[0] = 0"),
    Bad("d_negative", "d", [-1.0], PARAMETER, "d[0] < 0"),
    Bad("q_nan", "q_s", [NAN, 0.1, 0.0, 0.0], ARRAY, "NaN in Q"),
    Bad(
        "graph_cycle",
        "graph",
        CYCLE,
        GRAPH,
        "a cycle",
        {"q_sub_s": [REDUNDANT, HARMFUL], **TWO, "delta": [0.01, 0.01]},
    ),
)
"""Invalid steps, each a field or two away from the redundant step of key1 -> F."""


def control_cases() -> list[Case]:
    """One control step at constructed states: redundant, harmful, failing (9), order."""
    f = "control_step"
    rows = _judgement_rows() + _order_rows() + _coefficient_rows()
    return build([Table(f, {}, rows), Table(f, step(Q, [REDUNDANT], "key1 -> F"), ERRORS)])
