"""The extensions suite, E-1: the goal table Q_F judges in place of Q (``spec/extensions.md``).

The rows (E-1.2) Q~^F_i, the preconditions of the rejected candidates (E-1.3) and (E-1.4), one
control step under each judgement (``control_step`` with the inputs ``judgement`` and
``q_f_s``), and whole trials with ``extensions`` whose outputs hold the goal table Q_F. The
control steps put E-1 where its verdict differs from the paper's: Q negative everywhere but
Q_F positive (the paper does not judge, E-1 does), and Q and Q_F ordering the actions
differently. The trials are on maps with bumps (real reward -1), where Q and Q_F differ.
"""

from __future__ import annotations

from typing import Any

from subgoal_rl.conformance.cases.catalogue import Case, moved_into
from subgoal_rl.conformance.cases.control import HARMFUL, REDUNDANT, Q, step
from subgoal_rl.conformance.cases.maps import KEY_DOOR, SERIES, WRONG_FIRST, builtin_lines
from subgoal_rl.conformance.cases.table import (
    ARRAY,
    INF,
    NAN,
    PARAMETER,
    PRECONDITIONS,
    Bad,
    Row,
    Table,
    build,
)
from subgoal_rl.conformance.cases.trials import trial_input
from subgoal_rl.conformance.cases.witnesses import product_order, search

GOAL_INTERPRETATIONS = ("E-I2",)
"""E-1 judges on Q~^F_i throughout: precondition, verdicts and d° (E-I2)."""

TRIAL_INTERPRETATIONS = ("E-I1", "E-I2")
"""A trial under E-1: r_F = 1 on reaching F only (E-I1), judged on Q~^F_i (E-I2)."""

CONTROL_SPEC = (
    "extensions#eq-e-12",
    "extensions#eq-e-13",
    "extensions#eq-e-14",
    "order#the-control-step-fig-3",
    "judgement",
    "coefficients",
)
"""Where a control step under a judgement of E-1 is stated."""

TRIAL_SPEC = (
    "extensions#eq-e-11",
    "extensions#eq-e-12",
    "extensions#definition",
    "learner#one-learning-step-at-s_t-fig-3",
    "protocol#the-measures",
    "randomness",
)
"""Where a trial with an extension is stated."""

CONTROL_EQUATIONS = ("Fig. 3", "(E-1.2)", "(9)", "(10)", "(11)", "(12)", "(15)", "(16)")
TRIAL_EQUATIONS = ("(3)", "(4)", "(5)", "(E-1.1)", "(E-1.2)", "(9)", "(15)", "(16)", "Fig. 3")

NEGATIVE_Q = [-0.3, -0.1, -0.2, -0.4]
"""Q(s, .) negative everywhere (a step cost): the paper's (9) fails on Q~_i = Q."""

Q_F_FIRST = [0.5, 0.1, 0.0, 0.0]
"""A Q_F(s, .) whose greedy action is 0."""

Q_F_SECOND = [0.1, 0.5, 0.0, 0.0]
"""A Q_F(s, .) whose greedy action is 1, where :data:`Q` prefers 0."""

Q_F_SCALE = [0.5, 0.2, 0.0, 0.0]
"""A Q_F(s, .) with the greedy action of :data:`Q` but other differences: another d°."""

GOAL_ONLY = ("goal-precondition-only",)
D_CIRC_ON_Q = ("goal-d-circ-on-q",)
MOVED_Q_I = ("moved-q-i-nonzero",)
ON_TRUNCATION = ("goal-reward-on-truncation", "goal-truncation-terminal")


def judged(
    judgement: str,
    q_f_s: list[float] | None,
    q_s: list[float],
    q_sub_s: list[list[float]],
    text: str = "key1 -> F",
    **kwargs: Any,
) -> dict[str, Any]:
    """A ``control_step`` input of :func:`~.control.step` with ``judgement`` and ``q_f_s``."""
    return {**step(q_s, q_sub_s, text, **kwargs), "judgement": judgement, "q_f_s": q_f_s}


# --- Eq. (E-1.2) ---------------------------------------------------------------------------------


def _goal_q_tilde_table() -> list[Table]:
    order = search(product_order, 11)
    two = {"q_sub_s": [[0.5, 0.25, 0.0, 1.0], [0.125, 0.0, 0.5, 0.25]], "c": [1.0, 0.5]}
    base = {"q_f_s": [0.5, -0.0, 0.25, 0.0], **two, "d": [1.0, 1.0], "downstream": [0, 1]}
    rows: list[Row | Bad] = [
        Row(
            "no_downstream",
            {"downstream": []},
            "R_i empty: Q~^F_i = Q_F (a copy, -0.0 kept)",
        ),
        Row(
            "two_downstream",
            {},
            "R_i = {0, 1}: Q_F + c_0 d_0 Q_0 + c_1 d_1 Q_1; the -0.0 of Q_F plus +0.0 gives +0.0",
        ),
        Row(
            "arithmetic_order",
            {
                "q_f_s": order["q"],
                "q_sub_s": order["q_sub"],
                "c": order["c"],
                "d": order["d"],
                "downstream": [2, 0, 1],
            },
            "the products c_j d_j first, the sum in ascending j (R_i given unsorted); another "
            "order differs in the last bit",
            interpretations=("I-14",),
        ),
        Row(
            "c_zero",
            {"c": [0.0, 0.0], "downstream": [1]},
            "c_1 = 0: 0 * Q_1 added, so Q_F's -0.0 becomes +0.0",
        ),
        Row(
            "no_subgoals",
            {"q_sub_s": [], "c": [], "d": [], "downstream": []},
            "n = 0: Q~^F = Q_F",
        ),
    ]
    errors: list[Row | Bad] = [
        Bad("length_mismatch", "q_f_s", [0.5, 0.0, 0.25], ARRAY, "Q_F has 3 actions, Q_j 4"),
        Bad("q_f_nan", "q_f_s", [0.5, NAN, 0.0, 0.0], ARRAY, "NaN in Q_F"),
        Bad("c_negative", "c", [1.0, -0.5], PARAMETER, "c_j < 0"),
        Bad("downstream_out_of_range", "downstream", [2], ARRAY, "index outside 0..n-1"),
    ]
    return [Table("goal_q_tilde", base, rows + errors)]


# --- Eqs. (E-1.3) and (E-1.4) --------------------------------------------------------------------


def _precondition_tables() -> list[Table]:
    informed = "informed_preconditions_hold"
    moved = "moved_preconditions_hold"
    pos = [0.0, 0.3, 0.0, 0.0]
    informed_rows = [
        Row("both_positive", {"q_f_tilde_i": [0.0, 0.0, 0.2, 0.0]}, "a positive entry in each"),
        Row("q_f_tilde_zero", {"q_f_tilde_i": [0.0] * 4}, "Q~^F_i = 0: fails"),
        Row(
            "q_f_tilde_negative_zero",
            {"q_f_tilde_i": [-0.0, -0.0, 0.0, -0.0]},
            "-0.0 is not positive: fails",
        ),
        Row(
            "q_i_not_positive",
            {"q_i": [0.0, -0.1, 0.0, -0.0], "q_f_tilde_i": [0.5, 0.1, 0.0, 0.0]},
            "Q_i <= 0: fails",
        ),
        Row(
            "one_positive_among_negatives",
            {"q_f_tilde_i": [-1.0, -2.0, 5e-324, -3.0]},
            "the smallest subnormal is positive: holds",
        ),
    ]
    moved_rows = [
        Row(
            "negative_q_tilde",
            {"q_tilde_i": NEGATIVE_Q},
            "Q~_i < 0 everywhere (a step cost): (9) fails, (E-1.4) holds",
        ),
        Row("positive_q_tilde", {"q_tilde_i": [0.2, 0.0, 0.0, 0.0]}, "Q~_i > 0 somewhere: holds"),
        Row("zero_q_tilde", {"q_tilde_i": [0.0] * 4}, "Q~_i = 0, the initial value: fails"),
        Row(
            "negative_zero_q_tilde",
            {"q_tilde_i": [-0.0, 0.0, -0.0, -0.0]},
            "-0.0 == 0: Q~_i has not left 0, fails",
        ),
        Row(
            "q_i_negative",
            {"q_i": [-0.1, 0.0, 0.0, 0.0], "q_tilde_i": [0.3, 0.1, 0.0, 0.0]},
            "Q_i non-zero but not positive: fails (only Q~_i is relative to 0)",
            MOVED_Q_I,
        ),
        Row(
            "q_i_zero",
            {"q_i": [0.0] * 4, "q_tilde_i": NEGATIVE_Q},
            "Q_i = 0: fails",
        ),
        Row(
            "tiny_negative",
            {"q_tilde_i": [0.0, -5e-324, 0.0, 0.0]},
            "-5e-324 != 0: holds",
        ),
    ]
    pair_errors = [
        Bad("length_mismatch", "q_i", [0.1, 0.2, 0.3], ARRAY, "widths differ"),
        Bad("q_i_nan", "q_i", [0.1, NAN, 0.0, 0.0], ARRAY, "NaN"),
        Bad("empty", "q_i", [], ARRAY, "no actions"),
    ]
    informed_errors = [*pair_errors, Bad("inf", "q_f_tilde_i", [INF, 0.0, 0.0, 0.0], ARRAY, "inf")]
    moved_errors = [*pair_errors, Bad("inf", "q_tilde_i", [-INF, 0.0, 0.0, 0.0], ARRAY, "-inf")]
    return [
        Table(informed, {"q_i": pos, "q_f_tilde_i": [0.1, 0.0, 0.0, 0.0]}, informed_rows),
        Table(informed, {"q_i": pos, "q_f_tilde_i": [0.1, 0.0, 0.0, 0.0]}, informed_errors),
        Table(moved, {"q_i": pos, "q_tilde_i": [0.1, 0.0, 0.0, 0.0]}, moved_rows),
        Table(moved, {"q_i": pos, "q_tilde_i": [0.1, 0.0, 0.0, 0.0]}, moved_errors),
    ]


# --- one control step under each judgement -------------------------------------------------------


def _control_rows() -> list[Row]:
    """The judgements on constructed states where they disagree."""
    return _control_rows_where_they_disagree() + _control_rows_on_the_edges()


def _control_rows_where_they_disagree() -> list[Row]:
    """Q negative and Q, Q_F ordering the actions differently: the judgements part."""
    harm = [HARMFUL]
    return [
        Row(
            "paper_q_negative",
            judged("paper", None, NEGATIVE_Q, harm),
            "paper: Q <= 0, so Q~_0 = Q <= 0 and (9) fails: nothing changes",
            PRECONDITIONS,
        ),
        Row(
            "goal_q_negative",
            judged("goal", Q_F_FIRST, NEGATIVE_Q, harm),
            "E-1: Q <= 0 but Q_F > 0: (9) holds on Q~^F_0 = Q_F, a~*_0 = 0, A_0 = {1}: harmful, "
            "d° on Q_F (the paper does not judge here)",
            GOAL_ONLY + D_CIRC_ON_Q,
            GOAL_INTERPRETATIONS,
        ),
        Row(
            "informed_q_negative",
            judged("informed", Q_F_FIRST, NEGATIVE_Q, harm),
            "E-1-informed: (9) on Q_F holds, the verdict on Q~_0 = Q: a~*_0 = 1 = the greedy "
            "action of Q_0, redundant",
        ),
        Row(
            "moved_q_negative",
            judged("moved", None, NEGATIVE_Q, harm),
            "E-1-moved: Q~_0 = Q != 0, so judged on Q: redundant",
        ),
        Row(
            "paper_orders_differ",
            judged("paper", None, Q, harm),
            "paper: Q prefers action 0, Q_0 action 1: harmful",
        ),
        Row(
            "goal_orders_differ",
            judged("goal", Q_F_SECOND, Q, harm),
            "E-1: Q_F prefers action 1 like Q_0 (Q prefers 0): A_0 empty, redundant, "
            "c[0] := beta c[0] (the paper: harmful)",
            GOAL_ONLY,
            GOAL_INTERPRETATIONS,
        ),
        Row(
            "informed_orders_differ",
            judged("informed", Q_F_SECOND, Q, harm),
            "E-1-informed: the verdict on Q: harmful",
        ),
        Row(
            "goal_d_circ_on_q_f",
            judged("goal", Q_F_SCALE, Q, harm),
            "E-1: harmful as in the paper, but d° = 0.6 of Q_F, not 0.4 of Q",
            D_CIRC_ON_Q,
            GOAL_INTERPRETATIONS,
        ),
    ]


def _control_rows_on_the_edges() -> list[Row]:
    """Q_F = 0, the all-zero start, a chain, E-1-moved's edges and update_d false."""
    harm = [HARMFUL]
    return [
        Row(
            "goal_q_f_zero",
            judged("goal", [0.0] * 4, Q, [REDUNDANT]),
            "E-1: Q > 0 but Q_F = 0 (the goal's reward has not reached s): no verdict, where "
            "the paper finds key1 redundant",
            interpretations=GOAL_INTERPRETATIONS,
        ),
        Row(
            "informed_q_f_zero",
            judged("informed", [0.0] * 4, Q, [REDUNDANT]),
            "E-1-informed: Q_F = 0, (E-1.3) fails",
        ),
        Row(
            "goal_initial_zeros",
            judged("goal", [0.0] * 4, [0.0] * 4, [[0.0] * 4, [0.0] * 4], "key1 -> key2 -> F"),
            "the all-zero start: no verdict for either subgoal",
        ),
        Row(
            "goal_chain",
            judged(
                "goal",
                [0.2, 0.4, 0.0, 0.1],
                [-1.0, -1.0, -1.0, -1.0],
                [HARMFUL, REDUNDANT],
                "key1 -> key2 -> F",
                beta=0.5,
            ),
            "key1 -> key2 -> F: key2 first, on Q~^F_1 = Q_F; key1 on Q_F + c_1 d_1 Q_1 with "
            "c_1 as already halved",
            GOAL_ONLY + D_CIRC_ON_Q,
            ("I-6", *GOAL_INTERPRETATIONS),
        ),
        Row(
            "moved_q_i_negative",
            judged("moved", None, NEGATIVE_Q, [[-0.1, -0.0, 0.0, 0.0]]),
            "E-1-moved: Q_0 <= 0 (non-zero): (E-1.4) fails, nothing changes",
            MOVED_Q_I,
        ),
        Row(
            "moved_q_tilde_zero",
            judged("moved", None, [0.0, -0.0, 0.0, 0.0], [HARMFUL]),
            "E-1-moved: Q~_0 = Q = 0 (-0.0 included): not judged",
        ),
        Row(
            "goal_c_only",
            judged("goal", Q_F_FIRST, NEGATIVE_Q, harm, update_d=False),
            "E-1, update_d false: harmful recorded with its d° (of Q_F), d kept",
            GOAL_ONLY + D_CIRC_ON_Q,
        ),
    ]


CONTROL_ERRORS: tuple[Bad, ...] = (
    Bad("goal_without_q_f", "q_f_s", None, PARAMETER, "judgement goal, q_f_s null"),
    Bad(
        "informed_without_q_f",
        "q_f_s",
        None,
        PARAMETER,
        "judgement informed, q_f_s null",
        {"judgement": "informed"},
    ),
    Bad("paper_with_q_f", "judgement", "paper", PARAMETER, "q_f_s given, judgement paper"),
    Bad("moved_with_q_f", "judgement", "moved", PARAMETER, "q_f_s given, judgement moved"),
    Bad("unknown_judgement", "judgement", "E-1", PARAMETER, "an unknown judgement"),
    Bad("judgement_null", "judgement", None, PARAMETER, "judgement null (absent is paper)"),
    Bad("q_f_length", "q_f_s", [0.5, 0.1, 0.0], ARRAY, "Q_F has 3 actions, Q 4"),
    Bad("q_f_nan", "q_f_s", [0.5, NAN, 0.0, 0.0], ARRAY, "NaN in Q_F"),
    Bad("q_f_2d", "q_f_s", [[0.5, 0.1, 0.0, 0.0]], ARRAY, "Q_F not 1-d"),
)
"""Invalid steps, each one field away from the E-1 step on Q <= 0."""


# --- whole trials ------------------------------------------------------------------------------


def _trial_rows() -> list[Row]:
    """Trials under each extension on small maps (final tables) and on a built-in world.

    With the paper's parameters the short trials judge as the paper does (P-59: E-1 judges
    wherever the paper does); with temperature 1 and alpha 0.5 the agent bumps often, Q and
    Q_F part, and E-1's c and d differ from the paper's and from E-1-informed's.
    """
    return _trial_rows_with_bumps() + _trial_rows_elsewhere()


def _trial_rows_with_bumps() -> list[Row]:
    """E-1 and its candidates on WRONG_FIRST with bumps, and truncated."""
    e1 = ["E-1"]
    bumps: dict[str, Any] = {"temperature": 1.0, "alpha": 0.5}
    wrong_first: dict[str, Any] = {"episodes": 40, "seed": 0, "tables": True, **bumps}
    return [
        Row(
            "e1_bumps",
            trial_input(WRONG_FIRST, "key2 -> key1 -> F", extensions=e1, **wrong_first),
            "E-1, a wrong subgoal upstream of the correct one, temperature 1, alpha 0.5: c and "
            "d differ from the paper's and from E-1-informed's; final Q, Q_i and Q_F",
            GOAL_ONLY + D_CIRC_ON_Q,
            TRIAL_INTERPRETATIONS,
        ),
        Row(
            "informed_bumps",
            trial_input(
                WRONG_FIRST, "key2 -> key1 -> F", extensions=["E-1-informed"], **wrong_first
            ),
            "E-1-informed (rejected), as e1_bumps: (9) on Q~^F_i, the verdicts on Q~_i",
        ),
        Row(
            "moved_bumps",
            trial_input(WRONG_FIRST, "key2 -> key1 -> F", extensions=["E-1-moved"], **wrong_first),
            "E-1-moved (rejected), as e1_bumps: (9) relative to 0; no Q_F, no q_f in the output",
        ),
        Row(
            "e1_truncated",
            trial_input(
                WRONG_FIRST,
                "key2 -> key1 -> F",
                extensions=e1,
                **{**wrong_first, "max_steps": 4, "seed": 1},
            ),
            "E-1, 4-step episodes: no r_F on truncation, and Q_F bootstrapped there (I-13)",
            GOAL_ONLY + D_CIRC_ON_Q + ON_TRUNCATION,
            ("I-13", *TRIAL_INTERPRETATIONS),
        ),
    ]


def _trial_rows_elsewhere() -> list[Row]:
    """E-1 on other maps, with the control off, without subgoals and on gw2."""
    e1 = ["E-1"]
    bumps: dict[str, Any] = {"temperature": 1.0, "alpha": 0.5}
    return [
        Row(
            "e1_series_wrong_order",
            trial_input(
                SERIES, "key2 -> key1 -> F", episodes=40, seed=11, tables=True, extensions=e1
            ),
            "E-1 with the paper's parameters, the series in the wrong order: c and d as the "
            "paper's here; final Q, Q_i and Q_F",
            interpretations=TRIAL_INTERPRETATIONS,
        ),
        Row(
            "e1_key_door",
            trial_input(KEY_DOOR, "key1 -> F", episodes=40, seed=12, tables=True, extensions=e1),
            "E-1, a correct subgoal; final Q, Q_i and Q_F",
            interpretations=TRIAL_INTERPRETATIONS,
        ),
        Row(
            "e1_control_off",
            trial_input(
                SERIES,
                "key2 -> key1 -> F",
                episodes=20,
                seed=13,
                tables=True,
                control="off",
                extensions=e1,
            ),
            "E-1, control off: Q_F is learnt all the same, c = d = 1",
            interpretations=("E-I1",),
        ),
        Row(
            "e1_no_subgoals",
            trial_input(KEY_DOOR, "none", episodes=10, seed=14, tables=True, extensions=e1),
            "E-1 without subgoals: Q_F is learnt beside Q; the first episodes are truncated "
            "(200 steps): no r_F there, Q_F bootstrapped",
            ON_TRUNCATION,
            ("I-13", "E-I1"),
        ),
        Row(
            "e1_gw2_correct_wrong",
            trial_input(
                builtin_lines("gw2"),
                "key1 -> key2 -> F",
                episodes=60,
                seed=0,
                tables=True,
                extensions=e1,
                **bumps,
            ),
            "E-1 on gw2, the correct then the wrong subgoal in series, temperature 1, alpha 0.5, "
            "60 episodes: c and d differ from the paper's; final tables",
            GOAL_ONLY + D_CIRC_ON_Q,
            TRIAL_INTERPRETATIONS,
        ),
    ]


TRIAL_ERRORS: tuple[Bad, ...] = (
    Bad("unknown_extension", "extensions", ["E-2"], PARAMETER, "an unknown extension"),
    Bad("two_extensions", "extensions", ["E-1", "E-1-moved"], PARAMETER, "two E-1 variants"),
    Bad("extensions_not_a_list", "extensions", "E-1", PARAMETER, "a name, not a list"),
    Bad("extensions_repeated", "extensions", ["E-1", "E-1"], PARAMETER, "E-1 named twice"),
    Bad("extensions_null", "extensions", None, PARAMETER, "extensions null (absent is [])"),
    Bad("verdicts_null", "verdicts", None, PARAMETER, "verdicts null (a bool; absent is false)"),
)
"""Invalid extensions of a 3-episode trial on SERIES with key1 -> key2 -> F."""


def e1_cases(suite: str) -> list[Case]:
    """Every case of E-1, in a stable order; its control steps and trials moved into ``suite``."""
    control_base = judged("goal", Q_F_FIRST, NEGATIVE_Q, [HARMFUL])
    trial_base = trial_input(SERIES, "key1 -> key2 -> F", episodes=3, extensions=["E-1"])
    controls = build(
        [
            Table("control_step", {}, _control_rows()),
            Table("control_step", control_base, CONTROL_ERRORS),
        ]
    )
    trials = build([Table("trial", {}, _trial_rows()), Table("trial", trial_base, TRIAL_ERRORS)])
    return (
        build(_goal_q_tilde_table() + _precondition_tables())
        + moved_into(suite, controls, CONTROL_SPEC, CONTROL_EQUATIONS)
        + moved_into(suite, trials, TRIAL_SPEC, TRIAL_EQUATIONS)
    )
