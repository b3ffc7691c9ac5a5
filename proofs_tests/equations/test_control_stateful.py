"""Stateful checks of the control step over long runs (Fig. 3, ``spec/coefficients.md``).

A hypothesis state machine keeps one subgoal graph, beta, the rates delta_i, the control mode
and the coefficients c, d (from 1.0) for a whole run, and applies ``control_step`` to freshly
drawn rows, to the same rows many times over (towards the flush and towards the fixed point of
(16)), and to rows that put d°_i a few ulps from d_i (where the unclamped rounding of (16)
would raise d, N-9). After every single step it checks the step against the equations and the
bounds of ``spec/coefficients.md``.
These are sampled checks, not proofs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import event, settings
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    initialize,
    invariant,
    rule,
)

from subgoal_rl import equations as eq
from subgoal_rl.config import default_delta
from subgoal_rl.control import ControlResult, Verdict, control_step
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.validate import FloatArray

from .. import strategies as strat

TINY = 2.2250738585072014e-308
"""The smallest normal double: the flush threshold of (11) and (16), written out here so that
the checks do not share the constant with the implementation."""

MAX_SUBGOALS = 5

_actions = st.sampled_from([3, 2, 5, 4, 1])
"""A, fixed per run (A = 1 has no conflicts, so it comes last)."""

_betas = st.one_of(
    st.sampled_from([0.5, 0.99, 0.1, 1e-3, 1e-30, 1e-100, 2.0**-600, 5e-324]),
    strat.betas,
    st.floats(5e-324, 1e-6),
)
"""beta of (11): the paper's 0.99, the exact 0.5, and small factors whose flush to 0.0 comes
within a few dozen reductions (within one run)."""

_deltas = st.one_of(
    st.sampled_from([0.0025, 0.01, 0.2, 0.005, 0.00125, 1.0, 0.1, 0.5, 1e-9]),
    strat.deltas,
    strat.exact_weight_deltas,
)
"""delta_i of (16): the paper's and the I-9 values, 0.2, 0.1, 1e-9 (N-9), any rate in (0, 1]."""

_EXTREMES = (1e300, -1e300, 1e150, -1e150, 1e-300, -1e-300, 5e-324, -5e-324, TINY)
"""Huge and tiny magnitudes; |Q~| stays below 6e300, far from overflow, for n <= 5."""

_gaps = st.one_of(
    st.integers(1, 3).map(float),
    strat.positive_values,
    st.sampled_from([1e300, 1e-300, 5e-324]),
)
"""How much a conflicting action beats a~*_i on Q_i (huge gaps give tiny d°_i)."""


_jumps = st.one_of(st.floats(0.0, 1.0), st.sampled_from([0.0, 5e-324, 1e-310, TINY, 1e-300]))
"""Factors for a first move of d_i in ``near_fixed_point``: anywhere, or to the subnormals."""


def _value(draw: st.DrawFn) -> float:
    """One action value: mostly a small integer (ties, zeros, negatives), else any double."""
    branch = draw(st.integers(0, 9))
    if branch < 5:
        return float(draw(st.integers(-2, 3)))
    if branch < 9:
        return float(draw(strat.values))
    return float(draw(st.sampled_from(_EXTREMES)))


def _vector(draw: st.DrawFn, a: int) -> FloatArray:
    return np.array([_value(draw) for _ in range(a)], dtype=np.float64)


@dataclass(frozen=True)
class Setup:
    """What stays fixed during a run: graph, number of actions, beta, delta, control mode."""

    graph: SubgoalGraph
    a: int
    beta: float
    delta: tuple[float, ...]
    update_c: bool
    update_d: bool


@st.composite
def setups(draw: st.DrawFn) -> Setup:
    """A random DAG of 1..5 subgoals, A in 1..5, beta, one delta_i per subgoal, a mode."""
    graph = draw(strat.dags(min_n=1, max_n=MAX_SUBGOALS)).graph
    a = draw(_actions)
    beta = draw(_betas)
    if draw(st.integers(0, 3)) == 0:
        delta = default_delta(graph)
    else:
        delta = tuple(draw(st.lists(_deltas, min_size=graph.n, max_size=graph.n)))
    update_c, update_d = draw(
        st.sampled_from([(True, True), (True, True), (True, False), (False, True), (False, False)])
    )
    return Setup(graph, a, beta, delta, update_c, update_d)


@st.composite
def state_rows(
    draw: st.DrawFn, graph: SubgoalGraph, a: int, c: FloatArray, d: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Q(s, .) and Q_i(s, .) for every subgoal, each Q_i built against Q~_i (no filtering).

    Rows are drawn in update order, so Q~_i can be estimated from the downstream rows and the
    current coefficients; Q_i is then made harmful (some action beats a~*_i), harmful with a
    Q~-tie (d°_i = 0), redundant (a~*_i maximises Q_i), failing (9), or left as drawn.
    """
    q = _vector(draw, a)
    q_sub = np.zeros((graph.n, a), dtype=np.float64)
    for i in graph.update_order():
        est = eq.q_tilde(q, q_sub, c, d, graph.downstream(i), check=False)
        star = int(np.argmax(est))
        q_i = _vector(draw, a)
        kind = draw(st.sampled_from(["any", "harmful", "tie", "redundant", "failing"]))
        others = [b for b in range(a) if b != star]
        ties = [b for b in others if est[b] == est[star]]
        if kind in ("harmful", "tie") and others:
            b = draw(st.sampled_from(ties if kind == "tie" and ties else others))
            q_i[b] = max(float(q_i[star]), 0.0) + draw(_gaps)
        elif kind == "redundant":
            q_i[star] = max(float(q_i.max()), draw(strat.positive_values))
        elif kind == "failing":
            q_i = np.minimum(q_i, 0.0)
        q_sub[i] = q_i
    return q, q_sub


def _expected_verdict(q_i: FloatArray, qt: FloatArray) -> Verdict:
    if not eq.preconditions_hold(q_i, qt, check=False):
        return Verdict.PRECONDITIONS_FAILED
    return Verdict.HARMFUL if eq.conflict_actions(q_i, qt, check=False) else Verdict.REDUNDANT


class ControlMachine(RuleBasedStateMachine):
    """Fig. 3 / Eqs. (6)(9)(11)(15)(16): long runs of control steps, checked after every step.

    Checked (sampled): c_i, d_i finite and in [0, 1]; c_i never rises and changes only by
    (11) on a REDUNDANT decision with update_c (c = 2^-k exactly after k reductions with
    beta = 0.5); d_i changes only by (16) on a HARMFUL decision with update_d, rises at most
    one ulp, never rises when fl(1 - delta_i) + delta_i <= 1 and both products of (16) are
    normal, and stays >= min(d_i, d°_i) unless flushed; a 0.0 stays 0.0; each decision, in
    update order, is the equations on Q~_i from the returned coefficients; inputs unchanged.
    """

    def __init__(self) -> None:
        super().__init__()
        self.setup: Setup | None = None
        self.c = np.ones(0)
        self.d = np.ones(0)
        self.reductions: list[int] = []
        self.zero_c: set[int] = set()
        self.zero_d: set[int] = set()
        self.sinks: list[int] = []

    @initialize(setup=setups())
    def start(self, setup: Setup) -> None:
        """Draw the run's graph and parameters; c = d = 1."""
        self.setup = setup
        n = setup.graph.n
        self.c = np.ones(n)
        self.d = np.ones(n)
        self.reductions = [0] * n
        self.sinks = [i for i in range(n) if not setup.graph.downstream(i)]

    @property
    def _s(self) -> Setup:
        assert self.setup is not None
        return self.setup

    @rule(data=st.data())
    def step(self, data: st.DataObject) -> None:
        """One control step at a state with freshly drawn rows."""
        q, q_sub = data.draw(state_rows(self._s.graph, self._s.a, self.c, self.d), label="rows")
        self._apply(q, q_sub)

    @rule(data=st.data(), k=st.integers(2, 30))
    def repeat(self, data: st.DataObject, k: int) -> None:
        """k steps on the same rows: the same verdicts push c towards the flush, d to d°."""
        q, q_sub = data.draw(state_rows(self._s.graph, self._s.a, self.c, self.d), label="rows")
        for _ in range(k):
            self._apply(q, q_sub)

    @rule(data=st.data(), k=st.integers(1, 40), jump=st.none() | _jumps)
    def near_fixed_point(self, data: st.DataObject, k: int, jump: float | None) -> None:
        """k steps with d°_i a few ulps from d_i for a subgoal i directly before F (N-9).

        R_i is empty, so Q~_i = Q = [t, 0, <= t ...] with t = fl(target * c_i) and
        Q_i = [0, 1, <= 0 ...]: A_i = {1} and d°_i = t / c_i, close to the target. A first
        step towards ``jump * d_i`` moves d_i off 1.0 (d = 1.0 cannot rise) or towards the
        subnormals (the flush of (16)). With one action there is no conflict: plain steps.
        """
        s = self._s
        i = data.draw(st.sampled_from(self.sinks), label="i")
        q, q_sub = data.draw(state_rows(s.graph, s.a, self.c, self.d), label="rows")
        if jump is not None:
            self._apply(*self._towards(q, q_sub, i, jump * float(self.d[i])))
        ulps = data.draw(st.integers(-2, 6), label="ulps below d_i")
        target = float(self.d[i])
        for _ in range(abs(ulps)):
            target = math.nextafter(target, -math.inf if ulps > 0 else math.inf)
        q, q_sub = self._towards(q, q_sub, i, max(target, 0.0))
        for _ in range(k):
            self._apply(q, q_sub)

    def _towards(
        self, q: FloatArray, q_sub: FloatArray, i: int, target: float
    ) -> tuple[FloatArray, FloatArray]:
        """The rows with Q and Q_i set so that d°_i = fl(fl(target * c_i) / c_i)."""
        q, q_sub = q.copy(), q_sub.copy()
        if self._s.a >= 2:
            t = target * float(self.c[i])
            q[0], q[1] = t, 0.0
            q[2:] = np.minimum(q[2:], t)
            q_sub[i, 0], q_sub[i, 1] = 0.0, 1.0
            q_sub[i, 2:] = np.minimum(q_sub[i, 2:], 0.0)
        return q, q_sub

    def _apply(self, q: FloatArray, q_sub: FloatArray) -> None:
        """One control step on the current coefficients, checked against the previous ones."""
        s = self._s
        c_old, d_old = self.c.copy(), self.d.copy()
        inputs = (q, q_sub, self.c, self.d)
        copies = [x.copy() for x in inputs]
        for x in inputs:
            x.setflags(write=False)
        delta = list(s.delta)
        result = control_step(
            q, q_sub, self.c, self.d, s.graph, s.beta, delta,
            update_c=s.update_c, update_d=s.update_d,
        )  # fmt: skip
        for before, after in zip(copies, inputs, strict=True):
            assert before.tobytes() == after.tobytes(), "control_step modified an input"
        assert delta == list(s.delta)
        for out in (result.c, result.d):
            assert not any(np.shares_memory(out, x) for x in inputs)
        self._check_decisions(q, q_sub, result)
        for i in range(s.graph.n):
            self._check_c(i, float(c_old[i]), float(result.c[i]), result)
            self._check_d(i, float(d_old[i]), float(result.d[i]), result)
        self.c, self.d = result.c.copy(), result.d.copy()
        self._check_state()

    def _decision(self, result: ControlResult, i: int) -> tuple[Verdict, float | None]:
        dec = next(dec for dec in result.decisions if dec.subgoal == i)
        return dec.verdict, dec.d_circ

    def _check_decisions(self, q: FloatArray, q_sub: FloatArray, result: ControlResult) -> None:
        graph = self._s.graph
        assert [dec.subgoal for dec in result.decisions] == list(graph.update_order())
        for dec in result.decisions:
            i = dec.subgoal
            qt = eq.q_tilde(q, q_sub, result.c, result.d, graph.downstream(i), check=False)
            assert dec.verdict is _expected_verdict(q_sub[i], qt), (i, dec)
            event(f"verdict {dec.verdict.value}")
            if dec.verdict is Verdict.HARMFUL:
                dc = eq.d_circ(q_sub[i], qt, float(result.c[i]), check=False)
                assert dec.d_circ == dc, (i, dec, dc)
                if dc == 0.0:
                    event("d_circ = 0")
            else:
                assert dec.d_circ is None

    def _check_c(self, i: int, old: float, new: float, result: ControlResult) -> None:
        s = self._s
        verdict, _ = self._decision(result, i)
        assert math.isfinite(new) and 0.0 <= new <= old, (i, old.hex(), new.hex())
        if verdict is Verdict.REDUNDANT and s.update_c:
            want = s.beta * old
            want = 0.0 if want < TINY else want
            assert new == want, (i, old.hex(), new.hex(), want.hex())
            self.reductions[i] += 1
            if new == 0.0 and old != 0.0:
                event("c flushed to 0")
        else:
            assert new.hex() == old.hex(), (i, verdict, old.hex(), new.hex())

    def _check_d(self, i: int, old: float, new: float, result: ControlResult) -> None:
        s = self._s
        verdict, dc = self._decision(result, i)
        delta = s.delta[i]
        assert math.isfinite(new) and new >= 0.0, (i, old.hex(), new.hex())
        if not (verdict is Verdict.HARMFUL and s.update_d):
            assert new.hex() == old.hex(), (i, verdict, old.hex(), new.hex())
            return
        assert dc is not None
        want = old
        if old > dc:
            raw = ((1.0 - delta) * old) + (delta * dc)
            want = old if raw > old else (dc if raw < dc else raw)  # the clamp of N-9
            if raw > old:
                event("the clamp kept d (unclamped, d would rise)")
            want = 0.0 if want < TINY else want
        assert new == want, (i, old.hex(), dc.hex(), delta.hex(), new.hex(), want.hex())
        culprit = f"d {old.hex()} -> {new.hex()}, d_circ {dc.hex()}, delta {delta.hex()}"
        assert new <= old, culprit
        if new != 0.0:
            assert new >= min(old, dc), culprit
        elif old != 0.0:
            event("d flushed to 0")

    def _check_state(self) -> None:
        s = self._s
        for name, v in (("c", self.c), ("d", self.d)):
            assert np.all(np.isfinite(v)), (name, v.tolist())
            assert np.all(v >= 0.0) and np.all(v <= 1.0), (name, [x.hex() for x in v.tolist()])
        for zeros, v in ((self.zero_c, self.c), (self.zero_d, self.d)):
            assert all(v[i] == 0.0 for i in zeros), "a flushed coefficient came back"
            zeros.update(int(i) for i in np.flatnonzero(v == 0.0))
        for i, k in enumerate(self.reductions):
            c_i = float(self.c[i])
            if s.beta == 0.5:
                assert c_i == (math.ldexp(1.0, -k) if k <= 1022 else 0.0), (i, k, c_i.hex())
            elif c_i > 0.0:
                # k roundings of at most 2^-53 each: |log c - k log beta| <= k 2^-52 (+ slack).
                err = abs(math.log(c_i) - k * math.log(s.beta))
                assert err <= k * 2.0**-52 + 1e-12 * (1.0 + k * abs(math.log(s.beta))), (i, k)

    @invariant()
    def coefficients_stay_in_bounds(self) -> None:
        """c and d finite, in [0, 1]; zeros stay zero; c follows beta^k (checked after rules)."""
        if self.setup is not None:
            self._check_state()


TestControl = ControlMachine.TestCase
TestControl.pytestmark = [pytest.mark.slow]
TestControl.settings = settings(
    max_examples=max(10, settings.default.max_examples // 5), stateful_step_count=50
)
