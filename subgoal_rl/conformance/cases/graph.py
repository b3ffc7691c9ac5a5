"""The graph suite: R_i, the update order and default delta of assorted DAGs; invalid graphs."""

from __future__ import annotations

import random
from typing import Any

from subgoal_rl.conformance.cases.catalogue import Case
from subgoal_rl.conformance.cases.table import (
    CR_SPLITS,
    GOAL_CHAIN,
    GRAPH,
    UPSTREAM,
    Bad,
    Row,
    Table,
    build,
)
from subgoal_rl.graph import PRESETS, SubgoalGraph

ONE: dict[str, Any] = {"subgoals": ["a"], "edges": [["a", "F"]]}
"""The valid graph a -> F that the error rows of ``subgoal_graph`` spoil."""


def edges(text: str) -> dict[str, Any]:
    """The {subgoals, edges} input of a graph text (names in first appearance, name pairs)."""
    graph = SubgoalGraph.parse(text)
    pairs = sorted(
        graph.digraph.edges,
        key=lambda e: (graph.index(e[0]), graph.n if e[1] == "F" else graph.index(e[1])),
    )
    return {"subgoals": list(graph.subgoals), "edges": [list(e) for e in pairs]}


def random_dag(rnd: random.Random, n: int) -> dict[str, Any]:
    """A random DAG on n subgoals whose indices are not a topological order."""
    names = [f"g{k}" for k in range(n)]
    rank = list(range(n))
    rnd.shuffle(rank)  # rank[i] < rank[j] allows i -> j
    pairs: list[list[str]] = []
    for i in range(n):
        for j in range(n):
            if rank[i] < rank[j] and rnd.random() < 0.35:
                pairs.append([names[i], names[j]])
    for i in range(n):
        if not any(e[0] == names[i] for e in pairs) or rnd.random() < 0.2:
            pairs.append([names[i], "F"])
    return {"subgoals": names, "edges": pairs}


def _subgoal_graph_rows() -> list[Row]:
    """Valid graphs given as {subgoals, edges}: series, parallel, diamonds, random DAGs."""
    rows = [
        Row("empty", {"subgoals": [], "edges": []}, "no subgoals"),
        Row("single", edges("key1 -> F"), "one subgoal"),
        Row(
            "series",
            edges("key1 -> key2 -> F"),
            "two in series: key2 first, delta 0.005 / 0.01",
            UPSTREAM,
        ),
        Row("parallel", edges("key1 -> F; key2 -> F"), "two in parallel: lowest index first"),
        Row(
            "series_reversed_names",
            edges("key2 -> key1 -> F"),
            "names in first appearance: key2 is subgoal 0",
            UPSTREAM,
        ),
        Row(
            "lowest_available_first",
            {
                "subgoals": ["x0", "x1", "x2", "x3"],
                "edges": [["x0", "x2"], ["x1", "x3"], ["x2", "F"], ["x3", "F"]],
            },
            "order 2, 0, 3, 1: the lowest-index subgoal whose downstream is done",
            UPSTREAM,
        ),
        Row(
            "diamond",
            edges("a -> b -> d -> F; a -> c -> d"),
            "R_a = {b, c, d}; longest chain 2: delta 0.0025",
            UPSTREAM,
        ),
        Row(
            "chain_with_shortcuts",
            edges("a -> b -> c -> d -> F; a -> c; b -> d; a -> F"),
            "R_i is transitive reachability",
            UPSTREAM,
        ),
        Row(
            "shortcut_to_goal",
            edges("a -> b -> F; a -> F"),
            "an edge to F beside a path through b",
            UPSTREAM,
        ),
    ]
    return rows + [
        Row(
            f"random_dag_{k}",
            random_dag(random.Random(100 + k), n),
            f"a random DAG on {n} subgoals",
            UPSTREAM,
        )
        for k, n in enumerate((5, 6, 7, 7))
    ]


SUBGOAL_GRAPH_ERRORS: tuple[Bad, ...] = (
    Bad(
        "cycle",
        "edges",
        [["a", "b"], ["b", "a"], ["b", "F"]],
        GRAPH,
        "a cycle",
        {"subgoals": ["a", "b"]},
    ),
    Bad("self_loop", "edges", [["a", "a"], ["a", "F"]], GRAPH, "a self-loop"),
    Bad("goal_unreachable", "subgoals", ["a", "b"], GRAPH, "F unreachable from b"),
    Bad("edge_out_of_goal", "edges", [["a", "F"], ["F", "a"]], GRAPH, "an edge out of F"),
    Bad("unknown_name", "edges", [["a", "z"], ["a", "F"]], GRAPH, "an edge to an unknown subgoal"),
    Bad("duplicate_name", "subgoals", ["a", "a"], GRAPH, "a name given twice"),
    Bad("goal_as_subgoal", "subgoals", ["F"], GRAPH, "F named as a subgoal", {"edges": []}),
    Bad("duplicate_edge", "edges", [["a", "F"], ["a", "F"]], GRAPH, "an edge given twice"),
    Bad(
        "invalid_name",
        "subgoals",
        ["1x"],
        GRAPH,
        "a name that is not [A-Za-z_][A-Za-z0-9_]*",
        {"edges": [["1x", "F"]]},
    ),
)
"""Invalid graphs, each one field (or two) away from :data:`ONE`."""


def _parse_graph_rows() -> list[Row]:
    """Graph texts: the paper's presets, 'none', separators and the order of first appearance."""
    presets = [
        Row(
            f"preset_{preset.replace('-', '_')}",
            {"text": text},
            f"the paper's structure {preset}: {text}",
            UPSTREAM if text.count("->") > 1 else (),
        )
        for preset, text in PRESETS.items()
    ]
    return [
        *presets,
        Row("none", {"text": "none"}, "'none' is the empty graph"),
        Row("none_upper", {"text": " None "}, "'none' in any case, spaces around"),
        Row("empty_text", {"text": ""}, "'' is the empty graph"),
        Row(
            "newlines_and_spaces",
            {"text": "  b->a->F\n\nc ->  a ;"},
            "newline and ';' separate chains; spaces and empty chains are ignored",
            UPSTREAM,
        ),
        Row(
            "first_appearance",
            {"text": "key3 -> key1 -> F; key2 -> key1"},
            "indices by first appearance: key3 0, key1 1, key2 2",
            UPSTREAM,
        ),
        Row(
            "goal_alone_chain",
            {"text": "key1 -> F; F"},
            "a chain that is only F adds nothing and is not an error",
            GOAL_CHAIN,
        ),
        Row(
            "crlf_line_ends",
            {"text": "key1 -> F\r\nkey2 -> F\r\n"},
            "\\r\\n ends a chain: the \\r is stripped as white space",
        ),
    ]


PARSE_GRAPH_ERRORS: tuple[Bad, ...] = (
    Bad("stands_alone", "text", "key1", GRAPH, "a subgoal alone in a chain"),
    Bad("empty_node", "text", "key1 -> -> F", GRAPH, "an empty node"),
    Bad("dead_end", "text", "key1 -> key2", GRAPH, "key2 does not reach F"),
    Bad("self_loop", "text", "key1 -> key1 -> F", GRAPH, "a self-loop"),
    Bad("out_of_goal", "text", "F -> key1 -> F", GRAPH, "an edge out of F"),
    Bad("cycle", "text", "a -> b -> F; b -> a", GRAPH, "a cycle"),
    Bad("bad_name", "text", "key-1 -> F", GRAPH, "an invalid name"),
    Bad(
        "lone_cr",
        "text",
        "key1 -> F\rkey2 -> F",
        GRAPH,
        "a lone \\r does not separate chains (only ';' and \\n do): 'F\\rkey2' is no name",
        catches=CR_SPLITS,
    ),
)
"""Invalid graph texts."""


def graph_cases() -> list[Case]:
    """R_i, the update order and default delta of assorted DAGs; invalid graphs."""
    return build(
        [
            Table("subgoal_graph", {}, _subgoal_graph_rows()),
            Table("subgoal_graph", ONE, SUBGOAL_GRAPH_ERRORS),
            Table("parse_graph", {}, _parse_graph_rows()),
            Table("parse_graph", {}, PARSE_GRAPH_ERRORS),
        ]
    )
