"""Hypothesis strategies that CONSTRUCT the cases of the property checks (no filtering).

Action values come from a mix of small integers (to produce argmax ties) and bounded floats
(including subnormals); ``dyadic_*`` strategies draw values on a binary grid coarse enough that
every sum and product of the equations is exact in binary64, so algebraic identities such as
linearity can be asserted with ``==``. The state strategies build a subgoal's pair
(Q_i(s, .), Q~_i(s, .)) that is harmful, redundant or fails the preconditions (9) by
construction, and ``dags`` builds random valid subgoal graphs together with their edge lists.

Worlds: ``worlds`` (a monotone path from S to G, doors on it opened by keys before them) and
``gated_worlds`` (rooms joined by doors, as GW1) build valid maps of the fast-engine tests,
``trial_cases`` a world with a subgoal graph over its keys and a config; ``l_path_map_texts``
and ``corridor_worlds`` are the smaller valid maps of the dynamics and Gymnasium adapter tests;
``near_valid_map_texts`` and ``map_file_bytes`` the often invalid inputs of the fuzz tests.
``control_cases`` builds one control step's input.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st

from subgoal_rl.config import CONTROLS, SELECTORS, LearnConfig
from subgoal_rl.graph import GOAL, SubgoalGraph
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds import build_dynamics, parse_map
from subgoal_rl.worlds.dynamics import Dynamics

MAX_ACTIONS = 6
MAX_SUBGOALS = 5
VALUE_BOUND = 1e6
"""Bound of the general action values: far from overflow for every sum of the equations."""

values = st.one_of(
    st.integers(-3, 3).map(float),
    st.floats(-VALUE_BOUND, VALUE_BOUND, allow_nan=False, allow_infinity=False),
)
"""One action value: often a small integer (ties), otherwise any bounded double."""

positive_values = st.one_of(
    st.integers(1, 3).map(float),
    st.floats(1e-6, VALUE_BOUND, allow_nan=False, allow_infinity=False),
)
"""A strictly positive action value."""

non_positive_values = st.one_of(
    st.integers(-3, 0).map(float),
    st.floats(-VALUE_BOUND, 0.0, allow_nan=False, allow_infinity=False),
)
"""An action value <= 0."""

coefficients = st.one_of(
    st.sampled_from([0.0, 1.0]),
    st.floats(0.0, 1.0, allow_nan=False),
    st.floats(0.0, 4.0, allow_nan=False),
)
"""A coefficient c_i or d_i: finite and >= 0 (exact 0.0 and 1.0 often)."""

positive_coefficients = st.one_of(st.just(1.0), st.floats(1e-3, 4.0, allow_nan=False))
"""A coefficient c_i > 0, bounded away from 0 so that d° does not overflow."""

alphas = st.one_of(st.just(1.0), st.floats(0.0, 1.0, exclude_min=True))
gammas = st.one_of(st.just(0.0), st.floats(0.0, 1.0, exclude_max=True))
betas = st.one_of(
    st.sampled_from([0.5, 0.99]), st.floats(0.0, 1.0, exclude_min=True, exclude_max=True)
)
deltas = st.one_of(st.sampled_from([0.01, 0.005, 1.0]), st.floats(0.0, 1.0, exclude_min=True))
"""A rate delta_i of Eq. (16) in (0, 1], the paper's 0.01 and 0.005 often."""

exact_weight_deltas = st.one_of(
    st.sampled_from([0.01, 0.005, 0.5, 1.0]),
    st.integers(1, 2**52).map(lambda k: k * 2.0**-53),
    st.floats(0.5, 1.0),
)
"""Rates with fl(1 - delta) + delta <= 1 exactly (the weights of (16) do not sum above 1).

``k * 2^-53`` and ``delta >= 0.5`` make ``1 - delta`` exact; 0.01 and 0.005 round it down.
"""

DYADIC_VALUE = 2.0**-10
DYADIC_COEF = 2.0**-8
dyadic_values = st.integers(-(2**10), 2**10).map(lambda k: k * DYADIC_VALUE)
"""Values k / 1024 in [-1, 1]: every sum of (5)(6) over them is exact in binary64."""
dyadic_coefficients = st.integers(0, 2**8).map(lambda k: k * DYADIC_COEF)
"""Coefficients k / 256 in [0, 1]."""


def _array(items: list[float]) -> FloatArray:
    return np.array(items, dtype=np.float64)


@st.composite
def action_vectors(
    draw: st.DrawFn, n_actions: int | None = None, elements: st.SearchStrategy[float] = values
) -> FloatArray:
    """One state's action values, shape (A,), A in 1..MAX_ACTIONS unless given."""
    a = draw(st.integers(1, MAX_ACTIONS)) if n_actions is None else n_actions
    return _array(draw(st.lists(elements, min_size=a, max_size=a)))


@dataclass(frozen=True)
class Rows:
    """One state's rows: q (A,), q_sub (n, A), c and d (n,)."""

    q: FloatArray
    q_sub: FloatArray
    c: FloatArray
    d: FloatArray

    @property
    def n(self) -> int:
        """The number of subgoals."""
        return int(self.q_sub.shape[0])


@st.composite
def rows(
    draw: st.DrawFn,
    min_n: int = 0,
    max_n: int = MAX_SUBGOALS,
    min_actions: int = 1,
    elements: st.SearchStrategy[float] = values,
    coefs: st.SearchStrategy[float] = coefficients,
) -> Rows:
    """The rows of one state with n in min_n..max_n subgoals."""
    n = draw(st.integers(min_n, max_n))
    a = draw(st.integers(min_actions, MAX_ACTIONS))
    q = draw(action_vectors(a, elements))
    q_sub = np.array([draw(action_vectors(a, elements)) for _ in range(n)]).reshape(n, a)
    c = _array(draw(st.lists(coefs, min_size=n, max_size=n)))
    d = _array(draw(st.lists(coefs, min_size=n, max_size=n)))
    return Rows(q, q_sub, c, d)


def dyadic_rows(min_n: int = 0) -> st.SearchStrategy[Rows]:
    """Rows on the dyadic grid, so that (5)(6) are computed exactly."""
    return rows(min_n=min_n, elements=dyadic_values, coefs=dyadic_coefficients)


@st.composite
def _with_positive(
    draw: st.DrawFn, a: int, elements: st.SearchStrategy[float] = values
) -> FloatArray:
    """A vector of A values with at least one strictly positive entry."""
    v = draw(action_vectors(a, elements))
    v[draw(st.integers(0, a - 1))] = draw(positive_values)
    return v


@dataclass(frozen=True)
class Pair:
    """A subgoal's Q_i(s, .) and Q~_i(s, .) with the verdict they were built for."""

    q_i: FloatArray
    q_tilde_i: FloatArray
    kind: str
    """``harmful``, ``redundant`` or ``failing`` (the preconditions (9) fail)."""


@st.composite
def harmful_pairs(draw: st.DrawFn, min_actions: int = 2) -> Pair:
    """(9) holds and A_i(s) is non-empty: some action beats a~*_i on Q_i, by construction."""
    a = draw(st.integers(max(2, min_actions), MAX_ACTIONS))
    qt = draw(_with_positive(a))
    star = int(np.argmax(qt))
    q_i = draw(action_vectors(a))
    b = draw(st.integers(0, a - 2))
    b = b if b < star else b + 1
    gap = draw(positive_values)
    q_i[b] = max(q_i[star], 0.0) + gap
    return Pair(q_i, qt, "harmful")


@st.composite
def redundant_pairs(draw: st.DrawFn) -> Pair:
    """(9) holds and a~*_i maximises Q_i (ties with other actions allowed), by construction."""
    a = draw(st.integers(1, MAX_ACTIONS))
    qt = draw(_with_positive(a))
    star = int(np.argmax(qt))
    q_i = draw(action_vectors(a))
    top = max(float(q_i.max()), 0.0)
    q_i[star] = top if top > 0.0 else draw(positive_values)
    if a > 1 and draw(st.booleans()):
        q_i[draw(st.integers(0, a - 1))] = q_i[star]
    return Pair(q_i, qt, "redundant")


@st.composite
def failing_pairs(draw: st.DrawFn) -> Pair:
    """(9) fails: every Q_i(s, a) <= 0, or every Q~_i(s, a) <= 0, or both."""
    a = draw(st.integers(1, MAX_ACTIONS))
    which = draw(st.sampled_from(["q_i", "q_tilde_i", "both"]))
    low = action_vectors(a, non_positive_values)
    q_i = draw(low) if which != "q_tilde_i" else draw(action_vectors(a))
    qt = draw(low) if which != "q_i" else draw(action_vectors(a))
    return Pair(q_i, qt, "failing")


def pairs() -> st.SearchStrategy[Pair]:
    """A pair of any of the three kinds."""
    return st.one_of(harmful_pairs(), redundant_pairs(), failing_pairs())


@dataclass(frozen=True)
class Dag:
    """A random valid subgoal graph and the edges it was built from (names ``g0``..)."""

    graph: SubgoalGraph
    names: tuple[str, ...]
    edges: tuple[tuple[str, str], ...]


@st.composite
def dags(draw: st.DrawFn, min_n: int = 0, max_n: int = 7) -> Dag:
    """A random DAG of subgoals ending at F.

    A random topological position per subgoal; each forward pair is an edge with probability
    about 1/2; every subgoal without an outgoing edge leads to F, and some others lead to F too.
    """
    n = draw(st.integers(min_n, max_n))
    names = tuple(f"g{i}" for i in range(n))
    position = draw(st.permutations(range(n)))
    edges: list[tuple[str, str]] = []
    for u in range(n):
        for v in range(n):
            if position[u] < position[v] and draw(st.booleans()):
                edges.append((names[u], names[v]))
    has_out = {u for u, _ in edges}
    for name in names:
        if name not in has_out or draw(st.integers(0, 3)) == 0:
            edges.append((name, GOAL))
    order = draw(st.permutations(edges))
    return Dag(SubgoalGraph(names, order), names, tuple(order))


@dataclass(frozen=True)
class Mdp:
    """A small deterministic MDP with terminal transitions, for Eqs. (3)(4)."""

    next_state: tuple[tuple[int, ...], ...]
    reward: tuple[tuple[float, ...], ...]
    terminal: tuple[tuple[bool, ...], ...]
    alpha: float
    gamma: float

    @property
    def n_states(self) -> int:
        """The number of states."""
        return len(self.next_state)

    @property
    def n_actions(self) -> int:
        """The number of actions."""
        return len(self.next_state[0])


@st.composite
def mdps(draw: st.DrawFn, virtual: bool = False) -> Mdp:
    """A random deterministic MDP: 1-4 states, 1-3 actions, rewards, terminal transitions.

    ``virtual`` draws rewards in {0.0, 1.0} as the virtual reward of a subgoal (Eq. (4));
    otherwise in [-1, 1]. alpha in [0.3, 1] and gamma in [0, 0.9] keep the sweeps short.
    """
    s = draw(st.integers(1, 4))
    a = draw(st.integers(1, 3))
    reward = st.sampled_from([0.0, 1.0]) if virtual else st.floats(-1.0, 1.0)
    nxt = tuple(tuple(draw(st.integers(0, s - 1)) for _ in range(a)) for _ in range(s))
    rew = tuple(tuple(draw(reward) for _ in range(a)) for _ in range(s))
    term = tuple(tuple(draw(st.booleans()) for _ in range(a)) for _ in range(s))
    alpha = draw(st.floats(0.3, 1.0))
    gamma = draw(st.floats(0.0, 0.9))
    return Mdp(nxt, rew, term, alpha, gamma)


# ---------------------------------------------------------------- coefficient control cases


def index_ordered_graphs(min_n: int = 1, max_n: int = 4) -> st.SearchStrategy[SubgoalGraph]:
    """Subgoal DAGs ``key1 .. keyn`` whose index order is an order of the graph.

    Each pair i < j is an edge I_i -> I_j with probability 1/2 (``from_indices``); a subgoal
    without an outgoing edge leads to F.
    """

    @st.composite
    def build(draw: st.DrawFn) -> SubgoalGraph:
        n = draw(st.integers(min_n, max_n))
        names = [f"key{i + 1}" for i in range(n)]
        edges = [[i, j] for i in range(n) for j in range(i + 1, n) if draw(st.booleans())]
        return SubgoalGraph.from_indices(names, edges)

    return build()


ControlCase = tuple[
    FloatArray, FloatArray, FloatArray, FloatArray, SubgoalGraph, float, list[float]
]
"""One control step's input: q (A,), q_sub (n, A), c, d, the graph, beta, one delta per subgoal."""


@st.composite
def control_cases(
    draw: st.DrawFn,
    graphs: st.SearchStrategy[SubgoalGraph] | None = None,
    max_actions: int = MAX_ACTIONS,
    elements: st.SearchStrategy[float] = values,
    coefs: st.SearchStrategy[float] = coefficients,
    beta_values: st.SearchStrategy[float] = betas,
    delta_values: st.SearchStrategy[float] = deltas,
    shaped: bool = True,
) -> ControlCase:
    """A random subgoal DAG (``dags(max_n=5)`` unless given), one state's rows for it, beta and
    one delta per subgoal.

    ``shaped``: each Q_i row is often built harmful or redundant against Q (exactly so when R_i
    is empty), so that every verdict occurs; otherwise rows are drawn as they come.
    """
    graph = draw(dags(max_n=5)).graph if graphs is None else draw(graphs)
    n = graph.n
    a = draw(st.integers(1, max_actions))
    q = draw(action_vectors(a, elements))
    star = int(np.argmax(q))
    rows_ = []
    for _ in range(n):
        q_i = draw(action_vectors(a, elements))
        kind = draw(st.sampled_from(["any", "harmful", "redundant"])) if shaped else "any"
        if kind == "harmful" and a >= 2:
            b = (star + draw(st.integers(1, a - 1))) % a
            q_i[b] = max(q_i[star], 0.0) + draw(positive_values)
        elif kind == "redundant":
            q_i[star] = max(float(q_i.max()), draw(positive_values))
        rows_.append(q_i)
    q_sub = np.array(rows_).reshape(n, a)
    c = _array(draw(st.lists(coefs, min_size=n, max_size=n)))
    d = _array(draw(st.lists(coefs, min_size=n, max_size=n)))
    beta = draw(beta_values)
    delta = draw(st.lists(delta_values, min_size=n, max_size=n))
    return q, q_sub, c, d, graph, beta, delta


# ---------------------------------------------------------------- worlds: map texts and tables

DOOR_LETTERS = "ABCDEFHIJ"
"""Door letters (G and S are the goal and the start)."""


@dataclass(frozen=True)
class World:
    """A random map (its text) with its key ids."""

    text: str
    key_ids: tuple[int, ...]


def _subsets(items: list[int]) -> st.SearchStrategy[list[int]]:
    """A non-empty subset of distinct items (the keys that open a door)."""
    return st.permutations(sorted(set(items))).flatmap(
        lambda p: st.integers(1, len(p)).map(lambda k: list(p[:k]))
    )


@st.composite
def worlds(draw: st.DrawFn, max_keys: int = 3) -> World:
    """A random key/door world whose goal is reachable by construction.

    A monotone path of cells joins the start to the goal; every door on the path opens with a
    key that lies earlier on the path, so walking the path picks the keys up first (keys
    accumulate). Cells off the path are floor, wall or doors opened by any keys on the map.
    """
    width, height = draw(st.integers(2, 7)), draw(st.integers(1, 5))
    cells = [(x, y) for y in range(height) for x in range(width)]
    start, goal = draw(st.permutations(cells))[:2]
    if draw(st.booleans()):  # opposite corners: a longer path, more room for keys and doors
        start, goal = draw(st.permutations([cells[0], cells[-1]]))
    dx, dy = goal[0] - start[0], goal[1] - start[1]
    moves = draw(st.permutations(["x"] * abs(dx) + ["y"] * abs(dy)))
    path = [start]
    for move in moves:
        x, y = path[-1]
        step_x, step_y = (1 if dx > 0 else -1, 0) if move == "x" else (0, 1 if dy > 0 else -1)
        path.append((x + step_x, y + step_y))
    free = [cell for cell in cells if cell not in (start, goal)]
    n_keys = min(draw(st.integers(0, max_keys)), len(free))
    key_ids = tuple(draw(st.permutations(range(1, 10)))[:n_keys])
    inner_path = path[1:-1]
    off_path = [cell for cell in free if cell not in inner_path]
    # keys on the path first (they are picked up on the way), the rest anywhere
    key_cells = (draw(st.permutations(inner_path)) + draw(st.permutations(off_path)))[:n_keys]
    if n_keys and draw(st.booleans()):
        key_cells = draw(st.permutations(free))[:n_keys]
    grid = {cell: "." for cell in cells}
    grid[start], grid[goal] = "S", "G"
    for k, cell in zip(key_ids, key_cells, strict=True):
        grid[cell] = str(k)
    door_lines: list[str] = []
    letters = iter(DOOR_LETTERS)

    def add_door(cell: tuple[int, int], openers: list[int]) -> None:
        letter = next(letters, None)
        if letter is not None:
            grid[cell] = letter
            door_lines.append(f"!door {letter} {' '.join(map(str, sorted(openers)))}")

    keys_so_far: list[int] = []
    for cell in path[1:-1]:
        if grid[cell] != ".":
            keys_so_far += [int(grid[cell])] if grid[cell].isdigit() else []
            continue
        if keys_so_far and draw(st.integers(0, 3)) == 0:
            add_door(cell, draw(_subsets(keys_so_far)))
    on_path = set(path)
    for cell in free:
        if grid[cell] != "." or cell in on_path:
            continue
        kind = draw(st.sampled_from(["floor", "floor", "wall", "door"]))
        if kind == "wall":
            grid[cell] = "#"
        elif kind == "door" and key_ids:
            add_door(cell, draw(_subsets(list(key_ids))))
    rows_ = ["#" * (width + 2)]
    rows_ += ["#" + "".join(grid[(x, y)] for x in range(width)) + "#" for y in range(height)]
    rows_ += ["#" * (width + 2)]
    return World("\n".join(rows_ + door_lines) + "\n", key_ids)


@st.composite
def gated_worlds(draw: st.DrawFn) -> World:
    """Rooms in a row joined by doors, each door's key in a room before it (as in GW1).

    1 to 3 rooms of 1 to 3 columns and 1 to 4 rows; the start in the first room, the goal in
    the last; door j opens with its own key (sometimes also with another key on the map),
    which lies in one of rooms 1..j; sometimes one extra key that opens nothing. The keys
    matter: the goal is reachable only through them.
    """
    height = draw(st.integers(1, 4))
    widths = draw(st.lists(st.integers(1, 3), min_size=1, max_size=3))
    if len(widths) == 1 and widths[0] * height < 2:  # room for a start and a goal
        widths = [2]
    n_doors = len(widths) - 1
    extra = draw(st.integers(0, 1))
    ids = draw(st.permutations(range(1, 10)))[: n_doors + extra]
    rooms: list[list[tuple[int, int]]] = []
    door_x: list[int] = []
    x0 = 0
    for j, w in enumerate(widths):
        rooms.append([(x, y) for x in range(x0, x0 + w) for y in range(height)])
        x0 += w
        if j < n_doors:
            door_x.append(x0)
            x0 += 1
    width = x0
    grid = {(x, y): "#" if x in door_x else "." for x in range(width) for y in range(height)}
    start = draw(st.sampled_from(rooms[0]))
    goal = draw(st.sampled_from([cell for cell in rooms[-1] if cell != start]))
    grid[start], grid[goal] = "S", "G"
    door_lines = []
    for j in range(n_doors):
        free = [cell for room in rooms[: j + 1] for cell in room if grid[cell] == "."]
        if not free:  # no room left for the key: leave the door open (floor)
            grid[(door_x[j], draw(st.integers(0, height - 1)))] = "."
            continue
        grid[draw(st.sampled_from(free))] = str(ids[j])
        letter = DOOR_LETTERS[j]
        grid[(door_x[j], draw(st.integers(0, height - 1)))] = letter
        openers = {ids[j]} | ({ids[-1]} if extra and draw(st.booleans()) else set())
        door_lines.append(f"!door {letter} {' '.join(map(str, sorted(openers)))}")
    free = [cell for cell, ch in grid.items() if ch == "."]
    if extra and free:
        grid[draw(st.sampled_from(free))] = str(ids[-1])
    rows_ = ["#" * (width + 2)]
    rows_ += ["#" + "".join(grid[(x, y)] for x in range(width)) + "#" for y in range(height)]
    rows_ += ["#" * (width + 2)]
    text = "\n".join(rows_ + door_lines) + "\n"
    return World(text, tuple(sorted(int(ch) for ch in grid.values() if ch.isdigit())))


@st.composite
def l_path_map_texts(draw: st.DrawFn) -> str:
    """A random valid map text: an L-shaped floor path from S to G, walls, keys, doors.

    Doors stand off the path (the goal stays reachable); a door opens with its default key or,
    through a ``!door`` line, with a random non-empty set of the keys on the map. No border of
    walls: the boundary of the map is one.
    """
    w = draw(st.integers(2, 6))
    h = draw(st.integers(1, 4))
    cells = [(x, y) for y in range(h) for x in range(w)]
    s, g = draw(st.lists(st.sampled_from(cells), min_size=2, max_size=2, unique=True))
    path = {(x, s[1]) for x in range(min(s[0], g[0]), max(s[0], g[0]) + 1)}
    path |= {(g[0], y) for y in range(min(s[1], g[1]), max(s[1], g[1]) + 1)}
    grid = {c: draw(st.sampled_from(".#")) if c not in path else "." for c in cells}
    grid[s], grid[g] = "S", "G"
    free = [c for c in cells if c not in (s, g)]
    n_keys = draw(st.integers(0, min(3, len(free))))
    key_ids = draw(st.lists(st.integers(1, 4), min_size=n_keys, max_size=n_keys, unique=True))
    key_cells = draw(st.permutations(free))[:n_keys]
    for k, c in zip(key_ids, key_cells, strict=True):
        grid[c] = str(k)
    lines: list[str] = []
    off_path = [c for c in free if c not in path and c not in key_cells]
    if key_ids and off_path:
        letters = draw(st.lists(st.sampled_from("ABCD"), max_size=2, unique=True))
        door_cells = draw(st.permutations(off_path))[: len(letters)]
        for letter, cell in zip(letters, door_cells, strict=False):
            grid[cell] = letter
            if ord(letter) - ord("A") + 1 not in key_ids or draw(st.booleans()):
                openers = draw(st.lists(st.sampled_from(key_ids), min_size=1, unique=True))
                lines.append(f"!door {letter} " + " ".join(map(str, openers)))
    rows_ = ["".join(grid[(x, y)] for x in range(w)) for y in range(h)]
    return "\n".join([*lines, *rows_]) + "\n"


@st.composite
def corridor_worlds(draw: st.DrawFn) -> tuple[Dynamics, SubgoalGraph]:
    """A small map whose top row is a free corridor from S to G, keys and doors below it,
    and a random subgoal DAG over some of its keys (index order an order of the graph)."""
    width = draw(st.integers(3, 7))
    height = draw(st.integers(2, 5))
    cells = [["."] * width for _ in range(height)]
    sx, gx = draw(st.lists(st.integers(0, width - 1), min_size=2, max_size=2, unique=True))
    cells[0][sx], cells[0][gx] = "S", "G"
    free = [(x, y) for y in range(height) for x in range(width) if cells[y][x] == "."]
    n_keys = draw(st.integers(0, min(3, len(free))))
    chosen = draw(st.permutations(free))
    for k in range(n_keys):
        x, y = chosen[k]
        cells[y][x] = str(k + 1)
    for x, y in chosen[n_keys:]:
        if y > 0:
            kind = draw(st.sampled_from([".", "#", "door"] if n_keys else [".", "#"]))
            if kind == "door":
                cells[y][x] = chr(ord("A") + draw(st.integers(0, n_keys - 1)))
            else:
                cells[y][x] = kind
    dyn = build_dynamics(parse_map("\n".join("".join(r) for r in cells), "small"))
    keys = draw(st.lists(st.integers(1, n_keys), unique=True, max_size=n_keys)) if n_keys else []
    names = [f"key{k}" for k in keys]
    pairs = [(i, j) for i in range(len(names)) for j in range(i + 1, len(names))]
    edges = draw(st.lists(st.sampled_from(pairs), unique=True)) if pairs else []
    return dyn, SubgoalGraph.from_indices(names, [list(e) for e in edges])


MAP_CELLS = "#......123AB"
"""Cells of near-valid maps besides the start and goal: mostly floor, walls, keys and doors."""

MAP_JUNK = " x\t\ufeff\x0c\u2028a!;"
"""Characters that a map row may not hold (or that start a directive or comment line)."""

door_lines = st.builds(
    lambda word, letter, keys: " ".join([word, letter, *keys]),
    st.sampled_from(["!door", "!door", "!door", "!dor", "!"]),
    st.sampled_from(["A", "A", "B", "B", "C", "S", "G", "a", "AB", "1"]),
    st.lists(st.sampled_from(["1", "2", "3", "1", "2", "0", "10", "x", "\u0661"]), max_size=3),
)
"""A ``!door`` line, often valid, sometimes misspelt or naming a bad letter or key."""
extra_lines = st.one_of(st.just("; comment"), st.just(""), st.just("   "), door_lines)
line_breaks = st.sampled_from(["\n", "\r\n", "\r"])


@st.composite
def near_valid_map_texts(draw: st.DrawFn) -> str:
    """A near-valid map text, often valid: a grid with one S and one G, sometimes damaged.

    The grid is drawn from floor, wall, key and door cells; the start and the goal are placed
    on distinct cells; then, with some probability, a cell is replaced by a stray character or
    a start/goal, a row is cut or lengthened, and directive, comment and blank lines are mixed
    in. The goal need not be reachable (for the fuzzing of the parser and the tables).
    """
    width, height = draw(st.integers(2, 6)), draw(st.integers(1, 4))
    grid = [[draw(st.sampled_from(MAP_CELLS)) for _ in range(width)] for _ in range(height)]
    cells = [(x, y) for y in range(height) for x in range(width)]
    start, goal = draw(st.permutations(cells))[:2]
    grid[start[1]][start[0]], grid[goal[1]][goal[0]] = "S", "G"
    for _ in range(draw(st.integers(0, 2))):
        x, y = draw(st.sampled_from(cells))
        grid[y][x] = draw(st.sampled_from(MAP_JUNK + "SG"))
    lines = ["".join(row) for row in grid]
    if draw(st.integers(0, 4)) == 0:
        y = draw(st.integers(0, height - 1))
        lines[y] = lines[y][: draw(st.integers(0, width + 1))] + draw(st.sampled_from(["", "."]))
    for extra in draw(st.lists(extra_lines, max_size=3)):
        lines.insert(draw(st.integers(0, len(lines))), extra)
    text = draw(line_breaks).join(lines)
    return text + draw(st.sampled_from(["", "\n", "\r\n"]))


@st.composite
def map_file_bytes(draw: st.DrawFn) -> bytes:
    """Arbitrary bytes, or a near-valid map's UTF-8 with a few arbitrary bytes spliced in."""
    if draw(st.booleans()):
        return draw(st.binary(max_size=200))
    data = bytearray(draw(near_valid_map_texts()).encode("utf-8"))
    for junk in draw(st.lists(st.binary(min_size=1, max_size=2), max_size=2)):
        at = draw(st.integers(0, len(data)))
        data[at:at] = junk
    return bytes(data)


# ---------------------------------------------------------------- trials on random worlds


@st.composite
def subgoal_graphs(draw: st.DrawFn, key_ids: tuple[int, ...]) -> SubgoalGraph:
    """A random subgoal DAG over some of the world's keys (``keyK``), indexed in random order."""
    dag = draw(dags(min_n=min(1, len(key_ids)), max_n=len(key_ids)))
    chosen = draw(st.permutations(key_ids))[: len(dag.names)]
    rename = {name: f"key{k}" for name, k in zip(dag.names, chosen, strict=True)}
    rename[GOAL] = GOAL
    return SubgoalGraph(
        [rename[name] for name in dag.names], [(rename[u], rename[v]) for u, v in dag.edges]
    )


@st.composite
def learn_configs(
    draw: st.DrawFn, n: int, max_episodes: int = 8, max_steps: int = 40
) -> LearnConfig:
    """Parameters in their domains (often the paper's), a seed, a control mode, a selector."""
    episodes = draw(st.one_of(st.just(max_episodes), st.integers(1, max_episodes)))
    delta = draw(
        st.one_of(
            st.none(),
            st.lists(
                st.one_of(st.sampled_from([0.01, 0.005, 1.0]), st.floats(1e-3, 1.0)),
                min_size=n,
                max_size=n,
            ).map(tuple),
        )
    )
    return LearnConfig(
        episodes=episodes,
        seed=draw(st.one_of(st.integers(0, 2**64 - 1), st.sampled_from([0, 2**64 - 1]))),
        alpha=draw(st.one_of(st.sampled_from([1.0, 0.5, 0.05]), st.floats(1e-3, 1.0))),
        gamma=draw(st.one_of(st.sampled_from([0.9, 0.99, 0.5, 0.0]), st.floats(0.0, 0.999))),
        temperature=draw(st.one_of(st.sampled_from([0.1, 1e-3, 10.0]), st.floats(1e-4, 1e3))),
        beta=draw(st.one_of(st.sampled_from([0.99, 0.5, 1e-3]), st.floats(1e-6, 0.999))),
        delta=delta,
        max_steps=draw(st.one_of(st.just(max_steps), st.integers(1, max_steps))),
        control=draw(st.sampled_from(CONTROLS)),
        selector=draw(st.sampled_from(SELECTORS)),
        epsilon=draw(st.one_of(st.sampled_from([0.0, 0.1, 1.0]), st.floats(0.0, 1.0))),
    )


@dataclass(frozen=True)
class TrialCase:
    """A world's dynamics, a subgoal graph over its keys and a config."""

    dynamics: Dynamics
    graph: SubgoalGraph
    config: LearnConfig
    text: str


@st.composite
def trial_cases(draw: st.DrawFn, max_episodes: int = 8, max_steps: int = 40) -> TrialCase:
    """A random world (``worlds`` or ``gated_worlds``), a random subgoal DAG over its keys and
    random parameters."""
    world = draw(st.one_of(worlds(), gated_worlds()))
    graph = draw(subgoal_graphs(world.key_ids))
    config = draw(learn_configs(graph.n, max_episodes, max_steps))
    return TrialCase(build_dynamics(parse_map(world.text, "random")), graph, config, world.text)
