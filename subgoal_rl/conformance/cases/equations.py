"""The equations suite: every function of :mod:`subgoal_rl.equations` on its edge cases.

One table per function under test, in the order of the equations: (3)(4), (5), (6), (7)(8),
(9), A_i(s) of (15) with (10) and (12), (11), (15), (16) and the flush.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from subgoal_rl.conformance.cases.catalogue import Case
from subgoal_rl.conformance.cases.table import (
    ARRAY,
    FLUSH_MAGNITUDE,
    INF,
    NAN,
    PARAMETER,
    PRECONDITIONS,
    RECIPROCAL,
    SN,
    TIES,
    Bad,
    Row,
    Table,
    build,
)
from subgoal_rl.conformance.cases.witnesses import (
    product_order,
    q_learning_order,
    reciprocal_c,
    search,
    update_d_order,
)

PAIR: dict[str, Any] = {"q_i": [0.1, 0.2], "q_tilde_i": [0.1, 0.2]}
"""The valid (Q_i, Q~_i) pair that the error rows of (9), (10), (12) and (15) spoil."""

WIDTHS = Bad("length_mismatch", "q_tilde_i", [0.1, 0.2, 0.3], ARRAY, "widths differ")
NAN_Q_I = Bad("nan", "q_i", [0.1, NAN], ARRAY, "NaN")
INF_Q_TILDE = Bad("inf", "q_tilde_i", [INF, 0.2], ARRAY, "inf")

EMPTY: dict[str, Any] = {"q_i": [0.6, 0.1, 0.3, 0.2], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]}
"""a~* maximises Q_i: A_i(s) is empty."""

HARM: dict[str, Any] = {"q_i": [0.1, 0.7, 0.2, 0.0], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]}
"""A_i(s) = {1, 2}: both preconditions hold, the subgoal is harmful."""

JUDGED: tuple[Row, ...] = (
    Row("empty", EMPTY, "a~* maximises Q_i: A_i empty"),
    Row("two_actions", HARM, "A_i = {1, 2}"),
    Row(
        "q_tilde_tie",
        {"q_i": [0.2, 0.5, 0.1, 0.1], "q_tilde_i": [1.0, 1.0, 0.0, 0.0]},
        "Q~_i ties between 0 and 1: a~* = 0, so A_i = {1}",
        TIES,
    ),
    Row(
        "q_i_tie_with_star",
        {"q_i": [0.5, 0.5, 0.2, 0.1], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]},
        "Q_i(a) = Q_i(a~*) is not a conflict (strict >)",
    ),
    Row(
        "star_among_q_i_maximisers",
        {"q_i": [0.5, 0.5, 0.2, 0.1], "q_tilde_i": [0.3, 0.9, 0.5, 0.1]},
        "argmax Q_i not unique, a~* = 1 is a maximiser: redundant (I-3), A_i empty",
    ),
    Row(
        "negative_q_i",
        {"q_i": [-0.5, -0.1, -0.2, -0.9], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]},
        "no positive Q_i: (9) fails; A_i = {1, 2} all the same",
        PRECONDITIONS,
    ),
    Row(
        "q_tilde_not_positive",
        {"q_i": [0.6, 0.1, 0.3, 0.2], "q_tilde_i": [-0.1, -0.3, -0.5, -0.2]},
        "no positive Q~_i: (9) fails; A_i empty",
        PRECONDITIONS,
    ),
)
"""The rows shared by A_i(s) of (15), redundant (10) and harmful (12)."""

SKIPPING_9_SHOWS_IN: dict[str, str] = {
    "negative_q_i": "is_harmful",
    "q_tilde_not_positive": "is_redundant",
}
"""The one function whose verdict on a judged row changes when (9) is skipped.

``conflict_actions`` does not test (9); on ``negative_q_i`` A_i is non-empty, so redundant is
False with or without (9); on ``q_tilde_not_positive`` A_i is empty, so harmful is False.
"""


def _q_learning_update() -> list[Table]:
    """(3)(4): the bootstrap, the terminal step, the arithmetic order; invalid parameters."""
    q_next = [0.1, 0.7, -0.2, 0.3]
    base = {"q_sa": 0.5, "reward": 0.0, "q_next": q_next, "alpha": 0.05, "gamma": 0.9}
    rows = (
        Row("bootstrap", {}, "r + gamma max_b Q(s',b), zero reward"),
        Row(
            "terminal",
            {"q_next": None, "reward": 1.0},
            "entering the goal: no bootstrap",
            interpretations=("I-2",),
        ),
        Row("wall_penalty", {"reward": -1.0}, "a move into a wall: reward -1"),
        Row("negative_next", {"q_next": [-0.3, -0.1, -0.7, -0.2]}, "max of negative values"),
        Row(
            "alpha_one_gamma_zero",
            {"alpha": 1.0, "gamma": 0.0},
            "domain edges alpha = 1, gamma = 0",
        ),
        Row(
            "arithmetic_order",
            search(q_learning_order, 1),
            "q + alpha*(target - q), not (1-alpha)*q + alpha*target",
        ),
        Bad("alpha_zero", "alpha", 0.0, PARAMETER, "alpha must lie in (0, 1]"),
        Bad("alpha_above_one", "alpha", 1.5, PARAMETER, "alpha must lie in (0, 1]"),
        Bad("gamma_one", "gamma", 1.0, PARAMETER, "gamma must lie in [0, 1)"),
        Bad("gamma_negative", "gamma", -0.1, PARAMETER, "gamma must lie in [0, 1)"),
        Bad("q_sa_nan", "q_sa", NAN, PARAMETER, "q_sa must be finite"),
        Bad("reward_inf", "reward", INF, PARAMETER, "the reward must be finite"),
        Bad("q_next_nan", "q_next", [0.1, NAN, 0.0, 0.0], ARRAY, "NaN action value"),
        Bad("q_next_empty", "q_next", [], ARRAY, "no actions"),
        Bad("q_next_2d", "q_next", [[0.1, 0.2]], ARRAY, "not 1-d"),
    )
    return [Table("q_learning_update", base, rows)]


def _composite_q() -> list[Table]:
    """(5): two subgoals, none, zero coefficients, the arithmetic order; invalid arrays."""
    base = {
        "q": [0.5, -0.25, 0.125, 0.0],
        "q_sub": [[0.3, 0.1, 0.9, 0.2], [0.05, 0.6, 0.0, -0.4]],
        "c": [0.99, 0.5],
        "d": [0.75, 1.0],
    }
    none: dict[str, Any] = {"q_sub": [], "c": [], "d": []}
    rows = (
        Row("two_subgoals", {}, "Q + sum c_i d_i Q_i"),
        Row("no_subgoals", none, "n = 0: Q_A = Q"),
        Row("zero_coefficients", {"c": [0.0, 0.0]}, "c = 0: Q_A = Q exactly"),
        Row(
            "arithmetic_order",
            search(product_order, 2),
            "(c_i*d_i)*Q_i, summed in ascending i",
        ),
        Bad(
            "q_sub_width",
            "q_sub",
            [[0.3, 0.1, 0.9], [0.05, 0.6, 0.0]],
            ARRAY,
            "Q_i rows of another width",
        ),
        Bad("c_length", "c", [0.99], ARRAY, "c of the wrong length"),
        Bad("c_negative", "c", [0.99, -0.5], PARAMETER, "c_i < 0"),
        Bad("d_inf", "d", [INF, 1.0], PARAMETER, "d_i not finite"),
        Bad("d_nan", "d", [1.0, NAN], PARAMETER, "d_i NaN"),
        Bad("q_nan", "q", [0.5, NAN, 0.125, 0.0], ARRAY, "NaN in Q"),
        Bad(
            "q_sub_inf",
            "q_sub",
            [[0.3, 0.1, INF, 0.2], [0.05, 0.6, 0.0, -0.4]],
            ARRAY,
            "inf in Q_i",
        ),
        Bad("q_empty", "q", [], ARRAY, "no actions", also=none),
    )
    return [Table("composite_q", base, rows)]


def _q_tilde() -> list[Table]:
    """(6): which Q_j enter Q~_i, and in which order; invalid downstream sets."""
    base = {
        "q": [0.2, 0.4, 0.1, 0.0],
        "q_sub": [[0.5, 0.1, 0.0, 0.2], [0.3, 0.2, 0.6, 0.1], [0.7, 0.0, 0.1, 0.4]],
        "c": [0.9, 0.8, 0.7],
        "d": [1.0, 0.6, 0.3],
        "downstream": [1],
    }
    rows = (
        Row("one_downstream", {}, "Q~_0 with R_0 = {1}: Q_0 and Q_2 ignored"),
        Row("empty_downstream", {"downstream": []}, "R_i empty: Q~_i = Q"),
        Row(
            "ascending_sum",
            {**search(product_order, 3), "downstream": [2, 0]},
            "R_i given as [2, 0] is summed ascending: 0 then 2",
        ),
        Bad("downstream_out_of_range", "downstream", [3], ARRAY, "index outside 0..n-1"),
        Bad("downstream_negative", "downstream", [-1], ARRAY, "negative index"),
        Bad("downstream_duplicate", "downstream", [1, 1], ARRAY, "repeated index"),
        Bad("c_negative", "c", [0.9, -0.1, 0.7], PARAMETER, "c_j < 0"),
    )
    return [Table("q_tilde", base, rows)]


def _greedy(function: str, key: str) -> list[Table]:
    """(7) or (8): the argmax of one row of values, ``key``; ties go to the lowest index."""
    rows = (
        Row("unique", {key: [0.1, 0.3, 0.9, 0.2]}, "the unique maximiser"),
        Row("tie", {key: [0.5, 1.0, 1.0, 0.2]}, "a tie: the lowest index", TIES),
        Row("all_equal", {key: [0.0, 0.0, 0.0, 0.0]}, "all equal: action 0", TIES),
        Row("signed_zeros", {key: [-1.0, -0.0, 0.0, -2.0]}, "-0.0 and 0.0 tie: the lowest", TIES),
        Row("negative", {key: [-0.5, -0.25, -0.75, -1.0]}, "negative values"),
        Row("one_action", {key: [3.0]}, "a single action"),
        Bad("empty", key, [], ARRAY, "no actions"),
        Bad("nan", key, [0.0, NAN], ARRAY, "NaN"),
        Bad("inf", key, [INF, 1.0], ARRAY, "inf"),
    )
    return [Table(function, {}, rows)]


def _preconditions_hold() -> list[Table]:
    """(9): a positive entry in Q_i and in Q~_i, with zeros and subnormals on the edge."""
    rows = (
        Row(
            "both_positive",
            {"q_i": [0.0, 0.2, -0.1, 0.0], "q_tilde_i": [-0.3, 0.0, 0.1, 0.0]},
            "a positive entry in each",
        ),
        Row(
            "q_i_not_positive",
            {"q_i": [0.0, -0.2, -0.1, 0.0], "q_tilde_i": [0.3, 0.0, 0.1, 0.0]},
            "Q_i <= 0 everywhere",
        ),
        Row(
            "q_tilde_not_positive",
            {"q_i": [0.0, 0.2, 0.1, 0.0], "q_tilde_i": [-0.3, 0.0, -0.1, -0.0]},
            "Q~_i <= 0 everywhere",
        ),
        Row(
            "zero_is_not_positive",
            {"q_i": [0.0, 0.0, 0.0, 0.0], "q_tilde_i": [0.0, 0.0, 0.0, 0.0]},
            "all zero: the initial tables",
        ),
        Row(
            "subnormal_is_positive",
            {"q_i": [0.0, 5e-324, 0.0, 0.0], "q_tilde_i": [5e-324, 0.0, 0.0, 0.0]},
            "5e-324 > 0",
        ),
    )
    f = "preconditions_hold"
    return [Table(f, {}, rows), Table(f, PAIR, (WIDTHS, NAN_Q_I))]


def _judged(function: str) -> list[Table]:
    """A_i(s) of (15), redundant (10) or harmful (12) on the :data:`JUDGED` rows.

    A row catches "preconditions-skipped" only for the function named in
    :data:`SKIPPING_9_SHOWS_IN`.
    """
    rows = [
        replace(
            row,
            catches=tuple(
                v
                for v in row.catches
                if v not in PRECONDITIONS or SKIPPING_9_SHOWS_IN.get(row.name) == function
            ),
        )
        for row in JUDGED
    ]
    return [Table(function, {}, rows), Table(function, PAIR, (WIDTHS, INF_Q_TILDE))]


def _reduce_c() -> list[Table]:
    """(11): c := beta c and the flush around 2^-1022; invalid beta and c_i."""
    half_down = math.nextafter(0.5, 0.0)
    rows = (
        Row("one", {}, "c := beta c"),
        Row("zero", {"c_i": 0.0}, "0 stays 0"),
        Row(
            "lands_on_smallest_normal",
            {"c_i": 2 * SN, "beta": 0.5},
            "beta c = 2^-1022 exactly: kept",
        ),
        Row("below_smallest_normal", {"c_i": SN}, "beta c < 2^-1022: flushed to 0.0"),
        Row(
            "rounds_up_to_normal",
            {"c_i": 2 * SN, "beta": half_down},
            "beta c = 2^-1022 - 2^-1075 rounds (to even) up to 2^-1022: kept",
        ),
        Row(
            "largest_subnormal",
            {"c_i": 2 * SN, "beta": math.nextafter(half_down, 0.0)},
            "beta c is the largest subnormal: flushed",
        ),
        Row(
            "subnormal_stall",
            {"c_i": 5e-324},
            "without the flush beta * 5e-324 rounds back to 5e-324",
        ),
        Bad("beta_one", "beta", 1.0, PARAMETER, "beta must lie in (0, 1)"),
        Bad("beta_zero", "beta", 0.0, PARAMETER, "beta must lie in (0, 1)"),
        Bad("c_negative", "c_i", -0.5, PARAMETER, "c_i must be >= 0"),
        Bad("c_inf", "c_i", INF, PARAMETER, "c_i must be finite"),
        Bad("c_nan", "c_i", NAN, PARAMETER, "c_i must be finite"),
    )
    return [Table("reduce_c", {"c_i": 1.0, "beta": 0.99}, rows)]


def _d_circ() -> list[Table]:
    """(13)-(15): the minimum ratio over A_i(s) divided by c_i, with its overflows."""
    rows = (
        Row("minimum_over_two", {}, "m = min of the two ratios, then m / c_i"),
        Row("scaled_by_c", {"c_i": 0.25}, "m / c_i with c_i = 0.25"),
        Row(
            "reciprocal_differs",
            {"c_i": reciprocal_c(HARM["q_i"], HARM["q_tilde_i"])},
            "m / c_i, which here differs from (1/c_i) * m in the last bit",
            RECIPROCAL,
        ),
        Row("empty_conflict", EMPTY, "A_i empty: +inf"),
        Row("c_zero", {"c_i": 0.0}, "c_i = 0: +inf"),
        Row(
            "quotient_overflows",
            {"q_i": [0.0, 1e-300], "q_tilde_i": [1.0, 0.0], "c_i": 1e-10},
            "m / c_i overflows: +inf",
        ),
        Row(
            "ratio_overflows",
            {"q_i": [0.0, 1e-300], "q_tilde_i": [1e300, 0.0]},
            "the ratio overflows: +inf",
        ),
        Row(
            "difference_overflows",
            {"q_i": [-1e308, 1e308], "q_tilde_i": [1e308, -1e308]},
            "Q~_i(a~*) - Q~_i(a) overflows: both operands are halved first, ratio 1",
        ),
        Row(
            "halving_rounds_to_zero",
            {
                "q_i": [
                    float.fromhex("0x0.0000000000004p-1022"),
                    float.fromhex("0x0.0000000000003p-1022"),
                ],
                "q_tilde_i": [-1e308, 1e308],
            },
            "Q~_i's difference overflows; halving rounds Q_i's 4 and 3 times 2^-1074 both to 2 "
            "times 2^-1074, so the halved difference is 0 and the ratio +inf",
        ),
        Row(
            "zero_gap",
            {"q_i": [0.1, 0.3, 0.0, 0.0], "q_tilde_i": [1.0, 1.0, 0.0, 0.0]},
            "Q~_i ties with a conflict action: d° = 0",
            TIES,
        ),
        Row(
            "star_tie",
            {"q_i": [0.3, 0.1, 0.6, 0.0], "q_tilde_i": [0.8, 0.8, 0.2, 0.0]},
            "a~* = 0 (lowest of the tie) fixes the ratios",
            TIES,
        ),
        Row(
            "minimum_later",
            {"q_i": [0.0, 0.1, 0.9, 0.5], "q_tilde_i": [1.0, 0.5, 0.2, 0.9], "c_i": 0.5},
            "the minimum is at the last conflict action",
        ),
        Bad("c_negative", "c_i", -1.0, PARAMETER, "c_i < 0"),
        Bad("c_inf", "c_i", INF, PARAMETER, "c_i not finite"),
    )
    f = "d_circ"
    return [Table(f, {**HARM, "c_i": 1.0}, rows), Table(f, {**PAIR, "c_i": 1.0}, (NAN_Q_I, WIDTHS))]


def _update_d() -> list[Table]:
    """(16): d moves towards d° only from above, clamped to d, flushed; invalid arguments."""
    rows = (
        Row("moves_towards", {}, "d > d°: (1 - delta) d + delta d°"),
        Row("below_unchanged", {"d_i": 0.3}, "d < d°: unchanged"),
        Row("equal_unchanged", {"d_i": 0.5}, "d = d°: unchanged"),
        Row("inf_unchanged", {"d_circ_i": INF}, "d° = +inf: unchanged"),
        Row("towards_zero", {"d_i": 0.75, "d_circ_i": 0.0, "delta_i": 0.005}, "d° = 0"),
        Row("delta_one", {"d_i": 0.75, "d_circ_i": 0.25, "delta_i": 1.0}, "delta = 1: d := d°"),
        Row(
            "arithmetic_order",
            search(update_d_order, 4),
            "(1 - delta)*d + delta*d°, not d - delta*(d - d°)",
        ),
        Row(
            "clamped_to_d",
            {"d_i": 1.5, "d_circ_i": float.fromhex("0x1.7ffffffffffffp+0"), "delta_i": 0.2},
            "N-9: unclamped, the sum rounds one ulp above d (0x1.8000000000001p+0); "
            "the clamp returns d",
        ),
        Row(
            "clamped_to_d_paper_delta",
            {
                "d_i": float.fromhex("0x1.724a02000001fp-1021"),
                "d_circ_i": float.fromhex("0x1.724a02000001dp-1021"),
            },
            "N-9 with the paper's delta: delta d° is subnormal and the unclamped sum "
            "rounds above d (0x1.724a020000020p-1021); the clamp returns d",
        ),
        Row("flush", {"d_i": SN, "d_circ_i": 0.0}, "(1 - delta) 2^-1022 is subnormal: 0.0"),
        Row(
            "lands_on_smallest_normal",
            {"d_i": 2 * SN, "d_circ_i": 0.0, "delta_i": 0.5},
            "exactly 2^-1022: kept",
        ),
        Bad("delta_zero", "delta_i", 0.0, PARAMETER, "delta_i must lie in (0, 1]"),
        Bad("delta_above_one", "delta_i", 1.5, PARAMETER, "delta_i must lie in (0, 1]"),
        Bad("d_negative", "d_i", -1.0, PARAMETER, "d_i must be >= 0"),
        Bad("d_inf", "d_i", INF, PARAMETER, "d_i must be finite"),
        Bad("d_circ_negative", "d_circ_i", -0.5, PARAMETER, "d° must be >= 0"),
        Bad("d_circ_nan", "d_circ_i", NAN, PARAMETER, "d° must not be NaN"),
    )
    return [Table("update_d", {"d_i": 1.0, "d_circ_i": 0.5, "delta_i": 0.01}, rows)]


def _flush_to_zero() -> list[Table]:
    """The flush of (11) and (16) itself, on both sides of 2^-1022."""
    rows = (
        Row("smallest_normal", {"x": SN}, "2^-1022 is kept"),
        Row(
            "below_smallest_normal", {"x": math.nextafter(SN, 0.0)}, "the largest subnormal flushes"
        ),
        Row("smallest_subnormal", {"x": 5e-324}, "5e-324 flushes"),
        Row("above_smallest_normal", {"x": math.nextafter(SN, 1.0)}, "just above 2^-1022 is kept"),
        Row("zero", {"x": 0.0}, "0 stays 0"),
        Row("one", {"x": 1.0}, "1 stays 1"),
        Row(
            "negative",
            {"x": -1.0},
            "x < 2^-1022 flushes every negative value: -1 gives +0.0",
            FLUSH_MAGNITUDE,
        ),
        Row(
            "negative_zero",
            {"x": -0.0},
            "-0.0 < 2^-1022: -0.0 gives +0.0, not -0.0",
            FLUSH_MAGNITUDE,
        ),
        Row("negative_subnormal", {"x": -5e-324}, "-5e-324 gives +0.0", FLUSH_MAGNITUDE),
        Row("negative_infinity", {"x": -INF}, "-inf gives +0.0", FLUSH_MAGNITUDE),
    )
    return [Table("flush_to_zero", {}, rows)]


def equation_cases() -> list[Case]:
    """Every function of :mod:`subgoal_rl.equations` on its edge cases."""
    return build(
        _q_learning_update()
        + _composite_q()
        + _q_tilde()
        + _greedy("downstream_greedy_action", "q_tilde_i")
        + _greedy("subgoal_greedy_action", "q_i")
        + _preconditions_hold()
        + _judged("conflict_actions")
        + _judged("is_redundant")
        + _judged("is_harmful")
        + _reduce_c()
        + _d_circ()
        + _update_d()
        + _flush_to_zero()
    )
