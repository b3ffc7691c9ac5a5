"""The exact expected return of an adapter trial's greedy policy on a known transition table.

For environments whose transitions are known, as Gymnasium's toy-text environments give them
in ``env.unwrapped.P`` (``P[x][a]`` = a list of ``(probability, x_next, reward, terminated)``),
the greedy policy of a trial can be valued exactly instead of by one sampled rollout: the
measure of extension E-2 (``spec/extensions.md``, Eq. (E-2.2)) for the adapter. The policy acts
on the adapter's states (x, mask): pi(x, mask) = argmax_a Q_A, ties to the lowest index, with
Q_A of Eq. (5) from the trial's final tables and its final c and d (a row never learnt is
zero), and the mask grows by the subgoal detectors as in learning. One dense linear solve on
the (x, mask) reachable from the start under pi.

On a built-in world the adapter's states are (s, mask) with s the world's state index, and
:func:`masked_dynamics` gives the world on those states, so that an adapter trial's greedy
policy (:func:`masked_policy`) is valued by the functions of
:mod:`subgoal_rl.worlds.evaluation`, under slip too, as the reference engine's trials are.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt

from subgoal_rl import equations as eq
from subgoal_rl.errors import ParameterError
from subgoal_rl.gym.adapter import AdapterResult, Detector, EnvState, achieved
from subgoal_rl.worlds.dynamics import Dynamics
from subgoal_rl.worlds.evaluation import linear_fixed_point

Outcomes = Sequence[tuple[float, Any, float, bool]]
"""``P[x][a]``: the outcomes (probability, x_next, reward, terminated) of action a in x."""
TransitionTable = Mapping[Any, Mapping[int, Outcomes]]


def greedy_policy(result: AdapterResult, *, shaping: bool = False) -> Callable[[EnvState], int]:
    """The greedy policy of a trial's final Q_A: adapter state (x, mask) -> action column.

    The row lookups are built once. ``shaping``: the trial is the shaping baseline, whose Q is
    keyed by (x, mask).
    """
    q_rows = {key: r for r, key in enumerate(result.q_states)}
    sub_rows = [{key: r for r, key in enumerate(states)} for states in result.q_sub_states]
    zero = np.zeros(result.q.shape[1])
    c, d = result.c[-1], result.d[-1]

    def act(state: EnvState) -> int:
        x, mask = state
        r = q_rows.get(state if shaping else x)
        q_s = zero if r is None else result.q[r]
        q_sub_s = np.zeros((len(sub_rows), zero.size))
        for i, rows in enumerate(sub_rows):
            k = rows.get((x, mask >> i & 1))
            if k is not None:
                q_sub_s[i] = result.q_sub[i][k]
        return int(np.argmax(eq.composite_q(q_s, q_sub_s, c, d, check=False)))

    return act


def greedy_return(
    table: TransitionTable,
    start: Hashable,
    result: AdapterResult,
    detectors: Sequence[Detector],
    actions: Sequence[int],
    gamma: float,
    *,
    shaping: bool = False,
) -> float:
    """The exact expected discounted return from ``start`` of the trial's greedy policy.

    Args:
        table: the transition table ``P`` of the environment (keys: the tabular observations).
        start: the start observation.
        result: an adapter trial.
        detectors: the subgoal detectors in subgoal index order (called with an empty info).
        actions: the environment action of each table column.
        gamma: the discount factor, 0 <= gamma < 1.
        shaping: ``result`` is the shaping baseline (Q keyed by (x, mask), no Q_i); its
            return is the environment's, without the shaping bonus.

    Returns:
        v(start, 0) with v = r_pi + gamma P_pi v on the reachable (x, mask).

    Raises:
        ParameterError: gamma outside [0, 1).
    """
    if not 0.0 <= gamma < 1.0:
        raise ParameterError(f"gamma must lie in [0, 1), got {gamma!r}")
    index: dict[EnvState, int] = {(start, 0): 0}
    order: list[EnvState] = [(start, 0)]
    edges: list[tuple[int, int, float]] = []
    rewards: list[float] = []
    queue = deque([(start, 0)])
    policy = greedy_policy(result, shaping=shaping)
    while queue:
        x, mask = state = queue.popleft()
        act = actions[policy(state)]
        expected = 0.0
        for prob, x2, reward, terminated in table[x][act]:
            expected += prob * reward
            if terminated:
                continue
            nxt = (x2, mask | achieved(detectors, mask, x, act, x2, {}))
            if nxt not in index:
                index[nxt] = len(order)
                order.append(nxt)
                queue.append(nxt)
            edges.append((index[state], index[nxt], prob))
        rewards.append(expected)
    m = len(order)
    chain = np.zeros((m, m))
    for i, j, prob in edges:
        chain[i, j] += prob
    values = linear_fixed_point(gamma * chain, np.array(rewards, dtype=np.float64))
    return float(values[0])


def optimal_return(table: TransitionTable, start: Hashable, gamma: float) -> float:
    """The optimal expected discounted return from ``start`` (value iteration to a fixed point).

    Raises:
        ParameterError: gamma outside [0, 1).
    """
    if not 0.0 <= gamma < 1.0:
        raise ParameterError(f"gamma must lie in [0, 1), got {gamma!r}")
    values = dict.fromkeys(table, 0.0)
    while True:
        new = {
            x: max(
                sum(p * (r + (0.0 if done else gamma * values[x2])) for p, x2, r, done in outs)
                for outs in table[x].values()
            )
            for x in table
        }
        if max(abs(new[x] - values[x]) for x in table) <= 1e-15:
            return new[start]
        values = new


def masked_dynamics(dynamics: Dynamics, keys: Sequence[int]) -> Dynamics:
    """A world on the adapter's states (s, mask): bit i of mask says key ``keys[i]`` was picked up.

    State (s, mask) has index mask * n_states + s; a transition of s goes to the same
    transition's next state with mask | the bits of the keys it picks up (every key whose
    subgoal it achieves, as the adapter's mask grows); rewards, terminals and picks are the
    world's. A policy that does not depend on the mask has the same values as on the world.

    Args:
        dynamics: the tables of a built-in world.
        keys: the key id of each subgoal, in subgoal index order
            (:func:`subgoal_rl.learner.subgoal_keys`).

    Returns:
        The tables on 2**len(keys) * n_states states, start (start, 0).
    """
    n, masks = dynamics.n_states, 1 << len(keys)
    bits = np.zeros_like(dynamics.picked)
    for i, k in enumerate(keys):
        bits |= np.where(dynamics.picked == k, 1 << i, 0)
    mask = np.arange(masks, dtype=np.int64)[:, None, None]
    nxt = (mask | bits[None]) * n + dynamics.next_state[None]
    return replace(
        dynamics,
        next_state=nxt.reshape(masks * n, -1),
        reward=np.tile(dynamics.reward, (masks, 1)),
        terminal=np.tile(dynamics.terminal, (masks, 1)),
        picked=np.tile(dynamics.picked, (masks, 1)),
    )


def masked_policy(
    result: AdapterResult, n_states: int, n_subgoals: int, *, shaping: bool = False
) -> npt.NDArray[np.int64]:
    """The greedy policy of an adapter trial on a built-in world, on :func:`masked_dynamics`.

    pi(mask * n_states + s) = :func:`greedy_policy` at (s, mask), for every mask of the
    subgoals.

    Args:
        result: an adapter trial on a built-in world (its observations are state indices).
        n_states: the world's number of states.
        n_subgoals: the number of subgoals whose mask the trial kept (the graph's, for the
            shaping baseline too, which has no Q_i).
        shaping: ``result`` is the shaping baseline.

    Returns:
        One action column per state of the masked world, int64.
    """
    act = greedy_policy(result, shaping=shaping)
    masks = range(1 << n_subgoals)
    return np.array([act((s, m)) for m in masks for s in range(n_states)], dtype=np.int64)
