"""The z3 encodings of ``proofs_tests/smt/fp.py`` compute what the Python functions compute.

A proof is only as good as its encoding: each encoding is evaluated on concrete binary64
inputs (z3 simplifies the ground term) and compared bit for bit with the function of
``subgoal_rl`` that it models, on hypothesis-drawn inputs that include ties, zeros,
subnormals and values near overflow. Checked on samples (the encodings are code, not claims).
``test_every_encoding_a_query_uses_is_compared_with_the_code`` fails when a check of
``proofs_tests/smt/checks.py`` uses an encoding that no test here compares.
"""

from __future__ import annotations

import math
import struct
from fractions import Fraction
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

z3 = pytest.importorskip("z3")

from proofs_tests.smt import checks, fp, ulps  # noqa: E402
from subgoal_rl import equations as eq  # noqa: E402
from subgoal_rl import rng  # noqa: E402

from .. import strategies as strat  # noqa: E402
from ..conftest import budget  # noqa: E402

EXAMPLES = budget(0.25)
"""Each encoding is evaluated by z3 on every example: a quarter of the profile's examples."""

floats = st.one_of(
    st.integers(-3, 3).map(float),
    st.sampled_from([0.0, -0.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
                     -1.7976931348623157e308]),
    st.floats(allow_nan=False, allow_infinity=False),
)
"""Any finite double, with ties, signed zeros, subnormals and the extremes often."""
non_negative = floats.map(abs)
unit = st.floats(0.0, 1.0)


def _bits(x: float) -> int:
    return int(struct.unpack("<Q", struct.pack("<d", x))[0])


def same(term: z3.ExprRef, expected: float) -> bool:
    """The ground term evaluates to ``expected`` bit for bit (NaN to some NaN)."""
    got = fp.to_float(term)
    if math.isnan(expected):
        return math.isnan(got)
    return _bits(got) == _bits(expected)


def _index(term: z3.ExprRef) -> int:
    value = z3.simplify(term)
    assert isinstance(value, z3.BitVecNumRef)
    return int(value.as_long())


def _row(values: list[float]) -> list[z3.FPRef]:
    return [fp.const(v) for v in values]


@EXAMPLES
@given(non_negative, strat.betas)
def test_reduce_c_encoding(c: float, beta: float) -> None:
    """Eq. (11): fp.reduce_c equals equations.reduce_c."""
    assert same(fp.reduce_c(fp.const(c), fp.const(beta)), eq.reduce_c(c, beta))


@EXAMPLES
@given(non_negative, st.one_of(non_negative, st.just(math.inf)), strat.deltas)
def test_update_d_encoding(d: float, dc: float, delta: float) -> None:
    """Eq. (16): fp.update_d (with the clamp of N-9) equals equations.update_d."""
    assert same(fp.update_d(fp.const(d), fp.const(dc), fp.const(delta)),
                eq.update_d(d, dc, delta))


def test_update_d_encoding_on_the_clamped_cases() -> None:
    """Eq. (16): the encoding clamps exactly where the code does (the N-9 vectors)."""
    for d, dc, delta in ((1.5, math.nextafter(1.5, 0.0), 0.2),
                         (float.fromhex("0x1.724a02000001fp-1021"),
                          float.fromhex("0x1.724a02000001dp-1021"), 0.01)):
        raw = (1.0 - delta) * d + delta * dc
        assert raw > d
        assert same(fp.update_d_raw(fp.const(d), fp.const(dc), fp.const(delta)), raw)
        assert same(fp.update_d(fp.const(d), fp.const(dc), fp.const(delta)), d)


@EXAMPLES
@given(floats, st.lists(st.tuples(non_negative, non_negative, floats), max_size=4))
def test_weighted_sum_encoding(q: float, terms: list[tuple[float, float, float]]) -> None:
    """Eqs. (5)(6): fp.weighted_sum equals composite_q on one action."""
    n = len(terms)
    q_sub = np.array([[t[2]] for t in terms]).reshape(n, 1)
    c = np.array([t[0] for t in terms])
    d = np.array([t[1] for t in terms])
    with np.errstate(all="ignore"):
        expected = eq.composite_q(np.array([q]), q_sub, c, d, check=False)[0]
    encoded = fp.weighted_sum(fp.const(q), [tuple(fp.const(x) for x in t) for t in terms])
    assert same(encoded, float(expected))


@EXAMPLES
@given(st.integers(1, 5).flatmap(lambda a: st.tuples(st.lists(floats, min_size=a, max_size=a),
                                                    st.lists(floats, min_size=a, max_size=a))),
       non_negative)
def test_judgement_and_d_circ_encodings(rows: tuple[list[float], list[float]], c: float) -> None:
    """Eqs. (7)-(10), (12), (15): argmax, A_i(s), (9), the verdicts and d° equal the code."""
    q_i, q_t = rows
    ai, at = np.array(q_i), np.array(q_t)
    zi, zt = _row(q_i), _row(q_t)
    assert _index(fp.argmax(zt)) == eq.downstream_greedy_action(at)
    assert _index(fp.argmax(zi)) == eq.subgoal_greedy_action(ai)
    conflicts = [bool(z3.is_true(z3.simplify(k))) for k in fp.in_conflict(zi, zt)]
    assert tuple(a for a, k in enumerate(conflicts) if k) == eq.conflict_actions(ai, at)
    assert z3.is_true(z3.simplify(fp.preconditions_hold(zi, zt))) == eq.preconditions_hold(ai, at)
    assert z3.is_true(z3.simplify(fp.is_redundant(zi, zt))) == eq.is_redundant(ai, at)
    assert z3.is_true(z3.simplify(fp.is_harmful(zi, zt))) == eq.is_harmful(ai, at)
    assert same(fp.d_circ(zi, zt, fp.const(c)), eq.d_circ(ai, at, c))


def test_d_circ_encoding_on_overflowing_differences() -> None:
    """Eq. (15), N-6: the encoding halves the operands where the code does."""
    big = 1.7976931348623157e308
    q_i, q_t = [-big, big], [big, -big]
    assert same(fp.d_circ(_row(q_i), _row(q_t), fp.const(1.0)),
                eq.d_circ(np.array(q_i), np.array(q_t), 1.0))


@EXAMPLES
@given(floats, floats, st.one_of(st.none(), floats), strat.alphas, strat.gammas)
def test_q_learning_update_encoding(
    q: float, r: float, max_next: float | None, alpha: float, gamma: float
) -> None:
    """Eqs. (3)(4): fp.q_learning_update equals equations.q_learning_update."""
    q_next = None if max_next is None else np.array([max_next])
    with np.errstate(all="ignore"):
        expected = eq.q_learning_update(q, r, q_next, alpha, gamma, check=False)
    m = None if max_next is None else fp.const(max_next)
    assert same(fp.q_learning_update(fp.const(q), fp.const(r), m, fp.const(alpha),
                                     fp.const(gamma)), expected)


@EXAMPLES
@given(st.integers(0, 2**64 - 1))
def test_uniform_encoding(z: int) -> None:
    """I-11: the encoded U equals rng.to_uniform."""
    assert same(checks._uniform(z3.BitVecVal(z, 64)), rng.to_uniform(z))


@EXAMPLES
@given(st.lists(st.floats(-50, 50), min_size=1, max_size=4), st.floats(0.01, 10.0),
       st.integers(0, 2**53 - 1))
def test_softmax_pick_encoding(values: list[float], temperature: float, k: int) -> None:
    """I-11: the encoded draw on the exp weights equals rng.softmax_draw."""
    u = k * 2.0**-53
    m = max(values)
    weights = [math.exp((v - m) / temperature) for v in values]
    pick = checks._softmax_pick(_row(weights), fp.const(u))
    assert _index(pick) == rng.softmax_draw(values, temperature, u)


@EXAMPLES
@given(st.integers(1, 8), st.floats(0.0, 1.0, exclude_min=True), unit)
def test_epsilon_explore_encoding(n: int, epsilon: float, share: float) -> None:
    """I-15: the encoded explore index (capped) equals rng.epsilon_greedy_draw."""
    u = math.floor(share * epsilon * 2**53) * 2.0**-53
    if not u < epsilon:
        u = math.nextafter(epsilon, 0.0)
    index = fp.to_float(checks._explore_index(fp.const(u), fp.const(epsilon), n))
    assert min(n - 1, int(index)) == rng.epsilon_greedy_draw([0.0] * n, epsilon, u)


@EXAMPLES
@given(st.integers(1, 4).flatmap(lambda a: st.tuples(
    st.lists(floats, min_size=a, max_size=a),
    st.lists(st.tuples(non_negative, non_negative, st.lists(floats, min_size=a, max_size=a)),
             max_size=3),
)), st.data())
def test_q_tilde_encoding(case: tuple[list[float], list[Any]], data: st.DataObject) -> None:
    """Eq. (6): fp.weighted_sum over R_i (ascending), action by action, equals q_tilde."""
    q, subs = case
    n = len(subs)
    down = data.draw(st.lists(st.sampled_from(range(n)), unique=True) if n else st.just([]))
    c = np.array([t[0] for t in subs])
    d = np.array([t[1] for t in subs])
    q_sub = np.array([t[2] for t in subs]).reshape(n, len(q))
    with np.errstate(all="ignore"):
        expected = eq.q_tilde(np.array(q), q_sub, c, d, down, check=False)
    for a in range(len(q)):
        terms = [(fp.const(c[j]), fp.const(d[j]), fp.const(q_sub[j, a])) for j in sorted(down)]
        assert same(fp.weighted_sum(fp.const(q[a]), terms), float(expected[a]))


@EXAMPLES
@given(non_negative, st.one_of(non_negative, st.just(math.inf)), floats)
def test_settle_d_encoding(d: float, dc: float, raw: float) -> None:
    """Eq. (16) after the sum: fp.settle_d on ANY value r (P-33, P-34 quantify over every r)
    equals the clamp and flush of N-9 and N-4 as equations.update_d applies them to its sum."""
    clamped = d if raw > d else (dc if raw < dc else raw)
    expected = eq.flush_to_zero(clamped) if d > dc else d
    assert same(fp.settle_d(fp.const(d), fp.const(dc), fp.const(raw)), expected)


@EXAMPLES
@given(floats, floats, floats)
def test_arithmetic_primitives(x: float, y: float, z: float) -> None:
    """fp.add, sub, mul, div, half and term are Python's binary64 operations (round to nearest
    even); the encodings are built from them."""
    with np.errstate(all="ignore"):
        ops = ((fp.add, np.add), (fp.sub, np.subtract), (fp.mul, np.multiply),
               (fp.div, np.divide))
        for encoded, code in ops:
            assert same(encoded(fp.const(x), fp.const(y)), float(code(x, y)))
        assert same(fp.half(fp.const(x)), float(np.multiply(0.5, x)))
        assert same(fp.term(fp.const(x), fp.const(y), fp.const(z)),
                    float(np.multiply(np.multiply(x, y), z)))


@EXAMPLES
@given(floats, floats, st.one_of(st.none(), floats), strat.alphas, strat.gammas)
def test_q_target_and_step_encodings(
    q: float, r: float, max_next: float | None, alpha: float, gamma: float
) -> None:
    """Eqs. (3)(4): fp.q_target and fp.q_step, the parts P-3 reasons about, compose to the code."""
    m = None if max_next is None else fp.const(max_next)
    target = fp.q_target(fp.const(r), m, fp.const(gamma))
    with np.errstate(all="ignore"):
        t = r if max_next is None else float(np.add(r, np.multiply(gamma, max_next)))
        step = float(np.add(q, np.multiply(alpha, np.subtract(t, q))))
    assert same(target, t)
    assert same(fp.q_step(fp.const(q), fp.const(t), fp.const(alpha)), step)


# --- the exact model of (16) in units of ulp(d) (ulps.py) -------------------------------------


def _model_cases(d: float, dc: float, delta: float) -> list[str]:
    """Compare the model with binary64 at one input (d > d° > 0, both products normal): the
    model's exact round-to-nearest-even gives numpy's roundings, the binary64 values satisfy
    the z3 relation of their placement (one case per rounding), and the model's clamp of the
    sum is what ``update_d`` returns. Returns the cases that hold."""
    p1 = float(np.multiply(np.subtract(1.0, delta), d))
    p2 = float(np.multiply(delta, dc))
    raw = float(np.add(p1, p2))
    assert raw == (1.0 - delta) * d + delta * dc
    unit = ulps.ulp_of(d)
    actual = tuple(Fraction(x) / unit for x in (p1, p2, raw))
    exact = (ulps.weight(delta) * Fraction(d), Fraction(delta) * Fraction(dc))
    if min(exact) >= eq.SMALLEST_NORMAL:  # below it, binary64 rounds on the subnormal grid
        assert ulps.evaluate(d, dc, delta) == actual
    mod = ulps.model(delta, ulps.placement_of(d, dc))
    pairs = ulps.assignment(mod, d, dc, actual)
    held = ulps.holds(mod, pairs)
    new = z3.simplify(z3.substitute(ulps.clamped(mod), *pairs))
    assert new == z3.RealVal(Fraction(eq.update_d(d, dc, delta)) / unit)
    for name in ("p1", "p2", "raw"):
        assert any(h.startswith(f"{name} ") for h in held), (name, held, d.hex(), dc.hex())
    return [f"{mod.placement}: {h}" for h in held]


def _in_domain(d: float, dc: float, delta: float) -> bool:
    products = ((1.0 - delta) * d, delta * dc)
    return d > dc > 0.0 and all(p >= eq.SMALLEST_NORMAL for p in products)


_significands = st.one_of(st.integers(2**52, 2**53 - 1), st.integers(2**52, 2**52 + 64),
                          st.integers(2**53 - 64, 2**53 - 1),
                          st.sampled_from([math.ceil(2**52 / (1.0 - x)) for x in (0.01, 0.005)])
                          .flatmap(lambda m: st.integers(m - 64, m + 64)))
"""M of d = M 2^(e-52): anywhere, at either end of the binade, and where fl(w d) changes
binade."""


@EXAMPLES
@given(_significands, st.integers(-1022, 1023),
       st.one_of(st.integers(1, 2**12), st.floats(0.0, 1.0, exclude_min=True,
                                                  exclude_max=True)),
       st.sampled_from(checks.I9_DELTAS))
def test_ulps_model_is_binary64_update_d(m: int, e: int, below: int | float, delta: float
                                         ) -> None:
    """The exact model of ulps.py against numpy and equations.update_d for the I-9 defaults: d
    from every binade, d° a few half-ulps of d below it (across the binade boundary too) or a
    fraction of it."""
    d = math.ldexp(m, e - 52)
    dc = d - math.ldexp(below, e - 53) if isinstance(below, int) else d * below
    assume(_in_domain(d, dc, delta))
    _model_cases(d, dc, delta)


def _steps(x: float, k: int) -> float:
    """x moved k ulps (k < 0: down)."""
    for _ in range(abs(k)):
        x = math.nextafter(x, -math.inf if k < 0 else math.inf)
    return x


def _edges(delta: float) -> list[tuple[float, float]]:
    """Inputs at the model's case boundaries: gaps of one ulp, d° across d's binade, fl(w d) and
    fl(delta d°) at their binade changes, the sum rounding up to a binade's lower end, the top
    binade and the smallest d° with fl(delta d°) normal."""
    top, tiny = 1.7976931348623157e308, fp.SMALLEST_NORMAL / delta
    pairs = [(1.5, _steps(1.5, -1)), (_steps(1.0, 1), 1.0), (1.0, _steps(1.0, -1)),
             (1.0, 0.75), (1.0, 0.25), (1.75, 0.25), (top, _steps(top, -1)), (top, top / 3),
             (_steps(tiny, 9), tiny)]
    pairs += [(_steps(1.0 / (1.0 - delta), k), _steps(1.0 / (1.0 - delta), k - 1))
              for k in range(-3, 4)]
    for j in (-9, -8, -7, -6):
        pairs += [(_steps(2.0**j / delta, k + 2), _steps(2.0**j / delta, k)) for k in range(-3, 4)]
        pairs += [(_steps(1.0, k), _steps(2.0**j / delta, k)) for k in range(-3, 4)]
    return pairs


def test_ulps_model_covers_every_case_at_the_boundaries() -> None:
    """Every case of the model that binary64 can reach is reached at the boundary inputs (all
    but the outer ones, which cover results outside the windows, and a sum below d's binade
    when d° is in it, below d° then, which P-36 and P-37 exclude for the paper's deltas), and
    the model agrees with binary64 there."""
    for delta in checks.I9_DELTAS:
        seen = {c for d, dc in _edges(delta) if _in_domain(d, dc, delta)
                for c in _model_cases(d, dc, delta)}
        reachable = {f"{p}: {case.name}" for p in ulps.PLACEMENTS
                     for cases in ulps.model(delta, p).roundings for case in cases
                     if case.significand is not None or case.name.endswith("relative")}
        reachable.remove(f"{ulps.PLACEMENTS[0]}: raw in binade -1")
        assert seen == reachable, reachable ^ seen


def test_ulps_model_finds_the_rise_of_p38() -> None:
    """The model's query can fail on binary64's own behaviour: for delta = 0.0025 (P-38) it
    returns a counterexample, and binary64 confirms that the sum rises above d there. It
    takes about 2 s alone; the budget is wide because a loaded machine once ran out of 60 s."""
    outcome = checks.update_d_in_units_of_ulp(0.0025)(300.0)
    assert outcome.status == "refuted", outcome
    d = math.ldexp(int(outcome.witness["M"]), -52)
    dc = float(Fraction(outcome.witness["d_circ"]) * Fraction(2) ** -52)
    assert not d > (1.0 - 0.0025) * d + 0.0025 * dc >= dc


# --- every encoding a claim's query uses is compared above ------------------------------------

GUARDED = {
    "fp": {
        "reduce_c": "test_reduce_c_encoding", "update_d": "test_update_d_encoding",
        "update_d_raw": "test_update_d_encoding_on_the_clamped_cases",
        "settle_d": "test_settle_d_encoding", "flush_to_zero": "test_reduce_c_encoding",
        "weighted_sum": "test_weighted_sum_encoding", "term": "test_arithmetic_primitives",
        "argmax": "test_judgement_and_d_circ_encodings",
        "select": "test_judgement_and_d_circ_encodings",
        "in_conflict": "test_judgement_and_d_circ_encodings",
        "preconditions_hold": "test_judgement_and_d_circ_encodings",
        "is_redundant": "test_judgement_and_d_circ_encodings",
        "is_harmful": "test_judgement_and_d_circ_encodings",
        "min_ratio": "test_judgement_and_d_circ_encodings",
        "d_circ": "test_d_circ_encoding_on_overflowing_differences",
        "q_learning_update": "test_q_learning_update_encoding",
        "q_target": "test_q_target_and_step_encodings",
        "q_step": "test_q_target_and_step_encodings",
        "add": "test_arithmetic_primitives", "sub": "test_arithmetic_primitives",
        "mul": "test_arithmetic_primitives", "div": "test_arithmetic_primitives",
        "half": "test_arithmetic_primitives",
    },
    "checks": {
        "_uniform": "test_uniform_encoding", "_softmax_pick": "test_softmax_pick_encoding",
        "_pick_at": "test_softmax_pick_encoding", "_total": "test_softmax_pick_encoding",
        "_explore_index": "test_epsilon_explore_encoding",
    },
    "ulps": {
        "model": "test_ulps_model_is_binary64_update_d",
        "weight": "test_ulps_model_is_binary64_update_d",
        "round_sum": "test_ulps_model_covers_every_case_at_the_boundaries",
        "clamped": "test_ulps_model_is_binary64_update_d",
        "pull": "test_ulps_model_is_binary64_update_d",
        "rounds_to": "test_ulps_model_covers_every_case_at_the_boundaries",
    },
}
"""Each encoding a query may use, and the test above that compares it with the code."""

NOT_ENCODINGS = {
    "var", "row", "const", "finite", "coefficient_domain", "any_of", "every", "index",
    "to_float",
}
"""Names of fp that build variables, constants and domains, not arithmetic of the code."""

EXEMPT = {
    "_real_argmax": "P-21/P-22 are statements in the reals; no code computes them",
    "_real_select": "as _real_argmax", "_real_supremum": "as _real_argmax",
    "_real_claim": "as _real_argmax", "_composite_with": "Q~_i + c_i d_i Q_i by fp.weighted_sum",
    "_same_number": "a predicate of the claim", "_d_domain": "a domain",
    "_delta_domain": "a domain", "_weight_domain": "a domain", "_u_domain": "a domain",
    "_finite_rows": "a domain", "_shown": "the terms a counterexample shows",
    "_normal_products": "a domain", "_coefficients": "a domain", "_terms": "variables",
    "_pair": "variables", "_exists": "the solver call", "_clamp_claim": "the query",
    "_raw_is_a_number": "a lemma over fp.update_d_raw", "_raw_stays_between": "the query",
    "_per_delta": "the query", "_d_circ_cases": "the query", "_reductions": "runs eq.reduce_c",
    "_closure": "the enumeration's reference", "_lowest_index_order": "as _closure",
    "_graph_problems": "the enumeration", "labelled_dags": "the enumeration's cases",
    "_zero_term": "a lemma over fp.term", "_adds_zero": "a lemma over fp.add",
    "_interval_piece": "the query, over fp.update_d", "_gap_pieces": "the pieces' domains",
    "_model_goal": "the claim, in the model's units", "_model_piece": "the query, over ulps.model",
    "_settle_is_the_clamp": "a lemma over fp.settle_d",
}
"""Helpers of checks.py that encode nothing of the code (domains, queries, the reals)."""


def _used_names() -> dict[str, set[str]]:
    """The fp.NAME and checks helpers that the checks module refers to."""
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(checks))
    helpers = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    used: dict[str, set[str]] = {"fp": set(), "checks": set(), "ulps": set()}
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name):
            if node.value.id in ("fp", "ulps") and node.attr[0].islower():
                used[node.value.id].add(node.attr)
        elif isinstance(node, ast.Name) and node.id in helpers and node.id.startswith("_"):
            used["checks"].add(node.id)
    return used


def test_every_encoding_a_query_uses_is_compared_with_the_code() -> None:
    """A claim's query may only use encodings that a test above compares with the code: a new
    fp function or checks helper fails here until it is added to GUARDED (with its test) or,
    if it encodes nothing of the code, to NOT_ENCODINGS or EXEMPT."""
    used = _used_names()
    for name in sorted(used["fp"] - NOT_ENCODINGS):
        assert name in GUARDED["fp"], f"fp.{name} is used by a check but compared by no test"
    for name in sorted(used["checks"] - set(EXEMPT)):
        assert name in GUARDED["checks"], f"checks.{name} encodes code but no test compares it"
    for name in sorted(used["ulps"]):
        assert name in GUARDED["ulps"], f"ulps.{name} is used by a check but compared by no test"
    tests = {n for n in globals() if n.startswith("test_")}
    for part in GUARDED.values():
        assert set(part.values()) <= tests
