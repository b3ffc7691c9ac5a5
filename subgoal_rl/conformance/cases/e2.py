"""The extensions suite, E-2: slip and the outcome draw (``spec/extensions.md``).

The executed action of (E-2.1) on its edges (u at each threshold and one ulp below, p = 0, p so
small that fl(1 - p) = 1, p close to 1, every action) and its invalid arguments; trials with
``slip`` (with and without E-1, epsilon-greedy, truncation) whose outputs hold the final
tables, and ``slip`` 0 (present, the paper's trial bit for bit). The exact return of (E-2.2)
has no vectors: it is "exact up to the rounding of a dense linear solve", which a port cannot
reproduce bit for bit. The outcome draw (E-2.3) on its edges: u at and one ulp below a running
sum, outcomes of probability 0 before, between and after the others, sums that round below 1,
a single outcome, FrozenLake's row; and its invalid arguments.
"""

from __future__ import annotations

import math
from typing import Any

from subgoal_rl.conformance.cases.catalogue import Case, moved_into
from subgoal_rl.conformance.cases.maps import SERIES, WRONG_FIRST, builtin_lines
from subgoal_rl.conformance.cases.table import (
    ARRAY,
    INF,
    NAN,
    PARAMETER,
    Bad,
    Row,
    Table,
    build,
)
from subgoal_rl.conformance.cases.trials import trial_input
from subgoal_rl.conformance.codec import U64
from subgoal_rl.worlds.slip import thresholds

# --- Eq. (E-2.1): the slipped action ------------------------------------------------------------

SLIP_SPEC = (
    "extensions#eq-e-21",
    "extensions#e-2-stochastic-transitions-slip",
    "learner#one-learning-step-at-s_t-fig-3",
    "protocol#the-measures",
    "randomness",
)
"""Where a trial with a slip is stated."""

SLIP_EQUATIONS = ("(3)", "(4)", "(5)", "(E-2.1)", "(9)", "(15)", "(16)", "Fig. 3")

LARGEST_U = 1.0 - 2.0**-53
"""The largest uniform, 1 - 2^-53 (I-11)."""

DRAWN_FIRST = ("slip-drawn-first",)
AT_ZERO = ("slip-drawn-at-zero",)
SWAPPED = ("slip-perpendiculars-swapped",)
EXECUTED = ("slip-updates-executed",)
INCLUSIVE = ("slip-thresholds-inclusive",)
SUM = ("slip-threshold-sum",)
LOW = ("slip-interval-low",)
OUTCOME_INCLUSIVE = ("outcome-draw-inclusive",)
OUTCOME_LISTED = ("outcome-fallback-listed",)


def below(x: float) -> float:
    """The double just below ``x``."""
    return math.nextafter(x, -math.inf)


def _slip_rows() -> list[Row | Bad]:
    """The executed action on its edges: u at and just below the thresholds, tiny and large p."""
    return [*_slip_rows_per_action(), *_slip_rows_edges_of_p(), *SLIP_ACTION_ERRORS]


def _slip_rows_per_action() -> list[Row]:
    """p = 0.1 and p = 0 for every action: u at and one ulp below each threshold."""
    t1, t2 = thresholds(0.1)  # 0.9 and 0.95; fl(t1 + 0.5 p) = 0.9500000000000001
    rows: list[Row] = []
    for a in range(4):
        cw, ccw = (a + 1) % 4, (a + 3) % 4
        rows += [
            Row(
                f"p_0_1_below_t1_a{a}",
                {"action": a, "p": 0.1, "u": below(t1)},
                f"p = 0.1, u one ulp below fl(1 - p) = 0.9: the intended action {a}",
            ),
            Row(
                f"p_0_1_at_t1_a{a}",
                {"action": a, "p": 0.1, "u": t1},
                f"p = 0.1, u = fl(1 - p) = 0.9 (strict <): the clockwise {cw}",
                INCLUSIVE + SWAPPED + LOW,
            ),
            Row(
                f"p_0_1_below_t2_a{a}",
                {"action": a, "p": 0.1, "u": below(t2)},
                f"p = 0.1, u one ulp below fl(1 - fl(0.5 p)) = 0.95: the clockwise {cw}",
                SWAPPED + LOW,
            ),
            Row(
                f"p_0_1_at_t2_a{a}",
                {"action": a, "p": 0.1, "u": t2},
                f"p = 0.1, u = fl(1 - fl(0.5 p)) = 0.95: the counter-clockwise {ccw}; "
                "fl(fl(1 - p) + fl(0.5 p)) would be 0.9500000000000001",
                INCLUSIVE + SWAPPED + SUM + LOW,
            ),
            Row(
                f"p_zero_largest_u_a{a}",
                {"action": a, "p": 0.0, "u": LARGEST_U},
                f"p = 0: both thresholds 1.0, the intended action {a} even for u = 1 - 2^-53",
            ),
        ]
    return rows


def _slip_rows_edges_of_p() -> list[Row]:
    """p = +-0, p so small that fl(1 - p) = 1, p close to 1 and p = 0.5."""
    return _slip_rows_tiny_p() + _slip_rows_large_p()


def _slip_rows_tiny_p() -> list[Row]:
    """p = +-0, and p so small that fl(1 - p) = 1."""
    tiny_cw = math.nextafter(2.0**-54, 1.0)
    tiny_ccw = math.nextafter(2.0**-53, 1.0)
    return [
        Row("p_zero_u_zero", {"p": 0.0, "u": 0.0}, "p = 0, u = 0: the intended action"),
        Row(
            "p_negative_zero",
            {"p": -0.0, "u": LARGEST_U},
            "p = -0.0 is 0 (in [0, 1)): both thresholds 1.0, never slips",
        ),
        Row(
            "u_negative_zero",
            {"u": -0.0},
            "u = -0.0 is 0 (in [0, 1)): below fl(1 - p), the intended action",
            LOW,
        ),
        Row(
            "largest_u_a0",
            {"u": LARGEST_U},
            "p = 0.1, u = 1 - 2^-53: the counter-clockwise action 3",
            SWAPPED + LOW,
        ),
        Row(
            "tiny_p_2_55",
            {"action": 1, "p": 2.0**-55, "u": LARGEST_U},
            "p = 2^-55: fl(1 - p) = 1.0, never slips, even at u = 1 - 2^-53",
        ),
        Row(
            "tiny_p_2_54",
            {"action": 2, "p": 2.0**-54, "u": LARGEST_U},
            "p = 2^-54: 1 - p is a tie between 1 - 2^-53 and 1.0, rounded to even 1.0: never slips",
        ),
        Row(
            "tiny_p_above_2_54",
            {"action": 2, "p": tiny_cw, "u": LARGEST_U},
            "p one ulp above 2^-54 (below 2^-53): fl(1 - p) = 1 - 2^-53, fl(1 - fl(0.5 p)) = "
            "1.0: u = 1 - 2^-53 slips clockwise to 3 (p below 2^-53 can slip: only "
            "p <= 2^-54 never does)",
            INCLUSIVE + SWAPPED + SUM + LOW,
        ),
        Row(
            "tiny_p_above_2_54_below_largest_u",
            {"action": 2, "p": tiny_cw, "u": below(LARGEST_U)},
            "p one ulp above 2^-54, u = 1 - 2^-52: the intended action",
        ),
        Row(
            "tiny_p_above_2_53",
            {"action": 0, "p": tiny_ccw, "u": LARGEST_U},
            "p one ulp above 2^-53: both thresholds 1 - 2^-53 (the clockwise interval is "
            "empty), u = 1 - 2^-53 slips counter-clockwise to 3",
            INCLUSIVE + SWAPPED + SUM + LOW,
        ),
    ]


def _slip_rows_large_p() -> list[Row]:
    """p close to 1 and p = 0.5."""
    near_one = below(1.0)
    return [
        Row(
            "p_near_one_u_zero",
            {"action": 3, "p": near_one, "u": 0.0},
            "p = 1 - 2^-53: fl(1 - p) = 2^-53, u = 0 below it: the intended action",
            LOW,
        ),
        Row(
            "p_near_one_below_t1",
            {"action": 3, "p": near_one, "u": below(2.0**-53)},
            "p = 1 - 2^-53, u just below 2^-53: the intended action",
            LOW,
        ),
        Row(
            "p_near_one_at_t1",
            {"action": 3, "p": near_one, "u": 2.0**-53},
            "p = 1 - 2^-53, u = fl(1 - p) = 2^-53: the clockwise 0",
            INCLUSIVE + SWAPPED,
        ),
        Row(
            "p_near_one_below_t2",
            {"action": 3, "p": near_one, "u": below(0.5)},
            "p = 1 - 2^-53: fl(1 - fl(0.5 p)) = fl(0.5 + 2^-54) = 0.5 (a tie, to even); "
            "u just below 0.5: the clockwise 0",
            SWAPPED + LOW,
        ),
        Row(
            "p_near_one_at_t2",
            {"action": 3, "p": near_one, "u": 0.5},
            "p = 1 - 2^-53, u = 0.5 = fl(1 - fl(0.5 p)): the counter-clockwise 2",
            INCLUSIVE + SWAPPED,
        ),
        Row(
            "p_half",
            {"action": 1, "p": 0.5, "u": 0.5},
            "p = 0.5, u = fl(1 - p) = 0.5: the clockwise 2",
            INCLUSIVE + SWAPPED + LOW,
        ),
        Row(
            "p_half_at_t2",
            {"action": 1, "p": 0.5, "u": 0.75},
            "p = 0.5, u = 0.75 = fl(1 - fl(0.5 p)): the counter-clockwise 0, never the opposite 3",
            INCLUSIVE + SWAPPED + LOW,
        ),
    ]


SLIP_ACTION_ERRORS: tuple[Bad, ...] = (
    Bad("p_negative", "p", -0.1, PARAMETER, "p < 0"),
    Bad("p_negative_subnormal", "p", -5e-324, PARAMETER, "p = -5e-324 < 0"),
    Bad("p_one", "p", 1.0, PARAMETER, "p = 1 (the interval is [0, 1))"),
    Bad("p_above_one", "p", 1.5, PARAMETER, "p > 1"),
    Bad("p_nan", "p", NAN, PARAMETER, "p NaN"),
    Bad("p_inf", "p", INF, PARAMETER, "p infinite"),
    Bad("p_bool", "p", False, PARAMETER, "p a bool"),
    Bad("p_string", "p", "0.1", PARAMETER, "p a string"),
    Bad("action_four", "action", 4, PARAMETER, "action 4 (outside 0..3)"),
    Bad("action_negative", "action", -1, PARAMETER, "action -1"),
    Bad("action_bool", "action", True, PARAMETER, "action a bool"),
    Bad("action_fraction", "action", 1.5, PARAMETER, "action 1.5, not an integer"),
    Bad("action_integral_float", "action", 1.0, PARAMETER, "action the float 1.0"),
    Bad("action_u64_tag", "action", U64(1), PARAMETER, "action the u64 tag 1"),
    Bad("u_one", "u", 1.0, PARAMETER, "u = 1 (the interval is [0, 1))"),
    Bad("u_negative", "u", -5e-324, PARAMETER, "u < 0"),
    Bad("u_nan", "u", NAN, PARAMETER, "u NaN"),
    Bad("u_inf", "u", INF, PARAMETER, "u infinite"),
    Bad("u_bool", "u", False, PARAMETER, "u a bool"),
)
"""Invalid arguments of the slipped action, each one field away from action 0, p 0.1, u 0.5."""


# --- Eq. (E-2.3): the outcome draw ---------------------------------------------------------------

LAKE_ROW = [0.33333333333333337, 0.3333333333333333, 0.33333333333333337]
"""FrozenLake's slippery row: its running sums are 0.33333333333333337, 0.6666666666666667
and 1.0."""
TENTHS = [0.1] * 10
"""Ten outcomes of 0.1: the running sum ends at 0.9999999999999999 = 1 - 2^-53, below 1."""


def _outcome_rows() -> list[Row | Bad]:
    """The outcome draw on its edges, then its invalid arguments."""
    return [*_outcome_rows_boundaries(), *_outcome_rows_zeros_and_sums(), *OUTCOME_ERRORS]


def _outcome_rows_boundaries() -> list[Row]:
    """One outcome; u at and one ulp below the running sums of two rows."""
    s0, s1 = LAKE_ROW[0], LAKE_ROW[0] + LAKE_ROW[1]
    return [
        Row("single_u_zero", {"probabilities": [1.0], "u": 0.0}, "one outcome, u = 0: 0"),
        Row(
            "single_largest_u",
            {"probabilities": [1.0], "u": LARGEST_U},
            "one outcome, u = 1 - 2^-53: 0, always",
        ),
        Row("halves_below", {"u": below(0.5)}, "(0.5, 0.5), u one ulp below S_0 = 0.5: 0"),
        Row("halves_at", {"u": 0.5}, "(0.5, 0.5), u = S_0 = 0.5 (strict <): 1", OUTCOME_INCLUSIVE),
        Row(
            "lake_below_s0",
            {"probabilities": LAKE_ROW, "u": below(s0)},
            "FrozenLake's row, u one ulp below S_0 = 0.33333333333333337: 0",
        ),
        Row(
            "lake_at_s0",
            {"probabilities": LAKE_ROW, "u": s0},
            "FrozenLake's row, u = S_0: 1",
            OUTCOME_INCLUSIVE,
        ),
        Row(
            "lake_below_s1",
            {"probabilities": LAKE_ROW, "u": below(s1)},
            "FrozenLake's row, u one ulp below S_1 = fl(S_0 + p_1) = 0.6666666666666667: 1",
        ),
        Row(
            "lake_at_s1",
            {"probabilities": LAKE_ROW, "u": s1},
            "FrozenLake's row, u = S_1 = 0.6666666666666667: 2",
            OUTCOME_INCLUSIVE,
        ),
        Row(
            "lake_largest_u",
            {"probabilities": LAKE_ROW, "u": LARGEST_U},
            "FrozenLake's row, u = 1 - 2^-53: 2 (S_2 = 1.0 exactly)",
        ),
        Row(
            "running_sum_rounds_up",
            {"probabilities": [0.1, 0.2, 0.7], "u": 0.3},
            "(0.1, 0.2, 0.7), u = 0.3: S_1 = fl(0.1 + 0.2) = 0.30000000000000004 > u, so 1",
        ),
    ]


def _outcome_rows_zeros_and_sums() -> list[Row]:
    """Outcomes of probability 0; sums below and above 1."""
    return [
        Row(
            "leading_zero",
            {"probabilities": [0.0, 1.0], "u": 0.0},
            "(0, 1), u = 0: 1, never the outcome of probability 0 (u < S_0 = 0 fails)",
            OUTCOME_INCLUSIVE,
        ),
        Row(
            "zeros_between",
            {"probabilities": [0.0, 0.5, 0.0, 0.5], "u": 0.5},
            "(0, 0.5, 0, 0.5), u = 0.5 = S_1 = S_2: 3, not the zero outcome 2",
            OUTCOME_INCLUSIVE,
        ),
        Row(
            "zeros_between_below",
            {"probabilities": [0.0, 0.5, 0.0, 0.5], "u": below(0.5)},
            "(0, 0.5, 0, 0.5), u one ulp below 0.5: 1",
        ),
        Row(
            "tenths_largest_u",
            {"probabilities": TENTHS, "u": LARGEST_U},
            "ten outcomes of 0.1, u = 1 - 2^-53 = the sum (below 1): no S_k above u, the "
            "last outcome 9",
        ),
        Row(
            "tenths_then_zero",
            {"probabilities": [*TENTHS, 0.0], "u": LARGEST_U},
            "ten outcomes of 0.1 and one of 0, u = 1 - 2^-53: the fallback is the last "
            "outcome of positive probability, 9, not the listed 10",
            OUTCOME_LISTED,
        ),
        Row(
            "sum_below_one_fallback",
            {"probabilities": [0.5, 0.0], "u": 0.75},
            "(0.5, 0), sum 0.5 (the draw does not check it), u = 0.75: the fallback 0",
            OUTCOME_LISTED,
        ),
        Row(
            "sum_above_one",
            {"probabilities": [0.6, 0.6, 0.6], "u": 0.9},
            "(0.6, 0.6, 0.6), sum 1.8 (not checked), u = 0.9: 1; outcome 2 is never drawn",
        ),
        Row(
            "smallest_subnormal",
            {"probabilities": [5e-324, 1.0], "u": 0.0},
            "(5e-324, 1), u = 0: 0 (0 < 5e-324)",
        ),
        Row(
            "negative_zero",
            {"probabilities": [-0.0, 1.0], "u": -0.0},
            "(-0.0, 1), u = -0.0: -0.0 is a probability 0, u = -0.0 is 0: 1",
            OUTCOME_INCLUSIVE,
        ),
    ]


OUTCOME_ERRORS: tuple[Bad, ...] = (
    Bad("empty", "probabilities", [], ARRAY, "no outcome"),
    Bad("all_zero", "probabilities", [0.0, 0.0], ARRAY, "no outcome of positive probability"),
    Bad("negative", "probabilities", [-0.5, 1.0], ARRAY, "a negative probability"),
    Bad("above_one", "probabilities", [1.5], ARRAY, "a probability above 1"),
    Bad("nan", "probabilities", [NAN, 1.0], ARRAY, "a NaN probability"),
    Bad("inf", "probabilities", [INF], ARRAY, "an infinite probability"),
    Bad("bool", "probabilities", [True], ARRAY, "a bool for a probability"),
    Bad("nested", "probabilities", [[1.0]], ARRAY, "a 2-d list"),
    Bad("not_a_list", "probabilities", 1.0, ARRAY, "a number, not a list"),
    Bad("u_one", "u", 1.0, PARAMETER, "u = 1 (the interval is [0, 1))"),
    Bad("u_negative", "u", -5e-324, PARAMETER, "u < 0"),
    Bad("u_nan", "u", NAN, PARAMETER, "u NaN"),
    Bad("u_bool", "u", False, PARAMETER, "u a bool"),
)
"""Invalid arguments of the outcome draw, each one field away from (0.5, 0.5), u = 0.25."""


def _slip_trial_rows() -> list[Row]:
    """Trials with a slip on small maps with walls (a slip into a wall is a bump, -1)."""
    return _slip_trial_rows_on_the_series() + _slip_trial_rows_elsewhere()


def _slip_series() -> dict[str, Any]:
    """The input of trials.series, whose output slip 0 must reproduce."""
    return trial_input(SERIES, "key1 -> key2 -> F", episodes=40, seed=13, tables=True)


SLIP_EVERY = DRAWN_FIRST + SWAPPED + EXECUTED + LOW
"""The wrong readings of (E-2.1) that a trial with slip shows."""


def _slip_trial_rows_on_the_series() -> list[Row]:
    """Slips on the series: 0.1, 0, -0.0 and 2^-55."""
    series = _slip_series()
    every = SLIP_EVERY
    return [
        Row(
            "slip_series",
            {**series, "slip": 0.1},
            "slip 0.1 on the series (walls north and south): the executed action steps the "
            "world, Q and Q_i updated at the chosen one; final Q and Q_i",
            every,
        ),
        Row(
            "slip_zero_is_the_paper",
            {**series, "slip": 0.0},
            "slip 0.0 given: no U' is drawn, the trial is trials.series bit for bit",
            AT_ZERO,
        ),
        Row(
            "slip_negative_zero",
            {**series, "slip": -0.0},
            "slip -0.0 is 0: no U' drawn, the trial is trials.series bit for bit",
            AT_ZERO,
        ),
        Row(
            "slip_tiny_draws",
            {**series, "slip": 2.0**-55},
            "slip 2^-55: never slips (fl(1 - p) = 1.0), but p > 0 draws U' every step: the "
            "action draws differ from trials.series",
            DRAWN_FIRST,
        ),
    ]


def _slip_trial_rows_elsewhere() -> list[Row]:
    """Slips with a wrong subgoal, E-1, epsilon-greedy, truncation, no subgoals and on gw2."""
    series = _slip_series()
    wrong: dict[str, Any] = {"episodes": 40, "seed": 0, "tables": True}
    every = SLIP_EVERY
    return [
        Row(
            "slip_wrong_first",
            trial_input(WRONG_FIRST, "key2 -> key1 -> F", slip=0.2, **wrong),
            "slip 0.2, a wrong subgoal upstream of the correct one: the control's verdicts "
            "under slip; final tables",
            every,
        ),
        Row(
            "slip_e1",
            trial_input(
                WRONG_FIRST,
                "key2 -> key1 -> F",
                slip=0.2,
                extensions=["E-1"],
                temperature=1.0,
                alpha=0.5,
                **wrong,
            ),
            "slip 0.2 with E-1, temperature 1, alpha 0.5: Q_F updated at the chosen action "
            "with the executed one's outcome; final Q, Q_i and Q_F",
            every,
            ("E-I1", "E-I2"),
        ),
        Row(
            "slip_epsilon_greedy",
            {**series, "slip": 0.3, "selector": "epsilon-greedy", "epsilon": 0.2, "seed": 12},
            "slip 0.3, epsilon-greedy (I-15): U for the action, then U'",
            every,
            ("I-15",),
        ),
        Row(
            "slip_truncated",
            {**series, "slip": 0.3, "max_steps": 5, "seed": 13},
            "slip 0.3, 5-step episodes: truncation bootstraps (I-13)",
            every,
            ("I-13",),
        ),
        Row(
            "slip_plain",
            trial_input(CORRIDOR_WALLS, "none", episodes=30, seed=14, tables=True, slip=0.5),
            "slip 0.5 without subgoals: plain Q-learning, half the moves slip into the walls",
            every,
        ),
        Row(
            "slip_gw2",
            trial_input(builtin_lines("gw2"), "key1 -> F", episodes=30, seed=15, slip=0.1),
            "slip 0.1 on gw2, the correct subgoal, 30 episodes: the greedy rollout takes the "
            "chosen actions and draws nothing",
            DRAWN_FIRST + SWAPPED + LOW,
        ),
    ]


CORRIDOR_WALLS = ["######", "#S..G#", "######"]
"""A corridor: every slip of a move east or west is a bump into a wall."""

SLIP_ERRORS: tuple[Bad, ...] = (
    Bad("slip_one", "slip", 1.0, PARAMETER, "slip 1.0 (the interval is [0, 1))"),
    Bad("slip_negative", "slip", -0.1, PARAMETER, "slip < 0"),
    Bad("slip_nan", "slip", NAN, PARAMETER, "slip NaN"),
    Bad("slip_bool", "slip", True, PARAMETER, "slip a bool"),
    Bad("slip_null", "slip", None, PARAMETER, "slip null (absent is 0)"),
)
"""Invalid slips of a 3-episode trial on SERIES with key1 -> key2 -> F."""


def e2_cases(suite: str) -> list[Case]:
    """Every case of E-2, in a stable order; its trials moved into ``suite``."""
    slip_base = trial_input(SERIES, "key1 -> key2 -> F", episodes=3)
    slip_trials = build(
        [Table("trial", {}, _slip_trial_rows()), Table("trial", slip_base, SLIP_ERRORS)]
    )
    return build(
        [
            Table("slipped_action", {"action": 0, "p": 0.1, "u": 0.5}, _slip_rows()),
            Table("outcome_draw", {"probabilities": [0.5, 0.5], "u": 0.25}, _outcome_rows()),
        ]
    ) + moved_into(suite, slip_trials, SLIP_SPEC, SLIP_EQUATIONS)
