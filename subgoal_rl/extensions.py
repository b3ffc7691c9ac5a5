"""Extension E-1: the control's judgement under any reward scale (``spec/extensions.md``).

The paper judges subgoal I_i at s against Q~_i = Q + sum_{j in R_i} c_j d_j Q_j, where Q is
learnt from the real reward. Under the paper's rewards (+1 at the goal, -1 for a bump, 0
otherwise) and zero initial tables, Q~_i > 0 says that the goal's reward has reached s, and
Q's differences are on the scale of the Q_i (virtual reward 1). Under a step cost neither
holds: Q is negative wherever it was updated, so the precondition (9) fails almost everywhere,
and its differences are on the scale of the costs, so d° of (15) is large.

E-1 learns Q_F like a Q_i, with the virtual reward r_F = 1 on the transition that reaches the
final goal F (E-1.1), and judges against Q~^F_i = Q_F + sum_{j in R_i} c_j d_j Q_j (E-1.2): the
precondition (9), the verdicts (10) and (12) and d° of (15) all take Q~^F_i in place of Q~_i.
Actions are still drawn from Q_A of (5) with the real Q. The two rejected candidates are here
as well, so that they can be run beside it: (9) on Q~^F_i with the verdicts on Q~_i (E-1.3), and
(9) relative to the initial value 0 (E-1.4).
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from subgoal_rl import equations as eq
from subgoal_rl import validate
from subgoal_rl.validate import FloatArray


def goal_reward(reached: bool) -> float:
    """The virtual reward of the final goal F, Eq. (E-1.1).

    r_F = 1.0 on the transition that reaches F (in a grid world: enters the goal, which is
    terminal; in the Gymnasium adapter: a terminating transition), else 0.0.

    Args:
        reached: whether the transition reaches F.

    Returns:
        1.0 or 0.0.
    """
    return 1.0 if reached else 0.0


def goal_q_tilde(
    q_f_s: FloatArray,
    q_sub_s: FloatArray,
    c: FloatArray,
    d: FloatArray,
    downstream: Iterable[int],
    *,
    check: bool = True,
) -> FloatArray:
    """The row E-1 judges subgoal I_i against, Eq. (E-1.2): Eq. (6) with Q_F in place of Q.

    Q~^F_i(s, .) = Q_F(s, .) + sum_{j in R_i} c_j d_j Q_j(s, .), summed in ascending j as (6).

    Args:
        q_f_s: Q_F(s, .), shape (A,).
        q_sub_s: Q_j(s, .) for every subgoal, shape (n, A).
        c: coefficients c_j, shape (n,).
        d: coefficients d_j, shape (n,).
        downstream: R_i, the indices of the subgoals downstream of I_i.
        check: validate the arguments (default True).

    Returns:
        Q~^F_i(s, .), a fresh array of shape (A,).

    Raises:
        ArrayError: mismatched shapes or non-finite values.
        ParameterError: a negative or non-finite coefficient, a bad index in R_i.
    """
    return eq.q_tilde(q_f_s, q_sub_s, c, d, downstream, check=check)


def informed_preconditions_hold(
    q_i: FloatArray, q_f_tilde_i: FloatArray, *, check: bool = True
) -> bool:
    """The rejected candidate "E-1-informed", Eq. (E-1.3): (9) tested on Q~^F_i only.

    exists a: Q_i(s,a) > 0, and exists a: Q~^F_i(s,a) > 0; the verdicts then use Q~_i.

    Args:
        q_i: Q_i(s, .), shape (A,).
        q_f_tilde_i: Q~^F_i(s, .) of :func:`goal_q_tilde`, shape (A,).
        check: validate the arguments (default True).

    Returns:
        True if both vectors have a strictly positive entry.

    Raises:
        ArrayError: mismatched shapes or non-finite values.
    """
    return eq.preconditions_hold(q_i, q_f_tilde_i, check=check)


def moved_preconditions_hold(q_i: FloatArray, q_tilde_i: FloatArray, *, check: bool = True) -> bool:
    """The rejected candidate "E-1-moved", Eq. (E-1.4): (9) relative to the initial value 0.

    exists a: Q_i(s,a) > 0, and exists a: Q~_i(s,a) != 0.

    Args:
        q_i: Q_i(s, .), shape (A,).
        q_tilde_i: Q~_i(s, .), shape (A,).
        check: validate the arguments (default True).

    Returns:
        True if Q_i has a positive entry and Q~_i a non-zero one.

    Raises:
        ArrayError: mismatched shapes or non-finite values.
    """
    if check:
        q_i = validate.values("q_i", q_i, 1)
        q_tilde_i = validate.values("q_tilde_i", q_tilde_i, 1)
        validate.same_length("q_i", q_i, "q_tilde_i", q_tilde_i)
    return bool(q_i.max() > 0.0) and bool(np.any(q_tilde_i != 0.0))


def harm_share(redundant: int, harmful: int) -> float | None:
    """The share of a subgoal's judgements that found it harmful, Eq. (E-3.1).

    h_i = H_i / (R_i + H_i), where R_i and H_i count the verdicts redundant (10) and harmful
    (12) of subgoal I_i over a trial's control steps (a failed precondition (9) counts in
    neither); None when I_i was never judged (R_i + H_i = 0). H_i and R_i + H_i are taken to
    binary64 (exact up to 2^53) and divided once.

    Args:
        redundant: R_i, an int >= 0.
        harmful: H_i, an int >= 0.

    Returns:
        fl(H_i / (R_i + H_i)) in [0, 1], or None.

    Raises:
        ParameterError: a count that is not an int >= 0.
    """
    r = validate.count("redundant", redundant)
    h = validate.count("harmful", harmful)
    return None if r + h == 0 else float(h) / float(r + h)
