"""The tabulated path: a Gymnasium environment turned once into tables.

The adapter (:mod:`subgoal_rl.gym.adapter`) steps the environment at every learning step. For
an environment whose transitions are a function of the tabular observation x and the action
(deterministic, x Markov), everything the adapter's learning can meet is known in advance:
:func:`tabulate` explores the adapter's states (x, mask) breadth first from
``env.reset(seed=reset_seed)``, reaching each x again by resetting and replaying the actions
that first led to it, and records per state and action the next state, the reward,
terminated, truncated and the mask of the subgoals first achieved (each detector's bit). The
compiled kernel (:mod:`subgoal_rl.gym.compiled`) then learns on these tables with the
adapter's results, bit for bit.

An environment with a stochastic transition table ``P`` (toy text's, FrozenLake slippery) is
read from ``P`` instead (:func:`tabulate_p`): each (state, action) gets its list of outcomes
(:class:`Outcomes`), which the kernel samples by the outcome draw of ``spec/extensions.md``
(E-2.3).

What may depend on the step number t of the episode is modelled, not explored:

- time limits: a ``TimeLimit`` wrapper and Minigrid's own ``max_steps`` end every episode after
  that many steps, as the adapter's episodes end; the horizon is the least of them and
  ``config.max_steps``. Only the states within the horizon are explored: a state first reached
  at step h or later is never left by an episode.
- Minigrid's goal reward ``1 - 0.9 t / max_steps``: read from the environment's own reward
  function for every t (:attr:`EnvTables.step_reward`).

Every x is stepped once per action, at the earliest step it can be reached, so a time limit
or a time-dependent reward that is neither of these is not seen: it must be a ``TimeLimit``.
That x is Markov is checked by sampling (:meth:`_Explorer._check_again`), not proven. An
environment that cannot be tabulated raises :class:`~subgoal_rl.errors.ParameterError`
naming the reason (a stochastic ``P`` behind a wrapper that may change it, a replay that does
not come back to the same state, a step taken again that differs, an unhashable state, more
states than ``max_states``); nothing falls back to the adapter silently.
"""

from __future__ import annotations

import sys
from collections import deque
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium
import numpy as np
import numpy.typing as npt

from subgoal_rl import rng
from subgoal_rl.errors import ArrayError, ParameterError
from subgoal_rl.gym.adapter import Detector, Env, EnvState, StateKey, achieved
from subgoal_rl.validate import FloatArray, IntArray

DEFAULT_MAX_STATES = 1_000_000
"""The default cap on the number of tabulated states (x, mask)."""
UNEXPLORED = -1
"""The next state of a transition that no episode can take (its state lies past the horizon)."""

BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True)
class EnvTables:
    """An environment's transitions over the adapter's states (x, mask), per state and action.

    State s is ``states[s] = (observations[x_row[s]], mask[s])``; action column j is the env
    action ``actions[j]``. Rows of states past the horizon are :data:`UNEXPLORED`.

    Attributes:
        subgoals: the subgoal names, in the order of the mask's bits.
        actions: the env action of each column.
        observations: the tabular observations x, in the order first reached.
        states: the states (x, mask), breadth-first order; ``states[start]`` is the reset's.
        x_row: the index in ``observations`` of each state's x, shape (S,).
        mask: each state's mask of achieved subgoals, shape (S,).
        next_state: shape (S, A), int64; :data:`UNEXPLORED` past the horizon.
        reward: the env reward, shape (S, A), float64 (see ``timed``).
        timed: shape (S, A): the reward is ``step_reward[t]`` at step t of the episode.
        terminated: shape (S, A).
        truncated: shape (S, A) (a truncation that depends on the state, not a time limit).
        hits: the mask of the subgoals first achieved on the transition, shape (S, A).
        start: the reset's state, 0.
        horizon: the most steps an episode takes: ``max_steps`` or a time limit, the least.
        time_limit: the environment's own step limit (:func:`time_limit`), None without one.
        step_reward: the reward of a timed transition at step t, shape (horizon + 1,).
        outcomes: a stochastic table's outcomes of every (state, action) (None: the table
            is deterministic); the (S, A) columns above then hold each row's first outcome.
    """

    subgoals: tuple[str, ...]
    actions: tuple[int, ...]
    observations: list[Hashable] = field(repr=False)
    states: list[EnvState] = field(repr=False)
    x_row: IntArray = field(repr=False)
    mask: IntArray = field(repr=False)
    next_state: IntArray = field(repr=False)
    reward: FloatArray = field(repr=False)
    timed: BoolArray = field(repr=False)
    terminated: BoolArray = field(repr=False)
    truncated: BoolArray = field(repr=False)
    hits: IntArray = field(repr=False)
    start: int
    horizon: int
    time_limit: int | None
    step_reward: FloatArray = field(repr=False)
    outcomes: Outcomes | None = field(default=None, repr=False)

    @property
    def n_states(self) -> int:
        """The number of states (x, mask)."""
        return len(self.states)


@dataclass(frozen=True)
class Outcomes:
    """The outcomes of every (state, action) of a stochastic table, in the order ``P`` lists
    them, outcomes of probability 0 left out, K columns (a row with fewer is padded with
    probability 0.0, never drawn: Eq. (E-2.3)).

    Attributes:
        probability: shape (S, A, K), float64; all 0.0 in a row past the horizon.
        next_state: shape (S, A, K), int64 (:data:`UNEXPLORED` in the padding).
        reward: shape (S, A, K), float64.
        terminated: shape (S, A, K).
        hits: the mask of the subgoals first achieved by the outcome, shape (S, A, K).
    """

    probability: FloatArray
    next_state: IntArray
    reward: FloatArray
    terminated: BoolArray
    hits: IntArray


def time_limit(env: Env) -> int | None:
    """The step limit of an environment's episodes: its ``TimeLimit`` wrappers' and Minigrid's.

    Args:
        env: the environment, wrapped or not.

    Returns:
        The least of the limits, or None if there is none.
    """
    limits = []
    layer: Any = env
    while isinstance(layer, gymnasium.Wrapper):
        if isinstance(layer, gymnasium.wrappers.TimeLimit):
            limits.append(int(layer._max_episode_steps))
        layer = layer.env
    if _is_minigrid(env):
        limits.append(int(env.unwrapped.max_steps))  # type: ignore[attr-defined]
    return min(limits, default=None)


def _is_minigrid(env: Env) -> bool:
    """Whether the unwrapped env is a Minigrid env (without importing Minigrid)."""
    module = sys.modules.get("minigrid.minigrid_env")
    return module is not None and isinstance(env.unwrapped, module.MiniGridEnv)


def step_rewards(env: Env, horizon: int) -> FloatArray:
    """The reward of a timed transition at each step t = 0..horizon (0.0 without one).

    Minigrid's success reward ``1 - 0.9 * step_count / max_steps`` is computed by the
    environment's own ``_reward`` with ``step_count = t``, as its ``step`` does.
    """
    out = np.zeros(horizon + 1)
    if not _is_minigrid(env):
        return out
    u: Any = env.unwrapped
    saved = u.step_count
    try:
        for t in range(1, horizon + 1):
            u.step_count = t
            out[t] = float(u._reward())
    finally:
        u.step_count = saved
    return out


P_SUM_TOLERANCE = 1e-9
"""How far the sum of a row of ``P`` (in binary64, left to right) may be from 1."""

PASSIVE_WRAPPERS: tuple[type[Any], ...] = (
    gymnasium.wrappers.TimeLimit,
    gymnasium.wrappers.OrderEnforcing,
    gymnasium.wrappers.PassiveEnvChecker,
)
"""The wrappers a table ``P`` may be read through: those of ``gymnasium.make`` (the time
limit is modelled, :func:`time_limit`); another wrapper may change what ``P`` says."""

PRow = list[tuple[float, int, float, bool]]
"""One row of a stochastic ``P``: (probability, next state, reward, terminated), as listed."""


def stochastic_p(env: Env) -> dict[Any, dict[Any, Any]] | None:
    """The transition table ``P`` of a toy-text environment, if it is stochastic.

    Stochastic: some state and action of ``P`` have two or more outcomes of positive
    probability. Every row is checked (:func:`subgoal_rl.rng.outcome_probabilities`, and a
    sum within :data:`P_SUM_TOLERANCE` of 1).

    Args:
        env: the environment, wrapped or not.

    Returns:
        ``env.unwrapped.P``, or None: no ``P``, or a deterministic one (the env is then
        tabulated by stepping it).

    Raises:
        ParameterError: a stochastic ``P`` with a row that is not a probability distribution,
            behind a wrapper other than :data:`PASSIVE_WRAPPERS`, or with an observation space
            that is not Discrete.
    """
    table = getattr(env.unwrapped, "P", None)
    if not isinstance(table, dict):
        return None
    stochastic = False
    for s, row in table.items():
        for a, outcomes in row.items():
            probabilities = _p_row(env, s, a, outcomes)
            stochastic = stochastic or sum(p > 0.0 for p in probabilities) > 1
    if not stochastic:
        return None
    layer: Any = env
    while isinstance(layer, gymnasium.Wrapper):
        if not isinstance(layer, PASSIVE_WRAPPERS):
            raise ParameterError(
                f"cannot tabulate {_env_name(env)}: it is stochastic and wrapped in "
                f"{type(layer).__name__}, which its transition table P does not show; use the "
                "adapter"
            )
        layer = layer.env
    if not isinstance(env.observation_space, gymnasium.spaces.Discrete):
        raise ParameterError(
            f"cannot tabulate {_env_name(env)}: it is stochastic and its observation space "
            f"{env.observation_space} is not Discrete (the states of P); use the adapter"
        )
    return table


def _p_row(env: Env, s: Any, a: Any, outcomes: Any) -> list[float]:
    """The probabilities of one row of ``P``, checked.

    Raises:
        ParameterError: not a probability distribution (the message names the row).
    """
    if _certain(outcomes):
        return [1.0]
    try:
        probabilities = rng.outcome_probabilities([float(o[0]) for o in outcomes])
    except (ArrayError, TypeError, ValueError, IndexError) as err:
        raise ParameterError(
            f"cannot tabulate {_env_name(env)}: its transition table P for state {s}, "
            f"action {a} is not a list of (probability, next state, reward, terminated): {err}"
        ) from None
    total = 0.0
    for p in probabilities:
        total += p
    if abs(total - 1.0) > P_SUM_TOLERANCE:
        raise ParameterError(
            f"cannot tabulate {_env_name(env)}: the probabilities of its transition table P "
            f"for state {s}, action {a} sum to {total!r}, not 1"
        )
    return probabilities


def _certain(outcomes: Any) -> bool:
    """Whether a row of ``P`` is one outcome of probability 1.0, a Python float (a
    deterministic row, the common case: its check needs no conversion)."""
    return (
        isinstance(outcomes, list)
        and len(outcomes) == 1
        and isinstance(outcomes[0], tuple)
        and type(outcomes[0][0]) is float
        and outcomes[0][0] == 1.0
    )


def _env_name(env: Env) -> str:
    spec = env.spec
    return repr(spec.id) if spec is not None else type(env.unwrapped).__name__


Step = tuple[Hashable, float, bool, bool, dict[str, Any], int]
"""One env step: (x', reward, terminated, truncated, info, the step's number since the reset)."""


class _Replayer:
    """Reaches a tabulated x again by resetting with the seed and replaying its actions.

    ``at`` is (x, steps since the reset) of the env as it stands, None after an ending step:
    a step from there needs no replay.
    """

    def __init__(self, env: Env, key: StateKey, reset_seed: int) -> None:
        self.env, self.key, self.seed = env, key, reset_seed
        self.at: tuple[Hashable, int] | None = None

    def reset(self) -> Hashable:
        """``env.reset(seed)``; the tabular state of its observation."""
        obs, _ = self.env.reset(seed=self.seed)
        x = hashable(self.key(obs, self.env), self.env)
        self.at = (x, 0)
        return x

    def step_from(self, x: Hashable, path: Sequence[int], action: int) -> Step:
        """Step ``action`` from x reached by ``path`` (replayed unless the env stands there).

        Returns:
            As :meth:`step`.

        Raises:
            ParameterError: the replay does not come back to x (the env is not deterministic).
        """
        if self.at != (x, len(path)):
            obs, _ = self.env.reset(seed=self.seed)
            for b in path:
                obs, *_ = self.env.step(b)
            here = self.key(obs, self.env)
            if here != x:
                raise ParameterError(
                    f"cannot tabulate {_env_name(self.env)}: it is not deterministic (replaying "
                    f"actions {list(path)} from the reset reached {here!r}, before {x!r}); "
                    "use the adapter"
                )
            self.at = (x, len(path))
        return self.step(action)

    def step(self, action: int) -> Step:
        """Step ``action`` where the env stands (after a step that did not end, or a reset).

        Raises:
            RuntimeError: the env stands nowhere (after an ending step): a bug of the caller.
        """
        if self.at is None:
            raise RuntimeError("the env must be reset or replayed before it is stepped")
        t = self.at[1] + 1
        obs, reward, terminated, truncated, info = self.env.step(action)
        x2 = hashable(self.key(obs, self.env), self.env)
        self.at = None if terminated or truncated else (x2, t)
        return x2, float(reward), bool(terminated), bool(truncated), info, t


def hashable(x: Any, env: Env) -> Hashable:
    """``x`` if it can key a table.

    Raises:
        ParameterError: ``x`` is unhashable.
    """
    try:
        hash(x)
    except TypeError:
        raise ParameterError(
            f"cannot tabulate {_env_name(env)}: its tabular state is an unhashable "
            f"{type(x).__name__}; give state_key(obs, env) returning a hashable value"
        ) from None
    result: Hashable = x
    return result


@dataclass
class _Growing:
    """The tables while they grow, one list per column of :class:`EnvTables`."""

    observations: list[Hashable] = field(default_factory=list)
    x_index: dict[Hashable, int] = field(default_factory=dict)
    x_path: dict[int, tuple[int, ...]] = field(default_factory=dict)
    states: list[EnvState] = field(default_factory=list)
    index: dict[tuple[int, int], int] = field(default_factory=dict)
    rows: dict[int, list[tuple[int, float, bool, bool, bool, int]]] = field(default_factory=dict)

    def x_row(self, x: Hashable) -> int:
        """The index of observation x, added if new."""
        r = self.x_index.get(x)
        if r is None:
            r = self.x_index[x] = len(self.observations)
            self.observations.append(x)
        return r

    def state(self, xr: int, mask: int) -> int:
        """The index of state (x row, mask), added if new."""
        s = self.index.get((xr, mask))
        if s is None:
            s = self.index[xr, mask] = len(self.states)
            self.states.append((self.observations[xr], mask))
        return s


def tabulate(
    env: Env,
    subgoals: Sequence[str],
    detectors: Sequence[Detector],
    key: StateKey,
    actions: Sequence[int],
    reset_seed: int,
    max_steps: int,
    max_states: int = DEFAULT_MAX_STATES,
) -> EnvTables:
    """Explore the adapter's states breadth first from the reset and tabulate their transitions.

    A stochastic transition table ``P`` (:func:`stochastic_p`) is read instead of stepped
    (:func:`tabulate_p`).

    Args:
        env: a deterministic environment (x Markov: the same x has the same transitions), or
            one with a stochastic ``P``.
        subgoals: the subgoal names, in index order.
        detectors: one per subgoal, in index order.
        key: the state key (:func:`subgoal_rl.gym.adapter.tabular_key`).
        actions: the env action of each column.
        reset_seed: the seed of every reset.
        max_steps: the learner's step cap (the horizon is this or the env's time limit).
        max_states: give up beyond this many states (x, mask).

    Returns:
        The tables.

    Raises:
        ParameterError: the environment cannot be tabulated (the message names why).
    """
    limit = time_limit(env)
    horizon = max_steps if limit is None else min(max_steps, limit)
    table = stochastic_p(env)
    if table is not None:
        obs, _ = env.reset(seed=reset_seed)
        start_x = hashable(key(obs, env), env)
        return tabulate_p(env, table, start_x, (subgoals, detectors), actions, horizon,
                          max_states)  # fmt: skip
    replay = _Replayer(env, key, reset_seed)
    start = replay.reset()  # before step_rewards: Minigrid has a step count after a reset
    explore = _Explorer(replay, actions, horizon, step_rewards(env, horizon), _is_minigrid(env))
    grow = explore.grow
    x0 = grow.x_row(start)
    grow.x_path[x0] = ()
    grow.state(x0, 0)
    frontier: deque[tuple[int, int]] = deque([(0, 0)])
    queued = {0}
    while frontier:
        s, depth = frontier.popleft()
        x, mask = grow.states[s]
        xr = grow.x_index[x]
        row = []
        for j, act in enumerate(actions):
            x2r, reward, timed, term, trunc, info = explore.transition(xr, j)
            hits = achieved(detectors, mask, x, act, grow.observations[x2r], info)
            s2 = grow.state(x2r, mask | hits)
            row.append((s2, reward, timed, term, trunc, hits))
            _check_cap(env, len(grow.states), max_states, horizon)
            if not (term or trunc) and s2 not in queued and depth + 1 < horizon:
                queued.add(s2)
                frontier.append((s2, depth + 1))
        grow.rows[s] = row
    return _freeze(grow, tuple(subgoals), tuple(actions), horizon, limit, explore.step_reward)


def tabulate_p(
    env: Env,
    table: dict[Any, dict[Any, Any]],
    start_x: Hashable,
    subgoals: tuple[Sequence[str], Sequence[Detector]],
    actions: Sequence[int],
    horizon: int,
    max_states: int,
) -> EnvTables:
    """Tabulate a stochastic ``P`` over the adapter's states (x, mask), breadth first.

    x is the state of ``P`` (the Discrete observation); each (state, action) gets the
    outcomes of positive probability of ``P[x][action]``, in their order; the detectors are
    called with ``info = {"prob": p}``, the info of toy text's ``step``.

    Args:
        env: the environment (for messages).
        table: its ``P`` (:func:`stochastic_p`).
        start_x: the reset's state.
        subgoals: the subgoal names and their detectors, in index order.
        actions: the env action of each column.
        horizon: the most steps of an episode.
        max_states: give up beyond this many states (x, mask).

    Returns:
        The tables, with :attr:`EnvTables.outcomes`.

    Raises:
        ParameterError: more states than ``max_states``.
    """
    names, detectors = subgoals
    grow = _Growing()
    grow.state(grow.x_row(start_x), 0)
    frontier: deque[tuple[int, int]] = deque([(0, 0)])
    queued = {0}
    rows: dict[int, list[list[tuple[float, int, float, bool, int]]]] = {}
    while frontier:
        s, depth = frontier.popleft()
        x, mask = grow.states[s]
        rows[s] = []
        for act in actions:
            outs = []
            for p, x2, reward, term in table[x][act]:
                if float(p) <= 0.0:
                    continue
                hits = achieved(detectors, mask, x, act, int(x2), {"prob": p})
                s2 = grow.state(grow.x_row(int(x2)), mask | hits)
                outs.append((float(p), s2, float(reward), bool(term), hits))
                _check_cap(env, len(grow.states), max_states, horizon)
                if not term and s2 not in queued and depth + 1 < horizon:
                    queued.add(s2)
                    frontier.append((s2, depth + 1))
            rows[s].append(outs)
    for s, row in rows.items():
        grow.rows[s] = [(o[0][1], o[0][2], False, o[0][3], False, o[0][4]) for o in row]
    tables = _freeze(grow, tuple(names), tuple(actions), horizon, time_limit(env),
                     np.zeros(horizon + 1))  # fmt: skip
    return replace(tables, outcomes=_outcome_arrays(rows, tables.next_state.shape))


def _outcome_arrays(
    rows: dict[int, list[list[tuple[float, int, float, bool, int]]]], shape: tuple[int, ...]
) -> Outcomes:
    """The padded (S, A, K) arrays of the outcome lists of every explored state."""
    width = max(len(outs) for row in rows.values() for outs in row)
    full = (*shape, width)
    out = Outcomes(
        probability=np.zeros(full),
        next_state=np.full(full, UNEXPLORED, dtype=np.int64),
        reward=np.zeros(full),
        terminated=np.zeros(full, dtype=np.bool_),
        hits=np.zeros(full, dtype=np.int64),
    )
    for s, row in rows.items():
        for j, outs in enumerate(row):
            for k, (p, s2, reward, term, hits) in enumerate(outs):
                out.probability[s, j, k], out.next_state[s, j, k] = p, s2
                out.reward[s, j, k], out.terminated[s, j, k], out.hits[s, j, k] = reward, term, hits
    return out


def _check_cap(env: Env, n_states: int, max_states: int, horizon: int) -> None:
    """Refuse more than ``max_states`` states.

    Raises:
        ParameterError: ``n_states`` > ``max_states``.
    """
    if n_states > max_states:
        raise ParameterError(
            f"cannot tabulate {_env_name(env)}: more than max_states={max_states} "
            f"states (x, mask) within {horizon} steps of the reset; raise max_states "
            "or use the adapter"
        )


Sample = tuple[int, float, bool, bool, bool, dict[str, Any]]
"""One env step from an x: (x row of x', reward, timed, terminated, truncated, info)."""


@dataclass
class _Explorer:
    """Steps each (x, action) once and caches it.

    The path to an x is set by the breadth-first search only (:meth:`transition`), so it is a
    shortest one, and a replay ends at x's earliest step. After a step the env stands at x';
    while x' has actions not yet stepped, :meth:`transition` steps them from there (a walk),
    which saves a replay each.
    """

    replay: _Replayer
    actions: Sequence[int]
    horizon: int
    step_reward: FloatArray
    timed_rewards: bool
    grow: _Growing = field(default_factory=_Growing)
    cache: dict[tuple[int, int], Sample] = field(default_factory=dict)
    checks: int = 0

    def transition(self, xr: int, j: int) -> Sample:
        """The step of column j from x row ``xr`` (whose path is known), sampled if new.

        Raises:
            ParameterError: a replay fails, or a timed reward is not Minigrid's.
        """
        out = self.cache.get((xr, j))
        if out is None:
            out = self.cache[xr, j] = self._sample(xr, j)
        x2r, _, _, term, trunc, _ = out
        path = self.grow.x_path
        if not (term or trunc) and x2r not in path:
            path[x2r] = (*path[xr], self.actions[j])
        self._walk()
        return out

    def _walk(self) -> None:
        """Step from where the env stands while it has actions not yet stepped.

        Only steps that end before the horizon: no time limit cuts them (the transitions are
        the same at every step, time limits and Minigrid's reward aside). Where every action
        was stepped, the walk goes on by one already tabulated (:meth:`_check_again`): each new
        sample earns one such check, so checking at most doubles the steps.
        """
        while self.replay.at is not None:
            x, t = self.replay.at
            xr = self.grow.x_index[x]
            if t + 1 >= self.horizon:
                return
            j = next((j for j in range(len(self.actions)) if (xr, j) not in self.cache), None)
            if j is None:
                if self.checks <= 0:
                    return
                self.checks -= 1
                self._check_again(xr, self.checks % len(self.actions))
                continue
            self.cache[xr, j] = self._record(self.replay.step(self.actions[j]))
            self.checks += 1

    def _check_again(self, xr: int, j: int) -> None:
        """Step column j, already tabulated, again from here (another history) and compare.

        A sampled check that the env is deterministic and x Markov: the same x must have the
        same transitions however it was reached (a timed reward depends on the step).

        Raises:
            ParameterError: the step differs from the tabulated one.
        """
        x2r, reward, timed, term, trunc, _ = self._record(self.replay.step(self.actions[j]))
        x2r0, reward0, timed0, term0, trunc0, _ = self.cache[xr, j]
        if (x2r, timed, term, trunc) != (x2r0, timed0, term0, trunc0) or (
            not timed and reward != reward0
        ):
            obs = self.grow.observations
            raise ParameterError(
                f"cannot tabulate {_env_name(self.replay.env)}: its transitions are not a "
                f"function of the tabular state (action {self.actions[j]} from {obs[xr]!r} gave "
                f"{obs[x2r]!r}, reward {reward!r}, here, and {obs[x2r0]!r}, reward {reward0!r}, "
                "before): the env is random, or state_key leaves out what they depend on"
            )

    def _sample(self, xr: int, j: int) -> Sample:
        """Step column j from x row ``xr`` in the env (replaying its path unless it is there)."""
        x = self.grow.observations[xr]
        return self._record(self.replay.step_from(x, self.grow.x_path[xr], self.actions[j]))

    def _record(self, step: Step) -> Sample:
        """The sample of an env step (x', reward, terminated, truncated, info, step number).

        Raises:
            ParameterError: a timed reward that is not Minigrid's at that step number.
        """
        x2, reward, term, trunc, info, t = step
        timed = self.timed_rewards and term and reward != 0.0
        if timed and reward != self.step_reward[t]:
            raise ParameterError(
                f"cannot tabulate {_env_name(self.replay.env)}: its goal reward {reward!r} is "
                "not Minigrid's 1 - 0.9 t / max_steps (a reward wrapper?); use the adapter"
            )
        return self.grow.x_row(x2), reward, timed, term, trunc, info


def _freeze(
    grow: _Growing,
    subgoals: tuple[str, ...],
    actions: tuple[int, ...],
    horizon: int,
    limit: int | None,
    step_reward: FloatArray,
) -> EnvTables:
    """The arrays of grown tables (states never left get :data:`UNEXPLORED` rows)."""
    n_states, n_actions = len(grow.states), len(actions)
    next_state = np.full((n_states, n_actions), UNEXPLORED, dtype=np.int64)
    reward = np.zeros((n_states, n_actions))
    timed = np.zeros((n_states, n_actions), dtype=np.bool_)
    terminated = np.zeros((n_states, n_actions), dtype=np.bool_)
    truncated = np.zeros((n_states, n_actions), dtype=np.bool_)
    hits = np.zeros((n_states, n_actions), dtype=np.int64)
    for s, row in grow.rows.items():
        for j, (s2, r, tm, term, trunc, h) in enumerate(row):
            next_state[s, j], reward[s, j], timed[s, j] = s2, r, tm
            terminated[s, j], truncated[s, j], hits[s, j] = term, trunc, h
    return EnvTables(
        subgoals=subgoals,
        actions=actions,
        observations=list(grow.observations),
        states=list(grow.states),
        x_row=np.array([grow.x_index[x] for x, _ in grow.states], dtype=np.int64),
        mask=np.array([m for _, m in grow.states], dtype=np.int64),
        next_state=next_state,
        reward=reward,
        timed=timed,
        terminated=terminated,
        truncated=truncated,
        hits=hits,
        start=0,
        horizon=horizon,
        time_limit=limit,
        step_reward=step_reward,
    )


def shortest_length(tables: EnvTables) -> int | None:
    """The fewest steps from the reset to a terminating transition, within the horizon.

    :func:`subgoal_rl.gym.adapter.shortest_episode` on the tables: breadth first over the
    states, through transitions that do not end the episode (on a stochastic table, through
    every outcome of positive probability: the shortest episode the table allows).

    Args:
        tables: the tables.

    Returns:
        The length of a shortest terminating episode, or None if none ends within the horizon.
    """
    frontier: deque[tuple[int, int]] = deque([(tables.start, 0)])
    seen = {tables.start}
    while frontier:
        s, depth = frontier.popleft()
        if depth >= tables.horizon:
            continue
        steps = successors(tables, s)
        if any(term for _, term, _ in steps):
            return depth + 1
        for s2, _, trunc in steps:
            if not trunc and s2 not in seen:
                seen.add(s2)
                frontier.append((s2, depth + 1))
    return None


def successors(tables: EnvTables, s: int) -> list[tuple[int, bool, bool]]:
    """The transitions of positive probability from state s: (next state, terminated,
    truncated), by action column (and, on a stochastic table, outcome)."""
    out = tables.outcomes
    if out is None:
        return list(
            zip(
                tables.next_state[s].tolist(),
                tables.terminated[s].tolist(),
                tables.truncated[s].tolist(),
                strict=True,
            )
        )
    drawn = out.probability[s] > 0.0
    pairs = zip(out.next_state[s][drawn].tolist(), out.terminated[s][drawn].tolist(), strict=True)
    return [(s2, term, False) for s2, term in pairs]
