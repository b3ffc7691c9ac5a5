"""The extensions suite, E-3: the harm share (E-3.1) and the verdict counts of a trial
(``spec/extensions.md``)."""

from __future__ import annotations

from typing import Any

from subgoal_rl.conformance.cases.catalogue import Case, moved_into
from subgoal_rl.conformance.cases.maps import KEY_DOOR, SERIES, WRONG_FIRST, builtin_lines
from subgoal_rl.conformance.cases.table import (
    PARAMETER,
    Bad,
    Row,
    Table,
    build,
)
from subgoal_rl.conformance.cases.trials import trial_input
from subgoal_rl.conformance.codec import U64

UNJUDGED_ZERO = ("share-unjudged-zero",)
COUNT_UNJUDGED = ("verdicts-count-unjudged",)
VERDICT_SPEC = (
    "extensions#eq-e-31",
    "extensions#e-3-the-harm-share-the-judgement-averaged-over-the-trial",
)
VERDICT_EQUATIONS = ("(E-3.1)", "(9)", "(10)", "(12)", "Fig. 3")


def _harm_share_rows() -> list[Row | Bad]:
    """Eq. (E-3.1) on its edges: never judged, all or none harmful, a rounded quotient."""
    return [
        Row("never_judged", {"redundant": 0, "harmful": 0}, "R + H = 0: null", UNJUDGED_ZERO),
        Row("quarter", {"redundant": 3, "harmful": 1}, "one harmful verdict in four: 0.25"),
        Row("all_harmful", {"redundant": 0, "harmful": 5}, "R = 0: 1.0"),
        Row("none_harmful", {"redundant": 7, "harmful": 0}, "H = 0: 0.0"),
        Row(
            "two_thirds",
            {"redundant": 1, "harmful": 2},
            "2 / 3, one rounding: 0x1.5555555555555p-1",
        ),
        Row(
            "counts_at_2_53",
            {"redundant": 2**53 - 3, "harmful": 3},
            "R + H = 2^53, exact in binary64: 3 / 2^53",
        ),
        Row(
            "sum_above_2_53",
            {"redundant": 2**53 - 1, "harmful": 2},
            "R + H = 2^53 + 1 rounds to 2^53 (one rounding, to even): 2 / 2^53 = 2^-52, "
            "not the quotient of the exact sum",
        ),
        Bad("negative", "harmful", -1, PARAMETER, "a negative count"),
        Bad("text_count", "redundant", "3", PARAMETER, "a count given as text"),
        Bad("bool_count", "harmful", True, PARAMETER, "a bool"),
        Bad("null_count", "redundant", None, PARAMETER, "a missing count"),
        Bad("integral_float_count", "redundant", 3.0, PARAMETER, "a count given as 3.0"),
        Bad("u64_tag_count", "harmful", U64(1), PARAMETER, "a count given as a u64 tag"),
        Bad("count_2_53", "redundant", 2**53, PARAMETER, "a count of 2^53, not below it"),
    ]


def _verdict_trial_rows() -> list[Row]:
    """Trials whose output carries the verdict counts of E-3 (``verdicts: true``)."""
    bumps: dict[str, Any] = {"temperature": 1.0, "alpha": 0.5}
    return [
        Row(
            "verdicts_gw2_wrong_first",
            trial_input(
                builtin_lines("gw2"), "key2 -> key1 -> F", episodes=60, seed=0, verdicts=True
            ),
            "gw2, the wrong key upstream of the correct one, 60 episodes: R_i and H_i of both",
            COUNT_UNJUDGED,
        ),
        Row(
            "verdicts_e1_bumps",
            trial_input(
                WRONG_FIRST,
                "key2 -> key1 -> F",
                episodes=40,
                seed=0,
                extensions=["E-1"],
                verdicts=True,
                **bumps,
            ),
            "E-1, temperature 1, alpha 0.5: the verdicts of the goal's judgement counted",
            COUNT_UNJUDGED,
        ),
        Row(
            "verdicts_d_only",
            trial_input(
                SERIES, "key2 -> key1 -> F", episodes=40, seed=11, control="d-only", verdicts=True
            ),
            "control d-only: the redundant verdicts are counted although c is not updated",
            COUNT_UNJUDGED,
        ),
        Row(
            "verdicts_control_off",
            trial_input(
                SERIES, "key2 -> key1 -> F", episodes=10, seed=13, control="off", verdicts=True
            ),
            "control off: no control step, every count 0",
        ),
        Row(
            "verdicts_no_subgoals",
            trial_input(KEY_DOOR, "none", episodes=5, seed=14, verdicts=True),
            "no subgoals: an empty list of counts",
        ),
        Row(
            "verdicts_slip",
            trial_input(
                WRONG_FIRST, "key2 -> key1 -> F", episodes=40, seed=3, slip=0.2, verdicts=True
            ),
            "slip 0.2: the counts of a stochastic trial",
            COUNT_UNJUDGED,
        ),
    ]


def e3_cases(suite: str) -> list[Case]:
    """Every case of E-3, in a stable order; its trials moved into ``suite``."""
    return build(
        [Table("harm_share", {"redundant": 1, "harmful": 1}, _harm_share_rows())]
    ) + moved_into(
        suite, build([Table("trial", {}, _verdict_trial_rows())]), VERDICT_SPEC, VERDICT_EQUATIONS
    )
