"""Equations (3)-(16) of Murata's controlled use of subgoals, as pure functions of one state.

Every function takes the action values of ONE state: ``q`` of shape (A,) for the real-reward
table Q(s, .), ``q_sub`` of shape (n, A) for the n subgoal tables Q_i(s, .), and the coefficient
vectors ``c`` and ``d`` of shape (n,). Inputs are never modified.

Normative arithmetic (``spec/numerics.md``): IEEE-754 binary64; weighted sums run in ascending
subgoal index as ``v = q[a]; v += (c[i] * d[i]) * q_sub[i, a]``; argmax ties resolve to the
lowest index; coefficients below the smallest normal double flush to 0.0.

Each public function validates its arguments and raises :class:`~subgoal_rl.errors.ArrayError`
or :class:`~subgoal_rl.errors.ParameterError`; ``check=False`` skips the checks for callers
(the learner) that validated once up front.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from subgoal_rl import validate
from subgoal_rl.errors import ArrayError, ParameterError
from subgoal_rl.validate import FloatArray

SMALLEST_NORMAL = 2.2250738585072014e-308
"""The smallest positive normal binary64 number; coefficients below it flush to 0.0."""


def flush_to_zero(x: float) -> float:
    """Flush a coefficient below the smallest normal double to 0.0 (spec rule N-4).

    Args:
        x: a non-negative coefficient value.

    Returns:
        0.0 if ``x < 2.2250738585072014e-308``, else ``x``.

    Raises:
        ParameterError: ``x`` not one real number (None, a string, a list, an array, a bool).
    """
    if type(x) is not float and (
        isinstance(x, bool) or not isinstance(x, int | float | np.integer | np.floating)
    ):
        raise ParameterError(f"flush_to_zero: x must be one real number (a float), got {_kind(x)}")
    return 0.0 if x < SMALLEST_NORMAL else x


def _kind(value: object) -> str:
    """What a value that is not a number is, for a message: its type, an array's shape."""
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape}"
    return type(value).__name__


def q_learning_update(
    q_sa: float,
    reward: float,
    q_next: FloatArray | None,
    alpha: float,
    gamma: float,
    *,
    check: bool = True,
) -> float:
    """One-step Q-learning of one action value, Eq. (3) (and Eq. (4) with a virtual reward).

    Q(s,a) := Q(s,a) + alpha * (r + gamma * max_b Q(s',b) - Q(s,a)), computed as
    ``target = r + gamma * max(q_next)`` then ``q_sa + alpha * (target - q_sa)``.

    Args:
        q_sa: the current value Q(s_t, a_t).
        reward: the real reward r_{t+1} (Eq. 3) or the virtual reward of subgoal i (Eq. 4).
        q_next: the action values Q(s_{t+1}, .), or None for a terminal transition
            (no bootstrap: the target is the reward alone).
        alpha: learning rate, 0 < alpha <= 1.
        gamma: discount factor, 0 <= gamma < 1.
        check: validate the arguments (default True).

    Returns:
        The updated value Q(s_t, a_t).

    Raises:
        ParameterError: a parameter outside its domain or a non-finite value.
        ArrayError: ``q_next`` is not a finite 1-d array.
    """
    if check:
        q_sa = validate.real("q_sa", q_sa)
        reward = validate.real("reward", reward)
        alpha = validate.alpha(alpha)
        gamma = validate.gamma(gamma)
        if q_next is not None:
            q_next = validate.values("q_next", q_next, 1)
    target = reward if q_next is None else reward + gamma * float(q_next.max())
    return q_sa + alpha * (target - q_sa)


def _weighted_sum(
    q: FloatArray, q_sub: FloatArray, c: FloatArray, d: FloatArray, indices: Iterable[int]
) -> FloatArray:
    """v = q + sum over ``indices`` (ascending) of (c_i * d_i) * q_sub[i]: the sum of (5)(6)."""
    v = q.copy()
    for i in indices:
        v += (c[i] * d[i]) * q_sub[i]
    return v


def composite_q(
    q: FloatArray, q_sub: FloatArray, c: FloatArray, d: FloatArray, *, check: bool = True
) -> FloatArray:
    """The composite action values used for action selection, Eq. (5).

    Q_A(s,a) = Q(s,a) + sum_{i=1..n} c_i d_i Q_i(s,a), summed in ascending i.

    Args:
        q: Q(s, .), shape (A,).
        q_sub: Q_i(s, .) for every subgoal, shape (n, A); n may be 0.
        c: redundancy coefficients c_i, shape (n,), finite and >= 0.
        d: harm coefficients d_i, shape (n,), finite and >= 0.
        check: validate the arguments (default True).

    Returns:
        Q_A(s, .), a new array of shape (A,).

    Raises:
        ArrayError: mismatched shapes or non-finite action values.
        ParameterError: a negative or non-finite coefficient.
    """
    if check:
        q, q_sub, c, d = validate.rows(q, q_sub, c, d)
    return _weighted_sum(q, q_sub, c, d, range(q_sub.shape[0]))


def q_tilde(
    q: FloatArray,
    q_sub: FloatArray,
    c: FloatArray,
    d: FloatArray,
    downstream: Iterable[int],
    *,
    check: bool = True,
) -> FloatArray:
    """The action values towards the downstream subgoals of I_i and the goal, Eq. (6).

    Q~_i(s,a) = Q(s,a) + sum_{j in R_i} c_j d_j Q_j(s,a), summed in ascending j.

    Args:
        q: Q(s, .), shape (A,).
        q_sub: Q_j(s, .) for every subgoal, shape (n, A).
        c: coefficients c_j, shape (n,).
        d: coefficients d_j, shape (n,).
        downstream: R_i, the indices of the subgoals downstream of I_i (any order;
            summed ascending). Q_i itself is not in R_i.
        check: validate the arguments (default True).

    Returns:
        Q~_i(s, .), a new array of shape (A,).

    Raises:
        ArrayError: mismatched shapes, non-finite values, or an index outside 0..n-1.
        ParameterError: a negative or non-finite coefficient.
    """
    if check:
        q, q_sub, c, d = validate.rows(q, q_sub, c, d)
        downstream = _index_list(downstream, q_sub.shape[0])
    indices = sorted(downstream)
    if check:
        bad = [j for j in indices if not 0 <= j < q_sub.shape[0]]
        if bad or len(set(indices)) != len(indices):
            raise ArrayError(
                f"downstream must hold distinct indices in 0..{q_sub.shape[0] - 1}, got {indices}"
            )
    return _weighted_sum(q, q_sub, c, d, indices)


def _index_list(downstream: object, n: int) -> list[int]:
    """R_i as a list of ints (numpy integers accepted), refusing other types.

    Raises:
        ArrayError: not an iterable of integers (a bool, a float, None ...).
    """
    items = (
        list(downstream)
        if isinstance(downstream, Iterable) and not isinstance(downstream, str | bytes)
        else None
    )
    if items is None or not all(
        isinstance(j, int | np.integer) and not isinstance(j, bool | np.bool_) for j in items
    ):
        raise ArrayError(
            f"downstream must hold distinct indices in 0..{n - 1}, got "
            f"{validate.shown(downstream if items is None else items)}"
        )
    return [int(j) for j in items]


def _greedy(values: FloatArray, name: str, check: bool) -> int:
    if check:
        values = validate.values(name, values, 1)
    return int(np.argmax(values))


def downstream_greedy_action(q_tilde_i: FloatArray, *, check: bool = True) -> int:
    """The optimal action towards the downstream subgoals and the goal, Eq. (7).

    a~*_i(s) = argmax_a Q~_i(s,a), ties to the lowest index.

    Args:
        q_tilde_i: Q~_i(s, .), shape (A,).
        check: validate the argument (default True).

    Returns:
        The lowest action index that maximises ``q_tilde_i``.

    Raises:
        ArrayError: not a finite, non-empty 1-d array.
    """
    return _greedy(q_tilde_i, "q_tilde_i", check)


def subgoal_greedy_action(q_i: FloatArray, *, check: bool = True) -> int:
    """The optimal action towards subgoal I_i, Eq. (8).

    a*_i(s) = argmax_a Q_i(s,a), ties to the lowest index.

    Args:
        q_i: Q_i(s, .), shape (A,).
        check: validate the argument (default True).

    Returns:
        The lowest action index that maximises ``q_i``.

    Raises:
        ArrayError: not a finite, non-empty 1-d array.
    """
    return _greedy(q_i, "q_i", check)


def _check_pair(q_i: object, q_tilde_i: object) -> tuple[FloatArray, FloatArray]:
    qi = validate.values("q_i", q_i, 1)
    qt = validate.values("q_tilde_i", q_tilde_i, 1)
    validate.same_length("q_i", qi, "q_tilde_i", qt)
    return qi, qt


def preconditions_hold(q_i: FloatArray, q_tilde_i: FloatArray, *, check: bool = True) -> bool:
    """The preconditions for judging redundancy or harm, Eq. (9).

    exists a: Q_i(s,a) > 0, and exists a: Q~_i(s,a) > 0.

    Args:
        q_i: Q_i(s, .), shape (A,).
        q_tilde_i: Q~_i(s, .), shape (A,).
        check: validate the arguments (default True).

    Returns:
        True if both vectors have a strictly positive entry.

    Raises:
        ArrayError: mismatched shapes or non-finite values.
    """
    if check:
        q_i, q_tilde_i = _check_pair(q_i, q_tilde_i)
    return bool(q_i.max() > 0.0) and bool(q_tilde_i.max() > 0.0)


def conflict_actions(
    q_i: FloatArray, q_tilde_i: FloatArray, *, check: bool = True
) -> tuple[int, ...]:
    """The actions that subgoal I_i prefers to a~*_i, the set A_i(s) of Eq. (15).

    A_i(s) = { a : Q_i(s,a) > Q_i(s, a~*_i(s)) }, in ascending order.

    Args:
        q_i: Q_i(s, .), shape (A,).
        q_tilde_i: Q~_i(s, .), shape (A,).
        check: validate the arguments (default True).

    Returns:
        The ascending tuple of actions in A_i(s); empty iff a~*_i maximises Q_i.

    Raises:
        ArrayError: mismatched shapes or non-finite values.
    """
    if check:
        q_i, q_tilde_i = _check_pair(q_i, q_tilde_i)
    star = q_i[int(np.argmax(q_tilde_i))]
    return tuple(int(a) for a in np.flatnonzero(q_i > star))


def is_redundant(q_i: FloatArray, q_tilde_i: FloatArray, *, check: bool = True) -> bool:
    """Whether subgoal I_i is redundant in s, Eq. (10) under the preconditions (9).

    Redundant iff (9) holds and A_i(s) is empty, i.e. a~*_i(s) maximises Q_i(s, .)
    (interpretation I-3: equal to a*_i = a~*_i when argmax Q_i is unique).

    Args:
        q_i: Q_i(s, .), shape (A,).
        q_tilde_i: Q~_i(s, .), shape (A,).
        check: validate the arguments (default True).

    Returns:
        True iff the preconditions hold and no action beats a~*_i on Q_i.

    Raises:
        ArrayError: mismatched shapes or non-finite values.
    """
    if check:
        q_i, q_tilde_i = _check_pair(q_i, q_tilde_i)
    return preconditions_hold(q_i, q_tilde_i, check=False) and not conflict_actions(
        q_i, q_tilde_i, check=False
    )


def is_harmful(q_i: FloatArray, q_tilde_i: FloatArray, *, check: bool = True) -> bool:
    """Whether subgoal I_i is harmful in s, Eq. (12) under the preconditions (9).

    Harmful iff (9) holds and A_i(s) is non-empty, i.e. some action beats a~*_i(s) on Q_i
    (interpretation I-3: equal to a*_i != a~*_i when argmax Q_i is unique).

    Args:
        q_i: Q_i(s, .), shape (A,).
        q_tilde_i: Q~_i(s, .), shape (A,).
        check: validate the arguments (default True).

    Returns:
        True iff the preconditions hold and A_i(s) is non-empty.

    Raises:
        ArrayError: mismatched shapes or non-finite values.
    """
    if check:
        q_i, q_tilde_i = _check_pair(q_i, q_tilde_i)
    return preconditions_hold(q_i, q_tilde_i, check=False) and bool(
        conflict_actions(q_i, q_tilde_i, check=False)
    )


def reduce_c(c_i: float, beta: float, *, check: bool = True) -> float:
    """Shrink the coefficient of a redundant subgoal, Eq. (11).

    c_i := beta * c_i, flushed to 0.0 below the smallest normal double.

    Args:
        c_i: the current coefficient, finite and >= 0.
        beta: the reduction factor, 0 < beta < 1.
        check: validate the arguments (default True).

    Returns:
        The reduced coefficient.

    Raises:
        ParameterError: an argument outside its domain.
    """
    if check:
        c_i = validate.coefficient("c_i", c_i)
        beta = validate.beta(beta)
    return flush_to_zero(beta * c_i)


def d_circ(q_i: FloatArray, q_tilde_i: FloatArray, c_i: float, *, check: bool = True) -> float:
    """The largest d_i that removes the conflict of a harmful subgoal, Eq. (15).

    d°_i = (1/c_i) min_{a in A_i(s)} (Q~_i(a~*) - Q~_i(a)) / (Q_i(a) - Q_i(a~*)),
    computed as m / c_i with the minimum m taken in ascending action order (strict <).
    It is the supremum of the d' with a~*_i maximising Q~_i + c_i d' Q_i: the argmax
    condition Eq. (13), which holds when inequality Eq. (14) holds for every action.

    Args:
        q_i: Q_i(s, .), shape (A,).
        q_tilde_i: Q~_i(s, .), shape (A,).
        c_i: the coefficient c_i, finite and >= 0.
        check: validate the arguments (default True).

    Returns:
        d°_i >= 0; +inf when A_i(s) is empty, when c_i == 0, or when the quotient overflows.

    Raises:
        ArrayError: mismatched shapes or non-finite values.
        ParameterError: c_i negative or non-finite.
    """
    if check:
        q_i, q_tilde_i = _check_pair(q_i, q_tilde_i)
        c_i = validate.coefficient("c_i", c_i)
    star = int(np.argmax(q_tilde_i))
    qi = q_i.tolist()
    qt = q_tilde_i.tolist()
    m = math.inf
    for a in conflict_actions(q_i, q_tilde_i, check=False):
        num = qt[star] - qt[a]
        den = qi[a] - qi[star]
        if math.isinf(num) or math.isinf(den):
            # A difference of two finite values overflowed (|values| near 1.8e308): halve the
            # operands first, which is exact for such values and keeps the ratio (no inf/inf NaN).
            num = 0.5 * qt[star] - 0.5 * qt[a]
            den = 0.5 * qi[a] - 0.5 * qi[star]
        # den is 0 only when the Q~_i difference overflowed and halving rounded two subnormal
        # Q_i values together: the exact ratio then exceeds the largest double, and r_a is
        # +inf, as binary64's num / 0 gives for num > 0 (Python's / would raise).
        ratio = num / den if den != 0.0 else math.inf
        if ratio < m:
            m = ratio
    if c_i == 0.0 or math.isinf(m):
        return math.inf
    return m / c_i


def update_d(d_i: float, d_circ_i: float, delta_i: float, *, check: bool = True) -> float:
    """Move the coefficient of a harmful subgoal towards d°_i, Eq. (16).

    When d_i > d°_i: x = (1 - delta_i) * d_i + delta_i * d°_i, clamped to [d°_i, d_i] (the
    rounding of x can leave that interval, spec rule N-9), then flushed to 0.0 below the
    smallest normal double; otherwise d_i is unchanged.

    Args:
        d_i: the current coefficient, finite and >= 0.
        d_circ_i: d°_i from Eq. (15), >= 0, possibly +inf.
        delta_i: the rate, 0 < delta_i <= 1.
        check: validate the arguments (default True).

    Returns:
        The updated coefficient.

    Raises:
        ParameterError: an argument outside its domain.
    """
    if check:
        d_i = validate.coefficient("d_i", d_i)
        d_circ_i = validate.d_circ(d_circ_i)
        delta_i = validate.delta(delta_i, "delta_i")
    if d_i > d_circ_i:
        new = (1.0 - delta_i) * d_i + delta_i * d_circ_i
        return flush_to_zero(d_i if new > d_i else (d_circ_i if new < d_circ_i else new))
    return d_i
