"""The small maps of the dynamics, protocol and trials suites, and the built-in worlds' lines."""

from __future__ import annotations

from subgoal_rl.worlds.maps import load_map

CORRIDOR = ["#####", "#S.G#", "#####"]
KEY_DOOR = ["#######", "#S.1#G#", "#...A.#", "#######"]
TWO_KEYS = [
    "; door B opens with key 1 or key 2; door A (default) with key 1",
    "!door B 1 2",
    "#######",
    "#S2.#G#",
    "#.1.B.#",
    "#..A..#",
    "#######",
]
NO_BORDER = ["S.1", "..A", "..G"]
SERIES = ["#########", "#S.1.2.G#", "#########"]
SERIES_DOORS = ["#########", "#S1.A2BG#", "#########"]
PICKUP = ["######", "#S12G#", "######"]
WRONG_FIRST = ["#######", "#2....#", "#.S.1G#", "#######"]
COST = ["; a step cost of 0.01 on every transition", "!cost 0.01", *CORRIDOR]
"""The corridor with a step cost: -1.01 a bump, -0.01 a move, 0.99 into the goal."""
SERIES_COST = [SERIES[0], "!cost 0.25", *SERIES[1:]]
"""Two keys in series with a step cost of 0.25 (exact in binary64), its line between rows."""


def builtin_lines(name: str) -> list[str]:
    """The lines of the built-in map ``name``."""
    return load_map(name).text.splitlines()
