"""The checks behind the register: one function per claim, each returning an Outcome.

z3 checks state the claim over ALL inputs of its domain (binary64 via ``fp``, or the reals);
the enumerations run every case of a finite domain. Each function takes the solver timeout in
seconds. The register (``claims.py``) says which claim each check decides and what it must
return.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from fractions import Fraction

import z3

from proofs_tests.smt import fp, ulps
from proofs_tests.smt.solve import Outcome, all_of, enumerate_cases, pieces, prove
from subgoal_rl import equations as eq
from subgoal_rl import rng
from subgoal_rl.graph import SubgoalGraph

Check = Callable[[float], Outcome]

PAPER_DELTAS = (0.01, 0.005)
I9_DELTAS = (0.01, 0.005, 0.0025, 0.00125)
ZERO = fp.const(0.0)
ONE = fp.const(1.0)


def _exists(condition: z3.BoolRef, shown: dict[str, z3.ExprRef], timeout: float) -> Outcome:
    """An existential claim: proven by a witness (sat), refuted if unsat."""
    negated = prove(z3.Not(condition), [], shown, timeout, logic="QF_FPBV")
    if negated.status == "refuted":
        return Outcome("proven", negated.seconds, negated.witness)
    if negated.status == "proven":
        return Outcome("refuted", negated.seconds, reason="no witness exists")
    return negated


def _finite_rows(*rows: fp.Row) -> list[z3.BoolRef]:
    return [fp.finite(x) for r in rows for x in r]


def _shown(**rows: fp.Row) -> dict[str, z3.ExprRef]:
    return {f"{name}[{a}]": x for name, r in rows.items() for a, x in enumerate(r)}


# Eqs. (3)(4) -----------------------------------------------------------------------------


def terminal_ignores_gamma(timeout: float) -> Outcome:
    """Eq. (3): with q_next = None the result does not depend on gamma."""
    q, r, alpha, g1, g2 = (fp.var(x) for x in ("q", "r", "alpha", "gamma1", "gamma2"))
    claim = fp.q_learning_update(q, r, None, alpha, g1) == fp.q_learning_update(
        q, r, None, alpha, g2
    )
    return prove(claim, [], {"q": q, "r": r}, timeout)


def alpha_one_gives_target(timeout: float) -> Outcome:
    """Eq. (3) with alpha = 1: the result equals the target (false: rounding)."""
    q, r, m, gamma = fp.var("q"), fp.var("r"), fp.var("max_next"), fp.var("gamma")
    target = fp.add(r, fp.mul(gamma, m))
    new = fp.q_learning_update(q, r, m, ONE, gamma)
    domain = [*_finite_rows([q, r, m, gamma, new]), z3.fpGEQ(gamma, ZERO), z3.fpLT(gamma, ONE)]
    return prove(z3.fpEQ(new, target), domain, {"q_sa": q, "reward": r, "max_next": m,
                                                "gamma": gamma, "result": new}, timeout)


def subgoal_values_stay_non_negative(timeout: float) -> Outcome:
    """Eq. (4): Q_i stays >= 0 (so never NaN), r_i in {0, 1}, max Q_i(s') >= 0,
    0 < alpha <= 1, 0 <= gamma < 1, terminal or not.

    Shown in four solver steps, each over every binary64 value of its free variables, so
    that no step multiplies two symbolic values and adds the result (bitwuzla had not decided
    the single query when it was stopped after about 7 minutes):
    (a) the target t = r_i (+ fl(gamma max)) is finite and >= 0;
    (b) for finite t, q >= 0: x = fl(t - q) is finite and x >= -q;
    (c) for finite x, 0 < alpha <= 1: y = fl(alpha x) is finite and y >= min(x, 0);
    (d) for finite q >= 0 and finite y >= -q, fl(q + y) >= 0.
    Chaining them (each step's output satisfies the next step's input domain; y >= min(x, 0)
    >= -q) gives the claim, and (e) that ``fp.q_step`` is these three steps in this order (the
    target of (a) is ``fp.q_target`` itself). Finiteness is NOT claimed: with a target near
    1.8e308 the sum can overflow (a learning run stays far below, P-54).
    """
    q, m, alpha, gamma = fp.var("q"), fp.var("max_next"), fp.var("alpha"), fp.var("gamma")
    t, x, y = fp.var("t"), fp.var("x"), fp.var("y")
    nonneg = [fp.finite(q), z3.fpGEQ(q, ZERO)]
    outcomes = []
    for reward in (0.0, 1.0):
        r = fp.const(reward)
        target = fp.q_target(r, m, gamma)
        domain = [fp.finite(m), z3.fpGEQ(m, ZERO), z3.fpGEQ(gamma, ZERO), z3.fpLT(gamma, ONE)]
        claim = z3.And(fp.finite(target), z3.fpGEQ(target, ZERO))
        outcomes.append(prove(claim, domain, {"max_next": m, "gamma": gamma}, timeout))
    t_domain = [fp.finite(t), z3.fpGEQ(t, ZERO)]
    diff = fp.sub(t, q)
    outcomes.append(prove(z3.And(fp.finite(diff), z3.fpGEQ(diff, z3.fpNeg(q))),
                          [*t_domain, *nonneg], {"t": t, "q": q}, timeout))
    scaled = fp.mul(alpha, x)
    floor = z3.If(z3.fpLT(x, ZERO), x, ZERO)
    outcomes.append(prove(z3.And(fp.finite(scaled), z3.fpGEQ(scaled, floor)),
                          [fp.finite(x), z3.fpGT(alpha, ZERO), z3.fpLEQ(alpha, ONE)],
                          {"x": x, "alpha": alpha}, timeout))
    total = fp.add(q, y)
    y_domain = [fp.finite(y), z3.fpGEQ(y, z3.fpNeg(q))]
    outcomes.append(prove(z3.fpGEQ(total, ZERO), [*nonneg, *y_domain], {"q": q, "y": y},
                          timeout))
    # (e) the three steps (b)-(d) are fp.q_step's, in its order: so the chain is about it.
    steps = fp.q_step(q, t, alpha) == fp.add(q, fp.mul(alpha, fp.sub(t, q)))
    outcomes.append(prove(steps, [], {"q": q, "t": t, "alpha": alpha}, timeout))
    return all_of(outcomes)


# Eqs. (5)(6) -----------------------------------------------------------------------------

MAX_TERMS = 4


def _terms(n: int) -> list[tuple[z3.FPRef, z3.FPRef, z3.FPRef]]:
    return [(fp.var(f"c[{i}]"), fp.var(f"d[{i}]"), fp.var(f"q_sub[{i}]")) for i in range(n)]


def _coefficients(terms: list[tuple[z3.FPRef, z3.FPRef, z3.FPRef]], upper: float | None
                  ) -> list[z3.BoolRef]:
    out = []
    for c, d, q_i in terms:
        out += [fp.coefficient_domain(c), fp.coefficient_domain(d), fp.finite(q_i)]
        if upper is not None:
            out += [z3.fpLEQ(c, fp.const(upper)), z3.fpLEQ(d, fp.const(upper))]
    return out


def empty_sum_is_q(timeout: float) -> Outcome:
    """Eqs. (5)(6): with no subgoal summed, the value is Q(s, a) bit for bit."""
    q = fp.var("q")
    claim = fp.weighted_sum(q, []) == q  # SMT-LIB "=": bit-for-bit identity
    return prove(claim, [], {"q": q}, timeout)


def zero_coefficients_give_q_bitwise(timeout: float) -> Outcome:
    """Eq. (5): every c_i = 0 gives Q_A = Q bit for bit (false for Q = -0.0)."""
    q = fp.var("q")
    terms = [(ZERO, d, q_i) for _, d, q_i in _terms(2)]
    domain = [fp.finite(q), *_coefficients(terms, None)]
    claim = fp.weighted_sum(q, terms) == q  # SMT-LIB "=": identity, so +0.0 != -0.0
    return prove(claim, domain, {"q": q, "d[0]": terms[0][1], "q_sub[0]": terms[0][2]}, timeout)


def zero_coefficients_give_q(timeout: float) -> Outcome:
    """Eq. (5): every c_i = 0, or every d_i = 0, gives Q_A == Q, for n <= MAX_TERMS; and the
    lemmas of the induction over the fold for every n (a zeroed term is +-0.0, adding a zero
    keeps the number: so every partial sum is the same number as the finite Q(s, a))."""
    outcomes = []
    for n in range(MAX_TERMS + 1):
        q = fp.var("q")
        for which in (0, 1):
            terms = [
                (ZERO, d, q_i) if which == 0 else (c, ZERO, q_i) for c, d, q_i in _terms(n)
            ]
            domain = [fp.finite(q), *_coefficients(terms, None)]
            claim = z3.fpEQ(fp.weighted_sum(q, terms), q)
            outcomes.append(prove(claim, domain, {"q": q}, timeout))
    return all_of([*outcomes, _zero_term(0, timeout), _zero_term(1, timeout),
                   _adds_zero(timeout)])


def _zero_term(zero_at: int, timeout: float) -> Outcome:
    """Lemma: a term fl(fl(c_j d_j) Q_j(s, a)) with c_j = 0 (``zero_at`` 0) or d_j = 0
    (``zero_at`` 1), the other factors finite, is +-0.0."""
    x, q_j = fp.var("x"), fp.var("q_j")
    c, d = (ZERO, x) if zero_at == 0 else (x, ZERO)
    return prove(z3.fpIsZero(fp.term(c, d, q_j)), [fp.finite(x), fp.finite(q_j)],
                 {"x": x, "q_j": q_j}, timeout)


def _adds_zero(timeout: float) -> Outcome:
    """Lemma: adding +-0.0 leaves every value the same number (or NaN)."""
    x, z = fp.var("x"), fp.var("z")
    return prove(_same_number(fp.add(x, z), x), [z3.fpIsZero(z)], {"x": x, "z": z}, timeout)


def _same_number(x: z3.FPRef, y: z3.FPRef) -> z3.BoolRef:
    """Equal as numbers (+0.0 == -0.0), or both NaN."""
    return z3.Or(z3.fpEQ(x, y), z3.And(z3.fpIsNaN(x), z3.fpIsNaN(y)))


def q_tilde_is_the_restricted_composite(timeout: float) -> Outcome:
    """Eq. (6): the sum over R_i equals (5) with c_j = 0 outside R_i (as numbers, or both NaN),
    for every n, every R_i and every A.

    By induction over the terms of the zeroed sum, from three solver lemmas over every binary64
    value: (a) a term fl(fl(0 d_j) Q_j(s, a)) with finite d_j, Q_j(s, a) is +-0.0; (b) adding
    a zero leaves any value the same number (or NaN); (c) adding the same term to two values
    that are the same number gives the same number. So after each term the partial sums of the
    two sides are the same number, and so are the results.
    """
    x, y, t = fp.var("x"), fp.var("y"), fp.var("t")
    congruent = prove(_same_number(fp.add(x, t), fp.add(y, t)), [_same_number(x, y)],
                      {"x": x, "y": y, "t": t}, timeout)
    return all_of([_zero_term(0, timeout), _adds_zero(timeout), congruent])


def composite_never_nan(timeout: float) -> Outcome:
    """N-8 for Eq. (5): finite rows and any finite c, d >= 0 never give NaN (false)."""
    q = fp.var("q")
    terms = _terms(2)
    domain = [fp.finite(q), *_coefficients(terms, None)]
    claim = z3.Not(z3.fpIsNaN(fp.weighted_sum(q, terms)))
    return prove(claim, domain, {"q": q, **{f"{k}[{i}]": t[j] for i, t in enumerate(terms)
                                            for j, k in enumerate(("c", "d", "q_sub"))}}, timeout)


def composite_never_nan_for_unit_coefficients(timeout: float) -> Outcome:
    """Eq. (5): c, d in [0, 1] and finite rows never give NaN, for n <= MAX_TERMS."""
    outcomes = []
    for n in range(MAX_TERMS + 1):
        q = fp.var("q")
        terms = _terms(n)
        domain = [fp.finite(q), *_coefficients(terms, 1.0)]
        claim = z3.Not(z3.fpIsNaN(fp.weighted_sum(q, terms)))
        outcomes.append(prove(claim, domain, {"q": q}, timeout))
    return all_of(outcomes)


VALUE_BOUND = 2.0**1020


def composite_finite_for_bounded_rows(timeout: float) -> Outcome:
    """Eq. (5): |Q|, |Q_i| <= 2^1020 / (n + 1) and c, d in [0, 1] give a finite Q_A, n <= 4."""
    outcomes = []
    for n in range(MAX_TERMS + 1):
        bound = fp.const(VALUE_BOUND / (n + 1))
        q = fp.var("q")
        terms = _terms(n)
        domain = [fp.finite(q), *_coefficients(terms, 1.0),
                  *[z3.fpLEQ(z3.fpAbs(x), bound) for x in [q, *(t[2] for t in terms)]]]
        claim = fp.finite(fp.weighted_sum(q, terms))
        outcomes.append(prove(claim, domain, {"q": q}, timeout))
    return all_of(outcomes)


# Eqs. (7)-(10), (12) ---------------------------------------------------------------------

MAX_ACTIONS = 5


def _pair(n_actions: int) -> tuple[list[z3.FPRef], list[z3.FPRef]]:
    return fp.row("q_i", n_actions), fp.row("q_tilde_i", n_actions)


def verdicts_are_exclusive_and_exhaustive(timeout: float) -> Outcome:
    """Eqs. (9)(10)(12), I-3: under (9) exactly one verdict; without (9) none; A <= 5."""
    outcomes = []
    for n_actions in range(1, MAX_ACTIONS + 1):
        q_i, q_t = _pair(n_actions)
        pre = fp.preconditions_hold(q_i, q_t)
        red, harm = fp.is_redundant(q_i, q_t), fp.is_harmful(q_i, q_t)
        claim = z3.If(pre, red != harm, z3.And(z3.Not(red), z3.Not(harm)))
        outcomes.append(prove(claim, _finite_rows(q_i, q_t), _shown(q_i=q_i, q_t=q_t), timeout))
    return all_of(outcomes)


def verdicts_equal_the_literal_tests(timeout: float) -> Outcome:
    """Eqs. (10)(12), I-3: with a unique argmax of Q_i, redundant iff a*_i == a~*_i; A <= 5."""
    outcomes = []
    for n_actions in range(1, MAX_ACTIONS + 1):
        q_i, q_t = _pair(n_actions)
        star_i, star_t = fp.argmax(q_i), fp.argmax(q_t)
        top = fp.select(q_i, star_i)
        unique = fp.every([z3.Or(star_i == fp.index(a), z3.fpLT(x, top))
                           for a, x in enumerate(q_i)])
        pre = fp.preconditions_hold(q_i, q_t)
        claim = z3.And(
            fp.is_redundant(q_i, q_t) == z3.And(pre, star_i == star_t),
            fp.is_harmful(q_i, q_t) == z3.And(pre, star_i != star_t),
        )
        outcomes.append(prove(claim, [*_finite_rows(q_i, q_t), unique],
                              _shown(q_i=q_i, q_t=q_t), timeout))
    return all_of(outcomes)


def non_positive_rows_fail_the_preconditions(timeout: float) -> Outcome:
    """Eq. (9): a row with no entry > 0 (all zero, or wall penalties) fails (9); A <= 5."""
    outcomes = []
    for n_actions in range(1, MAX_ACTIONS + 1):
        q_i, q_t = _pair(n_actions)
        for bad in (q_i, q_t):
            domain = [*_finite_rows(q_i, q_t), *[z3.fpLEQ(x, ZERO) for x in bad]]
            outcomes.append(prove(z3.Not(fp.preconditions_hold(q_i, q_t)), domain, {}, timeout))
    return all_of(outcomes)


def tied_argmax_is_redundant(timeout: float) -> Outcome:
    """Eq. (10) edge case: some rows have a*_i != a~*_i and are redundant (a witness)."""
    q_i, q_t = _pair(2)
    condition = z3.And(*_finite_rows(q_i, q_t), fp.argmax(q_i) != fp.argmax(q_t),
                       fp.is_redundant(q_i, q_t))
    return _exists(condition, _shown(q_i=q_i, q_t=q_t), timeout)


# Eq. (11) ---------------------------------------------------------------------------------


def reduce_c_never_increases(timeout: float) -> Outcome:
    """Eq. (11): 0 <= reduce_c(c, beta) <= c, finite, for every c >= 0 finite, 0 < beta < 1."""
    c, beta = fp.var("c"), fp.var("beta")
    new = fp.reduce_c(c, beta)
    domain = [fp.coefficient_domain(c), z3.fpGT(beta, ZERO), z3.fpLT(beta, ONE)]
    claim = z3.And(z3.fpGEQ(new, ZERO), z3.fpLEQ(new, c), fp.finite(new),
                   z3.Implies(z3.fpIsZero(c), z3.fpIsZero(new)))
    return prove(claim, domain, {"c": c, "beta": beta}, timeout)


def _reductions(beta: float, flush: bool) -> tuple[int, float, float]:
    """(reductions until 0.0 or a fixed point, the last non-zero value, the final value)."""
    c, k, last = 1.0, 0, 1.0
    while True:
        new = eq.reduce_c(c, beta) if flush else beta * c
        if new == c:
            return k, last, c
        k += 1
        if new == 0.0:
            return k, last, new
        last, c = new, new


def halving_flushes_after_1023(timeout: float) -> Outcome:
    """Eq. (11), beta = 0.5, from c = 1: c = 2^-k exactly, 2^-1022 last, 0.0 at k = 1023."""

    def check(k: object) -> dict[str, str] | None:
        assert isinstance(k, int)
        c = 1.0
        for _ in range(k):
            c = eq.reduce_c(c, 0.5)
        expected = 2.0**-k if k <= 1022 else 0.0
        return None if c == expected else {"k": str(k), "c": c.hex()}

    return enumerate_cases(range(1025), check)


def flush_count_for_beta_0_99(timeout: float) -> Outcome:
    """Eq. (11), I-5: from c = 1 with beta = 0.99, 0.0 comes at reduction 70 485; without the
    flush c stalls at a subnormal near 2.4e-322."""
    start = time.perf_counter()
    k, _, final = _reductions(0.99, flush=True)
    k_raw, _, stall = _reductions(0.99, flush=False)
    seconds = time.perf_counter() - start
    ok = k == 70485 and final == 0.0 and 0.0 < stall < eq.SMALLEST_NORMAL and 0.99 * stall == stall
    if ok and math.isclose(stall, 2.4e-322, rel_tol=0.05):
        return Outcome("proven", seconds, {"flush at": str(k), "stall": stall.hex()})
    return Outcome("refuted", seconds, {"flush at": str(k), "stall": stall.hex(),
                                        "steps to stall": str(k_raw)})


# Eqs. (13)(14)(15) in the reals -----------------------------------------------------------

MAX_REAL_ACTIONS = 4


def _real_argmax(values: list[z3.ArithRef]) -> z3.ArithRef:
    best: z3.ArithRef = z3.IntVal(0)
    best_value = values[0]
    for a in range(1, len(values)):
        better = values[a] > best_value
        best = z3.If(better, z3.IntVal(a), best)
        best_value = z3.If(better, values[a], best_value)
    return best


def _real_select(values: list[z3.ArithRef], index: z3.ArithRef) -> z3.ArithRef:
    out = values[0]
    for a in range(1, len(values)):
        out = z3.If(index == a, values[a], out)
    return out


def _real_supremum(n_actions: int) -> tuple[list[z3.ArithRef], list[z3.ArithRef],
                                            z3.ArithRef, z3.ArithRef, list[z3.BoolRef]]:
    """Real rows, a~*_i, and m = c_i d°_i of (15) as a variable with its defining constraints.

    m is the minimum over A_i(s) of the quotients; the claims use e = c_i d' for the
    candidate d' >= 0 (c_i > 0, so d' < d° iff e < m and d' = d° iff e = m).
    """
    q_i = [z3.Real(f"q_i[{a}]") for a in range(n_actions)]
    q_t = [z3.Real(f"q_tilde_i[{a}]") for a in range(n_actions)]
    star = _real_argmax(q_t)
    qi_star, qt_star = _real_select(q_i, star), _real_select(q_t, star)
    m = z3.Real("m")
    conflicts = [x > qi_star for x in q_i]
    bounds = [z3.Implies(k, m * (x - qi_star) <= qt_star - y)
              for k, x, y in zip(conflicts, q_i, q_t, strict=True)]
    attained = z3.Or([z3.And(k, m * (x - qi_star) == qt_star - y)
                      for k, x, y in zip(conflicts, q_i, q_t, strict=True)])
    return q_i, q_t, star, m, [z3.Or(conflicts), *bounds, attained]


def _real_claim(build: Callable[[int], tuple[z3.BoolRef, list[z3.BoolRef],
                                             dict[str, z3.ExprRef]]], timeout: float) -> Outcome:
    outcomes = []
    for n_actions in range(2, MAX_REAL_ACTIONS + 1):
        claim, domain, shown = build(n_actions)
        outcomes.append(prove(claim, domain, shown, timeout, logic=None))
    return all_of(outcomes)


def argmax_condition_13_below_d_circ(timeout: float) -> Outcome:
    """Eq. (13), reals: for every d' in [0, d°) the lowest argmax of c d' Q_i + Q~_i is a~*_i;
    at d' = d° a~*_i is still a maximiser; with A_i(s) empty, for every d' >= 0; A <= 4."""

    def build(n: int) -> tuple[z3.BoolRef, list[z3.BoolRef], dict[str, z3.ExprRef]]:
        q_i, q_t, star, m, defs = _real_supremum(n)
        e = z3.Real("e")
        comp = [y + e * x for x, y in zip(q_i, q_t, strict=True)]
        below = z3.And(e >= 0, e < m)
        at = e == m
        claim = z3.And(
            z3.Implies(below, _real_argmax(comp) == star),
            z3.Implies(at, z3.And([c <= _real_select(comp, star) for c in comp])),
        )
        return claim, defs, {"e": e, "m": m}

    def build_empty(n: int) -> tuple[z3.BoolRef, list[z3.BoolRef], dict[str, z3.ExprRef]]:
        q_i = [z3.Real(f"q_i[{a}]") for a in range(n)]
        q_t = [z3.Real(f"q_tilde_i[{a}]") for a in range(n)]
        star = _real_argmax(q_t)
        e = z3.Real("e")
        empty = z3.And([x <= _real_select(q_i, star) for x in q_i])
        comp = [y + e * x for x, y in zip(q_i, q_t, strict=True)]
        return z3.Implies(z3.And(empty, e >= 0), _real_argmax(comp) == star), [], {"e": e}

    return all_of([_real_claim(build, timeout), _real_claim(build_empty, timeout)])


def inequality_14_supremum(timeout: float) -> Outcome:
    """Eq. (14), reals: it holds for every action and every d' in [0, d°]; every d' > d°
    violates it strictly for some action (d° is the supremum); A <= 4."""

    def build(n: int) -> tuple[z3.BoolRef, list[z3.BoolRef], dict[str, z3.ExprRef]]:
        q_i, q_t, star, m, defs = _real_supremum(n)
        e = z3.Real("e")
        qi_star, qt_star = _real_select(q_i, star), _real_select(q_t, star)
        holds = [e * x + y <= e * qi_star + qt_star for x, y in zip(q_i, q_t, strict=True)]
        violated = [e * x + y > e * qi_star + qt_star for x, y in zip(q_i, q_t, strict=True)]
        claim = z3.And(z3.Implies(z3.And(e >= 0, e <= m), z3.And(holds)),
                       z3.Implies(e > m, z3.Or(violated)))
        return claim, defs, {"e": e, "m": m}

    return _real_claim(build, timeout)


# Eq. (15) in binary64 ---------------------------------------------------------------------

MAX_FP_ACTIONS = 3


def _d_circ_cases(claim_of: Callable[[list[z3.FPRef], list[z3.FPRef], z3.FPRef],
                                     tuple[z3.BoolRef, list[z3.BoolRef]]],
                  timeout: float, max_actions: int = MAX_FP_ACTIONS) -> Outcome:
    outcomes = []
    for n_actions in range(1, max_actions + 1):
        q_i, q_t = _pair(n_actions)
        c = fp.var("c_i")
        claim, extra = claim_of(q_i, q_t, c)
        domain = [*_finite_rows(q_i, q_t), fp.coefficient_domain(c), *extra]
        outcomes.append(prove(claim, domain, {**_shown(q_i=q_i, q_t=q_t), "c_i": c}, timeout))
    return all_of(outcomes)


def d_circ_is_non_negative(timeout: float) -> Outcome:
    """Eq. (15): d° >= 0 and never NaN, every finite row pair and c_i >= 0, A <= 3."""

    def claim_of(q_i: list[z3.FPRef], q_t: list[z3.FPRef], c: z3.FPRef
                 ) -> tuple[z3.BoolRef, list[z3.BoolRef]]:
        return z3.fpGEQ(fp.d_circ(q_i, q_t, c), ZERO), []

    return _d_circ_cases(claim_of, timeout)


def d_circ_is_inf_exactly_in_the_listed_cases(timeout: float) -> Outcome:
    """Eq. (15): d° = +inf iff A_i(s) is empty, c_i == 0, every quotient of A_i(s) is +inf,
    or m / c_i overflows; A <= 3."""

    def claim_of(q_i: list[z3.FPRef], q_t: list[z3.FPRef], c: z3.FPRef
                 ) -> tuple[z3.BoolRef, list[z3.BoolRef]]:
        m = fp.min_ratio(q_i, q_t)
        conflicts = fp.in_conflict(q_i, q_t)
        listed = z3.Or(z3.Not(fp.any_of(conflicts)), z3.fpEQ(c, ZERO), z3.fpIsInf(m),
                       z3.fpIsInf(fp.div(m, c)))
        return z3.fpIsInf(fp.d_circ(q_i, q_t, c)) == listed, []

    return _d_circ_cases(claim_of, timeout)


def d_circ_is_zero_on_a_tie(timeout: float) -> Outcome:
    """Eq. (15) as the spec stated it: a conflicting action tied with a~*_i on Q~_i gives
    d° = 0 (false for c_i = 0: d° = +inf); A <= 2."""

    def claim_of(q_i: list[z3.FPRef], q_t: list[z3.FPRef], c: z3.FPRef
                 ) -> tuple[z3.BoolRef, list[z3.BoolRef]]:
        star_t = fp.select(q_t, fp.argmax(q_t))
        tie = fp.any_of([z3.And(k, z3.fpEQ(y, star_t))
                     for k, y in zip(fp.in_conflict(q_i, q_t), q_t, strict=True)])
        return z3.Implies(tie, fp.d_circ(q_i, q_t, c) == ZERO), []

    return _d_circ_cases(claim_of, timeout, 2)


def d_circ_is_zero_on_a_tie_with_positive_c(timeout: float) -> Outcome:
    """Eq. (15): with c_i > 0, a conflicting action tied with a~*_i on Q~_i gives d° == 0
    (+0.0, or -0.0 when the tie is -0.0 against +0.0); A <= 3."""

    def claim_of(q_i: list[z3.FPRef], q_t: list[z3.FPRef], c: z3.FPRef
                 ) -> tuple[z3.BoolRef, list[z3.BoolRef]]:
        star_t = fp.select(q_t, fp.argmax(q_t))
        tie = fp.any_of([z3.And(k, z3.fpEQ(y, star_t))
                     for k, y in zip(fp.in_conflict(q_i, q_t), q_t, strict=True)])
        return z3.Implies(tie, z3.fpIsZero(fp.d_circ(q_i, q_t, c))), [z3.fpGT(c, ZERO)]

    return _d_circ_cases(claim_of, timeout)


def _composite_with(q_i: list[z3.FPRef], q_t: list[z3.FPRef], c: z3.FPRef, d: z3.FPRef
                    ) -> list[z3.FPRef]:
    """Q~_i + c_i d Q_i in binary64: Q~_i(a) + fl(fl(c_i * d) * Q_i(a)) (the order of (5))."""
    return [fp.add(y, fp.mul(fp.mul(c, d), x)) for x, y in zip(q_i, q_t, strict=True)]


def d_circ_resolves_the_conflict(timeout: float) -> Outcome:
    """The user's invariant in binary64: with d_i := the computed d°, the lowest argmax of
    Q~_i + c_i d_i Q_i is a~*_i (false: at the supremum a conflicting action may tie)."""
    q_i, q_t = _pair(2)
    c = fp.var("c_i")
    dc = fp.d_circ(q_i, q_t, c)
    domain = [*_finite_rows(q_i, q_t), fp.coefficient_domain(c), fp.finite(dc),
              fp.any_of(fp.in_conflict(q_i, q_t))]
    claim = fp.argmax(_composite_with(q_i, q_t, c, dc)) == fp.argmax(q_t)
    return prove(claim, domain, {**_shown(q_i=q_i, q_t=q_t), "c_i": c, "d_circ": dc}, timeout)


def half_d_circ_resolves_the_conflict(timeout: float) -> Outcome:
    """Binary64: with d_i := fl(d° / 2), the lowest argmax of Q~_i + c_i d_i Q_i is a~*_i
    (false: rounding of the composite can still create the tie).

    The search for a counterexample is narrowed to c_i = 1, Q~_i = [1, 1 + 2^-52] and
    Q_i(s, .) in [1/32, 1/16], where a random search found one; a counterexample there is one
    of the claim.
    """
    q_i = fp.row("q_i", 2)
    q_t = [ONE, fp.const(1.0 + 2.0**-52)]
    c = ONE
    dc = fp.d_circ(q_i, q_t, c)
    half = fp.half(dc)
    box = [z3.And(z3.fpGEQ(x, fp.const(1 / 32)), z3.fpLEQ(x, fp.const(1 / 16))) for x in q_i]
    domain = [*box, fp.finite(dc), z3.fpGT(dc, ZERO), fp.any_of(fp.in_conflict(q_i, q_t))]
    claim = fp.argmax(_composite_with(q_i, q_t, c, half)) == fp.argmax(q_t)
    return prove(claim, domain, {**_shown(q_i=q_i, q_t=q_t), "c_i": c, "d": half}, timeout)


def m_over_c_differs_from_m_times_reciprocal(timeout: float) -> Outcome:
    """I-4: m / c_i and m * (1 / c_i) differ, e.g. m = 5, c_i = 3 (a witness, evaluated)."""
    start = time.perf_counter()
    ok = 5.0 / 3.0 != 5.0 * (1.0 / 3.0)
    return Outcome("proven" if ok else "refuted", time.perf_counter() - start,
                   {"5/3": (5.0 / 3.0).hex(), "5*(1/3)": (5.0 * (1.0 / 3.0)).hex()})


def halving_is_exact_when_a_difference_overflows(timeout: float) -> Outcome:
    """N-6: if fl(x - y) overflows for finite x, y, then fl(0.5 x) and fl(0.5 y) are exact and
    fl(0.5 x - 0.5 y) is finite."""
    x, y = fp.var("x"), fp.var("y")
    two = fp.const(2.0)
    hx, hy = fp.half(x), fp.half(y)
    claim = z3.And(fp.mul(two, hx) == x, fp.mul(two, hy) == y, fp.finite(fp.sub(hx, hy)))
    domain = [fp.finite(x), fp.finite(y), z3.fpIsInf(fp.sub(x, y))]
    return prove(claim, domain, {"x": x, "y": y}, timeout)


# Eq. (16) --------------------------------------------------------------------------------


def _d_domain(d: z3.FPRef, dc: z3.FPRef) -> list[z3.BoolRef]:
    """d_i finite >= 0; d°_i >= 0, +inf allowed (as ``update_d`` validates)."""
    return [fp.coefficient_domain(d), z3.Not(z3.fpIsNaN(dc)), z3.fpGEQ(dc, ZERO)]


def _delta_domain(delta: z3.FPRef) -> list[z3.BoolRef]:
    return [z3.fpGT(delta, ZERO), z3.fpLEQ(delta, ONE)]


def update_d_with_delta_one(timeout: float) -> Outcome:
    """Eq. (16), delta_i = 1: d_i := flush(d°_i) whenever d_i > d°_i."""
    d, dc = fp.var("d"), fp.var("d_circ")
    claim = z3.Implies(z3.fpGT(d, dc), fp.update_d(d, dc, ONE) == fp.flush_to_zero(dc))
    return prove(claim, _d_domain(d, dc), {"d": d, "d_circ": dc}, timeout)


def _raw_is_a_number(timeout: float) -> Outcome:
    """Lemma: for d_i > d°_i the unclamped sum of (16) is never NaN (its products are finite:
    both factors of each are at most 1 or finite), for every delta_i in (0, 1]."""
    d, dc, delta = fp.var("d"), fp.var("d_circ"), fp.var("delta")
    raw = fp.update_d_raw(d, dc, delta)
    domain = [*_d_domain(d, dc), *_delta_domain(delta), z3.fpGT(d, dc)]
    return prove(z3.Not(z3.fpIsNaN(raw)), domain, {"d": d, "d_circ": dc, "delta": delta},
                 timeout)


def _clamp_claim(
    claim_of: Callable[[z3.FPRef, z3.FPRef, z3.FPRef], z3.BoolRef], timeout: float
) -> Outcome:
    """A property of (16), ``fp.update_d`` = ``fp.settle_d`` of ``fp.update_d_raw``: shown for
    ``fp.settle_d`` of EVERY non-NaN value r (a superset of the values the sum can take), plus
    the lemma that ``fp.update_d_raw`` is never NaN."""
    d, dc, r = fp.var("d"), fp.var("d_circ"), fp.var("r")
    new = fp.settle_d(d, dc, r)
    domain = [*_d_domain(d, dc), z3.Not(z3.fpIsNaN(r))]
    bounds = prove(claim_of(d, dc, new), domain, {"d": d, "d_circ": dc, "r": r}, timeout)
    return all_of([bounds, _raw_is_a_number(timeout)])


def update_d_never_increases(timeout: float) -> Outcome:
    """Eq. (16): 0 <= d_new <= d_i, finite, for every d_i, d°_i and every delta_i in (0, 1]."""

    def claim_of(d: z3.FPRef, dc: z3.FPRef, new: z3.FPRef) -> z3.BoolRef:
        return z3.And(z3.fpLEQ(new, d), z3.fpGEQ(new, ZERO), fp.finite(new))

    return _clamp_claim(claim_of, timeout)


def update_d_stays_above_d_circ(timeout: float) -> Outcome:
    """Eq. (16): for d_i > d°_i, d_new >= d°_i, or d_new = 0.0 when d°_i < 2^-1022 (the flush);
    for d_i <= d°_i, d_new = d_i; every delta_i in (0, 1]."""

    def claim_of(d: z3.FPRef, dc: z3.FPRef, new: z3.FPRef) -> z3.BoolRef:
        flushed = z3.And(z3.fpIsZero(new), z3.fpLT(dc, fp.const(fp.SMALLEST_NORMAL)))
        return z3.If(z3.fpGT(d, dc), z3.Or(z3.fpGEQ(new, dc), flushed), new == d)

    return _clamp_claim(claim_of, timeout)


def _raw_stays_between(delta: float, products_normal: bool, timeout: float) -> Outcome:
    d, dc = fp.var("d"), fp.var("d_circ")
    w = fp.const(delta)
    raw = fp.update_d_raw(d, dc, w)
    domain = [fp.coefficient_domain(d), fp.finite(dc), z3.fpGEQ(dc, ZERO), z3.fpGT(d, dc)]
    if products_normal:
        domain += _normal_products(d, dc, w)
    claim = z3.And(z3.fpLEQ(raw, d), z3.fpGEQ(raw, dc))
    return prove(claim, domain, {"d": d, "d_circ": dc, "raw": raw}, timeout)


def _per_delta(deltas: tuple[float, ...], products_normal: bool) -> Check:
    def check(timeout: float) -> Outcome:
        outcomes = []
        for delta in deltas:
            o = _raw_stays_between(delta, products_normal, timeout)
            o = Outcome(o.status, o.seconds, {"delta": delta.hex(), **o.witness}, o.reason)
            outcomes.append(o)
            if o.status != "proven":
                break
        return all_of(outcomes)

    check.__doc__ = (
        f"Eq. (16) without the clamp, delta in {deltas}: fl(1-delta) d + delta d° lies in "
        f"[d°, d]{' when both products are normal' if products_normal else ''}."
    )
    return check


def _normal_products(d: z3.FPRef, dc: z3.FPRef, delta: z3.FPRef) -> list[z3.BoolRef]:
    """Both products of (16), fl(fl(1 - delta) d) and fl(delta d°), are normal."""
    return [z3.fpIsNormal(fp.mul(fp.sub(ONE, delta), d)), z3.fpIsNormal(fp.mul(delta, dc))]


def update_d_makes_strict_progress(timeout: float) -> Outcome:
    """Eq. (16) over ``fp.update_d``: d > d° with both products normal gives d_new < d, for the
    paper's deltas (false: when d - d° is a few ulps, the sum rounds back to d)."""
    outcomes = []
    for delta in PAPER_DELTAS:
        d, dc, w = fp.var("d"), fp.var("d_circ"), fp.const(delta)
        domain = [*_d_domain(d, dc), fp.finite(dc), z3.fpGT(d, dc), *_normal_products(d, dc, w)]
        o = prove(z3.fpLT(fp.update_d(d, dc, w), d), domain, {"d": d, "d_circ": dc}, timeout)
        outcomes.append(Outcome(o.status, o.seconds, {"delta": delta.hex(), **o.witness},
                                o.reason))
        if o.status != "proven":
            break
    return all_of(outcomes)


SPLIT_GAP_BITS = 8
"""The split proof of (16)'s interval covers d - d° >= fl(2^-8 d); the piece
[fl(2^-10 d), fl(2^-9 d)) was not decided in 90 s (bitwuzla 0.10, delta = 0.01)."""


def _interval_piece(d: z3.FPRef, dc: z3.FPRef, delta: float, piece: list[z3.BoolRef],
                    progress: bool, timeout: float) -> Outcome:
    """One piece of the split, for d > d° > 0 with both products normal, over ``fp.update_d``
    itself: the sum stays in [d°, d] and the clamp and flush leave it as it is; or, with
    ``progress``, d_new < d."""
    w = fp.const(delta)
    raw = fp.update_d_raw(d, dc, w)
    domain = [*_d_domain(d, dc), fp.finite(dc), z3.fpGT(dc, ZERO), z3.fpGT(d, dc),
              *_normal_products(d, dc, w), *piece]
    new = fp.update_d(d, dc, w)
    claim = (z3.fpLT(new, d) if progress else
             z3.And(z3.fpLEQ(raw, d), z3.fpGEQ(raw, dc), new == raw))
    return prove(claim, domain, {"d": d, "d_circ": dc, "raw": raw}, timeout)


def _gap_pieces(d: z3.FPRef, dc: z3.FPRef, gap_bits: int) -> list[tuple[str, list[z3.BoolRef]]]:
    """The pieces of the split, by where d° lies below d: d° < fl(d / 2); else (then
    d - d° is exact, Sterbenz) the first k = 2 .. gap_bits with d - d° >= fl(2^-k d).

    Each point of the domain d - d° >= fl(2^-gap_bits d) is in a piece: the pieces test the
    same computed thresholds, so they cover it whatever the thresholds' roundings are.
    """
    def below(k: int) -> z3.FPRef:
        return fp.mul(d, fp.const(2.0**-k))

    gap, near = fp.sub(d, dc), z3.fpGEQ(dc, below(1))
    out = [("d_circ < d/2", [z3.fpLT(dc, below(1))]),
           ("gap >= d/4", [near, z3.fpGEQ(gap, below(2))])]
    out += [(f"gap in [d/2^{k}, d/2^{k - 1})",
             [near, z3.fpGEQ(gap, below(k)), z3.fpLT(gap, below(k - 1))])
            for k in range(3, gap_bits + 1)]
    return out


def update_d_stays_between_split(delta: float, progress: bool = False,
                                 gap_bits: int = SPLIT_GAP_BITS) -> Check:
    """Eq. (16) over ``fp.update_d``: for d > d° > 0 with both products normal and
    d - d° >= fl(2^-gap_bits d), the unclamped sum lies in [d°, d] (so the clamp and the
    flush change nothing), or with ``progress`` d_new < d, decided in pieces
    (:func:`_gap_pieces`)."""

    def check(timeout: float) -> Outcome:
        d, dc = fp.var("d"), fp.var("d_circ")
        return pieces([
            (name, lambda part=part: _interval_piece(d, dc, delta, part, progress, timeout))
            for name, part in _gap_pieces(d, dc, gap_bits)
        ])

    check.__doc__ = update_d_stays_between_split.__doc__
    return check


def raw_update_stays_between(delta: float) -> Check:
    """The unclamped (16) stays in [d°, d] for this delta, over all binary64 d > d° >= 0."""
    return _per_delta((delta,), products_normal=False)


def raw_update_stays_between_for_normal_products(delta: float) -> Check:
    """The unclamped (16) stays in [d°, d] for this delta when both products are normal."""
    return _per_delta((delta,), products_normal=True)


# Eq. (16) in the exact model of ulps.py, in units of ulp(d) -------------------------------

CONTRACTION_ULPS = 4
"""P-65's rounding allowance: d_new - d° <= (1 - delta)(d - d°) + 4 * 2^-53 d."""


def _model_goal(mod: ulps.Model, delta: float, goals: tuple[str, ...]) -> z3.BoolRef:
    """In units of ulp(d): ``"interval"``, the unclamped sum lies in [d°, d];
    ``"contraction"``, the clamped result d_new = ``ulps.clamped`` satisfies
    d_new - d° <= (1 - delta)(d - d°) + 4 2^-53 d (delta its binary64 value)."""
    m = z3.ToReal(mod.m)
    goal = []
    if "interval" in goals:
        goal += [mod.raw >= mod.d_circ, mod.raw <= m]
    if "contraction" in goals:
        rate = z3.RealVal(1 - Fraction(delta))
        allowance = z3.RealVal(Fraction(CONTRACTION_ULPS, 2**53)) * m
        goal.append(ulps.clamped(mod) - mod.d_circ <= rate * (m - mod.d_circ) + allowance)
    return z3.And(*goal)


def _model_piece(delta: float, placement: str, goals: tuple[str, ...], timeout: float
                 ) -> Outcome:
    """One placement of d° (``ulps.PLACEMENTS``): the goal for every combination of the three
    roundings' cases, each combination a z3 query in linear integer/real arithmetic (one
    query with the cases as disjunctions was not decided in 60 s)."""
    mod = ulps.model(delta, placement)
    goal = _model_goal(mod, delta, goals)
    shown = {"M": mod.m, "d_circ": mod.d_circ, "p1": mod.p1, "p2": mod.p2, "raw": mod.raw}
    outcomes = []
    for name, case in mod.combinations():
        o = prove(z3.Implies(z3.And(*case), goal), mod.domain, shown, timeout, logic=None)
        outcomes.append(o)
        if o.status != "proven":
            return Outcome(o.status, sum(x.seconds for x in outcomes),
                           {"cases": name, **o.witness}, o.reason)
    return all_of(outcomes)


def _settle_is_the_clamp(delta: float, timeout: float) -> Outcome:
    """For d > d° with fl(delta d°) normal and every non-NaN r (the sum of two normal products
    is never NaN; +inf included), ``fp.settle_d`` (the clamp and the flush of (16)) returns d
    if r > d, d° if r < d°, else r, as ``ulps.clamped`` does: d° >= fl(delta d°) is normal, so
    nothing flushes. bitwuzla (z3 took 19 s for delta = 0.005)."""
    d, dc, r = fp.var("d"), fp.var("d_circ"), fp.var("r")
    domain = [*_d_domain(d, dc), fp.finite(dc), z3.fpGT(d, dc), z3.Not(z3.fpIsNaN(r)),
              z3.fpIsNormal(fp.mul(fp.const(delta), dc))]
    clamped = z3.If(z3.fpGT(r, d), d, z3.If(z3.fpLT(r, dc), dc, r))
    return prove(fp.settle_d(d, dc, r) == clamped, domain, {"d": d, "d_circ": dc, "r": r},
                 timeout, solver="bitwuzla")


def update_d_in_units_of_ulp(delta: float, goals: tuple[str, ...] = ("interval",)) -> Check:
    """Eq. (16) for d > d° > 0 with both products normal, in the exact model of ``ulps.py``
    (:func:`_model_goal`): ``"interval"``, the unclamped sum lies in [d°, d];
    ``"contraction"``, d_new - d° <= (1 - delta)(d - d°) + 4 2^-53 d, where d_new is the
    model's clamp of the sum because ``fp.settle_d`` is that clamp here (a binary64 piece). One
    piece per placement of d°, each every combination of the roundings' cases."""

    def check(timeout: float) -> Outcome:
        named: list[tuple[str, Callable[[], Outcome]]] = [
            (p, lambda p=p: _model_piece(delta, p, goals, timeout)) for p in ulps.PLACEMENTS
        ]
        if "contraction" in goals:
            named.append(("settle_d is the clamp", lambda: _settle_is_the_clamp(delta, timeout)))
        return pieces(named)

    check.__doc__ = update_d_in_units_of_ulp.__doc__
    return check


# Randomness (I-11, I-15) -------------------------------------------------------------------


def _uniform(z: z3.BitVecRef) -> z3.FPRef:
    """U = (z >> 11) * 2^-53 (exact: a 53-bit integer converts exactly)."""
    return fp.mul(z3.fpToFPUnsigned(fp.RNE, z3.LShR(z, 11), fp.F64), fp.const(2.0**-53))


def uniform_is_in_unit_interval(timeout: float) -> Outcome:
    """I-11: for every 64-bit output z, U = (z >> 11) 2^-53 is in [0, 1) and a multiple of
    2^-53; epsilon-greedy with epsilon = 0 never explores (U < 0 is impossible)."""
    z = z3.BitVec("z", 64)
    u = _uniform(z)
    scaled = fp.mul(u, fp.const(2.0**53))
    claim = z3.And(z3.fpGEQ(u, ZERO), z3.fpLT(u, ONE), z3.Not(z3.fpLT(u, ZERO)),
                   z3.fpRoundToIntegral(z3.RTZ(), scaled) == scaled)
    return prove(claim, [], {"z": z}, timeout, logic="QF_FPBV")


def splitmix_state_after_k_draws(timeout: float) -> Outcome:
    """I-11: after k draws the state is seed + k * 0x9E3779B97F4A7C15 mod 2^64 (the induction
    step, for every seed and k; k = 0 holds by definition)."""
    seed, k = z3.BitVec("seed", 64), z3.BitVec("k", 64)
    gamma = z3.BitVecVal(rng.GOLDEN_GAMMA, 64)
    claim = (seed + k * gamma) + gamma == seed + (k + 1) * gamma
    return prove(claim, [], {"seed": seed, "k": k}, timeout, logic="QF_BV")


MAX_DRAW_ACTIONS = 4


def _total(weights: list[z3.FPRef]) -> z3.FPRef:
    total = weights[0]
    for w in weights[1:]:
        total = fp.add(total, w)
    return total


def _pick_at(weights: list[z3.FPRef], threshold: z3.FPRef) -> z3.BitVecRef:
    """The search of I-11 for a given threshold: lowest a with threshold < w_0 + .. + w_a."""
    hits = []
    running = weights[0]
    for a, w in enumerate(weights):
        running = w if a == 0 else fp.add(running, w)
        hits.append(z3.fpLT(threshold, running))
    pick: z3.BitVecRef = fp.index(len(weights) - 1)
    for a in reversed(range(len(weights))):
        pick = z3.If(hits[a], fp.index(a), pick)
    return pick


def _softmax_pick(weights: list[z3.FPRef], u: z3.FPRef) -> z3.BitVecRef:
    """The draw of I-11 on given weights: lowest a with fl(u * tot) < w_0 + .. + w_a."""
    return _pick_at(weights, fp.mul(u, _total(weights)))


def _weight_domain(weights: list[z3.FPRef]) -> list[z3.BoolRef]:
    return [z3.And(z3.fpGEQ(w, ZERO), z3.fpLEQ(w, ONE)) for w in weights]


def _u_domain(u: z3.FPRef) -> list[z3.BoolRef]:
    return [z3.fpGEQ(u, ZERO), z3.fpLT(u, ONE)]


def softmax_draw_is_monotone_in_the_threshold(timeout: float) -> Outcome:
    """I-11: the drawn action is non-decreasing in the threshold t = fl(U tot), for all weights
    in [0, 1] and all t1 <= t2 (every value, which covers every fl(U tot)); A <= 4."""
    outcomes = []
    for n in range(1, MAX_DRAW_ACTIONS + 1):
        w = fp.row("w", n)
        t1, t2 = fp.var("t1"), fp.var("t2")
        domain = [*_weight_domain(w), z3.Not(z3.fpIsNaN(t1)), z3.Not(z3.fpIsNaN(t2)),
                  z3.fpLEQ(t1, t2)]
        claim = z3.ULE(_pick_at(w, t1), _pick_at(w, t2))
        outcomes.append(prove(claim, domain, {**_shown(w=w), "t1": t1, "t2": t2}, timeout,
                              logic="QF_FPBV"))
    return all_of(outcomes)


def softmax_never_draws_a_zero_weight(timeout: float) -> Outcome:
    """I-11: an action of weight 0 is drawn only as the last-action fallback; weights in
    [0, 1], A <= 4. Two steps: the threshold fl(U tot) is >= 0 for U in [0, 1); and for every
    threshold t >= 0 the search never stops at a weight-0 action before the last."""
    outcomes = []
    for n in range(1, MAX_DRAW_ACTIONS + 1):
        w = fp.row("w", n)
        u, t = fp.var("u"), fp.var("t")
        threshold = fp.mul(u, _total(w))
        outcomes.append(prove(z3.fpGEQ(threshold, ZERO), [*_weight_domain(w), *_u_domain(u)],
                              {**_shown(w=w), "u": u}, timeout, logic="QF_FPBV"))
        pick = _pick_at(w, t)
        claim = z3.Or(z3.fpGT(fp.select(w, pick), ZERO), pick == fp.index(n - 1))
        outcomes.append(prove(claim, [*_weight_domain(w), z3.fpGEQ(t, ZERO)],
                              {**_shown(w=w), "t": t}, timeout, logic="QF_FPBV"))
    return all_of(outcomes)


MAX_EPSILON_ACTIONS = 8


def _explore_index(u: z3.FPRef, epsilon: z3.FPRef, n: int) -> z3.FPRef:
    """floor(fl(fl(u / epsilon) * A)) of I-15, before the cap min(A - 1, .)."""
    return z3.fpRoundToIntegral(z3.RTZ(), fp.mul(fp.div(u, epsilon), fp.const(float(n))))


def epsilon_cap_never_binds(timeout: float) -> Outcome:
    """I-15: for every A <= 8, every U of the generator and epsilon in (0, 1] with U < epsilon,
    floor(fl(fl(U / epsilon) * A)) <= A - 1: the cap min(A - 1, .) never changes the action."""
    z = z3.BitVec("z", 64)
    u, epsilon = _uniform(z), fp.var("epsilon")
    outcomes = []
    for n in range(1, MAX_EPSILON_ACTIONS + 1):
        domain = [*_delta_domain(epsilon), z3.fpLT(u, epsilon)]
        claim = z3.fpLEQ(_explore_index(u, epsilon, n), fp.const(float(n - 1)))
        outcomes.append(prove(claim, domain, {"U": u, "epsilon": epsilon}, timeout,
                              logic="QF_FPBV"))
    return all_of(outcomes)


# The subgoal graph, R_i and the update order (I-6, I-8), enumerated ------------------------


def labelled_dags(n: int) -> list[tuple[tuple[int, int], ...]]:
    """Every DAG on the subgoals 0..n-1, as its sorted edge tuple (each subgoal without an
    outgoing edge leads to F): 1, 1, 3, 25, 543, 29281 for n = 0..5."""
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    seen: set[tuple[tuple[int, int], ...]] = set()
    for perm in itertools.permutations(range(n)):
        rank = {v: k for k, v in enumerate(perm)}
        forward = [p for p in pairs if rank[p[0]] < rank[p[1]]]
        for mask in range(1 << len(forward)):
            seen.add(tuple(sorted(p for k, p in enumerate(forward) if mask >> k & 1)))
    return sorted(seen)


def _closure(n: int, edges: tuple[tuple[int, int], ...]) -> list[frozenset[int]]:
    reach = [[False] * n for _ in range(n)]
    for i, j in edges:
        reach[i][j] = True
    for k in range(n):
        for i in range(n):
            for j in range(n):
                reach[i][j] = reach[i][j] or (reach[i][k] and reach[k][j])
    return [frozenset(j for j in range(n) if reach[i][j]) for i in range(n)]


def _lowest_index_order(downstream: list[frozenset[int]]) -> tuple[int, ...]:
    taken: list[int] = []
    while len(taken) < len(downstream):
        taken.append(min(i for i, r in enumerate(downstream)
                         if i not in taken and r <= set(taken)))
    return tuple(taken)


def _graph_problems(n: int, edges: tuple[tuple[int, int], ...], part: str) -> list[str]:
    names = [f"s{i}" for i in range(n)]
    g = SubgoalGraph.from_indices(names, [list(e) for e in edges])
    closure = _closure(n, edges)
    problems = []
    if part == "downstream":
        if [g.downstream(i) for i in range(n)] != closure:
            problems.append("R_i is not the transitive closure")
        if any(i in g.downstream(i) for i in range(n)):
            problems.append("i in R_i")
    elif part == "order":
        order = g.update_order()
        position = {i: k for k, i in enumerate(order)}
        flipped = SubgoalGraph.from_indices(names, [list(e) for e in reversed(edges)])
        if sorted(order) != list(range(n)):
            problems.append("the order is not a permutation")
        elif any(position[j] > position[i] for i in range(n) for j in closure[i]):
            problems.append("some j in R_i comes after i")
        if order != _lowest_index_order(closure):
            problems.append("not the lowest-index rule")
        if flipped.update_order() != order:
            problems.append("depends on the edge listing")
    else:
        text_graph = SubgoalGraph.parse(g.to_text())
        if set(text_graph.digraph.edges) != set(g.digraph.edges):
            problems.append("to_text changes the edges")
        if SubgoalGraph.parse(text_graph.to_text()) != text_graph:
            problems.append("a graph from text does not read back with its indices")
    return problems


def graph_rules_for_every_dag(max_nodes: int, part: str) -> Check:
    """One part (``downstream``, ``order``, ``text``) of the graph rules, for every DAG with
    up to ``max_nodes`` subgoals."""

    def check(timeout: float) -> Outcome:
        cases = [(n, e) for n in range(max_nodes + 1) for e in labelled_dags(n)]

        def one(case: object) -> dict[str, str] | None:
            n, edges = case  # type: ignore[misc]
            problems = _graph_problems(n, edges, part)
            if not problems:
                return None
            return {"edges": str(list(edges)), "problems": "; ".join(problems)}

        return enumerate_cases(cases, one)

    check.__doc__ = f"The graph rules ({part}) for every DAG with up to {max_nodes} subgoals."
    return check


def order_matters_example(timeout: float) -> Outcome:
    """order.md's example: key2 harmful (d° = 0.5), then key1 redundant; stale: key1 harmful."""
    import numpy as np

    from subgoal_rl.control import Verdict, control_step

    start = time.perf_counter()
    g = SubgoalGraph.parse("key1 -> key2 -> F")
    q = np.array([1.0, 0.0])
    q_sub = np.array([[0.5, 0.2], [0.0, 2.0]])
    ones = np.ones(2)
    result = control_step(q, q_sub, ones, ones, g, 0.5, (1.0, 1.0))
    verdicts = {x.subgoal: (x.verdict, x.d_circ) for x in result.decisions}
    stale = eq.q_tilde(q, q_sub, ones, ones, g.downstream(0))
    ok = (
        [x.subgoal for x in result.decisions] == [1, 0]
        and verdicts[1] == (Verdict.HARMFUL, 0.5)
        and verdicts[0][0] == Verdict.REDUNDANT
        and eq.is_harmful(q_sub[0], stale)
    )
    return Outcome("proven" if ok else "refuted", time.perf_counter() - start,
                   {} if ok else {"decisions": str(result.decisions)})


def draws_return_valid_actions(timeout: float) -> Outcome:
    """I-11, I-15: the softmax draw (A <= 4, weights in [0, 1]) and epsilon-greedy's explore
    branch (A <= 8, every U of the generator, epsilon in (0, 1]) return an action in 0..A-1."""
    outcomes = []
    for n in range(1, MAX_DRAW_ACTIONS + 1):
        w, u = fp.row("w", n), fp.var("u")
        claim = z3.ULE(_softmax_pick(w, u), fp.index(n - 1))
        outcomes.append(prove(claim, [*_weight_domain(w), *_u_domain(u)], {"u": u}, timeout,
                              logic="QF_FPBV"))
    z = z3.BitVec("z", 64)
    u, epsilon = _uniform(z), fp.var("epsilon")
    for n in range(1, MAX_EPSILON_ACTIONS + 1):
        index = _explore_index(u, epsilon, n)
        capped = z3.If(z3.fpLT(index, fp.const(float(n - 1))), index, fp.const(float(n - 1)))
        claim = z3.And(z3.fpGEQ(capped, ZERO), z3.fpLEQ(capped, fp.const(float(n - 1))),
                       fp.finite(index))
        domain = [*_delta_domain(epsilon), z3.fpLT(u, epsilon)]
        outcomes.append(prove(claim, domain, {"U": u, "epsilon": epsilon}, timeout,
                              logic="QF_FPBV"))
    return all_of(outcomes)


# Extension E-1 on the paper's worlds (extensions.md) -------------------------------------

PAPER_ALPHA = 0.05


def update_is_monotone(timeout: float) -> Outcome:
    """Eqs. (3)(4), the step lemma that an induction for P-58 would need: for 0 < alpha <= 1,
    0 <= gamma < 1 and finite q <= q', r <= r', max <= max', the binary64 update is
    non-decreasing, upd(q, r, max) <= upd(q', r', max'), and so is the terminal update
    (target = r). False.

    Decided on a sub-domain, so that a counterexample is one of the lemma on every wider
    domain: the paper's alpha = 0.05, the terminal step into the goal (target r = r' = 1, the
    same for Q and Q_F) and q < q' in [0, 1]. q appears twice with opposite
    signs in fl(q + fl(alpha fl(t - q))): the rounding of fl(t - q) can drop more than the
    (1 - alpha) (q' - q) that the exact combination gains.
    """
    q, q2 = fp.var("q"), fp.var("q_prime")
    alpha = fp.const(PAPER_ALPHA)
    new, new2 = (fp.q_learning_update(x, ONE, None, alpha, ZERO) for x in (q, q2))
    unit = [z3.And(z3.fpGEQ(x, ZERO), z3.fpLEQ(x, ONE)) for x in (q, q2)]
    return prove(z3.fpLEQ(new, new2), [*unit, z3.fpLT(q, q2)],
                 {"q": q, "q_prime": q2, "result": new, "result_prime": new2}, timeout)
