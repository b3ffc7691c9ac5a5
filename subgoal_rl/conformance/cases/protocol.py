"""The protocol suite: the greedy rollout of the measurement protocol on hand-made tables."""

from __future__ import annotations

from typing import Any

from subgoal_rl.conformance.cases.catalogue import Case
from subgoal_rl.conformance.cases.maps import CORRIDOR, SERIES
from subgoal_rl.conformance.cases.table import CAP_200, TIES, Row, Table, build


def q_table(n_states: int, prefer: dict[int, int]) -> list[list[float]]:
    """A Q table of zeros with 1.0 at (s, prefer[s])."""
    return [[1.0 if prefer.get(s) == a else 0.0 for a in range(4)] for s in range(n_states)]


def _corridor() -> Table:
    """Plain tables on CORRIDOR: 5 x 3 cells, no keys; start (1, 1) = state 6, then 7, goal 8."""
    east = q_table(15, {6: 1, 7: 1})
    tie = q_table(15, {7: 1})
    tie[6] = [1.0, 1.0, 0.0, 0.0]
    rows = (
        Row("reaches_goal", {"q": east}, "east twice: length 2"),
        Row(
            "all_zero",
            {"q": q_table(15, {})},
            "ties: north into the wall, a revisit: failed (null)",
        ),
        Row(
            "tie",
            {"q": tie},
            "north and east tie at the start: north (lowest), a wall, failed",
            TIES,
        ),
        Row(
            "loop",
            {"q": q_table(15, {6: 1, 7: 3})},
            "east then west: a state revisited, failed (null)",
        ),
        Row(
            "step_cap",
            {"q": east, "max_steps": 1},
            "the path needs 2 steps, the cap is 1: failed",
        ),
        Row("step_cap_exact", {"q": east, "max_steps": 2}, "the cap equals the path length"),
    )
    plain = {"map": CORRIDOR, "q_sub": [], "c": [], "d": [], "max_steps": 200}
    return Table("greedy_rollout", plain, rows)


def _series() -> Table:
    """Composite values on SERIES: 9 x 3 cells, keys 1 (x=3) and 2 (x=5), start 10, goal x=7."""
    n = 4 * 27
    guide = q_table(n, {})
    for mask, xs in ((1, (3, 4)), (3, (5, 6))):
        for x in xs:
            guide[(mask * 3 + 1) * 9 + x][1] = 1.0
    composite: dict[str, Any] = {
        "map": SERIES,
        "q": guide,
        "q_sub": [q_table(n, {10: 1, 11: 1}), q_table(n, {})],
        "c": [1.0, 1.0],
        "d": [1.0, 1.0],
        "max_steps": 200,
    }
    rows = (
        Row(
            "composite_values",
            {},
            "Q alone fails at the start; c[0] d[0] Q_0 leads to key 1",
            equations=("(5)",),
        ),
        Row(
            "composite_zero_coefficient",
            {"c": [0.0, 1.0]},
            "c[0] = 0: Q_0 is ignored, failed",
        ),
    )
    return Table("greedy_rollout", composite, rows)


LONG = ["#" * 207, "#S" + "." * 203 + "G#", "#" * 207]
"""A corridor of 207 x 3 cells whose shortest path, east from x = 1 to x = 205, is 204 steps."""


def _long() -> Table:
    """The cap is the trial's ``max_steps``, not 200: a 204-step path (I-12)."""
    east = q_table(3 * 207, {207 + x: 1 for x in range(1, 205)})
    rows = (
        Row(
            "cap_is_max_steps",
            {"max_steps": 250},
            "a 204-step path with max_steps 250: length 204 (the cap is max_steps, not 200)",
            CAP_200,
        ),
        Row("cap_below_path", {"max_steps": 203}, "max_steps 203 < 204: failed"),
    )
    return Table("greedy_rollout", {"map": LONG, "q": east, "q_sub": [], "c": [], "d": []}, rows)


def protocol_cases() -> list[Case]:
    """The greedy rollout of the measurement protocol on hand-made tables."""
    return build([_corridor(), _series(), _long()])
