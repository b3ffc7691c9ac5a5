"""The refuted claims of ``spec/extensions.md``, reproduced with the package itself.

As in ``test_refuted.py``: a solver found each counterexample on the encodings of
``proofs_tests/smt/fp.py``; these tests show the same behaviour in ``subgoal_rl``'s own
functions, with the exact floats.
"""

from __future__ import annotations

from subgoal_rl import equations as eq


def test_p60_the_update_is_not_monotone_in_q() -> None:
    """P-60 refuted, Eqs. (3)(4): the binary64 update is not non-decreasing in Q(s, a).

    At the paper's alpha = 0.05 on the terminal step into the goal (target 1, as for Q and
    Q_F), q < q' three ulps apart in [0, 1] give upd(q) one ulp above upd(q'): fl(1 - q) drops
    more than the (1 - alpha) (q' - q) that the exact combination gains. So P-58 (Q <= Q_F)
    cannot be proven by induction from a monotone update; it stays sampled (checked).
    """
    q = float.fromhex("0x1.280000000001fp-7")
    q_prime = float.fromhex("0x1.2800000000022p-7")
    new = eq.q_learning_update(q, 1.0, None, 0.05, 0.9)
    new_prime = eq.q_learning_update(q_prime, 1.0, None, 0.05, 0.9)
    assert q < q_prime
    assert new == float.fromhex("0x1.dfe666666666fp-5")
    assert new_prime == float.fromhex("0x1.dfe666666666ep-5")
    assert new > new_prime

