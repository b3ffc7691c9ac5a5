"""The rng suite: splitmix64 outputs and uniforms, softmax draws, epsilon-greedy draws."""

from __future__ import annotations

import math

from subgoal_rl.conformance.cases.catalogue import Case
from subgoal_rl.conformance.cases.table import (
    ARRAY,
    CODEC,
    INF,
    NAN,
    NAN_U,
    PARAMETER,
    PLAIN_SEED,
    SEED_FORM,
    UNCHECKED,
    Bad,
    Row,
    Table,
    build,
)
from subgoal_rl.conformance.codec import U64


def explore_edge() -> float:
    """The largest u < 0.1: u / 0.1 * 4 rounds to just below 4, so a = 3.

    In round-to-nearest u / epsilon * A never reaches A for u < epsilon; the clamp
    min(A - 1, ...) of I-15 is a guard that no vector can trigger.
    """
    return math.nextafter(0.1, 0.0)


def _splitmix64() -> Table:
    """Seeds on the edges of 64 bits, and a long stream."""
    rows = [
        Row(name, {"seed": U64(seed), "count": count}, text)
        for name, seed, count, text in (
            ("seed_0", 0, 8, "the first outputs for seed 0"),
            ("seed_7", 7, 64, "64 outputs for seed 7"),
            ("seed_large", 2**40 + 12345, 8, "a seed above 2^32"),
            ("seed_max", 2**64 - 1, 8, "seed 2^64 - 1: the state wraps"),
            ("seed_gamma", 0x9E3779B97F4A7C15, 4, "seed = the increment"),
            ("count_zero", 3, 0, "no outputs: the state is the seed"),
        )
    ]
    rows.append(
        Row(
            "seed_plain_int",
            {"seed": 7, "count": 4},
            "a seed below 2^53 may be a plain JSON integer: the same stream as {'u64': '7'}",
            SEED_FORM,
        )
    )
    rows.append(
        Row(
            "seed_plain_largest",
            {"seed": 2**53 - 1, "count": 2},
            "the largest plain seed, 2^53 - 1 (JavaScript's Number.MAX_SAFE_INTEGER)",
            SEED_FORM,
        )
    )
    return Table("splitmix64", {}, rows)


SEED_RANGE: tuple[tuple[str, int, str, tuple[str, ...]], ...] = (
    ("seed_plain_2_53", 2**53, "a plain seed of 2^53 (the u64 tag carries it)", PLAIN_SEED),
    (
        "seed_plain_above_2_53",
        2**53 + 1,
        "a plain seed of 2^53 + 1 (a binary64 JSON parser reads 2^53)",
        PLAIN_SEED,
    ),
    ("seed_plain_2_64_minus_1", 2**64 - 1, "a plain seed of 2^64 - 1", PLAIN_SEED),
    ("seed_plain_2_64", 2**64, "a plain seed of 2^64", ()),
)
"""Plain-integer seeds at and above 2^53 (name, seed, what, catches): ParameterError, stored as
given since the encoding itself carries no such integer."""


SPLITMIX64_ERRORS: tuple[Bad, ...] = (
    Bad("negative_seed", "seed", -1, PARAMETER, "a negative plain seed"),
    *(
        Bad(name, "seed", value, PARAMETER, what, raw=True, catches=catches)
        for name, value, what, catches in SEED_RANGE
    ),
    Bad(
        "seed_u64_2_64",
        "seed",
        {"u64": str(2**64)},
        CODEC,
        "a u64 tag of 2^64 breaks the encoding (a u64 is below 2^64)",
    ),
    Bad("float_seed", "seed", 1.5, PARAMETER, "a float seed"),
    Bad("integral_float_seed", "seed", 7.0, PARAMETER, "a seed given as the float 7.0"),
    Bad("string_seed", "seed", "7", PARAMETER, "a seed that is a string, not {'u64': ...}"),
    Bad("negative_count", "count", -1, PARAMETER, "count < 0"),
    Bad("bool_count", "count", True, PARAMETER, "a bool count"),
    Bad("integral_float_count", "count", 4.0, PARAMETER, "a count given as the float 4.0"),
)
"""Invalid splitmix64 requests over seed 7, count 4."""


SOFTMAX_ERRORS: tuple[Bad, ...] = (
    Bad("temperature_zero", "temperature", 0.0, PARAMETER, "T = 0"),
    Bad("temperature_negative", "temperature", -1.0, PARAMETER, "T < 0", catches=UNCHECKED),
    Bad("temperature_inf", "temperature", INF, PARAMETER, "T = inf", catches=UNCHECKED),
    Bad("u_one", "u", 1.0, PARAMETER, "u = 1 is not in [0, 1)", catches=UNCHECKED),
    Bad("u_negative", "u", -0.25, PARAMETER, "u < 0", catches=UNCHECKED),
    Bad("u_nan", "u", NAN, PARAMETER, "u = nan", catches=UNCHECKED + NAN_U),
    Bad("values_empty", "values", [], ARRAY, "no action"),
    Bad("values_nan", "values", [0.0, NAN, 0.0, 0.0], ARRAY, "a NaN value", catches=UNCHECKED),
    Bad("values_inf", "values", [0.0, INF, 0.0, 0.0], ARRAY, "an infinite value"),
)
"""Invalid softmax draws over flat values, T = 0.1, u = 0.5 (N-7)."""


EPSILON_ERRORS: tuple[Bad, ...] = (
    Bad("epsilon_above_one", "epsilon", 1.5, PARAMETER, "epsilon = 1.5 > 1", catches=UNCHECKED),
    Bad("epsilon_negative", "epsilon", -0.1, PARAMETER, "epsilon < 0", catches=UNCHECKED),
    Bad("epsilon_nan", "epsilon", NAN, PARAMETER, "epsilon = nan", catches=UNCHECKED),
    Bad("u_one", "u", 1.0, PARAMETER, "u = 1 is not in [0, 1)", catches=UNCHECKED),
    Bad("u_negative", "u", -0.5, PARAMETER, "u < 0", catches=UNCHECKED),
    Bad("u_nan", "u", NAN, PARAMETER, "u = nan", catches=UNCHECKED + NAN_U),
    Bad("values_empty", "values", [], ARRAY, "no action"),
    Bad("values_nan", "values", [0.0, NAN], ARRAY, "a NaN value", catches=UNCHECKED),
)
"""Invalid epsilon-greedy draws over values [0.1, 0.4, 0.4, 0.2], epsilon 0.1, u 0.5 (N-7)."""


def _softmax_draw() -> Table:
    """Flat and unequal weights, u on the boundaries, extreme values and temperatures."""
    spread = {"values": [0.1, 0.35, 0.3, -0.2]}
    rows = (
        Row("flat_u_zero", {}, "u = 0: action 0"),
        Row("flat_boundary", {"u": 0.25}, "u * tot = w_0 exactly: strict <, so action 1"),
        Row(
            "flat_below_boundary",
            {"u": math.nextafter(0.25, 0.0)},
            "just below the boundary: action 0",
        ),
        Row("flat_u_max", {"u": 1.0 - 2.0**-53}, "the largest uniform: the last action"),
        Row("spread_low", {**spread, "u": 0.05}, "unequal weights, small u"),
        Row("spread_mid", {**spread, "u": 0.5}, "unequal weights, u = 0.5"),
        Row("spread_high", {**spread, "u": 0.97}, "unequal weights, large u"),
        Row(
            "max_subtraction",
            {"values": [1000.0, 999.0, 998.0, 1000.0], "temperature": 1.0, "u": 0.6},
            "exp(1000) overflows without subtracting the max",
        ),
        Row(
            "tiny_weights",
            {"values": [0.0, -80.0, -75.0, -200.0], "u": 0.999999999},
            "weights underflow to 0: never drawn",
        ),
        Row(
            "cold",
            {"values": [0.3, 0.31, 0.29, 0.0], "temperature": 0.001, "u": 0.9},
            "T = 0.001: nearly greedy",
        ),
        Row(
            "hot",
            {"values": [0.3, 0.31, 0.29, 0.0], "temperature": 100.0, "u": 0.74},
            "T = 100: nearly uniform",
        ),
        Row("one_action", {"values": [0.5], "u": 0.7}, "a single action"),
    )
    return Table(
        "softmax_draw", {"values": [0.0, 0.0, 0.0, 0.0], "temperature": 0.1, "u": 0.0}, rows
    )


def _epsilon_greedy_draw() -> Table:
    """Exploring below epsilon, greedy from epsilon on, epsilon 0 and 1."""
    rows = (
        Row("explore", {"u": 0.05}, "u < epsilon: a = floor(u / epsilon * A) = 2"),
        Row("explore_edge", {"u": explore_edge()}, "the largest u < epsilon"),
        Row(
            "explore_low_epsilon",
            {"epsilon": 0.01, "u": 0.00999},
            "u just below a small epsilon: the last action",
        ),
        Row("greedy_at_epsilon", {"u": 0.1}, "u = epsilon: greedy"),
        Row("greedy_tie", {"u": 0.5}, "greedy with a tie: the lowest index"),
        Row("epsilon_zero", {"epsilon": 0.0, "u": 0.0}, "epsilon = 0: always greedy"),
        Row("epsilon_one", {"epsilon": 1.0, "u": 0.999}, "epsilon = 1: always explores"),
    )
    return Table("epsilon_greedy_draw", {"values": [0.1, 0.4, 0.4, 0.2], "epsilon": 0.1}, rows)


def rng_cases() -> list[Case]:
    """splitmix64 outputs and uniforms, softmax draws, epsilon-greedy draws."""
    return build(
        [
            _splitmix64(),
            Table("splitmix64", {"seed": 7, "count": 4}, SPLITMIX64_ERRORS),
            _softmax_draw(),
            Table(
                "softmax_draw",
                {"values": [0.0, 0.0, 0.0, 0.0], "temperature": 0.1, "u": 0.5},
                SOFTMAX_ERRORS,
            ),
            _epsilon_greedy_draw(),
            Table(
                "epsilon_greedy_draw",
                {"values": [0.1, 0.4, 0.4, 0.2], "epsilon": 0.1, "u": 0.5},
                EPSILON_ERRORS,
            ),
        ]
    )
