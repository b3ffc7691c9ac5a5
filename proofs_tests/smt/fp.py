"""The normative binary64 arithmetic of each equation, encoded in z3's floating-point theory.

One encoding per equation, in exactly the order of ``spec/numerics.md`` (N-1 .. N-6): Float64,
round-to-nearest-even, products before sums, sums in ascending index, the explicit flush of
N-4. Every encoding takes z3 terms (symbolic or concrete) and returns z3 terms, so the same
function is used to state a claim over ALL binary64 inputs and, on concrete values, to check
against the Python function that the encoding has not drifted from the code
(``proofs_tests/proofs/test_smt_encodings.py``).

Rows are Python lists of z3 terms, one per action. The arithmetic of (5)(6) is elementwise:
each action's value is computed from that action's entries alone, so a claim proven for one
action holds for every action of every A.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence

import z3

F64 = z3.Float64()
RNE = z3.RNE()
SMALLEST_NORMAL = 2.2250738585072014e-308

Term = z3.FPRef
Row = Sequence[z3.FPRef]


def const(x: float) -> z3.FPRef:
    """The binary64 constant ``x``, bit for bit (a Python float is a binary64 number)."""
    (bits,) = struct.unpack("<Q", struct.pack("<d", x))
    return z3.fpBVToFP(z3.BitVecVal(bits, 64), F64)


def any_of(terms: Sequence[z3.BoolRef]) -> z3.BoolRef:
    """The disjunction (a single term as itself: bitwuzla rejects a one-argument ``or``)."""
    return terms[0] if len(terms) == 1 else z3.Or(*terms)


def every(terms: Sequence[z3.BoolRef]) -> z3.BoolRef:
    """The conjunction (a single term as itself)."""
    return terms[0] if len(terms) == 1 else z3.And(*terms)


def var(name: str) -> z3.FPRef:
    """A symbolic binary64 value."""
    return z3.FP(name, F64)


def row(name: str, n_actions: int) -> list[z3.FPRef]:
    """A symbolic row of ``n_actions`` binary64 values, ``name[0] .. name[A-1]``."""
    return [var(f"{name}[{a}]") for a in range(n_actions)]


def finite(x: z3.FPRef) -> z3.BoolRef:
    """x is neither NaN nor an infinity (zeros, subnormals and normals)."""
    return z3.Not(z3.Or(z3.fpIsNaN(x), z3.fpIsInf(x)))


def coefficient_domain(x: z3.FPRef) -> z3.BoolRef:
    """The domain of c_i and d_i (N-7): finite and >= 0 (so -0.0 is allowed, as in Python)."""
    return z3.And(finite(x), z3.fpGEQ(x, const(0.0)))


def mul(x: z3.FPRef, y: z3.FPRef) -> z3.FPRef:
    """fl(x * y)."""
    return z3.fpMul(RNE, x, y)


def add(x: z3.FPRef, y: z3.FPRef) -> z3.FPRef:
    """fl(x + y)."""
    return z3.fpAdd(RNE, x, y)


def sub(x: z3.FPRef, y: z3.FPRef) -> z3.FPRef:
    """fl(x - y)."""
    return z3.fpSub(RNE, x, y)


def div(x: z3.FPRef, y: z3.FPRef) -> z3.FPRef:
    """fl(x / y)."""
    return z3.fpDiv(RNE, x, y)


def flush_to_zero(x: z3.FPRef) -> z3.FPRef:
    """N-4: ``0.0 if x < 2.2250738585072014e-308 else x`` (as ``equations.flush_to_zero``)."""
    return z3.If(z3.fpLT(x, const(SMALLEST_NORMAL)), const(0.0), x)


def reduce_c(c_i: z3.FPRef, beta: z3.FPRef) -> z3.FPRef:
    """Eq. (11): flush(fl(beta * c_i))."""
    return flush_to_zero(mul(beta, c_i))


def update_d_raw(d_i: z3.FPRef, d_circ_i: z3.FPRef, delta_i: z3.FPRef) -> z3.FPRef:
    """Eq. (16) before the clamp: fl(fl(fl(1 - delta) * d) + fl(delta * d°))."""
    weight = sub(const(1.0), delta_i)
    return add(mul(weight, d_i), mul(delta_i, d_circ_i))


def settle_d(d_i: z3.FPRef, d_circ_i: z3.FPRef, raw: z3.FPRef) -> z3.FPRef:
    """Eq. (16) after the sum: if d > d°, flush(d if raw > d else (d° if raw < d° else raw)),
    else d (the clamp of N-9 and the flush of N-4), for any value ``raw``."""
    clamped = z3.If(z3.fpGT(raw, d_i), d_i, z3.If(z3.fpLT(raw, d_circ_i), d_circ_i, raw))
    return z3.If(z3.fpGT(d_i, d_circ_i), flush_to_zero(clamped), d_i)


def update_d(d_i: z3.FPRef, d_circ_i: z3.FPRef, delta_i: z3.FPRef) -> z3.FPRef:
    """Eq. (16) (as ``equations.update_d``): :func:`settle_d` of :func:`update_d_raw`."""
    return settle_d(d_i, d_circ_i, update_d_raw(d_i, d_circ_i, delta_i))


def weighted_sum(
    q_a: z3.FPRef, terms: Sequence[tuple[z3.FPRef, z3.FPRef, z3.FPRef]]
) -> z3.FPRef:
    """One action of (5)(6): v = q[a]; v = fl(v + fl(fl(c_i * d_i) * q_i[a])), ascending i.

    Args:
        q_a: Q(s, a).
        terms: (c_i, d_i, Q_i(s, a)) for the summed subgoals, in ascending i.
    """
    v = q_a
    for c_i, d_i, q_ia in terms:
        v = add(v, term(c_i, d_i, q_ia))
    return v


def term(c_i: z3.FPRef, d_i: z3.FPRef, q_ia: z3.FPRef) -> z3.FPRef:
    """One term of (5)(6): fl(fl(c_i * d_i) * Q_i(s, a))."""
    return mul(mul(c_i, d_i), q_ia)


def half(x: z3.FPRef) -> z3.FPRef:
    """fl(0.5 * x), the halved operand of N-6."""
    return mul(const(0.5), x)


INDEX_BITS = 8
"""Action indices are 8-bit vectors (bitwuzla has no integers)."""


def index(a: int) -> z3.BitVecRef:
    """The action index ``a`` as a term."""
    return z3.BitVecVal(a, INDEX_BITS)


def argmax(values: Row) -> z3.BitVecRef:
    """Eqs. (7)(8), N-3: the lowest index of a maximum (strict > scan from action 0)."""
    best: z3.BitVecRef = index(0)
    best_value = values[0]
    for a in range(1, len(values)):
        better = z3.fpGT(values[a], best_value)
        best = z3.If(better, index(a), best)
        best_value = z3.If(better, values[a], best_value)
    return best


def select(values: Row, at: z3.BitVecRef) -> z3.FPRef:
    """values[at] for a symbolic index in 0 .. A-1."""
    out = values[0]
    for a in range(1, len(values)):
        out = z3.If(at == index(a), values[a], out)
    return out


def in_conflict(q_i: Row, q_tilde_i: Row) -> list[z3.BoolRef]:
    """Eq. (15)'s set A_i(s), as one condition per action: Q_i(a) > Q_i(a~*_i)."""
    star_value = select(q_i, argmax(q_tilde_i))
    return [z3.fpGT(q_ia, star_value) for q_ia in q_i]


def preconditions_hold(q_i: Row, q_tilde_i: Row) -> z3.BoolRef:
    """Eq. (9): some Q_i(s, a) > 0 and some Q~_i(s, a) > 0."""
    zero = const(0.0)
    return z3.And(any_of([z3.fpGT(x, zero) for x in q_i]),
                  any_of([z3.fpGT(x, zero) for x in q_tilde_i]))


def is_redundant(q_i: Row, q_tilde_i: Row) -> z3.BoolRef:
    """Eq. (10) in the form of I-3: (9) and A_i(s) empty."""
    return z3.And(preconditions_hold(q_i, q_tilde_i), z3.Not(any_of(in_conflict(q_i, q_tilde_i))))


def is_harmful(q_i: Row, q_tilde_i: Row) -> z3.BoolRef:
    """Eq. (12) in the form of I-3: (9) and A_i(s) non-empty."""
    return z3.And(preconditions_hold(q_i, q_tilde_i), any_of(in_conflict(q_i, q_tilde_i)))


def _ratio(qt_star: z3.FPRef, qt_a: z3.FPRef, qi_a: z3.FPRef, qi_star: z3.FPRef) -> z3.FPRef:
    """One quotient of (15), recomputed from halved operands if a difference overflowed (N-6)."""
    num = sub(qt_star, qt_a)
    den = sub(qi_a, qi_star)
    overflow = z3.Or(z3.fpIsInf(num), z3.fpIsInf(den))
    num = z3.If(overflow, sub(half(qt_star), half(qt_a)), num)
    den = z3.If(overflow, sub(half(qi_a), half(qi_star)), den)
    return div(num, den)


def min_ratio(q_i: Row, q_tilde_i: Row) -> z3.FPRef:
    """m of (15) (I-4): the minimum over A_i(s), ascending, strict <, from m = +inf."""
    star = argmax(q_tilde_i)
    qi_star = select(q_i, star)
    qt_star = select(q_tilde_i, star)
    m = z3.fpPlusInfinity(F64)
    for a, conflict in enumerate(in_conflict(q_i, q_tilde_i)):
        ratio = _ratio(qt_star, q_tilde_i[a], q_i[a], qi_star)
        m = z3.If(z3.And(conflict, z3.fpLT(ratio, m)), ratio, m)
    return m


def d_circ(q_i: Row, q_tilde_i: Row, c_i: z3.FPRef) -> z3.FPRef:
    """Eq. (15) (I-4, N-6): +inf if c_i == 0 or m == +inf, else fl(m / c_i)."""
    m = min_ratio(q_i, q_tilde_i)
    inf = z3.fpPlusInfinity(F64)
    return z3.If(z3.Or(z3.fpEQ(c_i, const(0.0)), z3.fpIsInf(m)), inf, div(m, c_i))


def q_learning_update(
    q_sa: z3.FPRef, reward: z3.FPRef, max_next: z3.FPRef | None, alpha: z3.FPRef, gamma: z3.FPRef
) -> z3.FPRef:
    """Eqs. (3)(4): :func:`q_step` of the :func:`q_target`."""
    return q_step(q_sa, q_target(reward, max_next, gamma), alpha)


def q_target(reward: z3.FPRef, max_next: z3.FPRef | None, gamma: z3.FPRef) -> z3.FPRef:
    """The target of (3)(4): r, or fl(r + fl(gamma * max_next)) when not terminal."""
    return reward if max_next is None else add(reward, mul(gamma, max_next))


def q_step(q_sa: z3.FPRef, target: z3.FPRef, alpha: z3.FPRef) -> z3.FPRef:
    """The step of (3)(4): fl(q + fl(alpha * fl(target - q)))."""
    return add(q_sa, mul(alpha, sub(target, q_sa)))


def to_float(term: z3.ExprRef, model: z3.ModelRef | None = None) -> float:
    """The Python float of a binary64 term, evaluated in ``model`` (or simplified if None)."""
    def evaluate(t: z3.ExprRef) -> z3.ExprRef:
        return model.eval(t, model_completion=True) if model else z3.simplify(t)

    if z3.is_true(evaluate(z3.fpIsNaN(term))):
        return math.nan  # fpToIEEEBV of a NaN is left unspecified by z3
    value = evaluate(z3.fpToIEEEBV(term))
    assert isinstance(value, z3.BitVecNumRef)
    (x,) = struct.unpack("<d", struct.pack("<Q", value.as_long()))
    return float(x)
