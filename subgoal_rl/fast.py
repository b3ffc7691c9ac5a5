"""The compiled engine: the loop of :func:`subgoal_rl.learner.run_trial`, written once for numba.

It runs the same learning step in the same arithmetic order as the reference engine and so
returns the same :class:`~subgoal_rl.learner.TrialResult`, bit for bit (``proofs_tests/
test_fast.py``). What the two engines share is not written again here: the world tables
(:class:`~subgoal_rl.worlds.dynamics.Dynamics`), the graph's update order and R_i
(:class:`~subgoal_rl.graph.SubgoalGraph`), parameter checking and delta
(:meth:`~subgoal_rl.config.LearnConfig.checked`), the subgoal keys
(:func:`~subgoal_rl.learner.subgoal_keys`), the splitmix64 constants and the flush threshold.

The numerics the reference fixes and this kernel keeps (``spec/numerics.md``): splitmix64 in
uint64 arithmetic, U = (z >> 11) * 2^-53; the softmax draw with max subtraction, the C library's
``exp`` (``math.exp``, never a vectorised exp), sums in ascending action order and the strict
``<`` search; ``v = q[a]; v += (c_i d_i) Q_i(s, a)`` in ascending i; the Q update
``q + alpha * (target - q)``; the control in :meth:`~subgoal_rl.graph.SubgoalGraph.update_order`
with Q~_i from the coefficients as already updated, I-3 verdicts, d° per I-4 and the flush to
zero below the smallest normal double (I-5). numba compiles without ``fastmath``, so no
reassociation and no fused multiply-add.

Speed: the helpers are inlined (numba ``inline="always"``), because a compiled call that takes
arrays costs an atomic reference count increment and decrement per array per call (about a
third of the step time, measured with ``perf``); for the same reason the kernel takes its arrays
out of its named tuples (:class:`GridWorld`, :class:`Control`, :class:`Learnt`,
:class:`History`) once per call, not per step, and ``error_model="numpy"`` removes the
division-by-zero exception paths (see :func:`_jit`). The helpers, the tuples and the chunked
driver (:func:`run_chunks`) serve this kernel and the tabulated path's
(:mod:`subgoal_rl.gym.compiled`).

Cost per learning step (``docs/performance.md``): O(nA) for Q_A, O(A) for the draw (A calls of
``exp``, one fewer when an action value equals the maximum: exp(0.0) == 1.0), O(nA) for the Q
and Q_i updates, and for the control O(nA) plus, for each subgoal whose preconditions can hold,
O(|R_i| A) for Q~_i. The products c_j d_j are kept up to date (O(1) per change), so Q~_i costs
|R_i| A multiply-adds, the least the fixed summation order allows: two Q~ with different R_i
share no partial sum, because each must start from Q(s, .) and add its own terms in ascending j.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, TypeVar, cast

import numba
import numpy as np
import numpy.typing as npt

from subgoal_rl.config import LearnConfig, TrialConfig
from subgoal_rl.engine import choose_numba_cache
from subgoal_rl.equations import SMALLEST_NORMAL
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult, subgoal_keys
from subgoal_rl.rng import GOLDEN_GAMMA, MASK64, MIX1, MIX2, TWO_POW_MINUS_53
from subgoal_rl.validate import FloatArray, IntArray
from subgoal_rl.worlds.dynamics import Dynamics

_F = TypeVar("_F", bound=Callable[..., Any])
BoolArray = npt.NDArray[np.bool_]


CHUNK_EPISODES = 1 << 14
"""Episodes per kernel call (bounds the history buffers; the result does not depend on it)."""
PROGRESS_CHUNK_EPISODES = 64
"""Episodes per kernel call when a progress callback is given."""

_GOLDEN = np.uint64(GOLDEN_GAMMA)
_M1 = np.uint64(MIX1)
_M2 = np.uint64(MIX2)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TINY = SMALLEST_NORMAL

choose_numba_cache(numba.config)  # before the first @_jit: numba picks the folder there


def _jit(fn: _F) -> _F:
    """Compile ``fn`` with numba in nopython mode, cached on disk: ``@njit(cache=True)``.

    ``error_model="numpy"``: a float division by zero would give inf or nan instead of raising.
    No division here can have a zero divisor (T > 0; Q_i(s, a) > Q_i(s, a~*) strictly, and
    with gradual underflow distinct doubles have a non-zero difference; c_i == 0 is tested
    first; the epsilon-greedy division runs only when U < epsilon, so epsilon > 0), so the
    results are those of Python's arithmetic, without the exception paths that would keep
    numba from removing reference counting from the loop.
    """
    return cast(_F, numba.njit(cache=True, error_model="numpy")(fn))


def _jit_inline(fn: _F) -> _F:
    """As :func:`_jit`, and inlined into its callers by numba (``inline="always"``).

    A call to a compiled function that takes arrays costs a reference count increment and
    decrement (atomic) per array; inlined, numba removes them.
    """
    return cast(_F, numba.njit(cache=True, error_model="numpy", inline="always")(fn))


@_jit
def _splitmix64(state: np.uint64) -> tuple[np.uint64, float]:
    """Advance splitmix64 once: return (new state, U = (z >> 11) * 2^-53) (I-11)."""
    state = state + _GOLDEN
    z = state
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    z = z ^ (z >> _S31)
    return state, np.float64(z >> _S11) * TWO_POW_MINUS_53


@_jit_inline
def _composite_rows(
    v: FloatArray,
    q: FloatArray,
    r: int,
    q_sub: FloatArray,
    w: FloatArray,
    base: int,
    m: int,
    skip_zero: bool,
) -> None:
    """Write Q_A into ``v``, Eq. (5), from the rows of one state, read in place.

    v = q[r, a]; v += w_i * q_sub[i, base + (m >> i & 1), a], i ascending. The grid engine's
    rows are the state's own (:func:`_composite`); the tabulated path's are Q's row of the
    state and Q_i's row of (x, bit i of the mask). ``w_i`` is c_i * d_i.

    With ``skip_zero`` False every term is added, w_i == 0.0 included, as
    :func:`subgoal_rl.equations.composite_q` adds it (skipping it would keep a -0.0 of Q where
    the equations give +0.0). With ``skip_zero`` True (the tabulated path) a term with
    w_i == 0.0 is left out: with Q_i finite and >= 0, as a trial's are, v then differs from the
    equations' at most in the sign of a zero, which no draw reads (:func:`_softmax`,
    :func:`_argmax` and :func:`_epsilon_greedy_draw` compare and subtract, where -0.0 and +0.0
    give the same results).
    """
    n_actions = v.shape[0]
    for a in range(n_actions):
        v[a] = q[r, a]
    for i in range(w.shape[0]):
        wi = w[i]
        if skip_zero and wi == 0.0:
            continue
        ri = base + (m >> i & 1)
        for a in range(n_actions):
            v[a] += wi * q_sub[i, ri, a]


@_jit_inline
def _composite(v: FloatArray, q: FloatArray, q_sub: FloatArray, w: FloatArray, s: int) -> None:
    """Write Q_A(s, .) into ``v``, Eq. (5), on tables indexed by the state (the grid engine)."""
    _composite_rows(v, q, s, q_sub, w, s, 0, False)


@_jit_inline
def _q_tilde(
    qt: FloatArray,
    basis: FloatArray,
    q_sub: FloatArray,
    w: FloatArray,
    ds_ptr: IntArray,
    ds_idx: IntArray,
    i: int,
    s: int,
) -> None:
    """Write Q~_i(s, .) into ``qt``, Eq. (6): Q + sum_{j in R_i} w_j Q_j, j ascending.

    R_i is ``ds_idx[ds_ptr[i]:ds_ptr[i + 1]]``, ascending; ``basis`` is Q (or Q_F, E-1).
    """
    n_actions = qt.shape[0]
    for a in range(n_actions):
        qt[a] = basis[s, a]
    for p in range(ds_ptr[i], ds_ptr[i + 1]):
        j = ds_idx[p]
        wj = w[j]
        for a in range(n_actions):
            qt[a] += wj * q_sub[j, s, a]


@_jit_inline
def _argmax(v: FloatArray) -> int:
    """The lowest index of the maximum of ``v`` (finite values)."""
    best = 0
    for a in range(1, v.shape[0]):
        if v[a] > v[best]:
            best = a
    return best


@_jit_inline
def _row_max(table: FloatArray, s: int) -> float:
    """max_b table[s, b] of Q."""
    m: float = table[s, 0]
    for b in range(1, table.shape[1]):
        if table[s, b] > m:
            m = table[s, b]
    return m


@_jit_inline
def _sub_row_max(table: FloatArray, i: int, s: int) -> float:
    """max_b table[i, s, b] of Q_i (no array view: views cost reference counting)."""
    m: float = table[i, s, 0]
    for b in range(1, table.shape[2]):
        if table[i, s, b] > m:
            m = table[i, s, b]
    return m


@_jit_inline
def _epsilon_greedy_draw(v: FloatArray, epsilon: float, u: float) -> int:
    """The draw of :func:`subgoal_rl.rng.epsilon_greedy_draw` (I-15)."""
    n_actions: int = v.shape[0]
    if u < epsilon:
        return min(n_actions - 1, int(u / epsilon * n_actions))
    return _argmax(v)


@_jit_inline
def _softmax(v: FloatArray, weights: FloatArray, temperature: float, u: float) -> int:
    """The draw of :func:`subgoal_rl.rng.softmax_draw` (I-11): max subtracted, ``math.exp``.

    ``weights`` receives exp((v[b] - max) / T); exp(0.0) == 1.0, so the maximum takes no call.
    """
    n_actions: int = v.shape[0]
    m = v[0]
    for b in range(1, n_actions):
        if v[b] > m:
            m = v[b]
    total = 0.0
    for b in range(n_actions):
        weights[b] = 1.0 if v[b] == m else math.exp((v[b] - m) / temperature)
        total += weights[b]
    threshold = u * total
    acc = 0.0
    for b in range(n_actions):
        acc += weights[b]
        if threshold < acc:
            return b
    return n_actions - 1


@_jit_inline
def _conflict(q_sub: FloatArray, i: int, s: int, qt: FloatArray, star: int) -> tuple[bool, float]:
    """Whether A_i(s) is non-empty, and m, the minimum of (15)'s quotients over it (I-4).

    As :func:`subgoal_rl.equations.d_circ`: ascending a, strict ``<``, m = +inf for an empty
    A_i(s), and a difference that overflows recomputed from halved operands (N-6).
    """
    qi_star = q_sub[i, s, star]
    m = math.inf
    harmful = False
    for a in range(qt.shape[0]):
        if q_sub[i, s, a] > qi_star:
            harmful = True
            num = qt[star] - qt[a]
            den = q_sub[i, s, a] - qi_star
            if math.isinf(num) or math.isinf(den):
                num = 0.5 * qt[star] - 0.5 * qt[a]
                den = 0.5 * q_sub[i, s, a] - 0.5 * qi_star
            ratio = num / den
            if ratio < m:
                m = ratio
    return harmful, m


@_jit_inline
def _d_circ(m: float, c_i: float) -> float:
    """d°_i = m / c_i, +inf when c_i == 0 or m is +inf (Eq. (15), I-4)."""
    return math.inf if c_i == 0.0 or math.isinf(m) else m / c_i


@_jit_inline
def _reduce_c(c_i: float, beta: float) -> float:
    """c_i := beta c_i, flushed below the smallest normal (Eq. (11), I-5)."""
    ci = beta * c_i
    return 0.0 if ci < _TINY else ci


@_jit_inline
def _update_d(d_i: float, d_circ: float, delta_i: float) -> float:
    """Eq. (16): d_i moved towards d°_i when d_i > d°_i, clamped (N-9) and flushed (I-5)."""
    if not d_i > d_circ:
        return d_i
    di = (1.0 - delta_i) * d_i + delta_i * d_circ
    di = d_i if di > d_i else (d_circ if di < d_circ else di)
    return 0.0 if di < _TINY else di


@_jit_inline
def _control(
    s: int,
    basis: FloatArray,
    q_sub: FloatArray,
    c: FloatArray,
    d: FloatArray,
    w: FloatArray,
    order: IntArray,
    ds_ptr: IntArray,
    ds_idx: IntArray,
    beta: float,
    delta: FloatArray,
    update_c: bool,
    update_d: bool,
    qt: FloatArray,
    tally: IntArray,
) -> None:
    """One control step at s (Fig. 3, :func:`subgoal_rl.control.control_step`), in place.

    Eqs. (6)-(16) with I-3, I-4, I-5 and I-6; ``w`` (c_i d_i) is kept equal to c * d;
    ``tally[i, 0]`` / ``tally[i, 1]`` count the redundant / harmful verdicts (E-3).
    R_i is ``ds_idx[ds_ptr[i]:ds_ptr[i + 1]]``, ascending. ``basis`` is Q, or Q_F under
    extension E-1 (Q~^F_i of (E-1.2) in place of Q~_i).
    """
    for k in range(order.shape[0]):
        i = order[k]
        if not _sub_row_max(q_sub, i, s) > 0.0:  # (9), first half: Q~_i is not needed
            continue
        _q_tilde(qt, basis, q_sub, w, ds_ptr, ds_idx, i, s)  # (6)
        star = _argmax(qt)  # (7)
        if not qt[star] > 0.0:  # (9), second half
            continue
        harmful, m = _conflict(q_sub, i, s, qt, star)  # (15)
        tally[i, 1 if harmful else 0] += 1
        if not harmful:  # redundant: (11)
            if update_c:
                c[i] = _reduce_c(c[i], beta)
                w[i] = c[i] * d[i]
        elif update_d:  # harmful: (15), (16)
            d[i] = _update_d(d[i], _d_circ(m, c[i]), delta[i])
            w[i] = c[i] * d[i]


@_jit_inline
def _greedy_length(
    nxt: IntArray,
    term: npt.NDArray[np.bool_],
    start: int,
    q: FloatArray,
    q_sub: FloatArray,
    w: FloatArray,
    max_steps: int,
    seen: IntArray,
    mark: int,
    v: FloatArray,
) -> int:
    """The greedy rollout of :func:`subgoal_rl.learner.greedy_rollout`; -1 for None (I-12).

    ``seen[s] == mark`` marks the states of this rollout (``mark`` is new for every rollout,
    so ``seen`` is never cleared).
    """
    s = start
    seen[s] = mark
    for t in range(1, max_steps + 1):
        _composite(v, q, q_sub, w, s)
        a = _argmax(v)
        if term[s, a]:
            return t
        s = nxt[s, a]
        if seen[s] == mark:
            return -1
        seen[s] = mark
    return -1


class GridWorld(NamedTuple):
    """The grid world as :func:`_run_episodes` reads it.

    The tables of :class:`~subgoal_rl.worlds.dynamics.Dynamics`, each (S, A), and the key of
    each subgoal.
    """

    next_state: IntArray
    reward: FloatArray
    terminal: BoolArray
    picked: IntArray
    keys: IntArray
    """Subgoal i is "key ``keys[i]`` picked up", shape (n,)."""


class Control(NamedTuple):
    """The subgoal graph as the control step reads it (both kernels).

    ``order`` is :meth:`~subgoal_rl.graph.SubgoalGraph.update_order`; R_i is
    ``ds_idx[ds_ptr[i]:ds_ptr[i + 1]]`` (:func:`downstream_arrays`); ``delta`` is delta_i.
    """

    order: IntArray
    ds_ptr: IntArray
    ds_idx: IntArray
    delta: FloatArray


class Params(NamedTuple):
    """A trial's scalar parameters as both kernels read them (:func:`kernel_params`).

    ``optimal_length`` -1 is unknown (no episode counts as optimal); ``max_steps`` is the
    horizon of an episode and of the greedy rollout; ``slip`` is read by the grid kernel
    only (extension E-2), ``shaping`` by the tabulated one only.
    """

    alpha: float
    gamma: float
    temperature: float
    beta: float
    epsilon: float
    slip: float
    start: int
    optimal_length: int
    max_steps: int
    episodes: int
    max_episodes: int
    softmax: bool
    update_c: bool
    update_d: bool
    controlled: bool
    goal: bool
    shaping: bool


class Learnt(NamedTuple):
    """What a trial carries from one kernel call to the next (both kernels).

    Q, the Q_i, Q_F of extension E-1 (one unread row without it), c, d, ``rng`` the
    splitmix64 state (shape (1,)), ``counters`` (episodes done, steps, first arrival, first
    optimal; -1 for None) and ``tally``, the redundant / harmful verdicts per subgoal (E-3).
    """

    q: FloatArray
    q_sub: FloatArray
    q_f: FloatArray
    c: FloatArray
    d: FloatArray
    rng: npt.NDArray[np.uint64]
    counters: IntArray
    tally: IntArray


class History(NamedTuple):
    """Per-episode records: row k is the k-th episode of a kernel call (or of the trial).

    c and d after the episode, shape (episodes, n), and the greedy length after it (-1: the
    rollout failed). :func:`run_chunks` joins the calls' records into the trial's.
    """

    c: FloatArray
    d: FloatArray
    lengths: IntArray


@_jit
def _run_episodes(world: GridWorld, ctrl: Control, p: Params, learnt: Learnt, out: History) -> int:
    """Run episodes of the trial until it ends or ``out`` is full; return how many ran.

    The loop of :func:`subgoal_rl.learner.run_trial` on a grid world, ``learnt`` updated in
    place. With ``p.goal`` (extension E-1) Q_F is learnt after the Q_i and judged against.
    The arrays are taken out of the tuples once, here: taken out per step, each would cost
    a reference count increment and decrement (see the module doc).
    """
    nxt, rew, term, picked, keys = world
    q, q_sub, q_f, c, d, rng, counters, tally = learnt
    order, ds_ptr, ds_idx, delta = ctrl
    c_hist, d_hist, lengths = out
    basis = q_f if p.goal else q
    n, n_actions = c.shape[0], q.shape[1]
    v, weights, w = np.empty(n_actions), np.empty(n_actions), c * d
    seen = np.zeros(nxt.shape[0], dtype=np.int64)
    state = rng[0]
    episode, steps = counters[0], counters[1]
    first_arrival, first_optimal = counters[2], counters[3]
    ran = 0
    while ran < c_hist.shape[0] and (
        episode < p.episodes or (first_optimal < 0 and episode < p.max_episodes)
    ):
        s = p.start
        for _ in range(p.max_steps):
            _composite(v, q, q_sub, w, s)  # Q_A(s_t, .), Eq. (5)
            state, u = _splitmix64(state)
            if p.softmax:
                a = _softmax(v, weights, p.temperature, u)
            else:
                a = _epsilon_greedy_draw(v, p.epsilon, u)
            x = a  # the executed action: a, or its slip (extension E-2)
            if p.slip > 0.0:
                state, us = _splitmix64(state)
                if not us < 1.0 - p.slip:
                    x = (a + 1) % 4 if us < 1.0 - 0.5 * p.slip else (a + 3) % 4
            s2, done, key = nxt[s, x], term[s, x], picked[s, x]
            target = rew[s, x] if done else rew[s, x] + p.gamma * _row_max(q, s2)  # (3)
            q[s, a] = q[s, a] + p.alpha * (target - q[s, a])
            for i in range(n):  # (4), i ascending, virtual reward I-2
                r = 1.0 if key == keys[i] else 0.0
                target = r if done else r + p.gamma * _sub_row_max(q_sub, i, s2)
                q_sub[i, s, a] = q_sub[i, s, a] + p.alpha * (target - q_sub[i, s, a])
            if p.goal:  # Q_F by (4) with r_F of (E-1.1)
                r = 1.0 if done else 0.0
                target = r if done else r + p.gamma * _row_max(q_f, s2)
                q_f[s, a] = q_f[s, a] + p.alpha * (target - q_f[s, a])
            if p.controlled:  # I-7
                _control(s, basis, q_sub, c, d, w, order, ds_ptr, ds_idx, p.beta, delta,
                         p.update_c, p.update_d, weights, tally)  # fmt: skip
            steps += 1
            s = s2
            if done:
                break
        episode += 1
        for i in range(n):
            c_hist[ran, i] = c[i]
            d_hist[ran, i] = d[i]
        length = _greedy_length(nxt, term, p.start, q, q_sub, w, p.max_steps, seen, episode, v)
        lengths[ran] = length
        if length >= 0 and first_arrival < 0:
            first_arrival = episode
        if length == p.optimal_length and first_optimal < 0:
            first_optimal = episode
        ran += 1
    rng[0] = state
    counters[0], counters[1] = episode, steps
    counters[2], counters[3] = first_arrival, first_optimal
    return ran


def downstream_arrays(graph: SubgoalGraph) -> tuple[IntArray, IntArray]:
    """R_i of every subgoal as CSR index arrays: R_i = idx[ptr[i]:ptr[i + 1]], ascending.

    Args:
        graph: the subgoal graph.

    Returns:
        (ptr, idx): ptr of shape (n + 1,), idx of shape (sum of |R_i|,), both int64.
    """
    sets = [sorted(graph.downstream(i)) for i in range(graph.n)]
    ptr = np.zeros(graph.n + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(r) for r in sets], dtype=np.int64)
    idx = np.array([j for r in sets for j in r], dtype=np.int64)
    return ptr, idx


def run_trial(
    dynamics: Dynamics,
    graph: SubgoalGraph,
    config: LearnConfig | TrialConfig,
    *,
    progress: Callable[[int], None] | None = None,
) -> TrialResult:
    """Run one learning trial with the compiled engine (same results as the reference's).

    Args:
        dynamics: the world's tables.
        graph: the subgoal graph (subgoals named keyK).
        config: the parameters.
        progress: called with the 1-based episode number after each episode, in order; the
            kernel runs episodes in chunks of :data:`PROGRESS_CHUNK_EPISODES`, so the calls for
            a chunk come when the chunk is done.

    Returns:
        The trial's results, identical to :func:`subgoal_rl.learner.run_trial`'s.

    Raises:
        ParameterError: invalid parameters, or a rejected candidate of E-1 (reference only).
        GraphError: a subgoal that is not a key on this map.
    """
    cfg = config.checked(graph)
    return _run(dynamics, graph, cfg, subgoal_keys(graph, dynamics), progress)


def run_with_keys(
    dynamics: Dynamics,
    graph: SubgoalGraph,
    config: LearnConfig | TrialConfig,
    keys: Sequence[int],
    *,
    progress: Callable[[int], None] | None = None,
) -> TrialResult:
    """:func:`run_trial` with the key of each subgoal given: subgoal i is "key keys[i] picked up".

    For worlds built as :class:`~subgoal_rl.worlds.maps.GridMap` objects with key ids the map
    format cannot write (above 9), as in the scaling study; the graph's names are then free.

    Raises:
        ParameterError: invalid parameters.
        GraphError: ``keys`` not one key id of the map per subgoal.
    """
    cfg = config.checked(graph)
    if len(keys) != graph.n or not set(keys) <= set(dynamics.grid.keys):
        raise GraphError(
            f"keys must give one key of the map per subgoal ({graph.n}), got {list(keys)}; "
            f"keys on the map: {list(dynamics.grid.key_ids)}"
        )
    return _run(dynamics, graph, cfg, keys, progress)


def kernel_params(
    cfg: TrialConfig, n: int, *, start: int, optimal_length: int, max_steps: int,
    shaping: bool = False,
) -> Params:  # fmt: skip
    """The kernels' :class:`Params` of a checked config.

    Args:
        cfg: the checked config.
        n: the number of subgoals the kernel learns (0: the control never runs).
        start: the start state.
        optimal_length: the optimal episode length, -1 if unknown.
        max_steps: the horizon of an episode (``cfg.max_steps`` or the environment's limit).
        shaping: the shaping baseline (the tabulated kernel only).

    Returns:
        The parameters as numba types them: float64, int64 and booleans.
    """
    return Params(
        alpha=float(cfg.alpha),
        gamma=float(cfg.gamma),
        temperature=float(cfg.temperature),
        beta=float(cfg.beta),
        epsilon=float(cfg.epsilon),
        slip=float(cfg.slip),
        start=int(start),
        optimal_length=int(optimal_length),
        max_steps=int(max_steps),
        episodes=int(cfg.episodes),
        max_episodes=int(cfg.max_episodes),
        softmax=cfg.selector == "softmax",
        update_c=bool(cfg.update_c),
        update_d=bool(cfg.update_d),
        controlled=bool(n > 0 and cfg.controlled),
        goal=bool(cfg.learns_goal),
        shaping=bool(shaping),
    )


def control_arrays(graph: SubgoalGraph | None, delta: Sequence[float]) -> Control:
    """The kernels' :class:`Control` of a graph.

    Args:
        graph: the subgoal graph; None: no subgoals (the shaping baseline).
        delta: delta_i of each subgoal (:meth:`~subgoal_rl.config.LearnConfig.checked`).

    Returns:
        The update order, R_i as CSR arrays (:func:`downstream_arrays`) and delta.
    """
    if graph is None:
        return Control(np.zeros(0, np.int64), np.zeros(1, np.int64), np.zeros(0, np.int64),
                       np.zeros(0, np.float64))  # fmt: skip
    ds_ptr, ds_idx = downstream_arrays(graph)
    order = np.array(graph.update_order(), dtype=np.int64)
    return Control(order, ds_ptr, ds_idx, np.array(delta, dtype=np.float64))


def fresh_learnt(q_rows: int, sub_rows: int, n_actions: int, n: int, cfg: TrialConfig) -> Learnt:
    """A trial's :class:`Learnt` before its first episode.

    Args:
        q_rows: the rows of Q (and of Q_F, when the config learns it).
        sub_rows: the rows of each Q_i.
        n_actions: the columns of every table.
        n: the number of subgoals.
        cfg: the checked config (its seed and whether it learns Q_F).

    Returns:
        Zero tables, c = d = 1, the seed's splitmix64 state, no episode done, no verdict.
    """
    return Learnt(
        q=np.zeros((q_rows, n_actions)),
        q_sub=np.zeros((n, sub_rows, n_actions)),
        q_f=np.zeros((q_rows if cfg.learns_goal else 1, n_actions)),
        c=np.ones(n),
        d=np.ones(n),
        rng=np.array([cfg.seed & MASK64], dtype=np.uint64),
        counters=np.array([0, 0, -1, -1], dtype=np.int64),
        tally=np.zeros((n, 2), dtype=np.int64),
    )


def run_chunks(
    kernel: Callable[[History], int],
    counters: IntArray,
    max_episodes: int,
    n: int,
    progress: Callable[[int], None] | None,
) -> History:
    """Call a kernel on fresh histories until the trial ends; return the whole history.

    Args:
        kernel: runs episodes into the history it is given and returns how many ran.
        counters: the trial's :attr:`Learnt.counters` (``counters[0]``: episodes done).
        max_episodes: the most episodes of the trial.
        n: the number of subgoals (the width of c and d).
        progress: called with the 1-based episode number after each episode, in order, a
            chunk of :data:`PROGRESS_CHUNK_EPISODES` at a time (None: chunks of
            :data:`CHUNK_EPISODES`, no calls).

    Returns:
        c, d and the greedy lengths of every episode of the trial.
    """
    chunk = CHUNK_EPISODES if progress is None else PROGRESS_CHUNK_EPISODES
    parts: list[History] = []
    while (size := min(chunk, max_episodes - int(counters[0]))) > 0:
        out = History(np.empty((size, n)), np.empty((size, n)), np.empty(size, dtype=np.int64))
        done_before = int(counters[0])
        ran = kernel(out)
        parts.append(History(out.c[:ran], out.d[:ran], out.lengths[:ran]))
        if progress is not None:
            for episode in range(done_before + 1, done_before + ran + 1):
                progress(episode)
        if ran < size:
            break
    episodes = int(counters[0])
    return History(
        np.concatenate([part.c for part in parts]).reshape(episodes, n),
        np.concatenate([part.d for part in parts]).reshape(episodes, n),
        np.concatenate([part.lengths for part in parts]),
    )


def _run(
    dynamics: Dynamics,
    graph: SubgoalGraph,
    cfg: TrialConfig,
    keys: Sequence[int],
    progress: Callable[[int], None] | None,
) -> TrialResult:
    """The trial on the kernel, ``cfg`` already checked, ``keys`` the key id of each subgoal.

    Raises:
        ParameterError: ``cfg`` has a rejected candidate of E-1 (reference engine only).
    """
    if cfg.judgement not in ("paper", "goal"):
        raise ParameterError(
            f"the extension {', '.join(cfg.extensions)} runs on the reference engine only"
        )
    world = GridWorld(
        np.ascontiguousarray(dynamics.next_state, dtype=np.int64),
        np.ascontiguousarray(dynamics.reward, dtype=np.float64),
        np.ascontiguousarray(dynamics.terminal, dtype=np.bool_),
        np.ascontiguousarray(dynamics.picked, dtype=np.int64),
        np.array(keys, dtype=np.int64),
    )
    ctrl = control_arrays(graph, cfg.delta)
    params = kernel_params(
        cfg, graph.n, start=dynamics.start, optimal_length=dynamics.optimal_length,
        max_steps=cfg.max_steps,
    )  # fmt: skip
    learnt = fresh_learnt(dynamics.n_states, dynamics.n_states, dynamics.n_actions, graph.n, cfg)
    history = run_chunks(
        lambda out: int(_run_episodes(world, ctrl, params, learnt, out)),
        learnt.counters,
        cfg.max_episodes,
        graph.n,
        progress,
    )
    counters = learnt.counters
    return TrialResult(
        first_arrival=None if counters[2] < 0 else int(counters[2]),
        first_optimal=None if counters[3] < 0 else int(counters[3]),
        optimal_length=dynamics.optimal_length,
        greedy_lengths=[None if k < 0 else int(k) for k in history.lengths.tolist()],
        c=history.c,
        d=history.d,
        q_f=learnt.q_f if cfg.learns_goal else None,
        steps=int(counters[1]),
        verdicts=learnt.tally,
        q=learnt.q,
        q_sub=learnt.q_sub,
    )
