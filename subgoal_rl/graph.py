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
import numpy as np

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


MAX_SUBGOALS = 1000
"""The most subgoals a graph may have. Building R_i costs O(n^2) (0.4 s at 1000 in series),
and the default delta of I-9 of a chain of k subgoals in series, 0.01 * 2^-(k-1), underflows
to 0.0 past k = 1068 (``docs/errors.md``)."""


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
        self._names = _name_list(names)
        if len(self._names) > MAX_SUBGOALS:
            raise GraphError(
                f"the subgoal graph has {len(self._names)} subgoals, more than the "
                f"{MAX_SUBGOALS} allowed (the R_i sets cost O(n^2), and the default delta of a "
                "chain that long underflows to 0.0)"
            )
        _check_names(self._names)
        g = nx.DiGraph()
        g.add_node(GOAL)
        g.add_nodes_from(self._names)
        for edge in _edge_list(edges):
            u, v = _pair(edge)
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
        known: set[str] = set()
        for chain in re.split(r"[;\n]", text):
            if not chain.strip():
                continue
            nodes = [part.strip() for part in chain.split("->")]
            for node in nodes:
                if not node:
                    raise GraphError(f"empty subgoal name in chain {chain.strip()!r}")
                _check_name(node)
                if node != GOAL and node not in known:
                    names.append(node)
                    known.add(node)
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
        edge_list = [_pair(edge) for edge in _edge_list(edges)]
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
            GraphError: an edge that is not two integers (numpy integers count) in 0..n-1,
                or any error of the constructor.
        """
        names = _name_list(names)
        pairs: list[tuple[str, str]] = []
        for edge in _edge_list(edges):
            i, j = _index_pair(edge, len(names))
            pairs.append((names[i], names[j]))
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
        if not isinstance(name, str):
            raise GraphError(
                f"a subgoal name is a string, got {_shown(name)} of type {type(name).__name__}"
            )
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
        if isinstance(i, bool) or not isinstance(i, int | np.integer) or not 0 <= i < self.n:
            raise GraphError(f"subgoal index must be in 0..{self.n - 1}, got {_shown(i)}")
        return int(i)

    def to_text(self) -> str:
        """The graph as a text that :meth:`parse` reads back to an equal graph.

        Edges are written so that the names first appear in index order, which is possible
        whenever the index order is the first appearance in some edge list (always for graphs
        from :meth:`parse` and :meth:`from_edges`). Otherwise (names given in an order no text
        can produce) the text still has the same edges, but parses to other indices. Edges are
        joined into chains (``key1 -> key2 -> F``) wherever that leaves the order of first
        appearance as it is: an edge continues the chain that ends where it starts, and a chain
        goes on along the edges into names already written.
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
        chains: list[list[str]] = []
        written: set[str] = {GOAL}

        def extend(chain: list[str]) -> None:
            # Go on along edges not yet written into names already written: the order of
            # first appearance stays as it is.
            while True:
                more = [e for e in remaining if e[0] == chain[-1] and e[1] in written]
                if not more:
                    return
                edge = min(more, key=key)
                remaining.remove(edge)
                chain.append(edge[1])

        for k, (u, v) in enumerate(ordered):
            if chains and chains[-1][-1] == u:
                chains[-1].append(v)
            else:
                chains.append([u, v])
            written.update((u, v))
            if k + 1 == len(ordered) or ordered[k + 1][0] != v:
                extend(chains[-1])
        while remaining:
            u, v = remaining.pop(0)
            if chains and chains[-1][-1] == u:
                chains[-1].append(v)
            else:
                chains.append([u, v])
            extend(chains[-1])
        return "; ".join(" -> ".join(chain) for chain in chains) or "none"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SubgoalGraph):
            return NotImplemented
        return self._names == other._names and set(self._graph.edges) == set(other._graph.edges)

    def __hash__(self) -> int:
        return hash((self._names, frozenset(self._graph.edges)))

    def __repr__(self) -> str:
        return f"SubgoalGraph.parse({self.to_text()!r})"


_MAX_SHOWN = 60
"""Longest repr of an offending value quoted in a message."""


def _shown(value: object) -> str:
    """The repr of an offending value on one line, cut to a readable length."""
    text = " ".join(repr(value).split())
    return text if len(text) <= _MAX_SHOWN else text[: _MAX_SHOWN - 3] + "..."


def _name_list(names: object) -> tuple[str, ...]:
    """The subgoal names as a tuple, refusing a single string or a non-iterable.

    Raises:
        GraphError: ``names`` is a string or not iterable.
    """
    if isinstance(names, str | bytes) or not isinstance(names, Iterable):
        raise GraphError(f"the subgoal names must be a sequence of strings, got {_shown(names)}")
    return tuple(names)


def _edge_list(edges: object) -> list[object]:
    """The edges as a list, refusing a string or a non-iterable.

    Raises:
        GraphError: ``edges`` is a string or not iterable.
    """
    if isinstance(edges, str | bytes) or not isinstance(edges, Iterable):
        raise GraphError(f"the edges must be an iterable of pairs, got {_shown(edges)}")
    return list(edges)


def _pair(edge: object) -> tuple[str, str]:
    """An edge as an (upstream, downstream) pair of names.

    Raises:
        GraphError: not a pair (tuple or list of two), or a name that is not a string.
    """
    if not isinstance(edge, tuple | list) or len(edge) != 2:
        raise GraphError(f"an edge must be a pair (upstream, downstream), got {_shown(edge)}")
    u, v = edge
    for node in (u, v):
        if not isinstance(node, str):
            raise GraphError(
                f"edge {_shown(edge)}: a subgoal name is a string, got {_shown(node)} of type "
                f"{type(node).__name__}"
            )
    return u, v


def _index_pair(edge: object, n: int) -> tuple[int, int]:
    """An index edge as two ints in 0..n-1 (numpy integers accepted, bools refused).

    Raises:
        GraphError: not two integers in range.
    """
    ok = isinstance(edge, Sequence | np.ndarray) and not isinstance(edge, str) and len(edge) == 2
    items = list(edge) if ok else []  # type: ignore[call-overload]
    if not ok or not all(
        not isinstance(k, bool | np.bool_) and isinstance(k, int | np.integer) and 0 <= k < n
        for k in items
    ):
        shown = _shown(items if ok else edge)
        raise GraphError(f"edge {shown} must be two indices in 0..{n - 1}")
    return int(items[0]), int(items[1])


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
    stuck = [name for name in names if name not in reaching]
    if stuck:
        # Every subgoal that cannot reach F leads only to such subgoals, so (the graph being
        # acyclic) some of them have no edge out at all: name the first such dead end.
        dead = next(name for name in stuck if g.out_degree(name) == 0)
        raise GraphError(
            f"subgoal {dead!r} does not reach the final goal F: no edge leaves it "
            f"(write {dead} -> F to say that it leads to the final goal)"
        )
