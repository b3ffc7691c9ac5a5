"""The subgoal DAG: subgoals I_1..I_n, the final goal F, the sets R_i and the update order.

Subgoals are indexed 0..n-1 in order of first appearance (in the text, or in the edge list);
that index is the i of every equation. F is not a subgoal and has no index.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Sequence
from functools import cached_property

import networkx as nx

from subgoal_rl.errors import GraphError

GOAL = "F"
"""The name of the final goal in graph texts and edge lists."""

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

PRESETS: dict[str, str] = {
    "fig5": "key1 -> key2 -> F",
    "correct": "key1 -> F",
    "wrong": "key2 -> F",
    "correct-wrong": "key1 -> key2 -> F",
    "wrong-correct": "key2 -> key1 -> F",
    "parallel": "key1 -> F; key2 -> F",
}
"""The paper's subgoal structures: Fig. 5 (grid world 1) and the five of Fig. 7 (a)-(e)."""


class SubgoalGraph:
    """A validated subgoal DAG ending at the final goal F.

    Build it with :meth:`parse`, :meth:`from_edges` or :meth:`from_indices`.
    """

    def __init__(self, names: Sequence[str], edges: Iterable[tuple[str, str]]) -> None:
        """Validate and store the graph (prefer the ``parse``/``from_*`` constructors).

        Args:
            names: the subgoal names in index order (F excluded), distinct.
            edges: (upstream, downstream) name pairs; the downstream end may be F.

        Raises:
            GraphError: duplicate, unknown or invalid names; F among the subgoals; an edge
                out of F; a self-loop; a duplicate edge; a cycle; a subgoal that cannot reach F.
        """
        self._names = tuple(names)
        _check_names(self._names)
        g = nx.DiGraph()
        g.add_node(GOAL)
        g.add_nodes_from(self._names)
        for u, v in edges:
            _check_edge(u, v, self._names, g)
            g.add_edge(u, v)
        _check_acyclic_and_reaching(g, self._names)
        self._graph = g
        self._index = {name: i for i, name in enumerate(self._names)}

    @classmethod
    def parse(cls, text: str) -> SubgoalGraph:
        """Parse a compact text such as ``"key1 -> key2 -> F; key3 -> F"``.

        Chains are separated by ``;`` (or newlines) and nodes by ``->``. ``""`` or ``"none"``
        is the empty graph (no subgoals).

        Args:
            text: the graph text.

        Returns:
            The graph, subgoals indexed in order of first appearance.

        Raises:
            GraphError: an empty node, an invalid name, or any error of the constructor.
        """
        if not isinstance(text, str):
            raise GraphError(f"a subgoal graph text must be a string, got {text!r}")
        if text.strip().lower() in ("", "none"):
            return cls((), ())
        edges: list[tuple[str, str]] = []
        names: list[str] = []
        for chain in re.split(r"[;\n]", text):
            if not chain.strip():
                continue
            nodes = [part.strip() for part in chain.split("->")]
            for node in nodes:
                if not node:
                    raise GraphError(f"empty subgoal name in chain {chain.strip()!r}")
                _check_name(node)
                if node != GOAL and node not in names:
                    names.append(node)
            if len(nodes) == 1 and nodes[0] != GOAL:
                raise GraphError(
                    f"subgoal {nodes[0]!r} stands alone; write {nodes[0]} -> F "
                    "to say that it leads to the final goal"
                )
            edges.extend(itertools.pairwise(nodes))
        return cls(names, edges)

    @classmethod
    def from_edges(cls, edges: Iterable[tuple[str, str]]) -> SubgoalGraph:
        """Build from (upstream, downstream) name pairs; subgoals indexed by first appearance.

        Raises:
            GraphError: see the constructor.
        """
        edge_list = list(edges)
        names: list[str] = []
        for edge in edge_list:
            for node in edge:
                if node != GOAL and node not in names:
                    names.append(node)
        return cls(names, edge_list)

    @classmethod
    def from_indices(cls, names: Sequence[str], edges: Iterable[Sequence[int]]) -> SubgoalGraph:
        """Build from index pairs [i, j] (I_i directly upstream of I_j), as the test vectors do.

        A subgoal with no outgoing edge leads directly to F.

        Raises:
            GraphError: an index outside 0..n-1, or any error of the constructor.
        """
        pairs: list[tuple[str, str]] = []
        for edge in edges:
            if len(edge) != 2 or not all(isinstance(k, int) and 0 <= k < len(names) for k in edge):
                raise GraphError(f"edge {list(edge)!r} must be two indices in 0..{len(names) - 1}")
            pairs.append((names[edge[0]], names[edge[1]]))
        has_out = {u for u, _ in pairs}
        pairs.extend((name, GOAL) for name in names if name not in has_out)
        return cls(names, pairs)

    @property
    def subgoals(self) -> tuple[str, ...]:
        """The subgoal names in index order."""
        return self._names

    @property
    def n(self) -> int:
        """The number of subgoals."""
        return len(self._names)

    @property
    def digraph(self) -> nx.DiGraph:
        """A copy of the underlying networkx DiGraph (nodes: names and F)."""
        return self._graph.copy()

    def index(self, name: str) -> int:
        """The index i of subgoal ``name``.

        Raises:
            GraphError: no such subgoal.
        """
        try:
            return self._index[name]
        except KeyError:
            raise GraphError(f"unknown subgoal {name!r}; known: {list(self._names)}") from None

    def downstream(self, i: int) -> frozenset[int]:
        """R_i: the indices of every subgoal reachable from I_i (F and I_i excluded).

        Raises:
            GraphError: i is not a subgoal index.
        """
        return self._downstream[self._checked(i)]

    def edges(self) -> tuple[tuple[int, int], ...]:
        """The subgoal-to-subgoal edges as index pairs, sorted (edges into F omitted)."""
        return tuple(
            sorted((self._index[u], self._index[v]) for u, v in self._graph.edges if v != GOAL)
        )

    def update_order(self) -> tuple[int, ...]:
        """The order of the coefficient control within one step: downstream subgoals first.

        Repeatedly take, among the subgoals not yet taken whose downstream subgoals are all
        taken, the one with the lowest index.
        """
        return self._order

    @cached_property
    def _downstream(self) -> tuple[frozenset[int], ...]:
        return tuple(
            frozenset(self._index[v] for v in nx.descendants(self._graph, name) if v != GOAL)
            for name in self._names
        )

    @cached_property
    def _order(self) -> tuple[int, ...]:
        reverse = self._graph.reverse(copy=True)
        reverse.remove_node(GOAL)
        order = nx.lexicographical_topological_sort(reverse, key=self._index.__getitem__)
        return tuple(self._index[name] for name in order)

    def _checked(self, i: int) -> int:
        if self.n == 0:
            raise GraphError(f"the graph has no subgoals, so there is no subgoal index {i!r}")
        if not isinstance(i, int) or not 0 <= i < self.n:
            raise GraphError(f"subgoal index must be in 0..{self.n - 1}, got {i!r}")
        return i

    def to_text(self) -> str:
        """The graph as a text that :meth:`parse` reads back to an equal graph.

        Edges are written so that the names first appear in index order, which is possible
        whenever the index order is the first appearance in some edge list (always for graphs
        from :meth:`parse` and :meth:`from_edges`). Otherwise (names given in an order no text
        can produce) the text still has the same edges, but parses to other indices.
        """

        def key(edge: tuple[str, str]) -> tuple[int, int]:
            u, v = edge
            return self._index[u], len(self._names) if v == GOAL else self._index[v]

        remaining = sorted(self._graph.edges, key=key)
        ordered: list[tuple[str, str]] = []
        mentioned: set[str] = {GOAL}
        for k, name in enumerate(self._names):
            if name in mentioned:
                continue
            joins = [
                e
                for e in remaining
                if (e[0] == name and e[1] in mentioned) or (e[1] == name and e[0] in mentioned)
            ]
            if not joins and k + 1 < len(self._names):
                joins = [e for e in remaining if e == (name, self._names[k + 1])]
            if not joins:
                break
            edge = min(joins, key=key)
            ordered.append(edge)
            remaining.remove(edge)
            mentioned.update(edge)
        edges = ordered + remaining
        return "; ".join(f"{u} -> {v}" for u, v in edges) or "none"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SubgoalGraph):
            return NotImplemented
        return self._names == other._names and set(self._graph.edges) == set(other._graph.edges)

    def __hash__(self) -> int:
        return hash((self._names, frozenset(self._graph.edges)))

    def __repr__(self) -> str:
        return f"SubgoalGraph.parse({self.to_text()!r})"


def _check_name(name: object) -> None:
    if not isinstance(name, str) or not _NAME.match(name):
        raise GraphError(f"invalid subgoal name {name!r}: use letters, digits and _")


def _check_names(names: tuple[str, ...]) -> None:
    seen: set[str] = set()
    for name in names:
        _check_name(name)
        if name == GOAL:
            raise GraphError(f"{GOAL!r} is the final goal and cannot be a subgoal")
        if name in seen:
            raise GraphError(f"duplicate subgoal name {name!r}")
        seen.add(name)


def _check_edge(u: object, v: object, names: tuple[str, ...], g: nx.DiGraph) -> None:
    for node in (u, v):
        if node != GOAL and node not in names:
            raise GraphError(f"unknown subgoal {node!r} in edge {u!r} -> {v!r}")
    if u == GOAL:
        raise GraphError(f"edge out of the final goal: {u} -> {v}")
    if u == v:
        raise GraphError(f"self-loop on subgoal {u!r}")
    if g.has_edge(u, v):
        raise GraphError(f"duplicate edge {u} -> {v}")


def _check_acyclic_and_reaching(g: nx.DiGraph, names: tuple[str, ...]) -> None:
    try:
        cycle = nx.find_cycle(g)
    except nx.NetworkXNoCycle:
        pass
    else:
        path = " -> ".join([str(u) for u, _ in cycle] + [str(cycle[0][0])])
        raise GraphError(f"the subgoal graph has a cycle: {path}")
    reaching = nx.ancestors(g, GOAL)
    for name in names:
        if name not in reaching:
            raise GraphError(f"the final goal F is unreachable from subgoal {name!r}")
