"""Controlled use of subgoals on any Gymnasium environment: the adapter learner.

The user gives the subgoal graph and, for each subgoal, a detector
``(x, action, x_next, info) -> bool`` that says whether the transition achieves it; ``x`` is
the tabular observation (the environment's observation when its space is ``Discrete``, else the
value of a user-given ``state_key(obs, env)``). The real reward is the environment's. Everything
else is the reference engine's (``subgoal_rl.learner``): the same equations
(:mod:`subgoal_rl.equations`), the same control step (:func:`subgoal_rl.control.control_step`),
the same splitmix64 draws (one uniform per learning step), the same step order and the same
greedy protocol (interpretation I-12), so that on the built-in worlds with key-pickup
detectors the adapter reproduces the reference engine bit for bit.

Tabular state. A subgoal is achieved at most once an episode (interpretation I-10, keys
accumulate, generalised): the agent's state is ``(x, mask)``, bit i of ``mask`` saying that
subgoal i was achieved earlier in the episode, and the virtual reward r_i = 1.0 is given only
on the transition that first achieves subgoal i (I-2). Each table is keyed by what its return
depends on: Q by x (by (x, mask) for the shaping baseline, whose potential counts the mask),
Q_i by (x, bit i of mask). So a subgoal does not split the real-reward table, and a wrong
subgoal cannot make the half of the states where it was not achieved look unexplored. The
tables are zero-initialised and grow by one row the first time a key is seen. On the built-in
worlds x (the state index) already holds the keys, so every key is a function of x and the
tables are the reference engine's rows.

Episodes. Every episode, learning or greedy, starts with ``env.reset(seed=reset_seed)``
(default: the run's seed): one fixed layout per run, as the paper's fixed start. An episode
ends on termination (no bootstrap), on the environment's truncation or after
``config.max_steps`` steps (bootstrapped, I-13). The greedy rollout counts a terminated
episode as a success: use it with environments that terminate only on success.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import numpy as np

from subgoal_rl.config import LearnConfig, TrialConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.loop import (
    Episodes,
    Progress,
    Rows,
    Transition,
    episodes_of,
    run_episodes,
    subgoal_walk,
)
from subgoal_rl.validate import FloatArray

Detector = Callable[[Any, int, Any, dict[str, Any]], bool]
"""``(x, action, x_next, info) -> bool``: does this transition achieve the subgoal?"""
StateKey = Callable[[Any, Any], Hashable]
"""``(obs, env) -> x``: the tabular observation of an observation (``env``: the env given)."""
Env = gymnasium.Env[Any, Any]
EnvState = tuple[Hashable, int]
"""The adapter's tabular state: the tabular observation x and the mask of achieved subgoals."""

_INITIAL_ROWS = 64


class Table:
    """One action-value table whose rows are added, zero, the first time a state is seen.

    Attributes:
        states: the tabular states in row order (``states[r]`` is the state of row r).
        index: the row of each state seen.
    """

    def __init__(self, n_actions: int) -> None:
        """An empty table of ``n_actions`` columns."""
        self.states: list[Hashable] = []
        self.index: dict[Hashable, int] = {}
        self._values = np.zeros((_INITIAL_ROWS, n_actions))
        self._zero = np.zeros(n_actions)

    @property
    def values(self) -> FloatArray:
        """The values; rows beyond ``len(states)`` are spare capacity (zero)."""
        return self._values

    def row(self, state: Hashable) -> int:
        """The row of ``state``, adding a zero row (doubling the capacity if full) if it is new."""
        r = self.index.get(state)
        if r is not None:
            return r
        r = len(self.states)
        if r == self._values.shape[0]:
            self._values = np.concatenate([self._values, np.zeros_like(self._values)])
        self.states.append(state)
        self.index[state] = r
        return r

    def get(self, state: Hashable) -> FloatArray:
        """The row of ``state`` (a zero row if it was never seen; the table does not grow)."""
        r = self.index.get(state)
        return self._zero if r is None else self._values[r]

    def trimmed(self) -> FloatArray:
        """A copy of the values without the spare capacity, shape (len(states), A)."""
        return self._values[: len(self.states)].copy()


class Tables:
    """Q and the Q_i of the adapter, a :class:`~subgoal_rl.loop.Tables` over states (x, mask).

    Q is keyed by the tabular observation x (the real reward does not depend on which
    subgoals were achieved), or by (x, mask) for the shaping baseline (Phi depends on the mask).
    Q_i is keyed by (x, achieved_i): the only part of the mask its virtual return depends on.
    """

    def __init__(self, n: int, n_actions: int, *, shaping: bool) -> None:
        """Empty tables for ``n`` subgoals."""
        self.shaping = shaping
        self.q = Table(n_actions)
        self.q_sub = [Table(n_actions) for _ in range(n)]
        self._empty = np.zeros((0, n_actions))

    def q_key(self, x: Hashable, mask: int) -> Hashable:
        """The key of Q's row for tabular observation x and achieved mask."""
        return (x, mask) if self.shaping else x

    def rows(self, state: EnvState) -> Rows:
        """The rows of (x, mask) in Q and in each Q_i, added if new."""
        x, mask = state
        return self.q.row(self.q_key(x, mask)), [
            t.row((x, mask >> i & 1)) for i, t in enumerate(self.q_sub)
        ]

    def values(self, rows: Rows) -> tuple[FloatArray, FloatArray]:
        """Q(s, .) and Q_i(s, .) for every i at the given rows, shapes (A,) and (n, A)."""
        s, s_sub = rows
        if not self.q_sub:
            return self.q.values[s], self._empty
        return self.q.values[s], np.array(
            [t.values[r] for t, r in zip(self.q_sub, s_sub, strict=True)]
        )

    def peek(self, state: EnvState) -> tuple[FloatArray, FloatArray]:
        """Q(s, .) and Q_i(s, .) of (x, mask) without growing (zero rows where unseen)."""
        x, mask = state
        q_s = self.q.get(self.q_key(x, mask))
        if not self.q_sub:
            return q_s, self._empty
        return q_s, np.array([t.get((x, mask >> i & 1)) for i, t in enumerate(self.q_sub)])

    def arrays(self) -> tuple[FloatArray, Sequence[FloatArray]]:
        """The current arrays of Q and of each Q_i (a table that grew has a new array)."""
        return self.q.values, [t.values for t in self.q_sub]


class EnvWorld:
    """A Gymnasium environment as a :class:`~subgoal_rl.loop.World` over states (x, mask).

    Every reset is ``env.reset(seed=reset_seed)``; x is the tabular observation and bit i of
    the mask says that subgoal i was achieved earlier in the episode. With ``shaping_gamma``
    set, the learning reward is r + F (:func:`shaping_bonus`).
    """

    def __init__(
        self,
        env: Env,
        key: StateKey,
        detectors: Sequence[Detector],
        actions: Sequence[int],
        reset_seed: int,
        shaping_gamma: float | None = None,
    ) -> None:
        """The world of ``env`` with the given state key, detectors and action columns."""
        self._env, self._key, self._detectors = env, key, detectors
        self._actions, self._seed, self._shaping_gamma = actions, reset_seed, shaping_gamma
        self._state: EnvState = (None, 0)

    def reset(self) -> EnvState:
        """``env.reset(seed=reset_seed)``; nothing achieved yet."""
        obs, _ = self._env.reset(seed=self._seed)
        self._state = (self._key(obs, self._env), 0)
        return self._state

    def step(self, action: int) -> Transition[EnvState]:
        """``env.step`` with the action of column ``action``; the subgoals first achieved."""
        x, mask = self._state
        act = self._actions[action]
        obs, reward, terminated, truncated, info = self._env.step(act)
        x2 = self._key(obs, self._env)
        hits = achieved(self._detectors, mask, x, act, x2, info)
        self._state = (x2, mask | hits)
        real = float(reward)
        learnt = real
        if self._shaping_gamma is not None:
            learnt += shaping_bonus(mask, mask | hits, terminated, self._shaping_gamma)
        return Transition(self._state, learnt, real, bool(terminated), bool(truncated), hits)


@dataclass(frozen=True)
class AdapterResult(Episodes):
    """What one adapter trial produced: :class:`~subgoal_rl.loop.Episodes`, returns and tables.

    ``first_arrival`` counts a greedy rollout that terminated; ``first_optimal`` is always
    None when ``optimal_length`` (the shortest episode length) is unknown; c and d have n = 0
    columns for the shaping baseline.

    Attributes:
        returns: the real (environment) return of each learning episode.
        q_states: the keys of Q's rows (x, or (x, mask) for shaping), in row order.
        q: the final Q table, shape (len(q_states), A).
        q_sub_states: for each subgoal, the keys (x, achieved_i) of its rows.
        q_sub: for each subgoal, its final Q_i table.
        walks: per subgoal, the steps of the walk through it after the trial
            (:func:`~subgoal_rl.loop.subgoal_walk`, with the final c and d; None: failed).
    """

    returns: list[float]
    q_states: list[Hashable] = field(repr=False)
    q: FloatArray = field(repr=False)
    q_sub_states: list[list[Hashable]] = field(repr=False)
    q_sub: list[FloatArray] = field(repr=False)
    walks: tuple[int | None, ...] = ()


def ordered_detectors(graph: SubgoalGraph, detectors: Mapping[str, Detector]) -> list[Detector]:
    """The detectors in subgoal index order.

    Raises:
        GraphError: a subgoal without a detector, or a detector for no subgoal of the graph.
    """
    missing = [name for name in graph.subgoals if name not in detectors]
    extra = sorted(set(detectors) - set(graph.subgoals))
    if missing or extra:
        raise GraphError(
            f"give exactly one detector per subgoal {list(graph.subgoals)}; "
            f"missing: {missing}, unknown: {extra}"
        )
    return [detectors[name] for name in graph.subgoals]


def tabular_key(env: Env, state_key: StateKey | None) -> StateKey:
    """The state-key function: ``state_key``, or the integer observation of a Discrete space.

    Raises:
        ParameterError: no ``state_key`` and an observation space that is not Discrete.
    """
    if state_key is not None:
        return state_key
    if not isinstance(env.observation_space, gymnasium.spaces.Discrete):
        raise ParameterError(
            f"the observation space {env.observation_space} is not Discrete: "
            "give state_key(obs, env) -> a hashable tabular state"
        )
    return lambda obs, _env: int(obs)


def action_list(env: Env, actions: Sequence[int] | None) -> tuple[int, ...]:
    """The environment actions the learner uses; table column j is action ``actions[j]``.

    Raises:
        ParameterError: no ``actions`` and an action space that is not Discrete, or an empty
            or repeated list.
    """
    if actions is None:
        space = env.action_space
        if not isinstance(space, gymnasium.spaces.Discrete):
            raise ParameterError(f"the action space {space} is not Discrete: give actions")
        return tuple(int(space.start) + a for a in range(int(space.n)))
    chosen = tuple(int(a) for a in actions)
    if not chosen or len(set(chosen)) != len(chosen):
        raise ParameterError(f"actions must be distinct and non-empty, got {list(actions)!r}")
    return chosen


def achieved(
    detectors: Sequence[Detector], mask: int, x: Any, action: int, x_next: Any, info: dict[str, Any]
) -> int:
    """The subgoals first achieved on a transition, as a bit mask (already achieved excluded).

    Args:
        detectors: one per subgoal, in index order.
        mask: the subgoals achieved before the transition (bit i: subgoal i).
        x, action, x_next, info: the transition (tabular observations, env action, info).

    Returns:
        The mask of the subgoals whose detector fires and that were not achieved yet.
    """
    hits = 0
    for i, detect in enumerate(detectors):
        if not mask >> i & 1 and detect(x, action, x_next, info):
            hits |= 1 << i
    return hits


def shaping_bonus(mask: int, mask_next: int, terminated: bool, gamma: float) -> float:
    """Potential-based shaping F = gamma * Phi(s') - Phi(s) (Ng, Harada & Russell 1999).

    Phi = the number of given subgoals achieved so far in the episode; Phi = 0 at the
    terminal state, so shaping leaves the optimal policies unchanged.

    Args:
        mask: the subgoals achieved in s.
        mask_next: the subgoals achieved in s'.
        terminated: whether s' is terminal.
        gamma: the discount factor.

    Returns:
        F, computed as ``gamma * Phi(s') - Phi(s)``.
    """
    phi_next = 0.0 if terminated else float(mask_next.bit_count())
    return gamma * phi_next - float(mask.bit_count())


def learn(
    env: Env,
    graph: SubgoalGraph,
    detectors: Mapping[str, Detector],
    config: LearnConfig | TrialConfig,
    *,
    state_key: StateKey | None = None,
    actions: Sequence[int] | None = None,
    reset_seed: int | None = None,
    optimal_length: int | None = None,
    shaping: bool = False,
    progress: Progress | None = None,
) -> AdapterResult:
    """Run one learning trial of controlled subgoal use on a Gymnasium environment.

    The loop is the reference engine's (:func:`subgoal_rl.loop.run_episodes`, I-7): a_t by
    the selector on Q_A(s_t, .) (5) with one splitmix64 uniform; ``env.step``; Q by (3) with
    the real reward; each Q_i, i ascending, by (4) with r_i = 1.0 on the transition that first
    achieves subgoal i; then the control step (Fig. 3) at s_t; after each episode the greedy
    rollout (I-12). With ``shaping=True`` it is instead the potential-based shaping baseline:
    plain Q-learning on r + F (:func:`shaping_bonus`), no Q_i and no control (c and d have
    zero columns).

    Args:
        env: the environment (reset with a seed, stepped with actions of ``actions``).
        graph: the subgoal graph.
        detectors: one detector per subgoal name of ``graph``.
        config: the parameters (``LearnConfig``; delta None takes the default of I-9).
        state_key: ``(obs, env) -> x``; needed when the observation space is not Discrete.
        actions: the environment actions to learn over (default: all of a Discrete space).
        reset_seed: the seed of every reset (default: ``config.seed``).
        optimal_length: the shortest episode length when known (enables ``first_optimal``
            and ``config.max_episodes``).
        shaping: run the shaping baseline instead of the controlled method.
        progress: called with the 1-based episode number after each episode.

    Returns:
        The trial's results.

    Raises:
        ParameterError: invalid parameters; ``max_episodes`` beyond ``episodes`` without an
            optimum; no state key or actions for non-Discrete spaces.
        GraphError: detectors that do not match the graph's subgoals.
    """
    cfg = config.checked(graph)
    detect = ordered_detectors(graph, detectors)
    key = tabular_key(env, state_key)
    acts = action_list(env, actions)
    if optimal_length is None and cfg.max_episodes > cfg.episodes:
        raise ParameterError("max_episodes > episodes needs a known optimal_length")
    seed = cfg.seed if reset_seed is None else reset_seed
    world = EnvWorld(env, key, detect, acts, seed, cfg.gamma if shaping else None)
    n = 0 if shaping else graph.n
    tables = Tables(n, len(acts), shaping=shaping)
    log = run_episodes(world, tables, n, graph, cfg, optimal_length, progress)
    c, d = (log.c[-1], log.d[-1]) if log.c else (np.ones(n), np.ones(n))
    walks = tuple(subgoal_walk(world, tables, c, d, i, cfg.max_steps) for i in range(n))
    return AdapterResult(
        **episodes_of(log, n),
        walks=walks,
        returns=log.returns,
        q_states=list(tables.q.states),
        q=tables.q.trimmed(),
        q_sub_states=[list(t.states) for t in tables.q_sub],
        q_sub=[t.trimmed() for t in tables.q_sub],
    )


def shortest_episode(
    env: Env,
    reset_seed: int,
    *,
    state_key: StateKey | None = None,
    actions: Sequence[int] | None = None,
    via: Detector | None = None,
    max_states: int = 100_000,
) -> int | None:
    """The fewest steps from ``env.reset(seed=reset_seed)`` to termination, by breadth-first search.

    For deterministic environments: a state is reached again by resetting with the same seed
    and replaying the actions that first led to it, so no copy of the environment is needed.
    With ``via``, only episodes that achieve that subgoal before terminating count (the
    length of the shortest path through a subgoal; minus the plain optimum, its detour).

    Args:
        env: the environment.
        reset_seed: the seed of the reset (the layout).
        state_key: as in :func:`learn`.
        actions: as in :func:`learn`.
        via: a detector that must fire on some transition of the episode.
        max_states: give up (None) after this many distinct search states.

    Returns:
        The length of a shortest (qualifying) terminating episode, or None if none was found.
    """
    key = tabular_key(env, state_key)
    acts = action_list(env, actions)
    obs, _ = env.reset(seed=reset_seed)
    start = (key(obs, env), via is None)
    frontier: deque[tuple[tuple[Hashable, bool], tuple[int, ...]]] = deque([(start, ())])
    seen = {start}
    while frontier and len(seen) <= max_states:
        (x, done), path = frontier.popleft()
        for a in acts:
            env.reset(seed=reset_seed)
            for b in path:
                env.step(b)
            obs, _, terminated, truncated, info = env.step(a)
            x2 = key(obs, env)
            done2 = done or (via is not None and via(x, a, x2, info))
            if terminated and done2:
                return len(path) + 1
            node = (x2, done2)
            if not (terminated or truncated) and node not in seen:
                seen.add(node)
                frontier.append((node, (*path, a)))
    return None
