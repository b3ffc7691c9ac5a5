"""The paper's experiments as data: Tables 1-5 and the ablation of Section 3.2.

Every row names its world, subgoal graph, delta_i and the role of each subgoal (which one the
paper calls correct, wrong, near or far), and carries the paper's published numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from subgoal_rl.config import Control

MAX_EPISODES = 200_000
"""Learning goes on past the horizon until the optimal path is found, up to this many episodes
(the paper's ablation bound)."""


@dataclass(frozen=True)
class PaperRow:
    """One row of a table: the trial setting and the paper's averages over five runs.

    ``roles`` maps a role ("correct", "wrong", "near", "far") to the subgoal name playing it;
    ``paper_d`` maps a role to the paper's mean d_i after learning; ``paper_ratio`` is the
    paper's d_correct / d_wrong (Tables 2-4), None where the paper has none.
    """

    label: str
    subgoals: str
    delta: tuple[float, ...]
    roles: tuple[tuple[str, str], ...]
    paper_first_arrival: float | None
    paper_optimal: float | None
    paper_d: tuple[tuple[str, float], ...] = ()
    paper_ratio: float | None = None
    paper_note: str = ""


@dataclass(frozen=True)
class PaperTable:
    """A table of the paper: one world, a horizon for d_i, rows, and the roles it compares."""

    name: str
    title: str
    world: str
    horizon: int
    rows: tuple[PaperRow, ...]
    role_names: tuple[str, str]
    control: Control = "on"


def _gw2_family_rows(
    numbers: tuple[tuple[float, float, float | None, float | None, float | None], ...],
    roles: tuple[str, str] = ("correct", "wrong"),
) -> tuple[PaperRow, ...]:
    """The six rows of Tables 2-5; key1 plays roles[0] and key2 roles[1]."""
    a, b = roles
    both = ((a, "key1"), (b, "key2"))
    settings = (
        ("none", "none", (), ()),
        (a, "key1 -> F", (0.01,), ((a, "key1"),)),
        (b, "key2 -> F", (0.01,), ((b, "key2"),)),
        (f"{a} & {b} in series", "key1 -> key2 -> F", (0.005, 0.01), both),
        (f"{b} & {a} in series", "key2 -> key1 -> F", (0.005, 0.01), both),
        (f"{a} & {b} in parallel", "key1 -> F; key2 -> F", (0.01, 0.01), both),
    )
    rows = []
    for (label, text, delta, role_map), (arrival, optimal, d_a, d_b, ratio) in zip(
        settings, numbers, strict=True
    ):
        paper_d = tuple((r, v) for r, v in ((a, d_a), (b, d_b)) if v is not None)
        rows.append(PaperRow(label, text, delta, role_map, arrival, optimal, paper_d, ratio))
    return tuple(rows)


TABLE1 = PaperTable(
    "table1",
    "Table 1: grid world 1, correct subgoals (Fig. 5)",
    "gw1",
    10_000,
    (
        PaperRow("without subgoals", "none", (), (), 11861.0, 13295.8),
        PaperRow(
            "with subgoals",
            "key1 -> key2 -> F",
            (0.005, 0.01),
            (("key 1", "key1"), ("key 2", "key2")),
            1063.2,
            1068.0,
        ),
    ),
    ("key 1", "key 2"),
)

TABLE2 = PaperTable(
    "table2",
    "Table 2: grid world 2 (key 1 correct, key 2 wrong)",
    "gw2",
    1000,
    _gw2_family_rows(
        (
            (99.4, 103.2, None, None, None),
            (76.2, 79.0, 2.61e-1, None, None),
            (139.0, 206.8, None, 9.79e-5, None),
            (116.6, 180.0, 3.48e-1, 3.52e-5, 1.30e7),
            (87.4, 97.8, 4.15e-2, 7.06e-3, 1.37e5),
            (116.8, 163.4, 9.85e-2, 2.21e-4, 1.03e8),
        )
    ),
    ("correct", "wrong"),
)

TABLE3 = PaperTable(
    "table3",
    "Table 3: grid world 2 with the keys exchanged (wrong key on the way to the correct one)",
    "gw2x",
    1000,
    _gw2_family_rows(
        (
            (323.8, 343.6, None, None, None),
            (117.4, 121.2, 3.82e-3, None, None),
            (196.8, 198.4, None, 2.23e-2, None),
            (188.2, 189.6, 6.84e-3, 9.42e-3, 2.53e1),
            (117.2, 126.8, 4.37e-5, 3.80e-1, 9.47e-4),
            (100.0, 100.6, 2.08e-2, 9.57e-3, 5.14),
        )
    ),
    ("correct", "wrong"),
)

TABLE4 = PaperTable(
    "table4",
    "Table 4: grid world 3 (correct and wrong keys in opposite directions)",
    "gw3",
    1000,
    _gw2_family_rows(
        (
            (153.8, 155.8, None, None, None),
            (95.8, 99.6, 4.80e-2, None, None),
            (150.4, 309.8, None, 1.08e-4, None),
            (170.2, 346.8, 1.84e-3, 9.83e-5, 7.32e1),
            (107.2, 109.0, 2.01e-3, 1.22e-4, 4.98e1),
            (106.4, 226.0, 6.04e-3, 4.75e-4, 1.05e6),
        )
    ),
    ("correct", "wrong"),
)

TABLE5 = PaperTable(
    "table5",
    "Table 5: grid world 2 with two correct keys (near key 1, far key 2)",
    "gw2two",
    1000,
    _gw2_family_rows(
        (
            (106.0, 109.6, None, None, None),
            (76.2, 79.0, 2.62e-1, None, None),
            (136.2, 203.8, None, 2.96e-3, None),
            (126.6, 205.2, 4.06e-1, 1.15e-5, None),
            (84.6, 95.0, 2.78e-2, 7.06e-3, None),
            (116.4, 169.6, 7.95e-2, 2.21e-4, None),
        ),
        roles=("near", "far"),
    ),
    ("near", "far"),
)
"""Table 5's deltas are assumed (I-17): the paper gives none, so Table 2's are used row by row."""

TABLES: dict[str, PaperTable] = {t.name: t for t in (TABLE1, TABLE2, TABLE3, TABLE4, TABLE5)}

ABLATION_CONTROLS: tuple[Control, ...] = ("off", "c-only", "d-only", "on")
"""Section 3.2: control disabled (c = d = 1), c only, d only, and both for comparison."""


_ABLATION_NOTES: dict[str, tuple[str, str]] = {
    "off": (
        "same as with the control",
        "optimal path not found within 200000 episodes in 4 of 5 runs",
    ),
    "c-only": ("similar to both coefficients", "similar, but learning delayed"),
    "d-only": ("similar to both coefficients", "similar, but learning delayed"),
    "on": ("Table 2 (both coefficients controlled)", "Table 2 (both coefficients controlled)"),
}


def ablation_tables() -> tuple[PaperTable, ...]:
    """The ablation of Section 3.2: Table 2's subgoal rows under each control mode.

    The paper reports it in prose only (``paper_note``; Table 2's numbers are left out):
    with the control disabled the correct subgoal gives the same result, and with any wrong
    subgoal the optimal path is not found within 200000 episodes except in one run of five;
    with c or d alone the results are similar to the full control, but learning is delayed
    when a wrong subgoal is given.
    """
    tables = []
    for mode in ABLATION_CONTROLS:
        correct_note, wrong_note = _ABLATION_NOTES[mode]
        rows = tuple(
            replace(
                row,
                paper_note=correct_note if row.subgoals == "key1 -> F" else wrong_note,
                paper_first_arrival=None,
                paper_optimal=None,
                paper_d=(),
                paper_ratio=None,
            )
            for row in TABLE2.rows[1:]
        )
        tables.append(
            PaperTable(
                f"ablation-{mode}",
                f"Ablation (Section 3.2): grid world 2, control {mode}",
                "gw2",
                1000,
                rows,
                ("correct", "wrong"),
                mode,
            )
        )
    return tuple(tables)
