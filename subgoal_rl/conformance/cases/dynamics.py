"""The dynamics suite: small maps with their full transition tables; invalid maps."""

from __future__ import annotations

from subgoal_rl.conformance.cases.catalogue import Case
from subgoal_rl.conformance.cases.maps import (
    CORRIDOR,
    COST,
    KEY_DOOR,
    NO_BORDER,
    PICKUP,
    SERIES,
    SERIES_COST,
    TWO_KEYS,
    builtin_lines,
)
from subgoal_rl.conformance.cases.table import (
    COST_BUMPS,
    MAP,
    SPACE_ROW,
    Bad,
    Row,
    Table,
    build,
)

BIG = 1 << 22
"""A ``max_states`` no valid map of the suite reaches."""


def _maps() -> list[Row]:
    """Valid maps: doors, '!door' lines, no border, keys in series, built-in worlds, costs."""
    return [
        Row(name, {"map": lines}, text)
        for name, lines, text in (
            ("corridor", CORRIDOR, "no keys: walls -1, the goal +1 and terminal"),
            ("key_door", KEY_DOOR, "a door opened by key 1; the agent stands in the open door"),
            ("two_keys", TWO_KEYS, "a '!door' line, comments, keys picked in either order"),
            ("no_border", NO_BORDER, "cells outside the map are walls"),
            ("keys_in_series", SERIES, "two keys on the way: picked once each, kept"),
            ("adjacent_keys", PICKUP, "keys side by side: each picked on entering its cell"),
            ("gw2", builtin_lines("gw2"), "the built-in world gw2"),
            (
                "step_cost_zero",
                ["!cost 0.000", *CORRIDOR],
                "'!cost 0.000': a cost of 0, the tables of the corridor without a '!cost' line",
            ),
        )
    ] + [
        *(
            Row(name, {"map": lines}, text, COST_BUMPS)
            for name, lines, text in (
                (
                    "step_cost_keys",
                    SERIES_COST,
                    "'!cost 0.25' between grid rows: -1.25 a bump, -0.25 a move or pickup, 0.75 "
                    "into the goal; next states, pickups and the optimal length unchanged",
                ),
                (
                    "step_cost_halfway",
                    ["!cost 2.0000000000000002220446049250313080847263336181640625", *CORRIDOR],
                    "a cost of 55 significant digits exactly halfway between 2 and the next "
                    "binary64: read correctly rounded, ties to even, it is 2.0 (not 2 + 2^-51)",
                ),
                (
                    "step_cost_nearest",
                    [
                        "!cost 0.1000000000000000124900090270330110797658562660217285156251",
                        *CORRIDOR,
                    ],
                    "a cost 10^-58 above halfway between 0.1 and the binary64 above it: correctly "
                    "rounded it is that binary64, 0.10000000000000002 (rounding past 20 "
                    "significant digits, as ECMAScript allows, gives 0.1)",
                ),
                (
                    "step_cost_gw2",
                    builtin_lines("gw2-cost"),
                    "the built-in world gw2-cost: gw2 with '!cost 0.01'",
                ),
            )
        ),
        Row(
            "step_cost",
            {"map": COST},
            "'!cost 0.01': every reward less 0.01 in binary64: -1.01 a bump, -0.01 a move, "
            "0.99 into the goal",
            COST_BUMPS,
        ),
        Row(
            "blank_lines_of_spaces_and_tabs",
            {"map": ["   ", "#####", "#S.G#", " \t ", "\t", "#####", "  "]},
            "lines of only spaces and tabs are blank, even between grid rows (skipped)",
            SPACE_ROW,
        ),
    ]


ERRORS: tuple[Bad, ...] = (
    Bad("empty", "map", ["; only a comment", ""], MAP, "no grid rows"),
    Bad("ragged", "map", ["####", "#SG", "####"], MAP, "ragged rows"),
    Bad("unknown_char", "map", ["#####", "#SxG#", "#####"], MAP, "an unknown character"),
    Bad("two_starts", "map", ["#####", "#SSG#", "#####"], MAP, "two starts"),
    Bad("no_goal", "map", ["####", "#S.#", "####"], MAP, "no goal"),
    Bad("key_twice", "map", ["######", "#S11G#", "######"], MAP, "a key twice"),
    Bad("door_without_key", "map", ["#####", "#SAG#", "#####"], MAP, "no key opens door A"),
    Bad(
        "bad_door_line",
        "map",
        ["!door A x", "######", "#S1AG#", "######"],
        MAP,
        "a malformed '!door' line",
    ),
    Bad(
        "door_line_unused",
        "map",
        ["!door B 1", "######", "#S1.G#", "######"],
        MAP,
        "a '!door' line for a door not on the map",
    ),
    Bad(
        "cost_signed",
        "map",
        ["!cost -0.01", *CORRIDOR],
        MAP,
        "a '!cost' with a sign (a cost is a plain decimal)",
    ),
    Bad("cost_exponent", "map", ["!cost 1e-2", *CORRIDOR], MAP, "a '!cost' with an exponent"),
    Bad("cost_point_first", "map", ["!cost .5", *CORRIDOR], MAP, "a '!cost' of '.5'"),
    Bad("cost_missing", "map", ["!cost", *CORRIDOR], MAP, "a '!cost' line without a cost"),
    Bad("cost_two", "map", ["!cost 0.1 0.2", *CORRIDOR], MAP, "a '!cost' line with two costs"),
    Bad(
        "cost_twice",
        "map",
        ["!cost 0.01", *CORRIDOR, "!cost 0.01"],
        MAP,
        "two '!cost' lines, even of one value",
    ),
    Bad(
        "cost_overflow",
        "map",
        ["!cost 2" + "0" * 308, *CORRIDOR],
        MAP,
        "a cost of 2e308, which rounds to inf in binary64",
    ),
    Bad("unreachable_goal", "map", ["#####", "#S#G#", "#####"], MAP, "the goal is unreachable"),
    Bad(
        "too_many_states",
        "max_states",
        100,
        MAP,
        "4 x 27 = 108 states > max_states 100",
        {"map": SERIES},
    ),
)
"""Invalid maps, and a valid one over ``max_states``."""


def dynamics_cases() -> list[Case]:
    """Small maps with their full transition tables; invalid maps."""
    base = {"map": CORRIDOR, "max_states": BIG}
    return build([Table("dynamics", base, _maps()), Table("dynamics", base, ERRORS)])
