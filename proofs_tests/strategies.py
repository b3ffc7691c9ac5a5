"""Hypothesis strategies that CONSTRUCT the cases of the property checks (no filtering).

Action values come from a mix of small integers (to produce argmax ties) and bounded floats
(including subnormals); ``dyadic_*`` strategies draw values on a binary grid coarse enough that
every sum and product of the equations is exact in binary64, so algebraic identities such as
linearity can be asserted with ``==``. The state strategies build a subgoal's pair
(Q_i(s, .), Q~_i(s, .)) that is harmful, redundant or fails the preconditions (9) by
construction, and ``dags`` builds random valid subgoal graphs together with their edge lists.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st

from subgoal_rl.graph import GOAL, SubgoalGraph
from subgoal_rl.validate import FloatArray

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
