"""The compiled learner on an environment's tables: the adapter's trial at the engine's speed.

:func:`run_tables` runs the loop of :func:`subgoal_rl.loop.run_episodes` on
:class:`~subgoal_rl.gym.tabulate.EnvTables` with the adapter's indexing
(:class:`subgoal_rl.gym.adapter.Tables`): Q by x (by (x, mask) for shaping), Q_i by
(x, bit i of mask), Q_F of extension E-1 by Q's row; rows are reported in the order the
adapter adds them (the order first reached by learning), so the result is the adapter's
:class:`~subgoal_rl.gym.adapter.AdapterResult`, bit for bit
(``proofs_tests/environments/test_tabulate.py``).

The arithmetic is the compiled engine's (:mod:`subgoal_rl.fast`), written there once for both
kernels: the draws, the row maxima, Q_A (``_composite_rows``, read in place through the row
maps, as copying the rows first ran gw2 at 0.48 of the fast engine's speed; with ``skip_zero``,
the terms of zero weight left out, which no draw can tell), the control step ``_control``,
run on the current state's rows copied into one-row buffers (copies change no bit), and the Q
updates in its order. The kernel takes the engine's named tuples
(:class:`~subgoal_rl.fast.Control`, :class:`~subgoal_rl.fast.Params`,
:class:`~subgoal_rl.fast.Learnt`, :class:`~subgoal_rl.fast.History`) and its own (:class:`World`,
:class:`Rows`).
On a stochastic table each learning step draws its outcome with a second uniform by the outcome
draw of E-2.3 (:func:`_outcome`, the inlined copy of :func:`subgoal_rl.rng.outcome_draw`), from
the outcome tables (:class:`Drawn`, :attr:`World.drawn`); whether the table is stochastic is a
constant of the compiled entry point (:func:`_entry`).
What the adapter adds is here too: a reward that depends on the step number (Minigrid's),
truncation, several subgoals achieved on one transition, the real return of each episode and
the shaping bonus.
"""

from __future__ import annotations

import hashlib
import sys
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np
import numpy.typing as npt

from subgoal_rl.config import LearnConfig, TrialConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.fast import (
    Control,
    History,
    Learnt,
    Params,
    _argmax,
    _composite_rows,
    _control,
    _epsilon_greedy_draw,
    _jit,
    _jit_inline,
    _row_max,
    _softmax,
    _splitmix64,
    _sub_row_max,
    control_arrays,
    fresh_learnt,
    kernel_params,
    run_chunks,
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


class Drawn(NamedTuple):
    """A stochastic table's outcomes as the kernel reads them, as :func:`_drawn` builds them.

    The arrays of :class:`~subgoal_rl.gym.tabulate.Outcomes`, each (S, A, K), the shaping
    bonus of each outcome and the seed of the greedy rollouts' generator; the (S, A, K)
    arrays are (1, 1, 1) zeros on a deterministic table (the kernel never reads them there).
    """

    probability: FloatArray
    next_state: IntArray
    reward: FloatArray
    terminated: BoolArray
    hits: IntArray
    bonus: FloatArray
    """The shaping bonus F of each outcome ((1, 1, 1) zeros without shaping)."""
    rollout_seed: npt.NDArray[np.uint64]
    """Shape (1,): every greedy rollout's generator starts from it (E-2.3)."""


class World(NamedTuple):
    """The tabulated kernel's tables, as :func:`_world` builds them.

    Each is (S, A) but the step reward (by step number), the three row maps (by state) and
    the outcomes of a stochastic table (``drawn``).
    """

    next_state: IntArray
    reward: FloatArray
    timed: BoolArray
    step_reward: FloatArray
    bonus: FloatArray
    """The shaping bonus F of each transition ((1, 1) zeros without shaping)."""
    terminated: BoolArray
    truncated: BoolArray
    hits: IntArray
    q_row: IntArray
    """Q's row of each state: x's row, or the state itself for shaping."""
    x_row: IntArray
    mask: IntArray
    drawn: Drawn


class Rows(NamedTuple):
    """The adapter's row order, carried from one kernel call to the next.

    ``q`` and ``sub``: the place of each row of Q and of the Q_i in the order first reached
    (-1: not reached yet); ``added``: the rows placed so far (``added[0]`` Q's, ``added[1 + i]``
    Q_i's).
    """

    q: IntArray
    sub: IntArray
    added: IntArray


class Buffers(NamedTuple):
    """One kernel call's scratch arrays.

    Q_A, the softmax weights or Q~_i, c_i d_i, and the gathered rows of Q, Q_F and the Q_i
    (shapes (1, A), (1, A) and (n, 1, A)).
    """

    v: FloatArray
    weights: FloatArray
    w: FloatArray
    gq: FloatArray
    gf: FloatArray
    gsub: FloatArray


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
def _visit(
    s: int,
    q_row: IntArray,
    x_row: IntArray,
    mask: IntArray,
    q_order: IntArray,
    sub_order: IntArray,
    added: IntArray,
) -> None:
    """Give state s's rows their places in the adapter's row order, if they have none yet."""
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
    q: FloatArray,
    q_sub: FloatArray,
    buffers: Buffers,
    seen: IntArray,
    mark: int,
    p: Params,
    stochastic: bool,
) -> int:
    """The greedy walk of :func:`subgoal_rl.loop.greedy_walk`; -1 when it fails (I-12).

    ``seen[s] == mark`` marks the states of this walk (a new ``mark`` for every walk). On a
    stochastic table (``stochastic``, a constant of the entry point) the outcomes are drawn
    by (E-2.3) with the rollout's own generator, seeded with ``world.drawn.rollout_seed[0]``
    at the start of every walk.
    """
    nxt, term, trunc = world.next_state, world.terminated, world.truncated
    q_row, x_row, mask = world.q_row, world.x_row, world.mask
    drawn = world.drawn
    probability, o_next, o_term = drawn.probability, drawn.next_state, drawn.terminated
    state = drawn.rollout_seed[0]
    v, w = buffers.v, buffers.w
    s = p.start
    seen[s] = mark
    for t in range(1, p.max_steps + 1):
        _composite_rows(v, q, q_row[s], q_sub, w, 2 * x_row[s], mask[s], True)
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
    p: Params,
) -> None:
    """Steps 3-4 of :func:`subgoal_rl.loop.run_episodes` at (s, a), learnt reward ``r``, next
    state ``s2``, terminal ``done`` and the subgoals ``h`` first achieved.

    Arrays are passed one by one, not in tuples: per step, taking an array out of a tuple
    costs numba a reference count increment and decrement.
    """
    alpha, gamma = p.alpha, p.gamma
    qr, qr2 = q_row[s], q_row[s2]
    target = r if done else r + gamma * _row_max(q, qr2)  # (3)
    q[qr, a] = q[qr, a] + alpha * (target - q[qr, a])
    base, base2, m, m2 = 2 * x_row[s], 2 * x_row[s2], mask[s], mask[s2]
    for i in range(q_sub.shape[0]):  # (4), i ascending, virtual reward I-2
        ri, ri2 = base + (m >> i & 1), base2 + (m2 >> i & 1)
        ri_reward = 1.0 if h >> i & 1 else 0.0
        target = ri_reward if done else ri_reward + gamma * _sub_row_max(q_sub, i, ri2)
        q_sub[i, ri, a] = q_sub[i, ri, a] + alpha * (target - q_sub[i, ri, a])
    if p.goal:  # Q_F by (4) with r_F of (E-1.1)
        r_f = 1.0 if done else 0.0
        target = r_f if done else r_f + gamma * _row_max(q_f, qr2)
        q_f[qr, a] = q_f[qr, a] + alpha * (target - q_f[qr, a])


@_jit_inline
def _episode(
    world: World,
    ctrl: Control,
    p: Params,
    learnt: Learnt,
    rows: Rows,
    buffers: Buffers,
    state: np.uint64,
    stochastic: bool,
) -> tuple[np.uint64, int, float]:
    """One learning episode (steps 1-5 until it ends); returns (rng state, steps, return).

    On a stochastic table (``stochastic``, a constant of the entry point) the outcome of
    (s_t, a_t) is drawn with U', the next uniform after a_t's (E-2.3).
    """
    nxt, real, timed, step_reward, bonus, term, trunc, hits, q_row, x_row, mask, drawn = world
    probability, o_next, o_real, o_term, o_hits, o_bonus = (
        drawn.probability, drawn.next_state, drawn.reward, drawn.terminated, drawn.hits,
        drawn.bonus,
    )  # fmt: skip
    q, q_sub, q_f, c, d = learnt.q, learnt.q_sub, learnt.q_f, learnt.c, learnt.d
    tally = learnt.tally
    q_order, sub_order, added = rows
    v, weights, w, gq, gf, gsub = buffers
    order, ds_ptr, ds_idx, delta = ctrl
    s = p.start
    _visit(s, q_row, x_row, mask, q_order, sub_order, added)
    total = 0.0
    steps = 0
    for t in range(1, p.max_steps + 1):
        _composite_rows(v, q, q_row[s], q_sub, w, 2 * x_row[s], mask[s], True)  # Q_A(s_t, .), (5)
        state, u = _splitmix64(state)
        if p.softmax:
            a = _softmax(v, weights, p.temperature, u)
        else:
            a = _epsilon_greedy_draw(v, p.epsilon, u)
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
            r = r_real + o_bonus[s, a, k] if p.shaping else r_real
        else:
            r_real = step_reward[t] if timed[s, a] else real[s, a]
            r = r_real + bonus[s, a] if p.shaping else r_real  # shaping: r + F
        total += r_real
        _learn_step(s, a, r, s2, done, h, q_row, x_row, mask, q, q_sub, q_f, p)
        if p.controlled:  # the control at s_t (I-7), on copies of the updated rows
            _gather(s, q, q_sub, q_row, x_row, mask, gq, gsub)
            if p.goal:
                for b in range(gf.shape[1]):
                    gf[0, b] = q_f[q_row[s], b]
            _control(0, gf if p.goal else gq, gsub, c, d, w, order, ds_ptr, ds_idx, p.beta,
                     delta, p.update_c, p.update_d, weights, tally)  # fmt: skip
        steps += 1
        ended = done if stochastic else done or trunc[s, a]
        s = s2
        if ended:
            break
    return state, steps, total


HELPERS_DIGEST = hashlib.sha256(
    b"".join(
        Path(str(sys.modules[name].__file__)).read_bytes()
        for name in ("subgoal_rl.fast", "subgoal_rl.rng", "subgoal_rl.equations")
    )
).hexdigest()
"""SHA-256 of the sources of the compiled engine's helpers (and the constants they freeze)."""


def _entry(helpers: str, stochastic: bool) -> Callable[..., int]:
    """The kernel's compiled entry point, cached on disk per ``helpers``.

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
        ctrl: Control,
        p: Params,
        learnt: Learnt,
        rows: Rows,
        out: History,
        returns: FloatArray,
    ) -> int:
        """Run episodes until the trial ends or ``out`` is full; return how many ran.

        The loop of :func:`subgoal_rl.loop.run_episodes` on tables, ``learnt`` and ``rows``
        updated in place; ``returns[k]`` is the real return of the k-th episode of the call.
        """
        if helpers == "":  # never true; it makes ``helpers`` part of the cache key
            return 0
        q, q_sub, c, d, rng, counters = (
            learnt.q, learnt.q_sub, learnt.c, learnt.d, learnt.rng, learnt.counters
        )  # fmt: skip
        c_hist, d_hist, lengths = out
        n, n_actions = c.shape[0], q.shape[1]
        buffers = Buffers(
            np.empty(n_actions), np.empty(n_actions), c * d, np.empty((1, n_actions)),
            np.empty((1, n_actions)), np.empty((n, 1, n_actions)),
        )  # fmt: skip
        seen = np.zeros(world.next_state.shape[0], dtype=np.int64)
        state = rng[0]
        episode, first_arrival, first_optimal = counters[0], counters[2], counters[3]
        ran = 0
        while ran < c_hist.shape[0] and (
            episode < p.episodes or (first_optimal < 0 and episode < p.max_episodes)
        ):
            state, steps, total = _episode(world, ctrl, p, learnt, rows, buffers, state,
                                           stochastic)  # fmt: skip
            counters[1] += steps
            episode += 1
            for i in range(n):
                c_hist[ran, i] = c[i]
                d_hist[ran, i] = d[i]
            returns[ran] = total
            length = _greedy_length(world, q, q_sub, buffers, seen, episode, p, stochastic)
            lengths[ran] = length
            if length >= 0 and first_arrival < 0:
                first_arrival = episode
            if p.optimal_length >= 0 and length == p.optimal_length and first_optimal < 0:
                first_optimal = episode
            ran += 1
        rng[0] = state
        counters[0], counters[2], counters[3] = episode, first_arrival, first_optimal
        return ran

    return run_table_episodes


_run_table_episodes = _entry(HELPERS_DIGEST, False)
_run_drawn_episodes = _entry(HELPERS_DIGEST, True)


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
    world = _world(tables, cfg.gamma, shaping, cfg.seed if rollout_seed is None else rollout_seed)
    ctrl = control_arrays(graph if n else None, cfg.delta if n else ())
    params = kernel_params(
        cfg, n, start=tables.start, max_steps=horizon, shaping=shaping,
        optimal_length=-1 if optimal_length is None else optimal_length,
    )  # fmt: skip
    n_x = len(tables.observations)
    n_q = tables.n_states if shaping else n_x
    learnt = fresh_learnt(n_q, 2 * n_x, len(tables.actions), n, cfg)
    rows = Rows(
        np.full(n_q, -1, dtype=np.int64),
        np.full((n, 2 * n_x), -1, dtype=np.int64),
        np.zeros(n + 1, dtype=np.int64),
    )
    returns: list[FloatArray] = []
    entry = _run_table_episodes if tables.outcomes is None else _run_drawn_episodes

    def kernel(out: History) -> int:
        """One kernel call, its episodes' returns kept."""
        chunk_returns = np.empty(out.lengths.shape[0])
        ran = int(entry(world, ctrl, params, learnt, rows, out, chunk_returns))
        returns.append(chunk_returns[:ran])
        return ran

    history = run_chunks(kernel, learnt.counters, cfg.max_episodes, n, progress)
    return _result(tables, learnt, rows, history, np.concatenate(returns), optimal_length,
                   shaping)  # fmt: skip


def _world(tables: EnvTables, gamma: float, shaping: bool, rollout_seed: int) -> World:
    """The kernel's tables of ``tables`` (Q's rows by state for shaping, else by x), with
    the outcome tables of :func:`_drawn`."""
    q_row = np.arange(tables.n_states, dtype=np.int64) if shaping else tables.x_row
    return World(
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
        _drawn(tables, gamma, shaping, rollout_seed),
    )


def _drawn(tables: EnvTables, gamma: float, shaping: bool, rollout_seed: int) -> Drawn:
    """The kernel's outcome tables of ``tables`` ((1, 1, 1) zeros on a deterministic one)."""
    seed = np.array([rollout_seed & MASK64], dtype=np.uint64)
    out = tables.outcomes
    if out is None:
        zeros = np.zeros((1, 1, 1))
        ints, flags = np.zeros((1, 1, 1), np.int64), np.zeros((1, 1, 1), np.bool_)
        return Drawn(zeros, ints, zeros, flags, ints, zeros, seed)
    bonus = _bonus(tables, gamma, out.hits, out.terminated) if shaping else np.zeros((1, 1, 1))
    return Drawn(
        np.ascontiguousarray(out.probability),
        np.ascontiguousarray(out.next_state),
        np.ascontiguousarray(out.reward),
        np.ascontiguousarray(out.terminated),
        np.ascontiguousarray(out.hits),
        bonus,
        seed,
    )


def _result(
    tables: EnvTables,
    learnt: Learnt,
    rows: Rows,
    history: History,
    returns: FloatArray,
    optimal_length: int | None,
    shaping: bool,
) -> AdapterResult:
    """The adapter's result of a finished trial, rows in the order first reached."""
    counters, n = learnt.counters, learnt.q_sub.shape[0]
    q_keys: list[Hashable] = list(tables.states) if shaping else list(tables.observations)
    q_rows = _in_order(rows.q)
    sub_rows = [_in_order(rows.sub[i]) for i in range(n)]
    return AdapterResult(
        first_arrival=None if counters[2] < 0 else int(counters[2]),
        first_optimal=None if counters[3] < 0 else int(counters[3]),
        optimal_length=optimal_length,
        greedy_lengths=[None if k < 0 else int(k) for k in history.lengths.tolist()],
        c=history.c,
        d=history.d,
        steps=int(counters[1]),
        verdicts=learnt.tally,
        returns=returns.tolist(),
        q_states=[q_keys[r] for r in q_rows],
        q=learnt.q[q_rows],
        q_sub_states=[[(tables.observations[r // 2], r % 2) for r in rows] for rows in sub_rows],
        q_sub=[learnt.q_sub[i][rows] for i, rows in enumerate(sub_rows)],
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
