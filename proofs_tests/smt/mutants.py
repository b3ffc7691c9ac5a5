"""Planted wrong encodings: each proof must be able to fail.

A mutant replaces one encoding (a function of ``fp``, a helper of ``checks`` or a method of the
code an enumeration runs) by a plausible wrong one. The register names, for each proven claim,
the mutants its query refutes (``Claim.mutants``); ``python -m proofs_tests.smt --mutants``
runs them and ``proofs_tests/proofs/test_proofs.py`` checks that each one is refuted. A claim whose
query refutes every mutant of its encoding has a proof that carries weight; a claim "by
construction" has none by definition (its statement is the encoding's form).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import z3

from proofs_tests.smt import checks, fp, ulps
from subgoal_rl import equations
from subgoal_rl.graph import SubgoalGraph

ZERO = fp.const(0.0)


@dataclass(frozen=True)
class Mutant:
    """A wrong encoding: ``attribute`` of ``owner`` replaced by ``build(original)``."""

    description: str
    owner: Any
    attribute: str
    build: Callable[[Any], Any]


def _weighted_sum_forgets_d(_: Any) -> Any:
    def wrong(q_a: z3.FPRef, terms: Any) -> z3.FPRef:
        v = q_a
        for c_i, _d_i, q_ia in terms:
            v = fp.add(v, fp.mul(c_i, q_ia))
        return v

    return wrong


def _weighted_sum_divides(_: Any) -> Any:
    def wrong(q_a: z3.FPRef, terms: Any) -> z3.FPRef:
        v = q_a
        for c_i, d_i, q_ia in terms:
            v = fp.add(v, fp.div(q_ia, fp.mul(c_i, d_i)))
        return v

    return wrong


def _argmax_highest(_: Any) -> Any:
    def wrong(values: fp.Row) -> z3.BitVecRef:
        best: z3.BitVecRef = fp.index(0)
        best_value = values[0]
        for a in range(1, len(values)):
            better = z3.fpGEQ(values[a], best_value)
            best = z3.If(better, fp.index(a), best)
            best_value = z3.If(better, values[a], best_value)
        return best

    return wrong


def _conflict_geq(_: Any) -> Any:
    def wrong(q_i: fp.Row, q_tilde_i: fp.Row) -> list[z3.BoolRef]:
        star_value = fp.select(q_i, fp.argmax(q_tilde_i))
        return [z3.fpGEQ(q_ia, star_value) for q_ia in q_i]

    return wrong


def _preconditions_geq(_: Any) -> Any:
    def wrong(q_i: fp.Row, q_tilde_i: fp.Row) -> z3.BoolRef:
        return z3.And(fp.any_of([z3.fpGEQ(x, ZERO) for x in q_i]),
                      fp.any_of([z3.fpGEQ(x, ZERO) for x in q_tilde_i]))

    return wrong


def _redundant_literal(_: Any) -> Any:
    def wrong(q_i: fp.Row, q_tilde_i: fp.Row) -> z3.BoolRef:
        return z3.And(fp.preconditions_hold(q_i, q_tilde_i),
                      fp.argmax(q_i) == fp.argmax(q_tilde_i))

    return wrong


def _flush_threshold_doubled(_: Any) -> Any:
    def wrong(x: z3.FPRef) -> z3.FPRef:
        return z3.If(z3.fpLT(x, fp.const(2 * fp.SMALLEST_NORMAL)), ZERO, x)

    return wrong


def _reduce_c_divides(_: Any) -> Any:
    return lambda c_i, beta: fp.flush_to_zero(fp.div(c_i, beta))


def _settle_unclamped(_: Any) -> Any:
    return lambda d_i, d_circ_i, raw: z3.If(z3.fpGT(d_i, d_circ_i), fp.flush_to_zero(raw), d_i)


def _raw_never_moves(_: Any) -> Any:
    return lambda d_i, d_circ_i, delta_i: d_i


def _raw_moves_away(_: Any) -> Any:
    def wrong(d_i: z3.FPRef, d_circ_i: z3.FPRef, delta_i: z3.FPRef) -> z3.FPRef:
        return fp.sub(fp.mul(fp.add(fp.const(1.0), delta_i), d_i), fp.mul(delta_i, d_circ_i))

    return wrong


def _model_weight_off(_: Any) -> Any:
    return lambda delta: 1 - Fraction(delta) + Fraction(1, 2**40)


def _model_sum_rounded_up(_: Any) -> Any:
    return lambda s, raw: ulps.rounds_to(s, raw, "raw", ulps.SUM_WINDOW, offset=1)


def _model_pulls_towards_d(_: Any) -> Any:
    return lambda delta, d, d_circ: delta * d


def _half_is_a_third(_: Any) -> Any:
    return lambda x: fp.div(x, fp.const(3.0))


def _ratio_without_halving(_: Any) -> Any:
    def wrong(qt_star: z3.FPRef, qt_a: z3.FPRef, qi_a: z3.FPRef, qi_star: z3.FPRef) -> z3.FPRef:
        return fp.div(fp.sub(qt_star, qt_a), fp.sub(qi_a, qi_star))

    return wrong


def _ratio_inverted(_: Any) -> Any:
    def wrong(qt_star: z3.FPRef, qt_a: z3.FPRef, qi_a: z3.FPRef, qi_star: z3.FPRef) -> z3.FPRef:
        return fp.div(fp.sub(qi_a, qi_star), fp.sub(qt_star, qt_a))

    return wrong


def _term_forgets_c(_: Any) -> Any:
    return lambda c_i, d_i, q_ia: fp.mul(d_i, q_ia)


def _target_bootstrap_subtracted(_: Any) -> Any:
    def wrong(reward: z3.FPRef, max_next: z3.FPRef | None, gamma: z3.FPRef) -> z3.FPRef:
        return reward if max_next is None else fp.sub(reward, fp.mul(gamma, max_next))

    return wrong


def _d_circ_divides_by_zero(_: Any) -> Any:
    def wrong(q_i: fp.Row, q_tilde_i: fp.Row, c_i: z3.FPRef) -> z3.FPRef:
        m = fp.min_ratio(q_i, q_tilde_i)
        return z3.If(z3.fpIsInf(m), z3.fpPlusInfinity(fp.F64), fp.div(m, c_i))

    return wrong


def _uniform_shift_10(_: Any) -> Any:
    def wrong(z: z3.BitVecRef) -> z3.FPRef:
        integer = z3.fpToFPUnsigned(fp.RNE, z3.LShR(z, 10), fp.F64)
        return fp.mul(integer, fp.const(2.0**-53))

    return wrong


def _pick_inclusive(_: Any) -> Any:
    def wrong(weights: list[z3.FPRef], threshold: z3.FPRef) -> z3.BitVecRef:
        hits, running = [], weights[0]
        for a, w in enumerate(weights):
            running = w if a == 0 else fp.add(running, w)
            hits.append(z3.fpLEQ(threshold, running))
        pick: z3.BitVecRef = fp.index(len(weights) - 1)
        for a in reversed(range(len(weights))):
            pick = z3.If(hits[a], fp.index(a), pick)
        return pick

    return wrong


def _code_flush_threshold_doubled(_: Any) -> Any:
    return lambda x: 0.0 if x < 2 * equations.SMALLEST_NORMAL else x


def _pick_comparison_reversed(_: Any) -> Any:
    def wrong(weights: list[z3.FPRef], threshold: z3.FPRef) -> z3.BitVecRef:
        hits, running = [], weights[0]
        for a, w in enumerate(weights):
            running = w if a == 0 else fp.add(running, w)
            hits.append(z3.fpGT(threshold, running))
        pick: z3.BitVecRef = fp.index(len(weights) - 1)
        for a in reversed(range(len(weights))):
            pick = z3.If(hits[a], fp.index(a), pick)
        return pick

    return wrong


def _pick_past_the_end(_: Any) -> Any:
    def wrong(weights: list[z3.FPRef], threshold: z3.FPRef) -> z3.BitVecRef:
        hits, running = [], weights[0]
        for a, w in enumerate(weights):
            running = w if a == 0 else fp.add(running, w)
            hits.append(z3.fpLT(threshold, running))
        pick: z3.BitVecRef = fp.index(len(weights))
        for a in reversed(range(len(weights))):
            pick = z3.If(hits[a], fp.index(a), pick)
        return pick

    return wrong


def _explore_one_more(_: Any) -> Any:
    def wrong(u: z3.FPRef, epsilon: z3.FPRef, n: int) -> z3.FPRef:
        scaled = fp.mul(fp.div(u, epsilon), fp.const(float(n + 1)))
        return z3.fpRoundToIntegral(z3.RTZ(), scaled)

    return wrong


def _order_upstream_first(original: Any) -> Any:
    return lambda self: tuple(reversed(original(self)))


def _downstream_direct_only(_: Any) -> Any:
    def wrong(self: SubgoalGraph, i: int) -> frozenset[int]:
        index = {name: k for k, name in enumerate(self.subgoals)}
        successors = self._graph.successors(self.subgoals[i])
        return frozenset(index[v] for v in successors if v in index)

    return wrong


def _to_text_last_index_first(_: Any) -> Any:
    def wrong(self: SubgoalGraph) -> str:
        rank = {name: k for k, name in enumerate(self.subgoals)}
        edges = sorted(self.digraph.edges, key=lambda e: -rank[e[0]])
        return "; ".join(f"{u} -> {v}" for u, v in edges) if edges else "none"

    return wrong


MUTANTS: dict[str, Mutant] = {
    "weighted-sum-forgets-d": Mutant("(5) sums c_i Q_i, without d_i", fp, "weighted_sum",
                                     _weighted_sum_forgets_d),
    "weighted-sum-divides": Mutant("(5) sums Q_i / (c_i d_i)", fp, "weighted_sum",
                                   _weighted_sum_divides),
    "term-forgets-c": Mutant("a term of (5)(6) is d_j Q_j, without c_j", fp, "term",
                             _term_forgets_c),
    "argmax-highest": Mutant("argmax ties to the highest index", fp, "argmax", _argmax_highest),
    "conflict-geq": Mutant("A_i(s) with >=, so a~*_i is in its own conflict set", fp,
                           "in_conflict", _conflict_geq),
    "preconditions-geq": Mutant("(9) with >= 0, so an all-zero row passes", fp,
                                "preconditions_hold", _preconditions_geq),
    "redundant-literal": Mutant("(10) as the literal a*_i = a~*_i", fp, "is_redundant",
                                _redundant_literal),
    "flush-threshold-doubled": Mutant("the flush below 2^-1021, not 2^-1022", fp,
                                      "flush_to_zero", _flush_threshold_doubled),
    "code-flush-threshold-doubled": Mutant("equations.flush_to_zero below 2^-1021 (the code "
                                           "the enumerations run)", equations, "flush_to_zero",
                                           _code_flush_threshold_doubled),
    "reduce-c-divides": Mutant("(11) as c_i / beta", fp, "reduce_c", _reduce_c_divides),
    "settle-unclamped": Mutant("(16) without the clamp of N-9 (spec 0.1.0)", fp, "settle_d",
                               _settle_unclamped),
    "update-d-never-moves": Mutant("(16)'s sum returns d_i: d never moves", fp,
                                   "update_d_raw", _raw_never_moves),
    "update-d-moves-away": Mutant("(16)'s sum with the sign of the step flipped, "
                                  "d + delta (d - d°): d moves away from d°", fp,
                                  "update_d_raw", _raw_moves_away),
    "model-weight-off": Mutant("the exact model's fl(1 - delta) as 1 - delta + 2^-40", ulps,
                               "weight", _model_weight_off),
    "model-sum-rounded-up": Mutant("the exact model's sum rounded one ulp above the nearest",
                                   ulps, "round_sum", _model_sum_rounded_up),
    "model-pulls-towards-d": Mutant("the exact model's second product delta d, not delta d°",
                                    ulps, "pull", _model_pulls_towards_d),
    "half-is-a-third": Mutant("N-6 scales the operands by 1/3, not 1/2", fp, "half",
                              _half_is_a_third),
    "ratio-without-halving": Mutant("(15)'s quotient without the halving of N-6 (the compiled "
                                    "engine before spec 0.5.0)", fp, "_ratio",
                                    _ratio_without_halving),
    "ratio-inverted": Mutant("(15)'s quotient upside down", fp, "_ratio", _ratio_inverted),
    "target-bootstrap-subtracted": Mutant("(3)'s target as r - gamma max Q(s', .)", fp,
                                          "q_target", _target_bootstrap_subtracted),
    "step-reversed": Mutant("(3)'s step as fl(q - fl(alpha fl(target - q)))", fp, "q_step",
                            lambda _: lambda q, t, a: fp.sub(q, fp.mul(a, fp.sub(t, q)))),
    "d-circ-divides-by-zero": Mutant("(15) without I-4's c_i = 0 case: m / 0", fp, "d_circ",
                                     _d_circ_divides_by_zero),
    "uniform-shift-10": Mutant("U = (z >> 10) 2^-53", checks, "_uniform", _uniform_shift_10),
    "pick-inclusive": Mutant("the softmax search with <=", checks, "_pick_at", _pick_inclusive),
    "pick-comparison-reversed": Mutant("the softmax search for threshold > cumulative", checks,
                                       "_pick_at", _pick_comparison_reversed),
    "pick-past-the-end": Mutant("the softmax fallback is action A, not A - 1", checks,
                                "_pick_at", _pick_past_the_end),
    "explore-one-more": Mutant("epsilon-greedy's index floor(U / epsilon (A + 1))", checks,
                               "_explore_index", _explore_one_more),
    "order-upstream-first": Mutant("the update order reversed: upstream first", SubgoalGraph,
                                   "update_order", _order_upstream_first),
    "downstream-direct-only": Mutant("R_i holds only the direct successors", SubgoalGraph,
                                     "downstream", _downstream_direct_only),
    "to-text-last-index-first": Mutant("to_text writes the edges of the last-indexed subgoal "
                                       "first", SubgoalGraph, "to_text",
                                       _to_text_last_index_first),
}
"""Every planted wrong encoding, by name."""


@contextmanager
def planted(name: str) -> Iterator[None]:
    """Run the body with the mutant ``name`` in place of its encoding (restored after)."""
    mutant = MUTANTS[name]
    original = getattr(mutant.owner, mutant.attribute)
    setattr(mutant.owner, mutant.attribute, mutant.build(original))
    try:
        yield
    finally:
        setattr(mutant.owner, mutant.attribute, original)
