"""Property checks (samples) of the subgoal graph (``spec/order.md``): R_i, indices, the
update order.

Reachability and the update order are recomputed here independently of networkx (a transitive
closure and the literal rule of I-6), on random DAGs built by ``strategies.dags``.
"""

from __future__ import annotations

import re

import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.errors import GraphError
from subgoal_rl.graph import GOAL, PRESETS, SubgoalGraph

from .. import strategies as strat


def _closure(n: int, edges: list[tuple[int, int]]) -> list[set[int]]:
    """Every subgoal reachable from each i by one or more edges (Warshall's algorithm)."""
    reach = [set() for _ in range(n)]  # type: list[set[int]]
    for u, v in edges:
        reach[u].add(v)
    for k in range(n):
        for i in range(n):
            if k in reach[i]:
                reach[i] |= reach[k]
    return reach


def _index_edges(dag: strat.Dag) -> list[tuple[int, int]]:
    index = {name: i for i, name in enumerate(dag.names)}
    return [(index[u], index[v]) for u, v in dag.edges if v != GOAL]


def _literal_order(n: int, reach: list[set[int]]) -> list[int]:
    """I-6 literally: repeatedly the lowest index whose downstream subgoals are all taken."""
    taken: list[int] = []
    while len(taken) < n:
        i = min(i for i in range(n) if i not in taken and reach[i] <= set(taken))
        taken.append(i)
    return taken


@given(strat.dags())
def test_downstream_is_transitive_reachability(dag: strat.Dag) -> None:
    """Eq. (6): R_i is every subgoal reachable from I_i in the DAG, F and I_i excluded (I-8)."""
    reach = _closure(dag.graph.n, _index_edges(dag))
    for i in range(dag.graph.n):
        assert dag.graph.downstream(i) == frozenset(reach[i])
        assert i not in dag.graph.downstream(i)


@given(strat.dags())
def test_update_order_puts_downstream_first_and_is_the_lowest_index_rule(dag: strat.Dag) -> None:
    """I-6: the update order lists every j in R_i before i; it is the lowest-index rule exactly."""
    g = dag.graph
    order = g.update_order()
    assert sorted(order) == list(range(g.n))
    position = {i: k for k, i in enumerate(order)}
    for i in range(g.n):
        assert all(position[j] < position[i] for j in g.downstream(i))
    reach = _closure(g.n, _index_edges(dag))
    assert list(order) == _literal_order(g.n, reach)


@given(strat.dags(), st.randoms(use_true_random=False))
def test_update_order_is_deterministic(dag: strat.Dag, rnd: object) -> None:
    """I-6: the same graph built from its edges in any order gives the same update order."""
    import random

    assert isinstance(rnd, random.Random)
    edges = list(dag.edges)
    rnd.shuffle(edges)
    again = SubgoalGraph(dag.names, edges)
    assert again == dag.graph
    assert again.update_order() == dag.graph.update_order()
    assert [again.downstream(i) for i in range(again.n)] == [
        dag.graph.downstream(i) for i in range(dag.graph.n)
    ]


@given(strat.dags(min_n=1), st.data())
def test_text_indices_follow_first_appearance_and_round_trip(
    dag: strat.Dag, data: st.DataObject
) -> None:
    """Subgoals parsed from text are indexed by first appearance (I-8); to_text reads back equal."""
    chains = [f"{u} -> {v}" for u, v in data.draw(st.permutations(dag.edges))]
    text = "; ".join(chains)
    parsed = SubgoalGraph.parse(text)
    first: list[str] = []
    for name in re.findall(r"[A-Za-z_][A-Za-z0-9_]*", text):
        if name != GOAL and name not in first:
            first.append(name)
    assert parsed.subgoals == tuple(first)
    assert SubgoalGraph.parse(parsed.to_text()) == parsed
    names = {name: k for k, name in enumerate(parsed.subgoals)}
    for i, name in enumerate(dag.names):
        mapped = frozenset(names[dag.names[j]] for j in dag.graph.downstream(i))
        assert parsed.downstream(names[name]) == mapped


@given(strat.dags(min_n=1))
def test_from_edges_and_from_indices_agree(dag: strat.Dag) -> None:
    """from_edges indexes by first appearance in the edge list; from_indices uses given names."""
    g = SubgoalGraph.from_edges(dag.edges)
    first: list[str] = []
    for u, v in dag.edges:
        for node in (u, v):
            if node != GOAL and node not in first:
                first.append(node)
    assert g.subgoals == tuple(first)
    assert SubgoalGraph.parse(g.to_text()) == g
    idx = SubgoalGraph.from_indices(dag.names, [list(e) for e in _index_edges(dag)])
    for i in range(idx.n):
        assert idx.downstream(i) == dag.graph.downstream(i)
    assert idx.update_order() == dag.graph.update_order()


def test_chain_text_gives_the_papers_series_order() -> None:
    """I-6, I-8: "key1 -> key2 -> F": R_1 = {2}, R_2 = {}; key2 (closest to F) is updated first."""
    g = SubgoalGraph.parse("key1 -> key2 -> F")
    assert g.subgoals == ("key1", "key2")
    assert g.downstream(0) == frozenset({1})
    assert g.downstream(1) == frozenset()
    assert g.update_order() == (1, 0)
    p = SubgoalGraph.parse("key1 -> F; key2 -> F")
    assert p.update_order() == (0, 1)
    assert p.downstream(0) == p.downstream(1) == frozenset()


def test_presets_are_the_papers_structures() -> None:
    """The presets: Fig. 5 and Fig. 7 (a)-(e): sizes and series / parallel shape."""
    shapes = {name: SubgoalGraph.parse(text) for name, text in PRESETS.items()}
    assert shapes["fig5"].subgoals == ("key1", "key2")
    assert shapes["fig5"].downstream(0) == frozenset({1})
    assert shapes["correct"].subgoals == ("key1",)
    assert shapes["wrong"].subgoals == ("key2",)
    assert shapes["correct-wrong"].subgoals == ("key1", "key2")
    assert shapes["correct-wrong"].downstream(0) == frozenset({1})
    assert shapes["wrong-correct"].subgoals == ("key2", "key1")
    assert shapes["wrong-correct"].downstream(0) == frozenset({1})
    assert shapes["parallel"].n == 2
    assert all(not shapes["parallel"].downstream(i) for i in range(2))


def test_empty_graph() -> None:
    """ "" and "none" are the graph without subgoals (plain Q-learning)."""
    for text in ("", "none", "  NONE "):
        g = SubgoalGraph.parse(text)
        assert g.n == 0
        assert g.update_order() == ()
        assert g.to_text() == "none"


BAD_GRAPHS = [
    ("a -> b -> a -> F", "cycle"),
    ("a -> b -> F; b -> a", "cycle"),
    ("a -> a -> F", "self-loop"),
    ("a -> F -> b", "out of the final goal"),
    ("a -> b", "subgoal 'b' does not reach the final goal F: no edge leaves it"),
    ("a", "stands alone"),
    ("a -> -> F", "empty subgoal name"),
    ("a b -> F", "invalid subgoal name"),
    ("1key -> F", "invalid subgoal name"),
    ("a -> F; a -> F", "duplicate edge"),
]


@pytest.mark.parametrize(("text", "message"), BAD_GRAPHS)
def test_invalid_graph_texts_raise_graph_error(text: str, message: str) -> None:
    """A cycle, self-loop, edge out of F, dead end, bad or empty name: a GraphError naming it."""
    with pytest.raises(GraphError, match=re.escape(message)) as info:
        SubgoalGraph.parse(text)
    assert isinstance(info.value, ValueError)


BAD_CONSTRUCTIONS = [
    (lambda: SubgoalGraph(["a", "a"], [("a", "F")]), "duplicate subgoal name 'a'"),
    (lambda: SubgoalGraph(["a"], [("a", "b")]), "unknown subgoal 'b'"),
    (lambda: SubgoalGraph(["F"], []), "final goal"),
    (lambda: SubgoalGraph(["a", "b"], [("a", "F")]), "subgoal 'b' does not reach the final goal F"),
    (lambda: SubgoalGraph.from_indices(["a"], [[0, 1]]), "two indices"),
    (lambda: SubgoalGraph.from_indices(["a", "b"], [[0, 1], [1, 0]]), "cycle"),
    (lambda: SubgoalGraph.parse("a -> F").index("b"), "unknown subgoal 'b'"),
    (lambda: SubgoalGraph.parse("a -> F").downstream(1), "subgoal index"),
    (lambda: SubgoalGraph.parse(42), "must be a string"),  # type: ignore[arg-type]
]


@pytest.mark.parametrize(("build", "message"), BAD_CONSTRUCTIONS)
def test_invalid_graph_constructions_raise_graph_error(build: object, message: str) -> None:
    """Duplicate or unknown names, F as a subgoal, bad indices: a GraphError naming them."""
    assert callable(build)
    with pytest.raises(GraphError, match=re.escape(message)):
        build()


@given(strat.dags(min_n=2), st.data())
def test_a_back_edge_on_a_random_dag_is_a_cycle(dag: strat.Dag, data: st.DataObject) -> None:
    """Adding an edge from a subgoal back to one upstream of it always raises GraphError."""
    pairs = [(i, j) for i in range(dag.graph.n) for j in dag.graph.downstream(i)]
    if not pairs:
        pairs = [(0, 0)]
    i, j = data.draw(st.sampled_from(pairs))
    with pytest.raises(GraphError, match=r"cycle|self-loop"):
        SubgoalGraph(dag.names, [*dag.edges, (dag.names[j], dag.names[i])])


@given(strat.dags())
def test_to_text_reads_back_and_is_a_fixed_point(dag: strat.Dag) -> None:
    """I-8: the text of a graph numbered by first appearance parses back to the same graph
    (names in the same order, the same edges), and writing that graph again gives the same
    text. Graphs whose numbering is not first appearance keep their edges."""
    g = dag.graph
    once = SubgoalGraph.parse(g.to_text())
    assert set(once.digraph.edges) == set(g.digraph.edges)
    text = once.to_text()
    again = SubgoalGraph.parse(text)
    assert again == once and again.subgoals == once.subgoals
    assert again.to_text() == text


def test_to_text_writes_chains() -> None:
    """An edge that starts where the one before it ends continues the chain: the text echoed
    for ``key1 -> key2 -> F`` is that text (it was ``key1 -> key2; key2 -> F``)."""
    for text in ("key1 -> key2 -> F", "key2 -> key1 -> F", "a -> b -> c -> F; d -> F"):
        assert SubgoalGraph.parse(text).to_text() == text


@given(strat.dags(min_n=1))
def test_a_dead_end_is_named(dag: strat.Dag) -> None:
    """Cutting a subgoal's edges to F and its downstream subgoals: the error names a subgoal
    that has no edge out, which really cannot reach F."""
    g = dag.graph
    cut = g.subgoals[-1]
    edges = [(u, v) for u, v in g.digraph.edges if u != cut]
    with pytest.raises(GraphError) as info:
        SubgoalGraph(g.subgoals, edges)
    named = str(info.value).split("'")[1]
    assert not any(u == named for u, _ in edges)
