"""Each refuted claim of the register (``docs/proofs.md``), reproduced with the package itself.

A solver found each counterexample on the encodings of ``proofs_tests/smt/fp.py``; these tests
show the same behaviour in ``subgoal_rl``'s own functions, with the exact floats, so that the
finding does not rest on the encodings. Each docstring names the claim and what the spec says
instead.
"""

from __future__ import annotations

import math

import numpy as np

from subgoal_rl import equations as eq


def _composite_argmax(q_i: list[float], q_tilde_i: list[float], c_i: float, d_i: float) -> int:
    """The lowest argmax of Q~_i + c_i d_i Q_i in binary64 (the arithmetic of (5))."""
    values = eq.composite_q(np.array(q_tilde_i), np.array([q_i]), np.array([c_i]),
                            np.array([d_i]))
    return int(np.argmax(values))


def test_p2_alpha_one_misses_the_target() -> None:
    """P-2 refuted, Eq. (3): alpha = 1 gives fl(q + fl(target - q)), not the target.

    With q = 1e16 and target 1, fl(1 - 1e16) = -1e16 and the result is 0.0.
    """
    assert eq.q_learning_update(1e16, 1.0, np.array([0.0]), 1.0, 0.0) == 0.0


def test_p7_zero_coefficients_turn_minus_zero_into_zero() -> None:
    """P-7 refuted, Eq. (5): c_i = 0 gives Q_A == Q as numbers (P-8), not bit for bit."""
    qa = eq.composite_q(np.array([-0.0]), np.array([[3.0]]), np.zeros(1), np.ones(1))
    assert qa[0] == 0.0
    assert math.copysign(1.0, qa[0]) == 1.0


def test_p10_overflowing_coefficients_make_a_nan() -> None:
    """P-10 refuted, Eq. (5), N-8: finite c_i d_i >= 0 can overflow and meet Q_i(s, a) = 0.

    The spec restates no-NaN for c_i, d_i in [0, 1] (P-11), where the control keeps them.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        qa = eq.composite_q(np.array([1.0]), np.array([[0.0]]), np.array([1e200]),
                            np.array([1e200]))
    assert math.isnan(qa[0])


def test_p25_a_tie_with_c_zero_gives_infinity() -> None:
    """P-25 refuted, Eq. (15): a conflicting action tied on Q~_i gives d° = 0 only for c_i > 0
    (P-26); with c_i = 0, d° = +inf."""
    q_i, q_t = np.array([0.0, 1.0]), np.array([1.0, 1.0])
    assert eq.conflict_actions(q_i, q_t) == (1,)
    assert eq.d_circ(q_i, q_t, 1.0) == 0.0
    assert eq.d_circ(q_i, q_t, 0.0) == math.inf


def test_p30_d_circ_itself_leaves_a_tie() -> None:
    """P-30 refuted, Eqs. (13)(15): with d_i := d°, the conflicting action 0 ties with
    a~*_i = 1 and wins on the lower index; every d' < d° removes the conflict (P-21)."""
    q_i, q_t = [1.0, 0.0], [0.0, 1.0]
    dc = eq.d_circ(np.array(q_i), np.array(q_t), 1.0)
    assert dc == 1.0
    assert _composite_argmax(q_i, q_t, 1.0, dc) == 0
    assert _composite_argmax(q_i, q_t, 1.0, math.nextafter(dc, 0.0)) == 1


def test_p31_half_d_circ_can_leave_the_conflict() -> None:
    """P-31 refuted, Eqs. (13)(15): even d_i := fl(d° / 2) can leave the conflict, through the
    roundings of the binary64 composite: the solver's counterexample, and one with ordinary
    magnitudes found by a random search near a tie of Q~_i."""
    q_t = [1.0, float.fromhex("0x1.0000000000001p+0")]
    for q_i in (["-0x1.0001000000000p+1007", "-0x1.0003000000000p+1007"],
                ["0x1.95b999d19ee40p-5", "0x1.95b999d19ee3ap-5"]):
        rows = [float.fromhex(x) for x in q_i]
        dc = eq.d_circ(np.array(rows), np.array(q_t), 1.0)
        assert 0.0 < dc < math.inf
        assert eq.downstream_greedy_action(np.array(q_t)) == 1
        assert _composite_argmax(rows, q_t, 1.0, 0.5 * dc) == 0


def test_p35_the_unclamped_update_can_raise_d() -> None:
    """P-35 refuted, Eq. (16): spec 0.1.0's unclamped sum rises above d for delta = 0.01 when
    delta d° is subnormal; spec 0.2.0's clamp (N-9) keeps d (P-33)."""
    d = float.fromhex("0x1.724a02000001fp-1021")
    dc = float.fromhex("0x1.724a02000001dp-1021")
    raw = (1.0 - 0.01) * d + 0.01 * dc
    assert 0.0 < 0.01 * dc < 2.2250738585072014e-308
    assert raw == float.fromhex("0x1.724a020000020p-1021") > d
    assert eq.update_d(d, dc, 0.01) == d


def test_p64_update_d_can_leave_d_where_it_is() -> None:
    """P-64 refuted, Eq. (16): with d - d° a few ulps and both products normal, the sum rounds
    back to d for delta = 0.01: no progress (P-65 bounds how close d° must be for that)."""
    d = float.fromhex("0x1.d169dcd924925p+557")
    dc = float.fromhex("0x1.d169dcd9248efp+557")
    assert d > dc and (1.0 - 0.01) * d >= 2.2250738585072014e-308 <= 0.01 * dc
    assert eq.update_d(d, dc, 0.01) == d


def _rises(d_hex: str, dc_hex: str, delta: float) -> None:
    d, dc = float.fromhex(d_hex), float.fromhex(dc_hex)
    raw = (1.0 - delta) * d + delta * dc
    assert (1.0 - delta) * d >= 2.2250738585072014e-308 and delta * dc >= 2.2250738585072014e-308
    assert raw == math.nextafter(d, math.inf)
    assert eq.update_d(d, dc, delta) == d


def test_p38_the_unclamped_update_rises_on_normal_values() -> None:
    """P-38 refuted, Eq. (16): for the I-9 default 0.0025 (fl(1 - delta) + delta > 1) the
    unclamped sum rises above d although both products are normal; the clamp keeps d."""
    _rises("0x1.3da86bf420215p+7", "0x1.3da86bf4201dep+7", 0.0025)
    _rises("0x1.b549a9144d27ep-260", "0x1.b549a9144d27dp-260", 0.0025)


def test_p39_the_unclamped_update_rises_on_normal_values() -> None:
    """P-39 refuted, Eq. (16): the same for the I-9 default 0.00125."""
    _rises("0x1.fefffffffffffp+880", "0x1.fefffffffff68p+880", 0.00125)
