"""The dynamics suite: small maps with their full transition tables; invalid maps."""

from __future__ import annotations

from subgoal_rl.conformance.cases.maps import (
    CORRIDOR,
    KEY_DOOR,
    NO_BORDER,
    PICKUP,
    SERIES,
    TWO_KEYS,
    builtin_lines,
)
from subgoal_rl.conformance.cases.model import Case
from subgoal_rl.conformance.cases.table import MAP, SPACE_ROW, Bad, Row, Table, build

BIG = 1 << 22
"""A ``max_states`` no valid map of the suite reaches."""


def _maps() -> list[Row]:
    """Valid maps: doors, '!door' lines, no border, keys in series, a built-in world."""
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
        )
    ] + [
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
