"""Property checks (samples) of Eqs. (3)-(16) (``spec/learning.md`` .. ``spec/coefficients.md``).

Each property test's docstring starts with the equation(s) it checks, "Eq. (N)" or
"Eqs. (N)(M)"; :mod:`proofs_tests.tools.equation_map` builds the equation -> test map of
``docs/equations.md`` from those tags. Exact claims about real numbers are checked in exact
rational arithmetic (``fractions.Fraction`` of the binary64 inputs); claims about the binary64
results are checked bit for bit against the normative arithmetic order.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, example, given
from hypothesis import strategies as st

from subgoal_rl import equations as eq
from subgoal_rl import fast
from subgoal_rl.errors import ArrayError, ParameterError
from subgoal_rl.validate import FloatArray

from .. import strategies as strat
from ..conftest import budget

U = 2.0**-53
"""The unit roundoff of binary64."""
SMALLEST_NORMAL = 2.2250738585072014e-308


def _lowest_argmax(values: list[Fraction] | list[float]) -> int:
    best = 0
    for a in range(1, len(values)):
        if values[a] > values[best]:
            best = a
    return best


def _spec_weighted_sum(
    q: FloatArray, q_sub: FloatArray, c: FloatArray, d: FloatArray, indices: list[int]
) -> list[float]:
    """The normative arithmetic of (5)(6): v = q[a]; v += (c[i] * d[i]) * q_sub[i, a]."""
    out = []
    for a in range(q.shape[0]):
        v = float(q[a])
        for i in sorted(indices):
            v += (float(c[i]) * float(d[i])) * float(q_sub[i, a])
        out.append(v)
    return out


def _exact_min_ratio(q_i: FloatArray, qt: FloatArray) -> Fraction | None:
    """The exact minimum m of (15) for the binary64 inputs, None when A_i(s) is empty."""
    star = _lowest_argmax([float(x) for x in qt])
    qi = [Fraction(float(x)) for x in q_i]
    qtf = [Fraction(float(x)) for x in qt]
    ratios = [(qtf[star] - qtf[a]) / (qi[a] - qi[star]) for a in range(len(qi)) if qi[a] > qi[star]]
    return min(ratios) if ratios else None


def _exact_sup(q_i: FloatArray, qt: FloatArray, c_i: float) -> Fraction | None:
    """The exact d°_i = m / c_i of (15), None for +inf (A_i(s) empty)."""
    m = _exact_min_ratio(q_i, qt)
    return None if m is None else m / Fraction(c_i)


def _combined(q_i: FloatArray, qt: FloatArray, c_i: float, d: Fraction) -> list[Fraction]:
    """Exact Q~_i(s, a) + c_i d Q_i(s, a) for every a: the two sides of (14)."""
    return [
        Fraction(float(t)) + Fraction(c_i) * d * Fraction(float(x))
        for t, x in zip(qt, q_i, strict=True)
    ]


# ---------------------------------------------------------------------------------- (3) (4)


@given(
    st.floats(-1e6, 1e6),
    st.floats(-1.0, 1.0),
    st.one_of(st.none(), strat.action_vectors()),
    strat.alphas,
    strat.gammas,
)
def test_q_learning_update_is_the_closed_form(
    q_sa: float, reward: float, q_next: FloatArray | None, alpha: float, gamma: float
) -> None:
    """Eq. (3): Q := Q + alpha (r + gamma max_b Q(s', b) - Q), target first, bit for bit."""
    target = reward if q_next is None else reward + gamma * max(float(x) for x in q_next)
    assert eq.q_learning_update(q_sa, reward, q_next, alpha, gamma) == q_sa + alpha * (
        target - q_sa
    )


@given(st.floats(-1e6, 1e6), st.floats(-1.0, 1.0), strat.alphas, strat.gammas, strat.gammas)
def test_terminal_transition_does_not_bootstrap(
    q_sa: float, reward: float, alpha: float, gamma: float, other_gamma: float
) -> None:
    """Eq. (3): q_next=None (entering the goal) gives the target r alone, whatever gamma."""
    new = eq.q_learning_update(q_sa, reward, None, alpha, gamma)
    assert new == q_sa + alpha * (reward - q_sa)
    assert new == eq.q_learning_update(q_sa, reward, None, alpha, other_gamma)


def _value_iteration(mdp: strat.Mdp) -> list[list[float]]:
    """Q* of a deterministic MDP by value iteration to a fixed point (independent of the code)."""
    q = np.zeros((mdp.n_states, mdp.n_actions))
    nxt = np.array(mdp.next_state)
    rew = np.array(mdp.reward)
    cont = ~np.array(mdp.terminal)
    for _ in range(10_000):
        new = rew + mdp.gamma * cont * q.max(axis=1)[nxt]
        done = float(np.abs(new - q).max()) <= 1e-15
        q = new
        if done:
            break
    rows: list[list[float]] = q.tolist()
    return rows


@budget(0.5)
@given(st.booleans().flatmap(lambda virtual: strat.mdps(virtual=virtual)))
def test_synchronous_sweeps_converge_to_value_iteration(mdp: strat.Mdp) -> None:
    """Eqs. (3)(4): repeated synchronous sweeps of the update converge to value iteration's Q*.

    One sweep updates every (s, a) from the previous sweep's table; the error contracts by
    k = 1 - alpha (1 - gamma) per sweep, so enough sweeps bring it below 1e-9. Virtual rewards
    in {0, 1} (Eq. (4)) and real rewards in [-1, 1] (Eq. (3)).
    """
    k = 1.0 - mdp.alpha * (1.0 - mdp.gamma)
    bound = 1.0 / (1.0 - mdp.gamma)
    sweeps = 1 + math.ceil(math.log(1e-10 / bound) / math.log(k)) if k > 0.0 else 1
    q = [[0.0] * mdp.n_actions for _ in range(mdp.n_states)]
    for _ in range(sweeps):
        old = [row[:] for row in q]
        for s in range(mdp.n_states):
            for a in range(mdp.n_actions):
                s2 = mdp.next_state[s][a]
                q_next = None if mdp.terminal[s][a] else np.array(old[s2])
                q[s][a] = eq.q_learning_update(
                    old[s][a], mdp.reward[s][a], q_next, mdp.alpha, mdp.gamma, check=False
                )
    star = _value_iteration(mdp)
    for s in range(mdp.n_states):
        for a in range(mdp.n_actions):
            assert abs(q[s][a] - star[s][a]) <= 1e-8


@budget(0.2)
@given(st.integers(1, 8), st.floats(0.3, 1.0), st.floats(0.0, 0.9))
def test_subgoal_values_learn_the_discounted_virtual_return(
    distance: int, alpha: float, gamma: float
) -> None:
    """Eq. (4): with r_i = 1.0 on the achieving transition, Q_i k steps away -> gamma^(k-1).

    A corridor of ``distance`` moves to the subgoal; after it the subgoal is held and no virtual
    reward ever comes again (I-10), so Q_i there stays 0 and the bootstrap of the achieving
    transition (I-2) adds nothing.
    """
    q = [0.0] * (distance + 1)
    for _ in range(200):
        for s in reversed(range(distance)):
            r = 1.0 if s == distance - 1 else 0.0
            q[s] = eq.q_learning_update(q[s], r, np.array([q[s + 1]]), alpha, gamma)
    for s in range(distance):
        assert q[s] == pytest.approx(gamma ** (distance - 1 - s), rel=1e-9, abs=1e-300)
    assert q[distance] == 0.0


# -------------------------------------------------------------------------------------- (5)


@given(strat.rows())
def test_composite_q_follows_the_normative_order(r: strat.Rows) -> None:
    """Eq. (5): Q_A = Q + sum_i (c_i d_i) Q_i in ascending i, bit for bit."""
    got = eq.composite_q(r.q, r.q_sub, r.c, r.d)
    assert got.dtype == np.float64
    assert got.tolist() == _spec_weighted_sum(r.q, r.q_sub, r.c, r.d, list(range(r.n)))


@given(strat.rows(), st.sampled_from(["c", "d", "both"]))
def test_composite_q_with_zero_coefficients_is_q(r: strat.Rows, which: str) -> None:
    """Eq. (5): every c_i = 0 (or every d_i = 0) gives exactly Q; no subgoal gives Q."""
    c = np.zeros(r.n) if which != "d" else r.c
    d = np.zeros(r.n) if which != "c" else r.d
    assert eq.composite_q(r.q, r.q_sub, c, d).tolist() == r.q.tolist()
    assert eq.composite_q(r.q, np.zeros((0, r.q.shape[0])), np.zeros(0), np.zeros(0)).tolist() == (
        r.q.tolist()
    )


@given(strat.dyadic_rows(min_n=1), st.data())
def test_composite_and_q_tilde_are_linear_in_each_coefficient(
    r: strat.Rows, data: st.DataObject
) -> None:
    """Eqs. (5)(6): f(c_i = x + y) - f(c_i = 0) = (f(x) - f(0)) + (f(y) - f(0)), and for d_i.

    On the dyadic grid every operation is exact, so the identity holds with ==.
    """
    i = data.draw(st.integers(0, r.n - 1))
    x = data.draw(strat.dyadic_coefficients)
    y = data.draw(strat.dyadic_coefficients)
    downstream = data.draw(st.sets(st.integers(0, r.n - 1)))
    downstream.add(i)

    def at(which: str, value: float, tilde: bool) -> FloatArray:
        c, d = r.c.copy(), r.d.copy()
        (c if which == "c" else d)[i] = value
        if tilde:
            return eq.q_tilde(r.q, r.q_sub, c, d, downstream)
        return eq.composite_q(r.q, r.q_sub, c, d)

    for which in ("c", "d"):
        for tilde in (False, True):
            base = at(which, 0.0, tilde)
            lhs = at(which, x + y, tilde) - base
            rhs = (at(which, x, tilde) - base) + (at(which, y, tilde) - base)
            assert lhs.tolist() == rhs.tolist()
            other = r.d[i] if which == "c" else r.c[i]
            assert lhs.tolist() == ((x + y) * other * r.q_sub[i]).tolist()


@given(strat.rows())
def test_composite_q_leaves_its_inputs_alone(r: strat.Rows) -> None:
    """Eq. (5): the inputs are not modified and the result is a fresh array."""
    copies = [r.q.copy(), r.q_sub.copy(), r.c.copy(), r.d.copy()]
    got = eq.composite_q(r.q, r.q_sub, r.c, r.d)
    for before, after in zip(copies, [r.q, r.q_sub, r.c, r.d], strict=True):
        assert np.array_equal(before, after)
    assert not np.shares_memory(got, r.q)


# -------------------------------------------------------------------------------------- (6)


@given(strat.rows(min_n=1), st.data())
def test_q_tilde_ignores_q_i_and_subgoals_outside_r_i(r: strat.Rows, data: st.DataObject) -> None:
    """Eq. (6): Q~_i depends on Q and on Q_j, c_j, d_j for j in R_i only (not on Q_i)."""
    i = data.draw(st.integers(0, r.n - 1))
    downstream = data.draw(st.sets(st.integers(0, r.n - 1))) - {i}
    got = eq.q_tilde(r.q, r.q_sub, r.c, r.d, downstream)
    q_sub, c, d = r.q_sub.copy(), r.c.copy(), r.d.copy()
    for j in range(r.n):
        if j not in downstream:
            q_sub[j] = data.draw(strat.action_vectors(r.q.shape[0]))
            c[j] = data.draw(strat.coefficients)
            d[j] = data.draw(strat.coefficients)
    assert eq.q_tilde(r.q, q_sub, c, d, downstream).tolist() == got.tolist()
    assert got.tolist() == _spec_weighted_sum(r.q, r.q_sub, r.c, r.d, sorted(downstream))


@given(strat.rows(), st.data())
def test_q_tilde_is_the_composite_restricted_to_r_i(r: strat.Rows, data: st.DataObject) -> None:
    """Eq. (6): Q~_i equals (5) with c_j = 0 outside R_i; empty R_i gives exactly Q."""
    downstream = data.draw(st.sets(st.integers(0, max(r.n - 1, 0))) if r.n else st.just(set()))
    c = np.array([r.c[j] if j in downstream else 0.0 for j in range(r.n)])
    got = eq.q_tilde(r.q, r.q_sub, r.c, r.d, list(reversed(sorted(downstream))))
    assert got.tolist() == eq.composite_q(r.q, r.q_sub, c, r.d).tolist()
    assert eq.q_tilde(r.q, r.q_sub, r.c, r.d, ()).tolist() == r.q.tolist()


# -------------------------------------------------------------------------------------- (7) (8)


@given(strat.action_vectors())
def test_greedy_actions_maximise_with_ties_to_the_lowest_index(v: FloatArray) -> None:
    """Eqs. (7)(8): a~*_i and a*_i maximise their vector; ties resolve to the lowest index."""
    for f in (eq.downstream_greedy_action, eq.subgoal_greedy_action):
        a = f(v)
        assert v[a] == v.max()
        assert all(v[b] < v[a] for b in range(a))


# ------------------------------------------------------------------------------ (9) (10) (12)


@given(strat.pairs())
def test_preconditions_hold_iff_both_vectors_have_a_positive_entry(p: strat.Pair) -> None:
    """Eq. (9): exists a Q_i(s,a) > 0 and exists a Q~_i(s,a) > 0; fails on the failing cases."""
    holds = eq.preconditions_hold(p.q_i, p.q_tilde_i)
    assert holds == (bool((p.q_i > 0).any()) and bool((p.q_tilde_i > 0).any()))
    assert holds == (p.kind != "failing")


@given(strat.pairs())
def test_redundant_and_harmful_are_exclusive_and_exhaustive_under_9(p: strat.Pair) -> None:
    """Eqs. (9)(10)(12): under (9) exactly one of redundant / harmful holds; neither without (9).

    The verdict is also the one the case was constructed to have (I-3).
    """
    redundant = eq.is_redundant(p.q_i, p.q_tilde_i)
    harmful = eq.is_harmful(p.q_i, p.q_tilde_i)
    if eq.preconditions_hold(p.q_i, p.q_tilde_i):
        assert redundant != harmful
    else:
        assert not redundant and not harmful
    assert (redundant, harmful) == (p.kind == "redundant", p.kind == "harmful")


@given(strat.pairs(), st.data())
def test_verdicts_equal_the_argmax_comparison_when_argmax_q_i_is_unique(
    p: strat.Pair, data: st.DataObject
) -> None:
    """Eqs. (10)(12): with a unique argmax of Q_i, redundant iff a*_i = a~*_i (I-3)."""
    q_i = p.q_i.copy()
    top = data.draw(st.integers(0, q_i.shape[0] - 1))
    q_i[top] = float(q_i.max()) + 1.0
    star = eq.subgoal_greedy_action(q_i)
    star_tilde = eq.downstream_greedy_action(p.q_tilde_i)
    pre = eq.preconditions_hold(q_i, p.q_tilde_i)
    assert eq.is_redundant(q_i, p.q_tilde_i) == (pre and star == star_tilde)
    assert eq.is_harmful(q_i, p.q_tilde_i) == (pre and star != star_tilde)


def test_tied_subgoal_argmax_is_redundant_not_harmful() -> None:
    """Eqs. (10)(12): Q_i tied between a~*_i and a lower action is redundant (I-3), not harmful.

    Read literally, (12) would call it harmful: a*_i = 0 (lowest index) differs from a~*_i = 1.
    """
    q_i, qt = np.array([1.0, 1.0]), np.array([0.0, 1.0])
    assert eq.subgoal_greedy_action(q_i) != eq.downstream_greedy_action(qt)
    assert eq.is_redundant(q_i, qt)
    assert not eq.is_harmful(q_i, qt)
    assert eq.conflict_actions(q_i, qt) == ()


@given(strat.pairs())
def test_conflict_actions_are_the_actions_beating_a_tilde_star_on_q_i(p: strat.Pair) -> None:
    """Eq. (15): A_i(s) = {a : Q_i(s,a) > Q_i(s, a~*_i(s))}, ascending; empty iff redundant-like."""
    star = eq.downstream_greedy_action(p.q_tilde_i)
    want = tuple(a for a in range(p.q_i.shape[0]) if p.q_i[a] > p.q_i[star])
    assert eq.conflict_actions(p.q_i, p.q_tilde_i) == want
    assert (want == ()) == (p.q_i[star] == p.q_i.max())
    if p.kind != "failing":
        assert (want != ()) == (p.kind == "harmful")


# ------------------------------------------------------------------------------------- (11)


@given(strat.coefficients, strat.betas)
def test_reduce_c_never_increases_never_goes_negative(c_i: float, beta: float) -> None:
    """Eq. (11): c := beta c, so 0 <= c_new <= c, finite; 0 stays 0."""
    new = eq.reduce_c(c_i, beta)
    assert 0.0 <= new <= c_i
    assert math.isfinite(new)
    assert new == (beta * c_i if beta * c_i >= SMALLEST_NORMAL else 0.0)


@given(strat.betas, st.integers(1, 60))
def test_k_reductions_of_c_give_beta_to_the_k_until_the_flush(beta: float, k: int) -> None:
    """Eq. (11): c_0 = 1 reduced k times equals beta^k (within k roundings) until it flushes.

    Near the flush boundary the result is 0.0 or a normal number, never a subnormal (I-5).
    """
    c, exact = 1.0, Fraction(1)
    for j in range(1, k + 1):
        c = eq.reduce_c(c, beta)
        exact *= Fraction(beta)
        if exact < SMALLEST_NORMAL * (1 + 4 * j * U):
            assert c == 0.0 or c >= SMALLEST_NORMAL
            return
        assert abs(Fraction(c) - exact) <= exact * Fraction(1.01 * j * U)


def test_halving_c_flushes_after_exactly_1023_reductions() -> None:
    """Eq. (11): with beta = 0.5, c = 2^-k exactly; 2^-1022 is the last normal, then 0.0 (I-5)."""
    c, k = 1.0, 0
    while c > 0.0:
        c = eq.reduce_c(c, 0.5)
        k += 1
        if c > 0.0:
            assert c == 2.0**-k
    assert k == 1023
    assert eq.reduce_c(2.0**-1021, 0.5) == SMALLEST_NORMAL
    assert eq.reduce_c(SMALLEST_NORMAL, 0.5) == 0.0


def test_without_the_flush_beta_c_stalls_at_a_subnormal() -> None:
    """Eq. (11): plain beta * c with beta = 0.99 stops at a subnormal near 2.4e-322 (why I-5).

    reduce_c reaches 0.0 after ln(2^-1022) / ln(0.99) = 70 484.9, i.e. 70 485, reductions.
    """
    x = 1.0
    for _ in range(80_000):
        x = 0.99 * x
    assert 0.0 < x < SMALLEST_NORMAL
    assert 0.99 * x == x
    assert 2e-322 < x < 3e-322
    c, k = 1.0, 0
    while c > 0.0:
        c = eq.reduce_c(c, 0.99, check=False)
        k += 1
    expected = math.log(SMALLEST_NORMAL) / math.log(0.99)
    assert abs(k - expected) <= 2


# ------------------------------------------------------------------------------- (13)-(15)


@given(strat.pairs(), strat.coefficients)
def test_d_circ_is_nonnegative_and_inf_exactly_in_the_listed_cases(
    p: strat.Pair, c_i: float
) -> None:
    """Eq. (15): d° >= 0; +inf iff A_i(s) is empty or c_i == 0 (or the quotient overflows)."""
    dc = eq.d_circ(p.q_i, p.q_tilde_i, c_i)
    assert dc >= 0.0
    m = _exact_min_ratio(p.q_i, p.q_tilde_i)
    if m is None or c_i == 0.0:
        assert dc == math.inf
        return
    big = Fraction(np.finfo(np.float64).max)
    if m > big * (1 + Fraction(1, 2**40)) or m / Fraction(c_i) > big * (1 + Fraction(1, 2**40)):
        assert dc == math.inf
    elif m < big * (1 - Fraction(1, 2**40)) and m / Fraction(c_i) < big * (1 - Fraction(1, 2**40)):
        assert math.isfinite(dc)


def test_d_circ_is_inf_when_the_quotient_overflows() -> None:
    """Eq. (15): a ratio or m / c_i beyond the largest double gives +inf, and d_i is unchanged."""
    assert eq.d_circ(np.array([0.0, 1e-300]), np.array([1e300, 0.0]), 1.0) == math.inf
    assert eq.d_circ(np.array([0.0, 1.0]), np.array([1.0, 0.0]), 5e-324) == math.inf
    assert eq.update_d(0.5, math.inf, 0.01) == 0.5


def test_d_circ_survives_differences_that_overflow() -> None:
    """Eq. (15): finite values whose differences overflow still give the true ratio (no NaN)."""
    assert eq.d_circ(np.array([-1e308, 1e308]), np.array([1e308, -1e308]), 1.0) == 1.0
    assert eq.d_circ(np.array([0.0, 4.0]), np.array([1e308, -1e308]), 1.0) == 5e307
    assert eq.d_circ(np.array([-1e308, 1e308]), np.array([1.0, 0.0]), 1.0) == 5e-309


def test_d_circ_is_inf_when_halving_rounds_the_q_i_difference_to_zero() -> None:
    """Eq. (15), N-6: Q~_i's difference overflows, so both are halved; Q_i's subnormal values
    4 and 3 times 2^-1074 halve to 2 and 2 (1.5 rounds to even), so e_a = 0 and r_a = +inf, the
    rounding of the exact ratio (> MAX / 2^-1072), as binary64 division gives it and as the
    compiled engine computes it."""
    q_i = np.array([4 * 5e-324, 0.0, 0.0, 3 * 5e-324, 0.0])
    q_tilde_i = np.array([-9.97920155e291, 0.0, 0.0, 1.7976931348623157e308, 0.0])
    assert eq.d_circ(q_i, q_tilde_i, 1.0) == math.inf
    star = int(np.argmax(q_tilde_i))
    harmful, m = fast._conflict(q_i.reshape(1, 1, -1), 0, 0, q_tilde_i, star)
    assert harmful and m == math.inf


def test_d_circ_divides_the_minimum_by_c() -> None:
    """Eq. (15): d° = m / c_i (one division), not m * (1 / c_i), which differs here (I-4)."""
    dc = eq.d_circ(np.array([0.0, 1.0]), np.array([5.0, 0.0]), 3.0)
    assert dc == 5.0 / 3.0
    assert dc != 5.0 * (1.0 / 3.0)


@given(strat.harmful_pairs(), strat.positive_coefficients)
def test_d_circ_is_the_exact_supremum_within_rounding(p: strat.Pair, c_i: float) -> None:
    """Eq. (15): the binary64 d° is the exact minimum ratio / c_i up to its four roundings."""
    exact = _exact_sup(p.q_i, p.q_tilde_i, c_i)
    assert exact is not None
    dc = eq.d_circ(p.q_i, p.q_tilde_i, c_i)
    assert abs(Fraction(dc) - exact) <= exact * Fraction(4.01 * U) + Fraction(2.0**-1060)


@given(strat.harmful_pairs(), strat.positive_coefficients, st.fractions(0, 1))
def test_inequality_14_holds_up_to_d_circ_and_fails_beyond(
    p: strat.Pair, c_i: float, t: Fraction
) -> None:
    """Eq. (14): for every d' in [0, d°] and every a, Q~(a) + c d' Q_i(a) <= the same at a~*.

    For every d' > d° some action strictly beats a~*_i: d° is the supremum. Exact arithmetic.
    """
    sup = _exact_sup(p.q_i, p.q_tilde_i, c_i)
    assert sup is not None
    star = eq.downstream_greedy_action(p.q_tilde_i)
    for d in (Fraction(0), t * sup, sup):
        v = _combined(p.q_i, p.q_tilde_i, c_i, d)
        assert all(v[a] <= v[star] for a in range(len(v)))
    beyond = sup * (1 + t / 2**30) + Fraction(1, 2**1100)
    v = _combined(p.q_i, p.q_tilde_i, c_i, beyond)
    assert any(v[a] > v[star] for a in range(len(v)))


@given(strat.harmful_pairs(), strat.positive_coefficients, st.fractions(0, 1))
def test_argmax_condition_13_holds_below_d_circ(p: strat.Pair, c_i: float, t: Fraction) -> None:
    """Eq. (13): argmax_a [c d' Q_i + Q~_i] = argmax_a Q~_i for d' in [0, d°), lowest-index ties.

    At d' = d° itself a~*_i is still a maximiser, but may tie with a lower conflicting action.
    """
    sup = _exact_sup(p.q_i, p.q_tilde_i, c_i)
    assert sup is not None
    star = eq.downstream_greedy_action(p.q_tilde_i)
    below = t * Fraction(1023, 1024) * sup
    assert _lowest_argmax(_combined(p.q_i, p.q_tilde_i, c_i, below)) == star
    at_sup = _combined(p.q_i, p.q_tilde_i, c_i, sup)
    assert at_sup[star] == max(at_sup)


# ------------------------------------------------------------------------------------- (16)


@st.composite
def _d_and_d_circ(draw: st.DrawFn) -> tuple[float, float]:
    """d > d° >= 0, with d° often within a few ulps of d (where rounding matters)."""
    d = draw(st.one_of(st.just(1.0), st.floats(0.0, 1e300, exclude_min=True)))
    mode = draw(st.integers(0, 2))
    if mode == 0:
        dc = d
        for _ in range(draw(st.integers(1, 6))):
            dc = math.nextafter(dc, 0.0)
    elif mode == 1:
        dc = d * draw(st.floats(0.0, 1.0, exclude_max=True))
    else:
        dc = draw(st.sampled_from([0.0, SMALLEST_NORMAL, 5e-324]))
    if not dc < d:
        dc = math.nextafter(d, 0.0)
    return d, dc


def _unclamped(d: float, dc: float, delta: float) -> float:
    """spec 0.1.0's (16) without the clamp of N-9."""
    return (1.0 - delta) * d + delta * dc


@example((1.5, math.nextafter(1.5, 0.0)), 0.2)
@given(_d_and_d_circ(), strat.deltas)
def test_update_d_lies_between_d_circ_and_d(pair: tuple[float, float], delta: float) -> None:
    """Eq. (16): d° <= d_new <= d, finite; below d° only by the flush (checked here on
    samples; proven for every input as P-33 and P-34)."""
    d, dc = pair
    new = eq.update_d(d, dc, delta)
    assert math.isfinite(new)
    assert new <= d
    assert new >= dc or (new == 0.0 and dc < SMALLEST_NORMAL)


@given(_d_and_d_circ(), strat.exact_weight_deltas)
def test_unclamped_update_stays_in_the_interval_for_exact_weights(
    pair: tuple[float, float], delta: float
) -> None:
    """Eq. (16): when fl(1 - delta) + delta <= 1 exactly (0.01, 0.005, ...) and both products
    are normal, the unclamped sum lies in [d°, d], so the clamp changes nothing (checked)."""
    assert Fraction(1.0 - delta) + Fraction(delta) <= 1
    d, dc = pair
    if (1.0 - delta) * d < SMALLEST_NORMAL or 0.0 < delta * dc < SMALLEST_NORMAL:
        return
    raw = _unclamped(d, dc, delta)
    assert dc <= raw <= d
    assert eq.update_d(d, dc, delta) == eq.flush_to_zero(raw)


def test_update_d_takes_an_integer_d_circ_as_binary64() -> None:
    """Eq. (16), N-1: an int d° is rounded to binary64 first, and the result is a float.

    2^53 + 1 rounds to 2^53; compared as an exact int it would be clamped to and returned.
    """
    new = eq.update_d(2.0**54, 2**53 + 1, 1.0)
    assert type(new) is float
    assert new == 2.0**53


def test_the_clamp_keeps_d_where_the_rounding_would_raise_it() -> None:
    """Eq. (16), N-9: where the unclamped sum rounds above d, update_d returns d.

    fl(1 - 0.2) + 0.2 = 1 + 2^-54 > 1, so with d° one ulp below d = 1.5 the unclamped
    combination rounds up to 1.5 + 2^-52; the same happens with the I-9 default 0.0025, and
    with 1e-9 it would climb for over 10^7 updates.
    """
    d = 1.5
    dc = math.nextafter(d, 0.0)
    assert Fraction(1.0 - 0.2) + Fraction(0.2) == 1 + Fraction(1, 2**54)
    assert _unclamped(d, dc, 0.2) == math.nextafter(d, math.inf)
    assert eq.update_d(d, dc, 0.2) == d
    d, dc = float.fromhex("0x1.b549a9144d27ep-260"), float.fromhex("0x1.b549a9144d27dp-260")
    assert _unclamped(d, dc, 0.0025) == math.nextafter(d, math.inf)
    assert eq.update_d(d, dc, 0.0025) == d
    x, dc = 0.3, math.nextafter(0.3, 0.0)
    for _ in range(1000):
        x = eq.update_d(x, dc, 1e-9)
    assert x == 0.3


@st.composite
def _d_and_nearby_d_circ(draw: st.DrawFn) -> tuple[float, float]:
    """d > d° with d° / d in [2^-20, 1): convergence within a few thousand updates."""
    d = draw(st.floats(1e-300, 1e300))
    dc = d * draw(st.floats(2.0**-20, 1.0, exclude_max=True))
    return d, (dc if dc < d else math.nextafter(d, 0.0))


@given(
    _d_and_nearby_d_circ(),
    st.one_of(st.sampled_from([0.01, 0.005, 0.125, 0.25, 1.0]), st.floats(0.5, 1.0)),
)
def test_repeated_update_d_converges_monotonically_to_d_circ(
    pair: tuple[float, float], delta: float
) -> None:
    """Eq. (16): repeated (16) with fixed d° is non-increasing, stays >= d° and stops near it.

    It reaches a fixed point d with d - d° <= 4 ulp(d) / delta (rounding stops it there), or 0.0
    by the flush when d° is below the smallest normal.
    """
    d, dc = pair
    for _ in range(20_000):
        new = eq.update_d(d, dc, delta, check=False)
        assert new <= d
        assert new >= dc or (new == 0.0 and dc < SMALLEST_NORMAL)
        if new == d:
            break
        d = new
    else:
        pytest.fail("no fixed point within 20000 updates")
    assert d - dc <= 4.0 * math.ulp(d) / delta


@given(
    st.builds(math.ldexp, st.floats(1.0, 2.0, exclude_max=True), st.integers(-1000, 1000)),
    st.one_of(st.integers(1, 64), st.floats(2.0**-40, 1.0, exclude_max=True)),
    st.one_of(st.sampled_from([0.01, 0.005, 0.0025, 0.00125, 0.5, 1.0]), st.floats(1e-6, 1.0)),
)
def test_update_d_contracts_towards_d_circ(d: float, below: int | float, delta: float) -> None:
    """P-65, Eq. (16): d_new - d° <= (1 - delta)(d - d°) + 4 * 2^-53 d in exact rationals when
    both products are normal; d from every binade, d° a few ulps below d or a fraction of it."""
    if isinstance(below, int):
        dc = d
        for _ in range(below):
            dc = math.nextafter(dc, 0.0)
    else:
        dc = d * below
    products = ((1.0 - delta) * d, delta * dc)
    assume(d > dc >= 0.0 and all(p >= SMALLEST_NORMAL for p in products))
    new = Fraction(eq.update_d(d, dc, delta))
    bound = (1 - Fraction(delta)) * (Fraction(d) - Fraction(dc)) + Fraction(4, 2**53) * Fraction(d)
    assert new - Fraction(dc) <= bound


@given(strat.coefficients, st.one_of(strat.coefficients, st.just(math.inf)), strat.deltas)
def test_update_d_leaves_d_alone_when_d_is_not_above_d_circ(
    d: float, dc: float, delta: float
) -> None:
    """Eq. (16): d <= d° (including d° = +inf) leaves d unchanged; delta = 1 jumps to d°."""
    lo, hi = min(d, dc), max(d, dc)
    assert eq.update_d(lo, hi, delta) == lo
    if math.isfinite(hi) and hi > lo and lo >= SMALLEST_NORMAL:
        assert eq.update_d(hi, lo, 1.0) == lo


def test_update_d_flushes_below_the_smallest_normal() -> None:
    """Eq. (16): a result below 2.2250738585072014e-308 is 0.0 (I-5); at the boundary it stays."""
    assert eq.update_d(1e-307, 0.0, 0.9) == 0.0
    assert eq.update_d(2 * SMALLEST_NORMAL, 0.0, 0.5) == SMALLEST_NORMAL
    assert eq.update_d(1.0, 1e-310, 1.0) == 0.0
    assert eq.flush_to_zero(math.nextafter(SMALLEST_NORMAL, 0.0)) == 0.0
    assert eq.flush_to_zero(SMALLEST_NORMAL) == SMALLEST_NORMAL


# --------------------------------------------------------------- numerics: domains, no warnings


@given(strat.rows(min_n=1), st.data())
def test_extreme_but_finite_values_give_finite_results(r: strat.Rows, data: st.DataObject) -> None:
    """Eqs. (5)(6)(15): values up to +-1e300 with c, d <= 1 give finite results, no warning."""
    scale = data.draw(st.sampled_from([1e300, -1e300, 1e-300]))
    q, q_sub = r.q / strat.VALUE_BOUND * scale, r.q_sub / strat.VALUE_BOUND * scale
    c, d = np.minimum(r.c, 1.0), np.minimum(r.d, 1.0)
    assert np.isfinite(eq.composite_q(q, q_sub, c, d)).all()
    qt = eq.q_tilde(q, q_sub, c, d, range(1, r.n))
    assert np.isfinite(qt).all()
    dc = eq.d_circ(q_sub[0], qt, float(c[0]))
    assert dc >= 0.0 and not math.isnan(dc)


def _blames(name: str) -> str:
    """A ``match=`` pattern for a message that blames the argument ``name`` and no other.

    Every message begins with the argument it blames (``c must hold ...``), so the pattern is
    anchored there: ``^c must`` cannot match the message about d (which contains a "c" too, in
    "coefficients"), ``^q must`` not one about q_sub, ``^d_i must`` not one about d_circ_i.
    ``"a+b"`` is a pair whose numbers of actions differ; that message names both, in order:
    ``a has N actions but b has M``.
    """
    first, _, second = name.partition("+")
    assert first.isidentifier() and (not second or second.isidentifier()), name
    if second:
        return rf"^{first} has \d+ actions but {second} has \d+;"
    return rf"^{first} must "


BAD_PARAMETERS = [
    ("alpha", lambda v: eq.q_learning_update(0.0, 0.0, None, v, 0.9), [0.0, -0.1, 1.5, math.nan]),
    ("gamma", lambda v: eq.q_learning_update(0.0, 0.0, None, 0.5, v), [1.0, -0.1, math.inf]),
    ("beta", lambda v: eq.reduce_c(1.0, v), [0.0, 1.0, 2.0, math.nan]),
    ("c_i", lambda v: eq.reduce_c(v, 0.5), [-1.0, math.inf, math.nan]),
    ("delta_i", lambda v: eq.update_d(1.0, 0.5, v), [0.0, 1.5, -0.01, math.nan]),
    ("d_i", lambda v: eq.update_d(v, 0.5, 0.1), [-1.0, math.inf]),
    ("d_circ_i", lambda v: eq.update_d(1.0, v, 0.1), [-1.0, math.nan]),
    ("c_i", lambda v: eq.d_circ(np.ones(2), np.ones(2), v), [-0.5, math.inf]),
    ("q_sa", lambda v: eq.q_learning_update(v, 0.0, None, 0.5, 0.9), [math.nan, math.inf]),
    ("reward", lambda v: eq.q_learning_update(0.0, v, None, 0.5, 0.9), [math.nan, -math.inf]),
]


@pytest.mark.parametrize(
    ("name", "call", "value"),
    [(name, call, v) for name, call, bad in BAD_PARAMETERS for v in bad],
    ids=[f"{name}={v}" for name, _, bad in BAD_PARAMETERS for v in bad],
)
def test_parameters_outside_their_domain_raise_parameter_error(
    name: str, call: object, value: float
) -> None:
    """Each parameter outside its spec domain raises ParameterError naming it (and ValueError)."""
    assert callable(call)
    with pytest.raises(ParameterError, match=_blames(name)) as info:
        call(value)
    assert isinstance(info.value, ValueError)


def test_coefficient_vectors_outside_their_domain_raise_parameter_error() -> None:
    """Negative or non-finite c or d vectors raise ParameterError naming c or d."""
    q, q_sub = np.zeros(2), np.zeros((1, 2))
    for bad in (np.array([-1.0]), np.array([math.nan]), np.array([math.inf])):
        with pytest.raises(ParameterError, match=_blames("c")):
            eq.composite_q(q, q_sub, bad, np.ones(1))
        with pytest.raises(ParameterError, match=_blames("d")):
            eq.q_tilde(q, q_sub, np.ones(1), bad, ())


BAD_ARRAYS = [
    ("q_sub+q", lambda: eq.composite_q(np.zeros(2), np.zeros((1, 3)), np.ones(1), np.ones(1))),
    ("c", lambda: eq.composite_q(np.zeros(2), np.zeros((1, 2)), np.ones(2), np.ones(1))),
    ("d", lambda: eq.composite_q(np.zeros(2), np.zeros((2, 2)), np.ones(2), np.ones(3))),
    ("q", lambda: eq.composite_q(np.array([0.0, math.nan]), np.zeros((0, 2)), (), ())),
    ("q_sub", lambda: eq.composite_q(np.zeros(1), np.array([[math.inf]]), [1.0], [1.0])),
    ("q", lambda: eq.composite_q(np.zeros((2, 2)), np.zeros((1, 2)), [1.0], [1.0])),
    ("q", lambda: eq.composite_q(np.zeros(0), np.zeros((0, 0)), (), ())),
    ("downstream", lambda: eq.q_tilde(np.zeros(2), np.zeros((1, 2)), [1.0], [1.0], [1])),
    ("downstream", lambda: eq.q_tilde(np.zeros(2), np.zeros((2, 2)), [1, 1], [1, 1], [0, 0])),
    ("q_tilde_i", lambda: eq.downstream_greedy_action(np.array([math.nan]))),
    ("q_i", lambda: eq.subgoal_greedy_action(np.zeros((1, 1)))),
    ("q_i+q_tilde_i", lambda: eq.preconditions_hold(np.zeros(2), np.zeros(3))),
    ("q_i", lambda: eq.conflict_actions(np.array([math.inf, 0.0]), np.zeros(2))),
    ("q_tilde_i", lambda: eq.is_redundant(np.zeros(2), np.array([0.0, -math.inf]))),
    ("q_i", lambda: eq.is_harmful(np.zeros(()), np.zeros(1))),
    ("q_i+q_tilde_i", lambda: eq.d_circ(np.zeros(2), np.zeros(1), 1.0)),
    ("q_next", lambda: eq.q_learning_update(0.0, 0.0, np.array([math.nan]), 0.5, 0.5)),
]


@pytest.mark.parametrize(
    ("name", "call"), BAD_ARRAYS, ids=[f"{n}-{k}" for k, (n, _) in enumerate(BAD_ARRAYS)]
)
def test_bad_arrays_raise_array_error(name: str, call: object) -> None:
    """Mismatched shapes, NaN or inf action values and bad indices raise ArrayError naming them."""
    assert callable(call)
    with pytest.raises(ArrayError, match=_blames(name)):
        call()
