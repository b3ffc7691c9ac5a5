"""The rng suite: splitmix64 outputs and uniforms, softmax draws, epsilon-greedy draws."""

from __future__ import annotations

import math

from subgoal_rl.conformance.cases.model import Case
from subgoal_rl.conformance.cases.table import Row, Table, build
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
    return Table("splitmix64", {}, rows)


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
    return build([_splitmix64(), _softmax_draw(), _epsilon_greedy_draw()])
