"""Exact values of policies on the known tables under slip (extension E-2).

A deterministic stationary policy gives one intended action per state; under slip probability
p (:mod:`subgoal_rl.worlds.slip`) it induces a Markov chain on the states, whose terminal
transitions (entering the goal) end the episode without a bootstrap. Every quantity here is
one dense linear solve (``numpy.linalg.solve``) on the states reachable from the start, found
by a breadth-first search over the outcomes of positive probability; the systems are
non-singular (gamma < 1, or restricted to the states that can still terminate). The optimal
values come from policy iteration, exact up to the rounding of the last solve.

Memory and time grow as m^2 and m^3 for m reachable states (the matrix is dense); a reachable
set larger than ``max_states`` (default :data:`MAX_EXACT_STATES`) raises MapError.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from subgoal_rl import validate
from subgoal_rl.errors import ArrayError, MapError, ParameterError
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds.dynamics import Dynamics
from subgoal_rl.worlds.maps import display_name
from subgoal_rl.worlds.slip import N_ACTIONS, SlipTables, outcome_distribution

IntArray = npt.NDArray[np.int64]

MAX_EXACT_STATES = 4096
"""Default bound on the reachable states of a dense solve (a 4096 x 4096 matrix is 128 MiB)."""

DEFAULT_TOL = 1e-12
"""Default tie tolerance of policy iteration: action values within it of the best are tied."""

WARM_SWEEPS = 256
"""The most sweeps of value iteration that choose the first policy of policy iteration."""

MAX_ITERATIONS = 10_000
"""Bound on the rounds of policy iteration (it takes a few dozen on the built-in worlds)."""


def greedy_policy(q_a: object) -> IntArray:
    """The greedy action of every state: pi(s) = argmax_a q_a[s, a], ties to the lowest index.

    Args:
        q_a: action values, shape (n_states, A), finite.

    Returns:
        One action per state, shape (n_states,), int64.

    Raises:
        ArrayError: not a finite 2-d array of real numbers with at least one action.
    """
    q = validate.values("q_a", q_a, 2)
    return np.asarray(np.argmax(q, axis=1), dtype=np.int64)


def _check_policy(policy: object, n_states: int) -> IntArray:
    """The policy as an int64 array of shape (n_states,) with actions in 0..3, or ArrayError."""
    a = np.asarray(policy)
    if a.dtype.kind not in "iu" or a.shape != (n_states,):
        raise ArrayError(
            f"policy must be an integer array of shape ({n_states},), one action per state, "
            f"got {validate.shown(policy)} of dtype {a.dtype} and shape {a.shape}"
        )
    bad = (a < 0) | (a >= N_ACTIONS)
    if bad.any():
        s = int(np.flatnonzero(bad)[0])
        raise ArrayError(f"policy must hold actions in 0..3, got policy[{s}] = {int(a[s])}")
    return a.astype(np.int64, copy=False)


def reachable_states(tables: SlipTables, policy: IntArray | None = None) -> IntArray:
    """The states reachable from the start by outcomes of positive probability, ascending.

    A breadth-first search that follows, from each state, the intended action ``policy[s]``
    (every action when ``policy`` is None: the set is then closed under every policy) and
    its executed outcomes of positive probability; terminal transitions are not followed.

    Args:
        tables: the slip tables of a world.
        policy: one intended action per state (not checked), or None.

    Returns:
        The reachable state indices, sorted, int64 (the start included).
    """
    seen = np.zeros(tables.n_states, dtype=np.bool_)
    seen[tables.start] = True
    frontier = np.array([tables.start], dtype=np.int64)
    live = tables.probability > 0.0
    while frontier.size:
        if policy is None:
            ns = tables.next_state[frontier][:, :, live]
            ends = tables.terminal[frontier][:, :, live]
        else:
            ns = tables.next_state[frontier, policy[frontier]][:, live]
            ends = tables.terminal[frontier, policy[frontier]][:, live]
        following = np.unique(ns[~ends])
        frontier = following[~seen[following]]
        seen[frontier] = True
    return np.flatnonzero(seen).astype(np.int64)


@dataclass(frozen=True)
class _Chain:
    """The chain of one policy on a set of states: r, the continuation matrix, termination."""

    states: IntArray
    start: int
    reward: FloatArray
    continuation: FloatArray
    termination: FloatArray
    successors: IntArray
    live: npt.NDArray[np.bool_]


def _chain(tables: SlipTables, policy: IntArray, states: IntArray, max_states: int) -> _Chain:
    """The policy's chain restricted to ``states`` (closed under its live outcomes).

    continuation[i, k] = sum of the probabilities of the non-terminal outcomes from states[i]
    to states[k]; termination[i] = the probability that the step from states[i] is terminal.
    """
    m = int(states.size)
    if m > max_states:
        raise MapError(
            f"{display_name(tables.name)}: {m} states are reachable, more than "
            f"max_states={max_states} for a dense exact solve"
        )
    pos = np.full(tables.n_states, -1, dtype=np.int64)
    pos[states] = np.arange(m, dtype=np.int64)
    actions = policy[states]
    prob = tables.probability
    ends = tables.terminal[states, actions]
    live = ~ends & (prob > 0.0)[None, :]
    successors = np.where(live, pos[tables.next_state[states, actions]], 0)
    continuation = np.zeros((m, m), dtype=np.float64)
    rows = np.nonzero(live)
    np.add.at(continuation, (rows[0], successors[rows]), np.broadcast_to(prob, live.shape)[rows])
    termination = np.where(ends, prob[None, :], 0.0).sum(axis=1)
    reward = tables.expected_reward()[states, actions]
    start = int(pos[tables.start])
    return _Chain(states, start, reward, continuation, termination, successors, live)


def _prepare(
    dynamics: Dynamics, policy: object, p: float, max_states: int
) -> tuple[SlipTables, _Chain]:
    """The slip tables and the chain of a checked policy on its reachable states."""
    tables = outcome_distribution(dynamics, p)
    pi = _check_policy(policy, dynamics.n_states)
    max_states = validate.positive_int("max_states", max_states)
    return tables, _chain(tables, pi, reachable_states(tables, pi), max_states)


def linear_fixed_point(matrix: FloatArray, rhs: FloatArray) -> FloatArray:
    """The fixed point x = rhs + matrix x of a Markov chain's value equations, by one solve.

    x = (I - matrix)^-1 rhs, by ``numpy.linalg.solve`` (LU with partial pivoting); with
    matrix = gamma P_pi and rhs = r_pi it is the policy's value v = r_pi + gamma P_pi v.
    Every exact value of this package and of :mod:`subgoal_rl.gym.evaluation` is one call.

    Args:
        matrix: an m x m float64 matrix with I - matrix invertible (a discounted or
            substochastic-and-absorbing chain).
        rhs: the m values of the right-hand side.

    Returns:
        x, float64, shape (m,).

    Raises:
        numpy.linalg.LinAlgError: I - matrix is singular.
    """
    return np.asarray(np.linalg.solve(np.eye(rhs.size) - matrix, rhs), dtype=np.float64)


def _can_terminate(chain: _Chain) -> npt.NDArray[np.bool_]:
    """Which states of the chain reach a terminal transition with positive probability."""
    can = chain.termination > 0.0
    while True:
        grown = can | (chain.live & can[chain.successors]).any(axis=1)
        if (grown == can).all():
            return can
        can = grown


def policy_return(
    dynamics: Dynamics,
    policy: object,
    p: float,
    gamma: float,
    *,
    max_states: int = MAX_EXACT_STATES,
) -> float:
    """The exact expected discounted return of a policy from the start under slip p, Eq. (E-2.2).

    E[sum_t gamma^t r_t] = v(start), with (I - gamma P_pi) v = r_pi on the states reachable
    from the start under the policy: r_pi(s) = sum_j prob_j r(s, a_j), P_pi(s, s') = the
    probability of a non-terminal step from s to s' (terminal steps end the episode).

    Args:
        dynamics: the tables of a world.
        policy: one intended action (0..3) per state, integer array of shape (n_states,).
        p: the slip probability, 0 <= p < 1.
        gamma: the discount factor, 0 <= gamma < 1.
        max_states: the largest reachable set solved densely.

    Returns:
        The expected discounted return.

    Raises:
        ParameterError: p, gamma or max_states outside its domain.
        ArrayError: a policy of the wrong shape or dtype, or an action outside 0..3.
        MapError: more than ``max_states`` reachable states.
    """
    gamma = validate.gamma(gamma)
    _, chain = _prepare(dynamics, policy, p, max_states)
    values = linear_fixed_point(gamma * chain.continuation, chain.reward)
    return float(values[chain.start])


def policy_goal_probability(
    dynamics: Dynamics, policy: object, p: float, *, max_states: int = MAX_EXACT_STATES
) -> float:
    """The probability that the policy, from the start under slip p, ever enters the goal.

    h = b + P_pi h with b(s) the probability of a terminal step from s, solved on the states
    T that can reach a terminal step; h = 0 on the others (they never terminate), which makes
    (I - P_TT) non-singular.

    Args:
        dynamics: the tables of a world.
        policy: one intended action (0..3) per state, integer array of shape (n_states,).
        p: the slip probability, 0 <= p < 1.
        max_states: the largest reachable set solved densely.

    Returns:
        The absorption probability, clipped to [0, 1] (the solve may round it past 1.0).

    Raises:
        ParameterError: p or max_states outside its domain.
        ArrayError: a bad policy (see :func:`policy_return`).
        MapError: more than ``max_states`` reachable states.
    """
    _, chain = _prepare(dynamics, policy, p, max_states)
    can = _can_terminate(chain)
    if not can[chain.start]:
        return 0.0
    sub = np.flatnonzero(can)
    h = linear_fixed_point(chain.continuation[np.ix_(sub, sub)], chain.termination[sub])
    h_start = float(h[int(np.searchsorted(sub, chain.start))])
    return min(1.0, max(0.0, h_start))


def policy_expected_steps(
    dynamics: Dynamics, policy: object, p: float, *, max_states: int = MAX_EXACT_STATES
) -> float:
    """The expected number of steps until the episode ends (the terminal step included).

    n = 1 + P_pi n on the reachable states; finite iff every reachable state can reach a
    terminal step (then the episode ends with probability 1), else ``math.inf``.

    Args:
        dynamics: the tables of a world.
        policy: one intended action (0..3) per state, integer array of shape (n_states,).
        p: the slip probability, 0 <= p < 1.
        max_states: the largest reachable set solved densely.

    Returns:
        The expected episode length from the start, or ``math.inf``.

    Raises:
        ParameterError: p or max_states outside its domain.
        ArrayError: a bad policy (see :func:`policy_return`).
        MapError: more than ``max_states`` reachable states.
    """
    _, chain = _prepare(dynamics, policy, p, max_states)
    if not _can_terminate(chain).all():
        return math.inf
    n = linear_fixed_point(chain.continuation, np.ones(chain.states.size, dtype=np.float64))
    return float(n[chain.start])


def action_values(tables: SlipTables, values: FloatArray, gamma: float) -> FloatArray:
    """The one-step backup of a value vector: Q(s, a) for every state and intended action.

    Q(s, a) = sum_j prob_j r(s, a_j) + gamma * sum_j prob_j [not terminal] v(s'_j), the sums in
    ascending j; outcomes of probability 0 and terminal outcomes contribute no v (so values
    may be NaN at states they lead to).

    Args:
        tables: the slip tables of a world.
        values: v, shape (n_states,).
        gamma: the discount factor (not checked).

    Returns:
        Q, shape (n_states, 4), float64.
    """
    prob = tables.probability
    cont = np.where(tables.terminal | (prob == 0.0), 0.0, prob * values[tables.next_state])
    future = cont[:, :, 0] + cont[:, :, 1] + cont[:, :, 2]
    return np.asarray(tables.expected_reward() + gamma * future, dtype=np.float64)


@dataclass(frozen=True)
class OptimalSolution:
    """The optimal values under slip p on the states reachable from the start.

    Attributes:
        states: the states reachable from the start under some policy, ascending (closed
            under every action).
        values: v*(s) on ``states``, NaN elsewhere; shape (n_states,).
        q: Q*(s, a) on ``states``, NaN elsewhere; shape (n_states, 4).
        policy: an optimal action on ``states``, the lowest index among the actions within
            ``tol`` of the best; 0 elsewhere; shape (n_states,).
        start: the start state.
        iterations: the rounds of policy iteration (policy evaluations).
    """

    states: IntArray
    values: FloatArray
    q: FloatArray
    policy: IntArray
    start: int
    iterations: int

    @property
    def value(self) -> float:
        """The optimal expected discounted return from the start, v*(start)."""
        return float(self.values[self.start])


def _lowest_within(q: FloatArray, best: FloatArray, tol: float) -> IntArray:
    """The lowest action per row whose value is at least best - tol."""
    return np.asarray(np.argmax(q >= (best - tol)[:, None], axis=1), dtype=np.int64)


def solve_optimal(
    dynamics: Dynamics,
    p: float,
    gamma: float,
    tol: float = DEFAULT_TOL,
    *,
    max_states: int = MAX_EXACT_STATES,
    warm_sweeps: int = WARM_SWEEPS,
) -> OptimalSolution:
    """Policy iteration for the optimal values under slip p, ties to the lowest action.

    Start from the greedy policy of at most ``warm_sweeps`` sweeps of value iteration; evaluate
    it, v = (I - gamma P)^-1 r; back up Q = r + gamma P v (:func:`action_values`); keep the
    current action where it is within ``tol`` of max_a Q, else take the lowest action within
    ``tol``; stop when the policy no longer changes. The values are those of the last
    evaluation (exact up to the rounding of one solve); the policy returned is then the
    lowest action within ``tol`` of max_a Q in every state.

    Args:
        dynamics: the tables of a world.
        p: the slip probability, 0 <= p < 1.
        gamma: the discount factor, 0 <= gamma < 1.
        tol: the tie tolerance, absolute, >= 0: action values closer than it to the best
            count as ties (choose it below the smallest difference of values that matters,
            e.g. 0.0 when gamma^(optimal_length - 1) is tiny).
        max_states: the largest reachable set solved densely.
        warm_sweeps: the most sweeps of value iteration before policy iteration (min(m, it)
            for m reachable states; 0 starts from the greedy policy of the expected rewards).

    Returns:
        The optimal values, action values and policy.

    Raises:
        ParameterError: p, gamma, tol, max_states or warm_sweeps outside its domain.
        MapError: more than ``max_states`` reachable states.
        RuntimeError: no convergence in MAX_ITERATIONS rounds (rounding cycling; raise tol).
    """
    gamma = validate.gamma(gamma)
    tol = validate.in_interval("tol", tol, 0.0, math.inf, low_open=False, high_open=True)
    max_states = validate.positive_int("max_states", max_states)
    if isinstance(warm_sweeps, bool) or not isinstance(warm_sweeps, int) or warm_sweeps < 0:
        raise ParameterError(
            f"warm_sweeps must be an integer >= 0, got {validate.shown(warm_sweeps)}"
        )
    tables = outcome_distribution(dynamics, p)
    states = reachable_states(tables)
    policy = np.zeros(tables.n_states, dtype=np.int64)
    policy[states] = _warm_start(tables, states, gamma, tol, warm_sweeps)
    for iteration in range(1, MAX_ITERATIONS + 1):
        values, q, improved = _improve(tables, policy, states, gamma, tol, max_states)
        if (improved == policy[states]).all():
            policy[states] = _lowest_within(q, q.max(axis=1), tol)
            q_full = np.full((tables.n_states, N_ACTIONS), np.nan)
            q_full[states] = q
            return OptimalSolution(states, values, q_full, policy, tables.start, iteration)
        policy[states] = improved
    raise RuntimeError(
        f"policy iteration did not converge in {MAX_ITERATIONS} rounds; raise tol={tol!r}"
    )


def _warm_start(
    tables: SlipTables, states: IntArray, gamma: float, tol: float, sweeps: int
) -> IntArray:
    """The greedy actions on ``states`` after min(m, sweeps) sweeps of value iteration.

    Value iteration from v = 0 costs no solve; its greedy policy is usually optimal already,
    so policy iteration then takes one or two rounds instead of one per step of the path.
    """
    values = np.zeros(tables.n_states, dtype=np.float64)
    q = action_values(tables, values, gamma)[states]
    for _ in range(min(int(states.size), sweeps)):
        values[states] = q.max(axis=1)
        q = action_values(tables, values, gamma)[states]
    return _lowest_within(q, q.max(axis=1), tol)


def _improve(
    tables: SlipTables,
    policy: IntArray,
    states: IntArray,
    gamma: float,
    tol: float,
    max_states: int,
) -> tuple[FloatArray, FloatArray, IntArray]:
    """One round of policy iteration: (v of the policy, its Q on ``states``, the new actions).

    v is NaN outside ``states``. The new action of a state is its current one when that is
    within ``tol`` of the best, else the lowest action within ``tol`` of the best.
    """
    chain = _chain(tables, policy, states, max_states)
    values = np.full(tables.n_states, np.nan)
    values[states] = linear_fixed_point(gamma * chain.continuation, chain.reward)
    q = action_values(tables, values, gamma)[states]
    best = q.max(axis=1)
    current = policy[states]
    kept = q[np.arange(states.size), current] >= best - tol
    return values, q, np.where(kept, current, _lowest_within(q, best, tol))


def optimal_return(
    dynamics: Dynamics,
    p: float,
    gamma: float,
    tol: float = DEFAULT_TOL,
    *,
    max_states: int = MAX_EXACT_STATES,
) -> float:
    """The optimal expected discounted return from the start under slip p: v*(start).

    max over policies of E[sum_t gamma^t r_t], by policy iteration (:func:`solve_optimal`).

    Args:
        dynamics: the tables of a world.
        p: the slip probability, 0 <= p < 1.
        gamma: the discount factor, 0 <= gamma < 1.
        tol: the tie tolerance of :func:`solve_optimal`.
        max_states: the largest reachable set solved densely.

    Returns:
        v*(start).

    Raises:
        ParameterError: p, gamma, tol or max_states outside its domain.
        MapError: more than ``max_states`` reachable states.
    """
    return solve_optimal(dynamics, p, gamma, tol, max_states=max_states).value


def optimal_policy(
    dynamics: Dynamics,
    p: float,
    gamma: float,
    tol: float = DEFAULT_TOL,
    *,
    max_states: int = MAX_EXACT_STATES,
) -> IntArray:
    """An optimal deterministic policy under slip p, ties (within ``tol``) to the lowest action.

    pi*(s) = the lowest a with Q*(s, a) >= max_b Q*(s, b) - tol on the states reachable from
    the start, 0 on the others (:func:`solve_optimal`).

    Args:
        dynamics: the tables of a world.
        p: the slip probability, 0 <= p < 1.
        gamma: the discount factor, 0 <= gamma < 1.
        tol: the tie tolerance of :func:`solve_optimal`.
        max_states: the largest reachable set solved densely.

    Returns:
        One action per state, shape (n_states,), int64.

    Raises:
        ParameterError: p, gamma, tol or max_states outside its domain.
        MapError: more than ``max_states`` reachable states.
    """
    return solve_optimal(dynamics, p, gamma, tol, max_states=max_states).policy
