"""The compiled learner on an environment's tables: the adapter's trial at the engine's speed.

:func:`run_tables` runs the loop of :func:`subgoal_rl.loop.run_episodes` on
:class:`~subgoal_rl.gym.tabulate.EnvTables` with the adapter's indexing
(:class:`subgoal_rl.gym.adapter.Tables`): Q by x (by (x, mask) for shaping), Q_i by
(x, bit i of mask), Q_F of extension E-1 by Q's row; rows are reported in the order the
adapter adds them (the order first reached by learning), so the result is the adapter's
:class:`~subgoal_rl.gym.adapter.AdapterResult`, bit for bit
(``proofs_tests/environments/test_tabulate.py``).

The arithmetic is the compiled engine's (:mod:`subgoal_rl.fast`): its helpers for the draws
and the row maxima; its control step ``_control``, run on the current state's rows copied
into one-row buffers (copies change no bit); the Q updates in its order; Q_A by
:func:`_composite_at`, ``_composite`` read through the row maps (copying the rows for it
ran gw2 at 0.48 of the fast engine's speed instead of 0.64); the softmax draw of its step
loop (:func:`_softmax`).
On a stochastic table each learning step draws its outcome with a second uniform by the outcome
draw of E-2.3 (:func:`_outcome`, the inlined copy of :func:`subgoal_rl.rng.outcome_draw`).
What the adapter adds is here too: a reward that depends on the step number (Minigrid's),
truncation, several subgoals achieved on one transition, the real return of each episode and
the shaping bonus.
"""

from __future__ import annotations

import hashlib
import math
import sys
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from subgoal_rl.config import LearnConfig, TrialConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.fast import (
    CHUNK_EPISODES,
    PROGRESS_CHUNK_EPISODES,
    _argmax,
    _control,
    _epsilon_greedy_draw,
    _jit,
    _jit_inline,
    _row_max,
    _splitmix64,
    _sub_row_max,
    downstream_arrays,
)
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym.adapter import (
    AdapterResult,
    Detector,
    Env,
    EnvState,
    StateKey,
    Tables,
    action_list,
    ordered_detectors,
    shaping_bonus,
    tabular_key,
)
from subgoal_rl.gym.tabulate import (
    DEFAULT_MAX_STATES,
    UNEXPLORED,
    EnvTables,
    shortest_length,
    stochastic_p,
    tabulate,
)
from subgoal_rl.loop import Progress, Transition, subgoal_walk
from subgoal_rl.rng import MASK64, SplitMix64, outcome_draw
from subgoal_rl.validate import FloatArray, IntArray

BoolArray = npt.NDArray[np.bool_]


@_jit_inline
def _gather(
    s: int,
    q: FloatArray,
    q_sub: FloatArray,
    q_row: IntArray,
    x_row: IntArray,
    mask: IntArray,
    gq: FloatArray,
    gsub: FloatArray,
) -> None:
    """Copy Q's row of state s into ``gq[0]`` and each Q_i's row into ``gsub[i, 0]``."""
    r = q_row[s]
    for a in range(q.shape[1]):
        gq[0, a] = q[r, a]
    base = 2 * x_row[s]
    m = mask[s]
    for i in range(q_sub.shape[0]):
        ri = base + (m >> i & 1)
        for a in range(q.shape[1]):
            gsub[i, 0, a] = q_sub[i, ri, a]


@_jit_inline
def _composite_at(
    v: FloatArray,
    q: FloatArray,
    q_sub: FloatArray,
    w: FloatArray,
    s: int,
    q_row: IntArray,
    x_row: IntArray,
    mask: IntArray,
) -> None:
    """:func:`subgoal_rl.fast._composite` on state s's rows: Q's ``q_row[s]``, Q_i's (x, bit i).

    Eq. (5) in the same order (v = Q(s, a), then += c_i d_i Q_i(s, a), i ascending, zero
    weights skipped), read in place: copying the rows first costs more than the sum.
    """
    n_actions = v.shape[0]
    r = q_row[s]
    for a in range(n_actions):
        v[a] = q[r, a]
    base = 2 * x_row[s]
    m = mask[s]
    for i in range(w.shape[0]):
        wi = w[i]
        if wi != 0.0:
            ri = base + (m >> i & 1)
            for a in range(n_actions):
                v[a] += wi * q_sub[i, ri, a]


@_jit_inline
def _visit(
    s: int,
    q_row: IntArray,
    x_row: IntArray,
    mask: IntArray,
    q_order: IntArray,
    sub_order: IntArray,
    added: IntArray,
) -> None:
    """Give state s's rows their places in the adapter's row order, if they have none yet.

    ``added[0]`` counts Q's rows, ``added[1 + i]`` Q_i's.
    """
    r = q_row[s]
    if q_order[r] < 0:
        q_order[r] = added[0]
        added[0] += 1
    base = 2 * x_row[s]
    m = mask[s]
    for i in range(sub_order.shape[0]):
        ri = base + (m >> i & 1)
        if sub_order[i, ri] < 0:
            sub_order[i, ri] = added[1 + i]
            added[1 + i] += 1


@_jit_inline
def _greedy_length(
    world: World,
    drawn: Drawn,
    q: FloatArray,
    q_sub: FloatArray,
    buffers: Buffers,
    seen: IntArray,
    mark: int,
    start: int,
    horizon: int,
    stochastic: bool,
) -> int:
    """The greedy walk of :func:`subgoal_rl.loop.greedy_walk`; -1 when it fails (I-12).

    ``seen[s] == mark`` marks the states of this walk (a new ``mark`` for every walk). On a
    stochastic table the outcomes are drawn by (E-2.3) with the rollout's own generator,
    seeded with ``drawn[6][0]`` at the start of every walk.
    """
    nxt, term, trunc, q_row, x_row, mask = (
        world[0],
        world[5],
        world[6],
        world[8],
        world[9],
        world[10],
    )
    v, w = buffers[0], buffers[2]
    probability, o_next, o_term = drawn[0], drawn[1], drawn[3]
    state = drawn[6][0]
    s = start
    seen[s] = mark
    for t in range(1, horizon + 1):
        _composite_at(v, q, q_sub, w, s, q_row, x_row, mask)
        a = _argmax(v)
        if stochastic:
            state, u = _splitmix64(state)
            k = _outcome(probability[s, a], u)
            if o_term[s, a, k]:
                return t
            s = o_next[s, a, k]
        else:
            if term[s, a]:
                return t
            if trunc[s, a]:
                return -1
            s = nxt[s, a]
        if seen[s] == mark:
            return -1
        seen[s] = mark
    return -1


@_jit_inline
def _softmax(v: FloatArray, scratch: FloatArray, temperature: float, u: float) -> int:
    """The draw of :func:`subgoal_rl.rng.softmax_draw`, as written out in :mod:`subgoal_rl.fast`."""
    n_actions: int = v.shape[0]
    m = v[0]
    for b in range(1, n_actions):
        if v[b] > m:
            m = v[b]
    total = 0.0
    for b in range(n_actions):  # exp(0.0) == 1.0: no call for the maximum
        scratch[b] = 1.0 if v[b] == m else math.exp((v[b] - m) / temperature)
        total += scratch[b]
    threshold = u * total
    acc = 0.0
    for b in range(n_actions):
        acc += scratch[b]
        if threshold < acc:
            return b
    return n_actions - 1


@_jit_inline
def _outcome(probability: FloatArray, u: float) -> int:
    """The outcome draw of :func:`subgoal_rl.rng.outcome_draw` (E-2.3) on one padded row."""
    total = 0.0
    last = 0
    for k in range(probability.shape[0]):
        p = probability[k]
        total += p
        if u < total:
            return k
        if p > 0.0:
            last = k
    return last


World = tuple[
    IntArray, FloatArray, BoolArray, FloatArray, FloatArray, BoolArray, BoolArray, IntArray,
    IntArray, IntArray, IntArray,
]  # fmt: skip
"""The kernel's tables: next state, reward, timed, step reward, shaping bonus, terminated,
truncated, hits (each (S, A) but the step reward), then Q's row, x's row and the mask of each
state."""
Drawn = tuple[
    FloatArray, IntArray, FloatArray, BoolArray, IntArray, FloatArray, npt.NDArray[np.uint64]
]
"""A stochastic table's outcomes (:class:`~subgoal_rl.gym.tabulate.Outcomes`): probability,
next state, reward, terminated, hits and shaping bonus, each (S, A, K), and the seed of the
greedy rollout's generator; (1, 1, 1) zeros on a deterministic table."""
Learnt = tuple[
    FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, npt.NDArray[np.uint64],
    IntArray, IntArray, IntArray, IntArray, IntArray, IntArray,
]  # fmt: skip
"""What a trial carries from chunk to chunk: Q, the Q_i, Q_F, c, d, the splitmix64 state,
the counters (episodes, steps, first arrival, first optimal; -1 for None), the greedy walk's
marks, the row order of Q and of the Q_i, the rows added and the verdict tally."""
Buffers = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]
"""Scratch: Q_A, the softmax weights or Q~_i, c_i d_i, and the gathered rows of Q, Q_F, Q_i."""


@_jit_inline
def _learn_step(
    s: int,
    a: int,
    r: float,
    s2: int,
    done: bool,
    h: int,
    q_row: IntArray,
    x_row: IntArray,
    mask: IntArray,
    q: FloatArray,
    q_sub: FloatArray,
    q_f: FloatArray,
    fparams: FloatArray,
    goal: bool,
) -> None:
    """Steps 3-4 of :func:`subgoal_rl.loop.run_episodes` at (s, a), learnt reward ``r``, next
    state ``s2``, terminal ``done`` and the subgoals ``h`` first achieved.

    Arrays are passed one by one, not in tuples: per step, taking an array out of a tuple
    costs numba a reference count increment and decrement.
    """
    alpha, gamma = fparams[0], fparams[1]
    qr, qr2 = q_row[s], q_row[s2]
    target = r if done else r + gamma * _row_max(q, qr2)  # (3)
    q[qr, a] = q[qr, a] + alpha * (target - q[qr, a])
    base, base2, m, m2 = 2 * x_row[s], 2 * x_row[s2], mask[s], mask[s2]
    for i in range(q_sub.shape[0]):  # (4), i ascending, virtual reward I-2
        ri, ri2 = base + (m >> i & 1), base2 + (m2 >> i & 1)
        ri_reward = 1.0 if h >> i & 1 else 0.0
        target = ri_reward if done else ri_reward + gamma * _sub_row_max(q_sub, i, ri2)
        q_sub[i, ri, a] = q_sub[i, ri, a] + alpha * (target - q_sub[i, ri, a])
    if goal:  # Q_F by (4) with r_F of (E-1.1)
        r_f = 1.0 if done else 0.0
        target = r_f if done else r_f + gamma * _row_max(q_f, qr2)
        q_f[qr, a] = q_f[qr, a] + alpha * (target - q_f[qr, a])


@_jit_inline
def _episode(
    world: World,
    drawn: Drawn,
    ctrl: tuple[IntArray, IntArray, IntArray, FloatArray],
    fparams: FloatArray,
    iparams: IntArray,
    learnt: Learnt,
    buffers: Buffers,
    state: np.uint64,
    stochastic: bool,
) -> tuple[np.uint64, int, float]:
    """One learning episode (steps 1-5 until it ends); returns (rng state, steps, return).

    On a stochastic table (``stochastic``, a constant of the entry point) the outcome of
    (s_t, a_t) is drawn with U', the next uniform after a_t's (E-2.3).
    """
    nxt, real, timed, step_reward, bonus, term, trunc, hits, q_row, x_row, mask = world
    q, q_sub, q_f, c, d = learnt[0], learnt[1], learnt[2], learnt[3], learnt[4]
    q_order, sub_order, added, tally = learnt[8], learnt[9], learnt[10], learnt[11]
    v, scratch, w, gq, gf, gsub = buffers
    order, ds_ptr, ds_idx, delta = ctrl
    temperature, beta, epsilon = fparams[2], fparams[3], fparams[4]
    softmax, update_c, update_d = iparams[5] != 0, iparams[6] != 0, iparams[7] != 0
    controlled, goal, shaping = iparams[8] != 0, iparams[9] != 0, iparams[10] != 0
    probability, o_next, o_real, o_term, o_hits, o_bonus = (
        drawn[0], drawn[1], drawn[2], drawn[3], drawn[4], drawn[5]
    )  # fmt: skip
    s = iparams[0]
    _visit(s, q_row, x_row, mask, q_order, sub_order, added)
    total = 0.0
    steps = 0
    for t in range(1, iparams[2] + 1):
        _composite_at(v, q, q_sub, w, s, q_row, x_row, mask)  # Q_A(s_t, .), Eq. (5)
        state, u = _splitmix64(state)
        a = _softmax(v, scratch, temperature, u) if softmax else _epsilon_greedy_draw(v, epsilon, u)
        k = 0
        if stochastic:  # U' after U, the outcome of (E-2.3)
            state, u = _splitmix64(state)
            k = _outcome(probability[s, a], u)
            s2, done, h = o_next[s, a, k], o_term[s, a, k], o_hits[s, a, k]
        else:
            s2, done, h = nxt[s, a], term[s, a], hits[s, a]
        _visit(s2, q_row, x_row, mask, q_order, sub_order, added)
        if stochastic:
            r_real = o_real[s, a, k]
            r = r_real + o_bonus[s, a, k] if shaping else r_real
        else:
            r_real = step_reward[t] if timed[s, a] else real[s, a]
            r = r_real + bonus[s, a] if shaping else r_real  # shaping: r + F
        total += r_real
        _learn_step(s, a, r, s2, done, h, q_row, x_row, mask, q, q_sub, q_f, fparams, goal)
        if controlled:  # the control at s_t (I-7), on copies of the updated rows
            _gather(s, q, q_sub, q_row, x_row, mask, gq, gsub)
            if goal:
                for b in range(gf.shape[1]):
                    gf[0, b] = q_f[q_row[s], b]
            _control(0, gf if goal else gq, gsub, c, d, w, order, ds_ptr, ds_idx, beta, delta,
                     update_c, update_d, scratch, tally)  # fmt: skip
        steps += 1
        ended = done if stochastic else done or trunc[s, a]
        s = s2
        if ended:
            break
    return state, steps, total


@_jit_inline
def _chunk(
    world: World,
    drawn: Drawn,
    ctrl: tuple[IntArray, IntArray, IntArray, FloatArray],
    fparams: FloatArray,
    iparams: IntArray,
    learnt: Learnt,
    out: tuple[FloatArray, FloatArray, IntArray, FloatArray],
    stochastic: bool,
) -> int:
    """Run episodes until the trial ends or the history ``out`` is full; return how many ran.

    The loop of :func:`subgoal_rl.loop.run_episodes` on tables. ``fparams`` = (alpha, gamma,
    temperature, beta, epsilon); ``iparams`` = (start, optimal_length (-1: unknown), horizon,
    episodes, max_episodes, softmax, update_c, update_d, controlled, goal, shaping); ``out`` =
    c and d after each episode, its greedy length (-1: failed) and its real return;
    ``stochastic``: the table's outcomes are drawn (``drawn``, E-2.3).
    """
    q, q_sub, c, d, rng, counters, seen = (
        learnt[0], learnt[1], learnt[3], learnt[4], learnt[5], learnt[6], learnt[7]
    )  # fmt: skip
    c_hist, d_hist, lengths, returns = out
    n, n_actions = c.shape[0], q.shape[1]
    buffers = (
        np.empty(n_actions), np.empty(n_actions), c * d, np.empty((1, n_actions)),
        np.empty((1, n_actions)), np.empty((n, 1, n_actions)),
    )  # fmt: skip
    start, optimal_length, horizon = iparams[0], iparams[1], iparams[2]
    state = rng[0]
    episode, first_arrival, first_optimal = counters[0], counters[2], counters[3]
    ran = 0
    while ran < c_hist.shape[0] and (
        episode < iparams[3] or (first_optimal < 0 and episode < iparams[4])
    ):
        state, steps, total = _episode(world, drawn, ctrl, fparams, iparams, learnt, buffers,
                                       state, stochastic)  # fmt: skip
        counters[1] += steps
        episode += 1
        for i in range(n):
            c_hist[ran, i] = c[i]
            d_hist[ran, i] = d[i]
        returns[ran] = total
        length = _greedy_length(world, drawn, q, q_sub, buffers, seen, episode, start, horizon,
                                stochastic)  # fmt: skip
        lengths[ran] = length
        if length >= 0 and first_arrival < 0:
            first_arrival = episode
        if optimal_length >= 0 and length == optimal_length and first_optimal < 0:
            first_optimal = episode
        ran += 1
    rng[0] = state
    counters[0], counters[2], counters[3] = episode, first_arrival, first_optimal
    return ran


HELPERS_DIGEST = hashlib.sha256(
    b"".join(
        Path(str(sys.modules[name].__file__)).read_bytes()
        for name in ("subgoal_rl.fast", "subgoal_rl.rng", "subgoal_rl.equations")
    )
).hexdigest()
"""SHA-256 of the sources of the compiled engine's helpers (and the constants they freeze)."""


def _entry(helpers: str, stochastic: bool) -> Callable[..., int]:
    """The kernel's compiled entry point (:func:`_chunk`), cached on disk per ``helpers``.

    numba keys a cached function by its own file and bytecode only, not by the files of the
    functions it inlines: without ``helpers`` (a closure variable, which numba's cache key
    does include), an edit of :mod:`subgoal_rl.fast` would leave the old helpers in the
    cached kernel. ``stochastic``, a closure variable too, is a constant of the compiled
    code: a deterministic table's kernel has no branch of the outcome draw (with a run-time
    flag, gw2 ran at 0.52 to 0.58 of the fast engine's steps per CPU second, without it at
    0.64 and 0.66; ``benchmark.tabulated.bench_gw2(300, 7)``, a loaded machine).
    """

    @_jit
    def run_table_episodes(
        world: World,
        drawn: Drawn,
        ctrl: tuple[IntArray, IntArray, IntArray, FloatArray],
        fparams: FloatArray,
        iparams: IntArray,
        learnt: Learnt,
        out: tuple[FloatArray, FloatArray, IntArray, FloatArray],
    ) -> int:
        if helpers == "":  # never true; it makes ``helpers`` part of the cache key
            return 0
        return _chunk(world, drawn, ctrl, fparams, iparams, learnt, out, stochastic)

    return run_table_episodes


_run_table_episodes = _entry(HELPERS_DIGEST, False)
_run_drawn_episodes = _entry(HELPERS_DIGEST, True)


def _history(parts: list[FloatArray], episodes: int, width: int) -> FloatArray:
    """The per-episode rows of the kernel's chunks as one array, shape (episodes, width)."""
    return np.concatenate(parts).reshape(episodes, width)


def run_tables(
    tables: EnvTables,
    graph: SubgoalGraph,
    config: LearnConfig | TrialConfig,
    *,
    optimal_length: int | None = None,
    shaping: bool = False,
    progress: Callable[[int], None] | None = None,
    rollout_seed: int | None = None,
) -> AdapterResult:
    """Run one trial of :func:`subgoal_rl.gym.adapter.learn` on an environment's tables.

    A stochastic table's outcomes are drawn by Eq. (E-2.3) (``spec/extensions.md``).

    Args:
        tables: the tables of the environment (:func:`subgoal_rl.gym.tabulate.tabulate`),
            tabulated with the graph's subgoals in order and at least this config's horizon.
        graph: the subgoal graph.
        config: the parameters.
        optimal_length: as in :func:`subgoal_rl.gym.adapter.learn`.
        shaping: the shaping baseline instead of the controlled method.
        progress: called with the 1-based episode number after each episode (in chunks).
        rollout_seed: the greedy rollouts' seed on a stochastic table (default: the trial's).

    Returns:
        The adapter's result, bit for bit on a deterministic table.

    Raises:
        ParameterError: invalid parameters; a reference-only extension or slip; a horizon
            beyond the tabulated one; ``max_episodes`` beyond ``episodes`` without an optimum.
        GraphError: tables of other subgoals than the graph's.
    """
    cfg = config.checked(graph)
    horizon = _check(tables, graph, cfg, optimal_length)
    n = 0 if shaping else graph.n
    world = _world(tables, cfg.gamma, shaping)
    drawn = _drawn(tables, cfg.gamma, shaping, cfg.seed if rollout_seed is None else rollout_seed)
    ds_ptr, ds_idx = (
        downstream_arrays(graph) if n else (np.zeros(1, np.int64), np.zeros(0, np.int64))
    )
    ctrl = (
        np.array(graph.update_order() if n else [], dtype=np.int64),
        ds_ptr,
        ds_idx,
        np.array(cfg.delta if n else [], dtype=np.float64),
    )
    fparams = np.array([cfg.alpha, cfg.gamma, cfg.temperature, cfg.beta, cfg.epsilon])
    iparams = np.array(
        [
            tables.start,
            -1 if optimal_length is None else optimal_length,
            horizon,
            cfg.episodes,
            cfg.max_episodes,
            cfg.selector == "softmax",
            cfg.update_c,
            cfg.update_d,
            n > 0 and cfg.controlled,
            cfg.learns_goal,
            shaping,
        ],
        dtype=np.int64,
    )
    learnt = _fresh(tables, n, cfg, shaping)
    chunk = CHUNK_EPISODES if progress is None else PROGRESS_CHUNK_EPISODES
    parts: list[list[npt.NDArray[Any]]] = [[], [], [], []]
    counters = learnt[6]
    kernel = _run_table_episodes if tables.outcomes is None else _run_drawn_episodes
    while (size := min(chunk, cfg.max_episodes - int(counters[0]))) > 0:
        out = (np.empty((size, n)), np.empty((size, n)), np.empty(size, np.int64), np.empty(size))
        done_before = int(counters[0])
        ran = kernel(world, drawn, ctrl, fparams, iparams, learnt, out)
        for part, array in zip(parts, out, strict=True):
            part.append(array[:ran])
        if progress is not None:
            for episode in range(done_before + 1, done_before + ran + 1):
                progress(episode)
        if ran < size:
            break
    return _result(tables, learnt, parts, optimal_length, shaping)


def _world(tables: EnvTables, gamma: float, shaping: bool) -> World:
    """The kernel's tables of ``tables`` (Q's rows by state for shaping, else by x)."""
    q_row = np.arange(tables.n_states, dtype=np.int64) if shaping else tables.x_row
    return (
        np.ascontiguousarray(tables.next_state),
        np.ascontiguousarray(tables.reward),
        np.ascontiguousarray(tables.timed),
        np.ascontiguousarray(tables.step_reward),
        _bonus(tables, gamma, tables.hits, tables.terminated) if shaping else np.zeros((1, 1)),
        np.ascontiguousarray(tables.terminated),
        np.ascontiguousarray(tables.truncated),
        np.ascontiguousarray(tables.hits),
        q_row,
        np.ascontiguousarray(tables.x_row),
        np.ascontiguousarray(tables.mask),
    )


def _drawn(tables: EnvTables, gamma: float, shaping: bool, rollout_seed: int) -> Drawn:
    """The kernel's outcome tables of ``tables`` ((1, 1, 1) zeros on a deterministic one)."""
    seed = np.array([rollout_seed & MASK64], dtype=np.uint64)
    out = tables.outcomes
    if out is None:
        zeros = np.zeros((1, 1, 1))
        ints, flags = np.zeros((1, 1, 1), np.int64), np.zeros((1, 1, 1), np.bool_)
        return zeros, ints, zeros, flags, ints, zeros, seed
    bonus = _bonus(tables, gamma, out.hits, out.terminated) if shaping else np.zeros((1, 1, 1))
    return (
        np.ascontiguousarray(out.probability),
        np.ascontiguousarray(out.next_state),
        np.ascontiguousarray(out.reward),
        np.ascontiguousarray(out.terminated),
        np.ascontiguousarray(out.hits),
        bonus,
        seed,
    )


def _fresh(tables: EnvTables, n: int, cfg: TrialConfig, shaping: bool) -> Learnt:
    """Zero tables, c = d = 1, the seed's splitmix64 state and empty counters."""
    n_actions, n_x = len(tables.actions), len(tables.observations)
    n_q = tables.n_states if shaping else n_x
    return (
        np.zeros((n_q, n_actions)),
        np.zeros((n, 2 * n_x, n_actions)),
        np.zeros((n_q if cfg.learns_goal else 1, n_actions)),
        np.ones(n),
        np.ones(n),
        np.array([cfg.seed & MASK64], dtype=np.uint64),
        np.array([0, 0, -1, -1], dtype=np.int64),
        np.zeros(tables.n_states, dtype=np.int64),
        np.full(n_q, -1, dtype=np.int64),
        np.full((n, 2 * n_x), -1, dtype=np.int64),
        np.zeros(n + 1, dtype=np.int64),
        np.zeros((n, 2), dtype=np.int64),
    )


def _result(
    tables: EnvTables,
    learnt: Learnt,
    parts: list[list[npt.NDArray[Any]]],
    optimal_length: int | None,
    shaping: bool,
) -> AdapterResult:
    """The adapter's result of a finished trial, rows in the order first reached."""
    q, q_sub, counters, q_order, sub_order, tally = (
        learnt[0], learnt[1], learnt[6], learnt[8], learnt[9], learnt[11]
    )  # fmt: skip
    n, episodes = q_sub.shape[0], int(counters[0])
    q_keys: list[Hashable] = list(tables.states) if shaping else list(tables.observations)
    q_rows = _in_order(q_order)
    sub_rows = [_in_order(sub_order[i]) for i in range(n)]
    return AdapterResult(
        first_arrival=None if counters[2] < 0 else int(counters[2]),
        first_optimal=None if counters[3] < 0 else int(counters[3]),
        optimal_length=optimal_length,
        greedy_lengths=[None if k < 0 else int(k) for k in np.concatenate(parts[2]).tolist()],
        c=_history(parts[0], episodes, n),
        d=_history(parts[1], episodes, n),
        steps=int(counters[1]),
        verdicts=tally,
        returns=np.concatenate(parts[3]).tolist(),
        q_states=[q_keys[r] for r in q_rows],
        q=q[q_rows],
        q_sub_states=[[(tables.observations[r // 2], r % 2) for r in rows] for rows in sub_rows],
        q_sub=[q_sub[i][rows] for i, rows in enumerate(sub_rows)],
    )


def _in_order(order: IntArray) -> IntArray:
    """The rows that were reached, in the order they were first reached."""
    reached = np.flatnonzero(order >= 0)
    rows: IntArray = reached[np.argsort(order[reached], kind="stable")]
    return rows


def _bonus(tables: EnvTables, gamma: float, hits: IntArray, terminated: BoolArray) -> FloatArray:
    """The shaping bonus F (:func:`subgoal_rl.gym.adapter.shaping_bonus`) of every transition
    whose ``hits`` and ``terminated`` are given: shape (S, A), or (S, A, K) for the outcomes."""
    out = np.zeros(hits.shape)
    for index in np.ndindex(*hits.shape):
        m = int(tables.mask[index[0]])
        out[index] = shaping_bonus(m, m | int(hits[index]), bool(terminated[index]), gamma)
    return out


def _check(
    tables: EnvTables, graph: SubgoalGraph, cfg: TrialConfig, optimal_length: int | None
) -> int:
    """The trial's horizon on these tables.

    Raises:
        ParameterError: see :func:`run_tables`.
        GraphError: see :func:`run_tables`.
    """
    if tuple(graph.subgoals) != tables.subgoals:
        raise GraphError(
            f"the tables were made for the subgoals {list(tables.subgoals)}, "
            f"not {list(graph.subgoals)}"
        )
    if cfg.judgement not in ("paper", "goal"):
        raise ParameterError(
            f"the extension {', '.join(cfg.extensions)} runs on the reference engine only"
        )
    if cfg.slip:
        raise ParameterError("slip (extension E-2) runs on the adapter only")
    if optimal_length is None and cfg.max_episodes > cfg.episodes:
        raise ParameterError("max_episodes > episodes needs a known optimal_length")
    horizon = cfg.max_steps if tables.time_limit is None else min(cfg.max_steps, tables.time_limit)
    if horizon > tables.horizon:
        raise ParameterError(
            f"the tables reach {tables.horizon} steps from the reset, the trial needs {horizon}: "
            f"tabulate with max_steps={horizon}"
        )
    return horizon


def learn(
    env: Env,
    graph: SubgoalGraph,
    detectors: Mapping[str, Detector],
    config: LearnConfig | TrialConfig,
    *,
    state_key: StateKey | None = None,
    actions: Sequence[int] | None = None,
    reset_seed: int | None = None,
    optimal_length: int | Literal["shortest"] | None = None,
    shaping: bool = False,
    max_states: int = DEFAULT_MAX_STATES,
    progress: Progress | None = None,
) -> AdapterResult:
    """:func:`subgoal_rl.gym.adapter.learn` on the tabulated path: tabulate, then learn compiled.

    The arguments and the result are the adapter's (``max_states``: the cap of
    :func:`~subgoal_rl.gym.tabulate.tabulate`; ``optimal_length="shortest"``: the shortest
    episode on the tables, :func:`~subgoal_rl.gym.tabulate.shortest_length`); so is the
    result, bit for bit, on a deterministic environment.

    On a stochastic ``P`` (:func:`~subgoal_rl.gym.tabulate.stochastic_p`) the trial samples it
    by Eq. (E-2.3), with the reset seed as the greedy rollouts' seed (:func:`run_tables`).

    Raises:
        ParameterError: as the adapter, or the environment cannot be tabulated (the message
            names why), or the config needs the adapter (slip) or the reference engine, or a
            ``state_key`` with a stochastic ``P``.
        GraphError: detectors that do not match the graph's subgoals.
    """
    cfg = config.checked(graph)
    detect = ordered_detectors(graph, detectors)
    key = tabular_key(env, state_key)
    acts = action_list(env, actions)
    seed = cfg.seed if reset_seed is None else reset_seed
    if state_key is not None and stochastic_p(env) is not None:
        raise ParameterError(
            "a stochastic transition table P is tabulated with x = its state: state_key is "
            "not applied to it; leave it out, or use the adapter"
        )
    tables = tabulate(env, graph.subgoals, detect, key, acts, seed, cfg.max_steps, max_states)
    optimum = shortest_length(tables) if optimal_length == "shortest" else optimal_length
    result = run_tables(tables, graph, cfg, optimal_length=optimum, shaping=shaping,
                        progress=progress, rollout_seed=seed)  # fmt: skip
    return replace(result, walks=table_walks(tables, result, cfg.max_steps, seed))


class TableWorld:
    """An environment's tables as a :class:`~subgoal_rl.loop.World` over states (x, mask).

    For the walks after a trial (:func:`table_walks`): each step is read from the tables, and
    the environment's time limit truncates the episode as its ``step`` does. On a stochastic
    table each step's outcome is drawn by Eq. (E-2.3) from the greedy rollouts' generator,
    seeded with ``rollout_seed`` at every reset (as the kernel's greedy rollout).
    """

    def __init__(self, tables: EnvTables, rollout_seed: int = 0) -> None:
        """The world of ``tables``, at its reset state."""
        self._tables, self._seed = tables, rollout_seed
        self._s, self._t = tables.start, 0
        self._draws = SplitMix64(rollout_seed)

    def reset(self) -> EnvState:
        """Back to the reset's state; no step taken yet (the rollouts' generator seeded)."""
        self._s, self._t = self._tables.start, 0
        self._draws = SplitMix64(self._seed)
        return self._tables.states[self._s]

    def step(self, action: int) -> Transition[EnvState]:
        """The tabulated transition of action column ``action`` (an outcome drawn for it).

        Raises:
            RuntimeError: a transition past the tabulated horizon (never within it).
        """
        t, s, a = self._tables, self._s, action
        s2, reward, terminated, trunc, hits = self._transition(s, a)
        if s2 == UNEXPLORED:
            raise RuntimeError(f"state {t.states[s]} was not tabulated past step {self._t}")
        self._s, self._t = s2, self._t + 1
        if t.timed[s, a]:
            reward = float(t.step_reward[self._t])
        limit = t.time_limit is not None and self._t >= t.time_limit
        truncated = trunc or limit
        return Transition(t.states[s2], reward, reward, terminated, truncated, hits)

    def _transition(self, s: int, a: int) -> tuple[int, float, bool, bool, int]:
        """(next state, reward, terminated, truncated, hits) of column a at state s."""
        t, out = self._tables, self._tables.outcomes
        if out is None:
            return (int(t.next_state[s, a]), float(t.reward[s, a]), bool(t.terminated[s, a]),
                    bool(t.truncated[s, a]), int(t.hits[s, a]))  # fmt: skip
        k = outcome_draw(out.probability[s, a].tolist(), self._draws.uniform(), check=False)
        return (int(out.next_state[s, a, k]), float(out.reward[s, a, k]),
                bool(out.terminated[s, a, k]), False, int(out.hits[s, a, k]))  # fmt: skip


def learnt_tables(result: AdapterResult) -> Tables:
    """The adapter's :class:`~subgoal_rl.gym.adapter.Tables` holding a result's Q and Q_i."""
    n_actions = result.q.shape[1]
    tables = Tables(len(result.q_sub), n_actions, shaping=False)
    pairs = [(tables.q, result.q_states, result.q)]
    pairs += list(zip(tables.q_sub, result.q_sub_states, result.q_sub, strict=True))
    for table, keys, values in pairs:
        for key, row in zip(keys, values, strict=True):
            r = table.row(key)
            table.values[r] = row
    return tables


def table_walks(
    tables: EnvTables, result: AdapterResult, max_steps: int, rollout_seed: int = 0
) -> tuple[int | None, ...]:
    """The walk through each subgoal after a trial (:func:`~subgoal_rl.loop.subgoal_walk`),
    on the tables, with the final c and d: the adapter's ``walks``, which step the env.

    Args:
        tables: the environment's tables.
        result: the trial learnt on them (no walks for the shaping baseline: n = 0).
        max_steps: the most steps of one walk (``config.max_steps``).
        rollout_seed: the seed of the walks' generator on a stochastic table (the reset seed).

    Returns:
        Per subgoal, the walk's steps (None: it failed).
    """
    n = result.c.shape[1]
    if n == 0:
        return ()
    c = result.c[-1] if len(result.c) else np.ones(n)
    d = result.d[-1] if len(result.d) else np.ones(n)
    world, learnt = TableWorld(tables, rollout_seed), learnt_tables(result)
    return tuple(subgoal_walk(world, learnt, c, d, i, max_steps) for i in range(n))
