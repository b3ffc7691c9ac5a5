"""The trials suite: whole learning trials, with their measures and optionally final tables.

Short trials on every built-in world with the paper's subgoal structures, small worlds with
their final tables, a few single trials on an edge, one long trial; invalid trial inputs.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from subgoal_rl.config import default_delta
from subgoal_rl.conformance.cases.catalogue import Case
from subgoal_rl.conformance.cases.graph import edges
from subgoal_rl.conformance.cases.maps import (
    CORRIDOR,
    KEY_DOOR,
    NO_BORDER,
    SERIES,
    SERIES_DOORS,
    TWO_KEYS,
    WRONG_FIRST,
    builtin_lines,
)
from subgoal_rl.conformance.cases.table import (
    CAP_200,
    CODEC,
    DELTA_NULL,
    GRAPH,
    MAP,
    PARAMETER,
    PLAIN_SEED,
    SEED_FORM,
    UPSTREAM,
    WHILE_OPTIMAL,
    Bad,
    Row,
    Table,
    build,
)
from subgoal_rl.conformance.codec import U64
from subgoal_rl.graph import PRESETS, SubgoalGraph
from subgoal_rl.worlds.maps import BUILTIN

PAPER_GRAPHS: dict[str, tuple[str, ...]] = {
    "gw1": ("none", "key1 -> key2 -> F"),
    "gw2": tuple(
        PRESETS[k] for k in ("correct", "wrong", "correct-wrong", "wrong-correct", "parallel")
    ),
    "gw2x": ("key1 -> F", "key2 -> key1 -> F"),
    "gw3": ("key1 -> F", "key1 -> F; key2 -> F"),
    "gw2two": ("key1 -> key2 -> F",),
}
"""The subgoal structures of the paper on each built-in world (Tables 1-5)."""

SMALL: tuple[tuple[str, list[str], str, dict[str, Any], str], ...] = (
    ("corridor_plain", CORRIDOR, "none", {}, "plain Q-learning on the corridor"),
    ("key_door", KEY_DOOR, "key1 -> F", {}, "a correct subgoal behind no door"),
    ("series", SERIES, "key1 -> key2 -> F", {}, "two subgoals in series"),
    ("series_wrong_order", SERIES, "key2 -> key1 -> F", {}, "the series in the wrong order"),
    ("series_doors", SERIES_DOORS, "key1 -> key2 -> F", {}, "keys that open the doors"),
    (
        "two_keys_parallel",
        TWO_KEYS,
        "key1 -> F; key2 -> F",
        {},
        "two parallel subgoals, '!door' line",
    ),
    ("control_off", SERIES, "key2 -> key1 -> F", {"control": "off"}, "control off: c = d = 1"),
    ("c_only", SERIES, "key2 -> key1 -> F", {"control": "c-only"}, "control of c only"),
    ("d_only", SERIES, "key2 -> key1 -> F", {"control": "d-only"}, "control of d only"),
    (
        "epsilon_greedy",
        SERIES,
        "key1 -> key2 -> F",
        {"selector": "epsilon-greedy", "epsilon": 0.2},
        "epsilon-greedy selection (I-15)",
    ),
    (
        "truncated",
        SERIES,
        "key1 -> key2 -> F",
        {"max_steps": 5},
        "5-step episodes: truncation bootstraps (I-13)",
    ),
    (
        "no_border",
        NO_BORDER,
        "key1 -> F",
        {"gamma": 0.5, "alpha": 0.5, "temperature": 0.5},
        "other parameters",
    ),
)
"""Small worlds, 40 episodes with the final tables: name, map, graph, overrides, description."""

PARAMETER_ERRORS: tuple[Bad, ...] = (
    Bad("alpha_zero", "alpha", 0.0, PARAMETER, "alpha = 0"),
    Bad("episodes_zero", "episodes", 0, PARAMETER, "0 episodes"),
    Bad("delta_length", "delta", [0.01], PARAMETER, "one delta, two subgoals"),
    Bad("unknown_control", "control", "sometimes", PARAMETER, "an unknown control"),
    Bad("negative_seed", "seed", -1, PARAMETER, "seed < 0"),
    Bad(
        "seed_plain_2_64_minus_1",
        "seed",
        2**64 - 1,
        PARAMETER,
        "a plain seed of 2^64 - 1 (plain seeds end at 2^53 - 1; the u64 tag carries it)",
        raw=True,
        catches=PLAIN_SEED,
    ),
    Bad("seed_u64_2_64", "seed", {"u64": str(2**64)}, CODEC, "a u64 tag of 2^64 (not a u64)"),
    Bad("episodes_integral_float", "episodes", 3.0, PARAMETER, "episodes given as the float 3.0"),
    Bad("tables_null", "tables", None, PARAMETER, "tables null (a bool: true or false)"),
)
"""Invalid parameters of a 3-episode trial on SERIES with key1 -> key2 -> F."""

GRAPH_ERRORS: tuple[Bad, ...] = (
    Bad("key_not_on_map", "map", CORRIDOR, GRAPH, "no key 1 on the map"),
    Bad(
        "not_a_key",
        "subgoals",
        ["door"],
        GRAPH,
        "a subgoal not named keyK",
        {"edges": [["door", "F"]]},
    ),
    Bad("graph_self_loop", "edges", [["key1", "key1"], ["key1", "F"]], GRAPH, "a self-loop"),
)
"""Invalid subgoals of a 3-episode trial on SERIES with key1 -> F."""


KEY_BELOW_GOAL = ["####", "#G.#", "#..#", "#..#", "#1S#", "####"]
"""Key 1 west of the start, the goal three cells north of the key: a 4-step shortest path."""


def trial_input(
    lines: Sequence[str],
    text: str,
    *,
    episodes: int,
    seed: int | U64 = 0,
    tables: bool = False,
    **params: Any,
) -> dict[str, Any]:
    """A ``trial`` input: the paper's parameters and default delta unless given in ``params``."""
    graph = edges(text)
    inp: dict[str, Any] = {
        "map": list(lines),
        "subgoals": graph["subgoals"],
        "edges": graph["edges"],
        "alpha": 0.05,
        "gamma": 0.9,
        "temperature": 0.1,
        "beta": 0.99,
        "delta": list(default_delta(SubgoalGraph.parse(text))),
        "max_steps": 200,
        "seed": seed,
        "episodes": episodes,
        "max_episodes": None,
        "control": "on",
        "selector": "softmax",
        "epsilon": 0.1,
        "tables": tables,
    }
    inp.update(params)
    return inp


def slug(text: str) -> str:
    """A case-name fragment for a graph text: ``key1 -> F`` gives ``key1_F``."""
    return text.replace(" -> ", "_").replace("; ", "__").replace("none", "plain")


def _paper_rows() -> list[Row]:
    """Every built-in world with each of its paper structures, 30 episodes."""
    return [
        Row(
            f"{world}_{slug(text)}",
            trial_input(builtin_lines(world), text, episodes=30, seed=k),
            f"{world}, subgoals {text}, 30 episodes",
        )
        for world in BUILTIN
        for k, text in enumerate(PAPER_GRAPHS[world])
    ]


def _small_rows() -> list[Row]:
    """The :data:`SMALL` worlds, seeds 11, 12, ... in table order."""
    return [
        Row(
            name,
            trial_input(lines, text, episodes=40, seed=11 + k, tables=True, **params),
            f"{description}; final Q and Q_i tables",
            interpretations=("I-15",) if "selector" in params else (),
        )
        for k, (name, lines, text, params, description) in enumerate(SMALL)
    ]


def _single_rows() -> list[Row]:
    """Single trials on an edge: the control order, max_episodes, a large seed, the flush."""
    gw2 = builtin_lines("gw2")
    return [
        Row(
            "series_order",
            trial_input(WRONG_FIRST, "key2 -> key1 -> F", episodes=40, seed=0, tables=True),
            "a wrong subgoal upstream of the correct one: the control order changes c and d",
            UPSTREAM,
        ),
        Row(
            "max_episodes",
            trial_input(gw2, "key1 -> F", episodes=5, max_episodes=400, seed=3),
            "learning goes on past episodes until the greedy path is optimal",
        ),
        Row(
            "rollout_cap_is_max_steps",
            trial_input(KEY_BELOW_GOAL, "key1 -> F", episodes=6, seed=0, max_steps=3),
            "max_steps 3, shortest path 4: every greedy rollout fails (capped at max_steps); "
            "capped at 200 the zero-valued ties lead north from key 1 into G in 4 steps",
            CAP_200,
        ),
        Row(
            "first_optimal_stops",
            trial_input(NO_BORDER, "key1 -> F", episodes=5, max_episodes=60, seed=3),
            "first optimal at episode 3, episode 5 not optimal: learning stops after 5 episodes "
            "(once an optimal episode has been seen), not when the current one is optimal",
            WHILE_OPTIMAL,
        ),
        Row(
            "seed_u64_tag",
            trial_input(SERIES, "key1 -> key2 -> F", episodes=8, seed=U64(2**64 - 1)),
            "a seed given as {'u64': ...}: 2^64 - 1, beyond what a plain JSON integer carries",
            SEED_FORM,
        ),
        Row(
            "delta_null",
            trial_input(SERIES, "key1 -> key2 -> F", episodes=8, seed=4, delta=None),
            "delta null: the default delta of the graph (I-9)",
            DELTA_NULL,
            interpretations=("I-9",),
        ),
        Row(
            "seed_above_2_32",
            trial_input(SERIES, "key1 -> key2 -> F", episodes=20, seed=2**40 + 12345, tables=True),
            "a seed above 2^32",
        ),
        Row(
            "long_flush",
            trial_input(gw2, "key1 -> F", episodes=1100, seed=0),
            "gw2, correct subgoal, 1100 episodes: c_1 reaches the flush to 0.0 (I-5)",
            interpretations=("I-5",),
        ),
    ]


def trial_cases() -> Iterator[Case]:
    """Short trials on every built-in world, small worlds with tables, one long trial."""
    f = "trial"
    no_goal = ["#####", "#S.##", "#####"]
    tables = [
        Table(f, {}, _paper_rows() + _small_rows() + _single_rows()),
        Table(f, trial_input(SERIES, "key1 -> key2 -> F", episodes=3), PARAMETER_ERRORS),
        Table(f, trial_input(SERIES, "key1 -> F", episodes=3), GRAPH_ERRORS),
        Table(
            f,
            trial_input(CORRIDOR, "none", episodes=3),
            (Bad("bad_map", "map", no_goal, MAP, "no goal"),),
        ),
    ]
    return iter(build(tables))
