"""Stochastic transitions (extension E-2): the FrozenLake-style slip of an intended action.

With slip probability p the agent executes its intended action a with probability 1 - p, and
each of the two perpendicular actions with probability p / 2: ``(a + 1) % 4`` (clockwise: north
-> east -> south -> west) and ``(a + 3) % 4`` (counter-clockwise). It never executes the
opposite action ``(a + 2) % 4``. The executed action then follows the deterministic tables of
:class:`~subgoal_rl.worlds.dynamics.Dynamics` (actions 0 north, 1 east, 2 south, 3 west).

Normative sampling rule, to be reproduced bit for bit by every port: one uniform double u in
[0, 1) per step, and the two thresholds computed in IEEE-754 binary64 exactly as

    t1 = 1.0 - p            t2 = 1.0 - 0.5 * p

u < t1: the intended action; else u < t2: ``(a + 1) % 4``; else ``(a + 3) % 4``. With p == 0.0
both thresholds are 1.0 and u < 1.0 always, so p == 0 executes the intended action for every u
with no special case.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from subgoal_rl import validate
from subgoal_rl.errors import ArrayError, ParameterError
from subgoal_rl.worlds.dynamics import Dynamics

N_ACTIONS = 4
"""The slip is defined for the four grid actions (north, east, south, west) only."""

OFFSETS: tuple[int, int, int] = (0, 1, 3)
"""The executed actions of intended action a are ``(a + k) % 4`` for k in OFFSETS, in order:
the intended one, the clockwise perpendicular, the counter-clockwise perpendicular."""


def slip_probability(value: object, name: str = "p") -> float:
    """The slip probability p: a finite real number with 0 <= p < 1 (bool refused).

    Ints and numpy scalars are accepted as the other parameters of ``validate`` are.

    Args:
        value: the slip probability to check.
        name: the name the error message gives it (``slip`` in a trial's configuration).

    Returns:
        ``float(value)``.

    Raises:
        ParameterError: not a real number (a bool, a string, ...), NaN, an infinity, or
            outside [0.0, 1.0).
    """
    return validate.in_interval(name, value, 0.0, 1.0, low_open=False, high_open=True)


def thresholds(p: float) -> tuple[float, float]:
    """The two thresholds of the sampling rule: (1.0 - p, 1.0 - 0.5 * p) in binary64.

    Args:
        p: the slip probability, 0 <= p < 1 (not checked).

    Returns:
        (t1, t2): u < t1 executes the intended action, t1 <= u < t2 the clockwise one.
    """
    return 1.0 - p, 1.0 - 0.5 * p


def _check_action(action: object) -> int:
    """Return the intended action as an int in 0..3, or raise ParameterError."""
    if isinstance(action, bool) or not isinstance(action, int | np.integer):
        raise ParameterError(f"action must be an integer in 0..3, got {validate.shown(action)}")
    if not 0 <= action < N_ACTIONS:
        raise ParameterError(f"action must be an integer in 0..3, got {int(action)}")
    return int(action)


def slipped_action(action: int, p: float, u: float, *, check: bool = True) -> int:
    """The action actually executed for an intended action under slip probability p, Eq. (E-2.1).

    a if u < 1.0 - p; else (a + 1) % 4 if u < 1.0 - 0.5 * p; else (a + 3) % 4. The
    thresholds are computed in binary64 exactly in that form (:func:`thresholds`). p == 0
    returns ``action`` for every u in [0, 1), since then both thresholds are 1.0.

    Args:
        action: the intended action, 0 north, 1 east, 2 south, 3 west.
        p: the slip probability, 0 <= p < 1.
        u: one uniform draw in [0, 1).
        check: validate the arguments (default True).

    Returns:
        The executed action, never the opposite ``(action + 2) % 4``.

    Raises:
        ParameterError: an action outside 0..3, p outside [0, 1), or u outside [0, 1).
    """
    if check:
        action = _check_action(action)
        p = slip_probability(p)
        u = validate.in_interval("u", u, 0.0, 1.0, low_open=False, high_open=True)
    t1, t2 = thresholds(p)
    if u < t1:
        return action
    if u < t2:
        return (action + 1) % N_ACTIONS
    return (action + 3) % N_ACTIONS


def slipped_actions(
    actions: npt.NDArray[np.int64], p: float, u: npt.NDArray[np.float64]
) -> npt.NDArray[np.int64]:
    """:func:`slipped_action` elementwise, for many episodes at once (same thresholds).

    Args:
        actions: intended actions in 0..3, any shape.
        p: the slip probability, 0 <= p < 1.
        u: uniform draws in [0, 1), the shape of ``actions``.

    Returns:
        The executed actions, int64, the shape of ``actions``.

    Raises:
        ParameterError: p outside [0, 1).
        ArrayError: ``actions`` and ``u`` differ in shape, an action outside 0..3, or a draw
            outside [0, 1) (NaN included).
    """
    p = slip_probability(p)
    a = np.asarray(actions, dtype=np.int64)
    draws = np.asarray(u, dtype=np.float64)
    if a.shape != draws.shape:
        raise ArrayError(f"actions has shape {a.shape} but u has shape {draws.shape}")
    if a.size and (a.min() < 0 or a.max() >= N_ACTIONS):
        raise ArrayError(f"actions must lie in 0..3, got {validate.shown(a)}")
    if draws.size and not ((draws >= 0.0) & (draws < 1.0)).all():
        raise ArrayError(f"u must lie in [0.0, 1.0), got {validate.shown(draws)}")
    t1, t2 = thresholds(p)
    offset = np.where(draws < t1, 0, np.where(draws < t2, 1, 3))
    return (a + offset) % N_ACTIONS


@dataclass(frozen=True)
class SlipTables:
    """The three outcomes of every (state, intended action) under slip probability p.

    Outcome j of intended action a executes ``executed[a, j] = (a + OFFSETS[j]) % 4`` with
    probability ``probability[j]``: (1.0 - p, 0.5 * p, 0.5 * p); no outcome is merged with
    another, so with p == 0 the two slip columns have probability 0.0. ``probability`` has
    shape (3,) and broadcasts against the (n_states, 4, 3) tables.

    Attributes:
        p: the slip probability.
        executed: the executed actions, shape (4, 3), int64.
        probability: the outcome probabilities, shape (3,), float64.
        next_state: ``dynamics.next_state[s, executed[a, j]]``, shape (n_states, 4, 3).
        reward: the real reward of that executed transition, shape (n_states, 4, 3).
        terminal: whether it enters the goal (no bootstrap), shape (n_states, 4, 3).
        picked: the key id it picks up (0: none), shape (n_states, 4, 3).
        start: the start state.
        name: the world's name (for messages).
    """

    p: float
    executed: npt.NDArray[np.int64]
    probability: npt.NDArray[np.float64]
    next_state: npt.NDArray[np.int64]
    reward: npt.NDArray[np.float64]
    terminal: npt.NDArray[np.bool_]
    picked: npt.NDArray[np.int64]
    start: int
    name: str

    @property
    def n_states(self) -> int:
        """The number of states."""
        return int(self.next_state.shape[0])

    def expected_reward(self) -> npt.NDArray[np.float64]:
        """The expected real reward of each (state, intended action), shape (n_states, 4).

        r(s, a) = sum_j probability[j] * reward[s, a, j], summed in ascending j.
        """
        prob, r = self.probability, self.reward
        total = prob[0] * r[:, :, 0] + prob[1] * r[:, :, 1] + prob[2] * r[:, :, 2]
        return np.asarray(total, dtype=np.float64)


def outcome_distribution(dynamics: Dynamics, p: float) -> SlipTables:
    """Tabulate the three executed actions of every (s, a) and their probabilities.

    P(executed = a) = 1 - p, P(executed = (a + 1) % 4) = p / 2, P(executed = (a + 3) % 4) = p / 2,
    computed as ``(1.0 - p, 0.5 * p, 0.5 * p)``.

    Args:
        dynamics: the deterministic tables of a world (4 actions).
        p: the slip probability, 0 <= p < 1.

    Returns:
        The slip tables.

    Raises:
        ParameterError: p outside [0, 1), not a real number or a bool.
        ArrayError: the dynamics do not have exactly 4 actions.
    """
    p = slip_probability(p)
    if dynamics.n_actions != N_ACTIONS:
        raise ArrayError(
            f"the slip needs 4 actions (north, east, south, west), got {dynamics.n_actions}"
        )
    base = np.arange(N_ACTIONS, dtype=np.int64)[:, None]
    executed = (base + np.array(OFFSETS, dtype=np.int64)[None, :]) % N_ACTIONS
    probability = np.array([1.0 - p, 0.5 * p, 0.5 * p], dtype=np.float64)
    return SlipTables(
        p=p,
        executed=executed,
        probability=probability,
        next_state=dynamics.next_state[:, executed],
        reward=dynamics.reward[:, executed],
        terminal=dynamics.terminal[:, executed],
        picked=dynamics.picked[:, executed],
        start=dynamics.start,
        name=dynamics.grid.name,
    )
