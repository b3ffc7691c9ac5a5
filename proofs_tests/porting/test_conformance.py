"""The conformance harness, the reference program, the JavaScript port and broken variants.

Checks: the reference conformance program and the Node port pass every vector of every suite;
the deliberately wrong readings of the spec (highest-index argmax ties, the preconditions
(9) skipped, d° = (1/c_i) m instead of m / c_i, the update order upstream first, a greedy
rollout capped at 200 steps, learning that stops only while the current episode is optimal, a
flush by magnitude keeping the sign, a line of spaces taken as a grid row, a chain ``F``
refused, a lone ``\r`` splitting graph chains, unchecked draws, a seed in one encoding only,
``delta: null`` refused, plain seeds accepted up to 2^64 - 1, draws that let u = NaN pass; of
extension E-1: only (9) moved to Q~^F_i, d° left on Q~_i, the test != 0 of (E-1.4) applied to
Q_i too, r_F given on a truncation, Q_F not bootstrapped on a truncation; of extension E-2:
the slip's uniform U' drawn before the action's U, a U' drawn when p = 0 too, the two
perpendicular actions swapped, the tables updated at the executed action, the thresholds
inclusive (u <= t), the second threshold as fl(fl(1 - p) + fl(0.5 p)), the slips on the low
end of [0, 1) (u < p); and of E-3: the share of a subgoal never judged as 0.0, a failed
precondition counted as redundant) each fail every case built to catch them, for the rule and
not by crashing; the harness compares exactly (float bits, types), reports each failure with
its spec section and equations, ends with ``N passed, N failed`` and exits 1 on a failure; a
program that dies or hangs fails its cases.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import re
import shlex
import shutil
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import cli, control, learner, loop, rng
from subgoal_rl import equations as eq
from subgoal_rl import extensions as ext
from subgoal_rl.conformance import codec, fuzz, handlers, harness, reference, transport
from subgoal_rl.conformance.cases import VARIANTS
from subgoal_rl.errors import GraphError, MapError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.worlds import slip

from ..conftest import REPO

VECTORS = REPO / "subgoal_rl" / "conformance" / "vectors"
PYTHON = shlex.quote(sys.executable)
REFERENCE = f"{PYTHON} -m subgoal_rl.conformance.reference"
NODE = shutil.which("node")


@pytest.fixture(scope="module")
def records() -> list[dict[str, Any]]:
    """Every committed case."""
    return harness.load(VECTORS)


def in_process(line: str) -> str:
    """The reference program without a subprocess (it sees monkeypatches)."""
    return json.dumps(reference.respond(line))


def failures(outcomes: list[harness.Outcome]) -> dict[str, str]:
    return {o.name: o.problem for o in outcomes if o.problem is not None}


# --- the reference and the port pass everything ------------------------------------------------


@pytest.mark.slow
def test_reference_program_passes_every_case(records: list[dict[str, Any]]) -> None:
    program = transport.Subprocess(REFERENCE, timeout=600.0, cwd=REPO)
    try:
        outcomes = harness.run(records, program)
    finally:
        assert program.close() == 0
    assert failures(outcomes) == {}
    assert {o.record["manifest"]["suite"] for o in outcomes} == set(harness.SUITES)


@pytest.mark.skipif(NODE is None, reason="node is not installed")
@pytest.mark.slow
def test_javascript_port_passes_every_case(records: list[dict[str, Any]]) -> None:
    program = transport.Subprocess(f"{NODE} ports/js/main.js", timeout=600.0, cwd=REPO)
    try:
        outcomes = harness.run(records, program)
    finally:
        assert program.close() == 0
    assert failures(outcomes) == {}


# --- broken variants fail the cases built to catch them ---------------------------------------


class _HighestIndexNumpy:
    """numpy, except that argmax resolves ties to the highest index."""

    def __getattr__(self, name: str) -> Any:
        return getattr(np, name)

    @staticmethod
    def argmax(values: npt.ArrayLike) -> int:
        a = np.asarray(values)
        return int(a.size - 1 - np.argmax(a[::-1]))


def _highest_index_ties(mp: pytest.MonkeyPatch) -> None:
    mp.setattr(eq, "np", _HighestIndexNumpy())
    mp.setattr(loop, "np", _HighestIndexNumpy())


def _preconditions_skipped(mp: pytest.MonkeyPatch) -> None:
    # (9) itself stays right; the judgements and the control do not consult it.
    honest = eq.preconditions_hold
    mp.setitem(
        handlers.HANDLERS,
        "preconditions_hold",
        lambda inp: honest(inp["q_i"], inp["q_tilde_i"]),
    )
    mp.setattr(eq, "preconditions_hold", lambda q_i, q_tilde_i, *, check=True: True)


def _reciprocal_d_circ(mp: pytest.MonkeyPatch) -> None:
    honest = eq.d_circ

    def d_circ(q_i: Any, q_tilde_i: Any, c_i: float, *, check: bool = True) -> float:
        honest(q_i, q_tilde_i, c_i, check=check)  # the same input checks
        m = honest(np.asarray(q_i, float), np.asarray(q_tilde_i, float), 1.0)  # m / 1.0 == m
        return math.inf if c_i == 0.0 or math.isinf(m) else (1.0 / c_i) * m

    mp.setattr(eq, "d_circ", d_circ)


def _upstream_first(mp: pytest.MonkeyPatch) -> None:
    honest_order = SubgoalGraph.update_order
    honest_delta = handlers.default_delta

    def delta(graph: SubgoalGraph) -> tuple[float, ...]:
        with pytest.MonkeyPatch.context() as inner:
            inner.setattr(SubgoalGraph, "update_order", honest_order)
            return honest_delta(graph)

    mp.setattr(SubgoalGraph, "update_order", lambda self: tuple(reversed(honest_order(self))))
    mp.setattr(handlers, "default_delta", delta)


def _greedy_cap_200(mp: pytest.MonkeyPatch) -> None:
    honest_rollout, honest_length = handlers.greedy_rollout, loop.greedy_length
    mp.setattr(handlers, "greedy_rollout", lambda dyn, q, qs, c, d, _: honest_rollout(
        dyn, q, qs, c, d, 200))  # fmt: skip
    mp.setattr(loop, "greedy_length", lambda w, t, c, d, _: honest_length(w, t, c, d, 200))


def _stop_while_optimal(mp: pytest.MonkeyPatch) -> None:
    def running(self: loop.EpisodeLog) -> bool:
        done = len(self.lengths)
        optimal_now = bool(self.lengths) and self.lengths[-1] == self.optimal_length
        return done < self._episodes or (not optimal_now and done < self._max_episodes)

    mp.setattr(loop.EpisodeLog, "running", running)


def _flush_by_magnitude(mp: pytest.MonkeyPatch) -> None:
    mp.setattr(eq, "flush_to_zero", lambda x: math.copysign(0.0, x) if abs(x) < eq.SMALLEST_NORMAL
               else x)  # fmt: skip


def _space_line_is_row(mp: pytest.MonkeyPatch) -> None:
    honest = handlers._world

    def world(lines: Any, max_states: int = handlers.DEFAULT_MAX_STATES) -> Any:
        if any(line and not line.strip() for line in lines):
            raise MapError("map:1: ragged rows (a line of spaces read as a grid row)")
        return honest(lines, max_states)

    mp.setattr(handlers, "_world", world)


def _cost_spares_bumps(mp: pytest.MonkeyPatch) -> None:
    honest = handlers._world

    def world(lines: Any, max_states: int = handlers.DEFAULT_MAX_STATES) -> Any:
        dyn = honest(lines, max_states)
        bump = dyn.next_state == np.arange(dyn.n_states)[:, None]
        reward = np.where(bump & ~dyn.terminal, -1.0, dyn.reward)
        return dataclasses.replace(dyn, reward=reward)

    mp.setattr(handlers, "_world", world)


def _wrap(mp: pytest.MonkeyPatch, function: str, before: Callable[[Any], Any]) -> None:
    """Replace a handler by ``before`` (which may raise or rewrite the input) then the honest."""
    honest = handlers.HANDLERS[function]
    mp.setitem(handlers.HANDLERS, function, lambda inp: honest(before(inp)))


def _refuse(error: type[Exception], message: str, when: Callable[[Any], bool]) -> Any:
    def check(inp: Any) -> Any:
        if when(inp):
            raise error(message)
        return inp

    return check


def _goal_chain_refused(mp: pytest.MonkeyPatch) -> None:
    alone = _refuse(GraphError, "a chain of F alone", lambda inp: any(
        chain.strip() == "F" for chain in re.split(r"[;\n]", inp["text"])))  # fmt: skip
    _wrap(mp, "parse_graph", alone)


def _cr_splits_chains(mp: pytest.MonkeyPatch) -> None:
    _wrap(mp, "parse_graph", lambda inp: {"text": inp["text"].replace("\r", "\n")})


def _draws_unchecked(mp: pytest.MonkeyPatch) -> None:
    mp.setitem(handlers.HANDLERS, "softmax_draw", lambda inp: rng.softmax_draw(
        inp["values"], inp["temperature"], inp["u"], check=False))  # fmt: skip
    mp.setitem(handlers.HANDLERS, "epsilon_greedy_draw", lambda inp: rng.epsilon_greedy_draw(
        inp["values"], inp["epsilon"], inp["u"], check=False))  # fmt: skip


def _seed_one_form(mp: pytest.MonkeyPatch) -> None:
    is_tag = lambda inp: isinstance(inp["seed"], codec.U64)  # noqa: E731
    _wrap(mp, "splitmix64", _refuse(ParameterError, "a u64 seed", lambda inp: not is_tag(inp)))
    _wrap(mp, "trial", _refuse(ParameterError, "an int seed", is_tag))


def _plain_seed_to_2_64(mp: pytest.MonkeyPatch) -> None:
    # Plain-integer seeds accepted up to 2^64 - 1, the range of the u64 tag.
    honest = handlers.seed_value

    def lenient(value: Any) -> int:
        plain = isinstance(value, int) and not isinstance(value, bool)
        return value if plain and 0 <= value < 2**64 else honest(value)

    mp.setattr(handlers, "seed_value", lenient)


def _draw_u_nan_accepted(mp: pytest.MonkeyPatch) -> None:
    # The draws check u as `u < 0 or u >= 1`, which u = NaN passes; the rest is checked.
    for name, draw, parameter in (
        ("softmax_draw", rng.softmax_draw, "temperature"),
        ("epsilon_greedy_draw", rng.epsilon_greedy_draw, "epsilon"),
    ):
        honest = handlers.HANDLERS[name]

        def handler(inp: Any, honest: Any = honest, draw: Any = draw, p: str = parameter) -> Any:
            if not (isinstance(inp["u"], float) and math.isnan(inp["u"])):
                return honest(inp)
            honest({**inp, "u": 0.0})  # values and T or epsilon checked as usual
            return draw(inp["values"], inp[p], inp["u"], check=False)

        mp.setitem(handlers.HANDLERS, name, handler)


def _delta_null_refused(mp: pytest.MonkeyPatch) -> None:
    _wrap(mp, "trial", _refuse(ParameterError, "delta", lambda inp: inp["delta"] is None))


def _control_step_as(mp: pytest.MonkeyPatch, wrong: Callable[..., Any]) -> None:
    """Replace the control step where the harness and the learner call it."""
    mp.setattr(handlers, "control_step", wrong)
    mp.setattr(loop, "control_step", wrong)


def _goal_precondition_only(mp: pytest.MonkeyPatch) -> None:
    # E-1 read as moving (9) only: the judgement "goal" computed as the candidate (E-1.3).
    honest = control.control_step

    def step(*args: Any, judgement: str = "paper", **kwargs: Any) -> Any:
        return honest(*args, judgement="informed" if judgement == "goal" else judgement, **kwargs)

    _control_step_as(mp, step)


def _goal_d_circ_on_q(mp: pytest.MonkeyPatch) -> None:
    # E-1 with (9) and the verdicts on Q~^F_i, but d° of (15) still on Q~_i (Q, not Q_F).
    honest = control.control_step

    def step(q_s: Any, *args: Any, judgement: str = "paper", **kwargs: Any) -> Any:
        if judgement != "goal":
            return honest(q_s, *args, judgement=judgement, **kwargs)
        q = np.asarray(q_s, dtype=np.float64)

        class Eq:
            """The equations, with d° computed on Q~_i from the arguments of the last Q~."""

            def __getattr__(self, name: str) -> Any:
                return getattr(eq, name)

            def q_tilde(self, basis: Any, *rest: Any, check: bool = True) -> Any:
                self.rest = rest
                return eq.q_tilde(basis, *rest, check=check)

            def d_circ(self, q_i: Any, _qt: Any, c_i: float, *, check: bool = True) -> float:
                return eq.d_circ(q_i, eq.q_tilde(q, *self.rest, check=False), c_i, check=check)

        patched = Eq()

        class Ext:
            """The extensions, with Q~^F_i recorded as the Q~ that d° above replaces."""

            def __getattr__(self, name: str) -> Any:
                return getattr(ext, name)

            def goal_q_tilde(self, basis: Any, *rest: Any, check: bool = True) -> Any:
                return patched.q_tilde(basis, *rest, check=check)

        with pytest.MonkeyPatch.context() as inner:
            inner.setattr(control, "eq", patched)
            inner.setattr(control, "ext", Ext())
            return honest(q_s, *args, judgement=judgement, **kwargs)

    _control_step_as(mp, step)


def _moved_q_i_nonzero(mp: pytest.MonkeyPatch) -> None:
    # (E-1.4) read as "relative to 0" for Q_i too: a non-zero Q_i entry suffices.
    honest = ext.moved_preconditions_hold

    def moved(q_i: Any, q_tilde_i: Any, *, check: bool = True) -> bool:
        honest(q_i, q_tilde_i, check=check)  # the same input checks
        return bool(np.any(np.asarray(q_i) != 0.0) and np.any(np.asarray(q_tilde_i) != 0.0))

    mp.setattr(ext, "moved_preconditions_hold", moved)


def _goal_on_truncation(*, reward: bool, terminal: bool) -> Callable[[pytest.MonkeyPatch], None]:
    """Q_F given r_F = 1 on a truncation (``reward``), or not bootstrapped there (``terminal``)."""

    def update(
        self: loop.GoalTable, rows: Any, rows_next: Any, action: int, terminated: bool, cfg: Any
    ) -> None:
        k = self.__dict__.get("_steps", 0) + 1  # the steps of this episode so far
        truncated = not terminated and k == cfg.max_steps
        self.__dict__["_steps"] = 0 if terminated or truncated else k
        nxt = None if terminated or (terminal and truncated) else self.row(rows_next[0])
        row = self.row(rows[0])
        r_f = ext.goal_reward(terminated or (reward and truncated))
        row[action] = eq.q_learning_update(row[action], r_f, nxt, cfg.alpha, cfg.gamma)

    return lambda mp: mp.setattr(loop.GoalTable, "update", update)


def _slip_as(mp: pytest.MonkeyPatch, wrong: Callable[..., int]) -> None:
    """Replace the slipped action (E-2.1) where the harness and the learner call it."""
    mp.setattr(slip, "slipped_action", wrong)
    mp.setattr(loop, "slipped_action", wrong)


class _Reordered(rng.SplitMix64):
    """The trial's generator with its uniforms in another order (see ``_uniforms_as``)."""

    swap = False  # U' before U: each step's pair of uniforms swapped
    skip = False  # one uniform more a step, unused (drawn for p = 0 too)

    def uniform(self) -> float:
        if self.skip:
            u = super().uniform()
            super().uniform()
            return u
        pending: list[float] = self.__dict__.setdefault("pending", [])
        if pending:
            return pending.pop()
        first = super().uniform()
        pending.append(first)
        return super().uniform()


def _uniforms_as(mp: pytest.MonkeyPatch, *, swap: bool, when: Callable[[float], bool]) -> None:
    """Trials whose slip satisfies ``when`` run on a reordered generator."""
    honest = learner.run_episodes
    kind = type("Reordered", (_Reordered,), {"swap": swap, "skip": not swap})

    def run(world: Any, tables: Any, n: int, graph: Any, cfg: Any, *rest: Any) -> Any:
        with pytest.MonkeyPatch.context() as inner:
            if when(cfg.slip):
                inner.setattr(loop, "SplitMix64", kind)
            return honest(world, tables, n, graph, cfg, *rest)

    mp.setattr(learner, "run_episodes", run)


def _slip_drawn_first(mp: pytest.MonkeyPatch) -> None:
    # U' drawn before the action's U: each step's two uniforms in the other order.
    _uniforms_as(mp, swap=True, when=lambda p: p > 0.0)


def _slip_drawn_at_zero(mp: pytest.MonkeyPatch) -> None:
    # U' drawn (and unused) when p = 0 too: every step takes two uniforms.
    _uniforms_as(mp, swap=False, when=lambda p: p == 0.0)


def _slip_perpendiculars_swapped(mp: pytest.MonkeyPatch) -> None:
    # (a + 3) % 4 on the first slip interval, (a + 1) % 4 on the second.
    honest = slip.slipped_action

    def wrong(action: int, p: float, u: float, *, check: bool = True) -> int:
        x = honest(action, p, u, check=check)
        return {(action + 1) % 4: (action + 3) % 4, (action + 3) % 4: (action + 1) % 4}.get(x, x)

    _slip_as(mp, wrong)


def _slip_updates_executed(mp: pytest.MonkeyPatch) -> None:
    # Q, the Q_i and Q_F updated at the executed action x_t instead of the chosen a_t.
    honest_slip, honest_update, honest_goal = (
        slip.slipped_action, loop.update_values, loop.GoalTable.update,
    )  # fmt: skip
    executed: list[int] = []
    used: list[int] = [0]

    def slipped(action: int, p: float, u: float, *, check: bool = True) -> int:
        x = honest_slip(action, p, u, check=check)
        executed[:] = [x]
        return x

    def update(tables: Any, rows: Any, rows_next: Any, action: int, *rest: Any) -> None:
        used[0] = executed.pop() if executed else action
        honest_update(tables, rows, rows_next, used[0], *rest)

    def goal(self: loop.GoalTable, rows: Any, rows_next: Any, _: int, *rest: Any) -> None:
        honest_goal(self, rows, rows_next, used[0], *rest)

    mp.setattr(loop, "slipped_action", slipped)
    mp.setattr(loop, "update_values", update)
    mp.setattr(loop.GoalTable, "update", goal)


def _slip_with(rule: Callable[[int, float, float, float, float], int]) -> Callable[..., int]:
    """A slipped action by ``rule(action, p, u, t1, t2)``, with the honest argument checks."""
    honest = slip.slipped_action

    def wrong(action: int, p: float, u: float, *, check: bool = True) -> int:
        honest(action, p, u, check=check)  # the same checks
        t1, t2 = slip.thresholds(p)
        return rule(int(action), float(p), float(u), t1, t2) % 4

    return wrong


def _slip_thresholds_inclusive(mp: pytest.MonkeyPatch) -> None:
    # u <= t instead of u < t.
    _slip_as(mp, _slip_with(lambda a, p, u, t1, t2: a if u <= t1 else a + 1 if u <= t2 else a + 3))


def _slip_threshold_sum(mp: pytest.MonkeyPatch) -> None:
    # The second threshold as fl(fl(1 - p) + fl(0.5 p)) (1 - p/2 in another rounding order).
    _slip_as(mp, _slip_with(lambda a, p, u, t1, t2: a if u < t1 else a + 1
                            if u < (1.0 - p) + 0.5 * p else a + 3))  # fmt: skip


def _slip_interval_low(mp: pytest.MonkeyPatch) -> None:
    # The slips on the low end of [0, 1): u < p/2 clockwise, u < p counter-clockwise.
    _slip_as(mp, _slip_with(lambda a, p, u, t1, t2: a + 1 if u < 0.5 * p else a + 3
                            if u < p else a))  # fmt: skip


def _share_unjudged_zero(mp: pytest.MonkeyPatch) -> None:
    # (E-3.1) with 0.0 for a subgoal never judged, in place of null.
    honest = ext.harm_share

    def share(redundant: Any, harmful: Any) -> float:
        h = honest(redundant, harmful)
        return 0.0 if h is None else h

    mp.setattr(ext, "harm_share", share)


def _verdicts_count_unjudged(mp: pytest.MonkeyPatch) -> None:
    # E-3's counts with a failed precondition (9) counted as a redundant verdict.
    honest = loop.control_step

    def counted(*args: Any, **kwargs: Any) -> control.ControlResult:
        result = honest(*args, **kwargs)
        failed = control.Verdict.PRECONDITIONS_FAILED
        decisions = tuple(
            control.Decision(x.subgoal, control.Verdict.REDUNDANT) if x.verdict is failed else x
            for x in result.decisions
        )
        return control.ControlResult(result.c, result.d, decisions)

    mp.setattr(loop, "control_step", counted)


def _outcome_as(mp: pytest.MonkeyPatch, inclusive: bool, listed: bool) -> None:
    # (E-2.3) with u <= S_k for u < S_k, or the last listed outcome as the fallback.
    honest = rng.outcome_draw

    def draw(probabilities: Any, u: Any, *, check: bool = True) -> int:
        honest(probabilities, u, check=check)  # the same checks
        total = 0.0
        for k, p in enumerate(probabilities):
            total += p
            if (u <= total) if inclusive else (u < total):
                return k
        return len(probabilities) - 1 if listed else honest(probabilities, u)

    mp.setattr(rng, "outcome_draw", draw)


def _outcome_draw_inclusive(mp: pytest.MonkeyPatch) -> None:
    _outcome_as(mp, inclusive=True, listed=False)


def _outcome_fallback_listed(mp: pytest.MonkeyPatch) -> None:
    _outcome_as(mp, inclusive=False, listed=True)


BREAK: dict[str, Callable[[pytest.MonkeyPatch], None]] = {
    "highest-index-ties": _highest_index_ties,
    "preconditions-skipped": _preconditions_skipped,
    "reciprocal-d-circ": _reciprocal_d_circ,
    "upstream-first": _upstream_first,
    "greedy-cap-200": _greedy_cap_200,
    "stop-while-optimal": _stop_while_optimal,
    "flush-by-magnitude": _flush_by_magnitude,
    "space-line-is-row": _space_line_is_row,
    "cost-spares-bumps": _cost_spares_bumps,
    "goal-chain-refused": _goal_chain_refused,
    "cr-splits-chains": _cr_splits_chains,
    "draws-unchecked": _draws_unchecked,
    "seed-one-form": _seed_one_form,
    "delta-null-refused": _delta_null_refused,
    "plain-seed-to-2-64": _plain_seed_to_2_64,
    "draw-u-nan-accepted": _draw_u_nan_accepted,
    "goal-precondition-only": _goal_precondition_only,
    "goal-d-circ-on-q": _goal_d_circ_on_q,
    "moved-q-i-nonzero": _moved_q_i_nonzero,
    "goal-reward-on-truncation": _goal_on_truncation(reward=True, terminal=False),
    "goal-truncation-terminal": _goal_on_truncation(reward=False, terminal=True),
    "slip-drawn-first": _slip_drawn_first,
    "slip-drawn-at-zero": _slip_drawn_at_zero,
    "slip-perpendiculars-swapped": _slip_perpendiculars_swapped,
    "slip-updates-executed": _slip_updates_executed,
    "slip-thresholds-inclusive": _slip_thresholds_inclusive,
    "slip-threshold-sum": _slip_threshold_sum,
    "slip-interval-low": _slip_interval_low,
    "outcome-draw-inclusive": _outcome_draw_inclusive,
    "outcome-fallback-listed": _outcome_fallback_listed,
    "share-unjudged-zero": _share_unjudged_zero,
    "verdicts-count-unjudged": _verdicts_count_unjudged,
}


def test_every_variant_is_implemented() -> None:
    assert set(BREAK) == set(VARIANTS)


@pytest.fixture(params=VARIANTS)
def broken(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    """The reference in this process, broken in one way."""
    BREAK[request.param](monkeypatch)
    yield request.param


def test_broken_variant_fails_the_cases_meant_to_catch_it(
    broken: str, records: list[dict[str, Any]]
) -> None:
    meant = [r for r in records if broken in r["manifest"]["catches"]]
    assert meant
    failed = failures(harness.run(meant, in_process))
    assert set(failed) == {r["manifest"]["case"] for r in meant}
    assert not [p for p in failed.values() if "InternalError" in p], failed


def test_broken_variant_still_passes_what_it_does_not_touch(
    broken: str, records: list[dict[str, Any]]
) -> None:
    untouched = [
        r
        for r in records
        if r["manifest"]["function"] in ("splitmix64", "dynamics") and not r["manifest"]["catches"]
    ]
    assert untouched and failures(harness.run(untouched, in_process)) == {}


# --- the comparison -----------------------------------------------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=False)


@given(st.floats(min_value=eq.SMALLEST_NORMAL, max_value=1e300), st.sampled_from([1.0, -1.0]))
def test_a_float_differs_from_its_neighbour(magnitude: float, sign: float) -> None:
    x = sign * magnitude
    other = math.nextafter(x, 0.0)
    assert harness.difference(x, x) is None
    assert harness.difference(x, other) is not None
    assert harness.difference(x, other, rel_tol=1e-9) is None


@given(st.lists(st.lists(finite, min_size=1, max_size=4), min_size=1, max_size=4), st.data())
def test_one_bit_anywhere_is_found(rows: list[list[float]], data: st.DataObject) -> None:
    i = data.draw(st.integers(0, len(rows) - 1))
    j = data.draw(st.integers(0, len(rows[i]) - 1))
    changed = [list(r) for r in rows]
    changed[i][j] = math.nextafter(changed[i][j], -math.inf)
    found = harness.difference({"q": rows}, {"q": changed})
    assert found is not None and found.startswith(f"at output.q[{i}][{j}]:")


def test_types_are_strict() -> None:
    assert harness.difference(1.0, 1) is not None  # a bare JSON number is not a float
    assert harness.difference(1, True) is not None
    assert harness.difference(0, 0.0) is not None
    assert harness.difference(0.0, -0.0) is not None
    assert harness.difference(math.nan, math.nan) is None
    assert harness.difference(math.inf, math.inf, rel_tol=0.5) is None
    assert harness.difference(math.inf, 1e308, rel_tol=0.5) is not None
    assert harness.difference([1], [1, 2]) is not None
    assert harness.difference({"a": 1}, {"b": 1}) is not None
    assert harness.difference(None, 0) is not None


def _record(expected: dict[str, Any]) -> dict[str, Any]:
    manifest = {
        "case": "d_circ.x", "suite": "equations", "function": "d_circ", "equations": ["(15)"],
        "interpretations": ["I-4"], "spec": ["spec/coefficients.md"], "catches": [],
        "description": "an example", "spec_version": "0.1.0",
    }  # fmt: skip
    return {"manifest": manifest, "input": {}, **expected}


@pytest.mark.parametrize(
    ("expected", "response", "passes"),
    [
        ({"output": {"float": "0.5"}}, {"id": "d_circ.x", "output": {"float": "0.5"}}, True),
        ({"output": {"float": "0.5"}}, {"id": "d_circ.x", "output": 0.5}, False),
        ({"output": {"float": "0.5"}}, {"id": "other", "output": {"float": "0.5"}}, False),
        ({"error": "ArrayError"}, {"id": "d_circ.x", "error": "ArrayError: q_i is empty"}, True),
        ({"error": "ArrayError"}, {"id": "d_circ.x", "error": "ParameterError: no"}, False),
        ({"error": "ArrayError"}, {"id": "d_circ.x", "output": {"float": "0.5"}}, False),
        ({"output": {"float": "0.5"}}, {"id": "d_circ.x", "error": "ArrayError"}, False),
        ({"output": {"float": "0.5"}}, {"id": "d_circ.x"}, False),
        ({"output": [1, 1]}, {"id": "d_circ.x", "output": {"runs": [[1, 2]]}}, True),
    ],
)
def test_judge(expected: dict[str, Any], response: dict[str, Any], passes: bool) -> None:
    outcome = harness.judge(_record(expected), json.dumps(response))
    assert (outcome.problem is None) == passes


def test_judge_refuses_lines_that_are_not_json() -> None:
    outcome = harness.judge(_record({"output": 1}), "not json")
    assert outcome.problem is not None and "not JSON" in outcome.problem


def test_report_names_the_spec_and_counts() -> None:
    good = harness.Outcome(_record({"output": 1}), None, 1)
    bad = harness.Outcome(_record({"output": 1}), "at output: expected 1, got 2", 2)
    out = io.StringIO()
    assert harness.report([good, bad, bad], out) == 2
    text = out.getvalue()
    assert "FAIL d_circ.x" in text and "spec/coefficients.md; equations (15); I-4" in text
    assert text.splitlines()[-1] == "1 passed, 2 failed"


# --- programs that misbehave, and the command line ---------------------------------------------


def _program(code: str) -> str:
    return f"{PYTHON} -c {shlex.quote(code)}"


def test_a_program_that_exits_fails_every_case(records: list[dict[str, Any]]) -> None:
    program = transport.Subprocess(_program("pass"), timeout=60.0)
    outcomes = harness.run(records[:3], program)
    program.close()
    assert len(failures(outcomes)) == 3
    assert all("exited" in (o.problem or "") for o in outcomes)


def test_a_program_that_hangs_is_stopped(records: list[dict[str, Any]]) -> None:
    program = transport.Subprocess(_program("import time; time.sleep(3600)"), timeout=0.5)
    outcomes = harness.run(records[:2], program)
    program.close()
    assert "no answer" in (outcomes[0].problem or "")
    assert (outcomes[1].problem or "").startswith("not run")


def test_a_program_that_cannot_start() -> None:
    with pytest.raises(transport.ProgramError):
        transport.Subprocess("/nonexistent/program", timeout=1.0)


def test_the_reference_answers_protocol_errors() -> None:
    assert reference.respond("{").get("error", "").startswith("ProtocolError")
    bad_function = reference.respond(json.dumps({"id": 1, "function": "nope", "input": {}}))
    assert bad_function["id"] == 1 and bad_function["error"].startswith("ProtocolError")
    not_object = reference.respond(json.dumps({"id": 2, "function": "d_circ", "input": [1]}))
    assert not_object["error"].startswith("ProtocolError")
    missing = reference.respond(json.dumps({"id": 3, "function": "d_circ", "input": {}}))
    assert missing["error"].startswith("InternalError: KeyError")


def test_reference_serves_until_the_input_ends() -> None:
    requests = "\n".join(
        json.dumps({"id": k, "function": "flush_to_zero", "input": {"x": codec.encode(x)}})
        for k, x in enumerate([1.0, 1e-310])
    )
    out = io.StringIO()
    assert reference.serve(io.StringIO(requests + "\n\n"), out) == 0
    answers = [json.loads(line) for line in out.getvalue().splitlines()]
    assert answers == [{"id": 0, "output": {"float": "1.0"}}, {"id": 1, "output": {"float": "0.0"}}]


def test_cli_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    ok = ["conformance", "--program", REFERENCE, "--suite", "rng", "--case", "softmax_draw.*"]
    assert cli.main(ok) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "21 passed, 0 failed"
    wrong = _program(
        "import json, sys\n"
        "for line in sys.stdin:\n"
        "    print(json.dumps({'id': json.loads(line)['id'], 'output': 0}), flush=True)\n"
    )
    assert cli.main(["conformance", "--program", wrong, "--case", "softmax_draw.flat*"]) == 1
    out = capsys.readouterr().out
    assert "FAIL softmax_draw.flat_boundary" in out and "spec/randomness.md" in out
    assert out.splitlines()[-1] == "2 passed, 2 failed"
    assert cli.main(["conformance", "--program", REFERENCE, "--case", "no.such.case"]) == 2
    assert cli.main(["conformance", "--program", REFERENCE, "--rel-tol", "-1"]) == 2


def test_vectors_dir_is_the_package_directory() -> None:
    from subgoal_rl.commands.vectors import vectors_dir
    from subgoal_rl.conformance import generate

    assert vectors_dir().resolve() == VECTORS.resolve() == generate.VECTORS_DIR
    assert isinstance(vectors_dir(), Path)


def test_conformance_works_from_any_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    assert cli.main(["conformance", "--program", REFERENCE, "--case", "flush_to_zero.*"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "10 passed, 0 failed"


@pytest.mark.slow
def test_vectors_check_elsewhere_says_where_it_looked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.main(["vectors", "check", "--dir", str(tmp_path / "none")]) == 1
    err = capsys.readouterr().err
    assert "no vectors to check (no such directory" in err and "stale" not in err
    assert str(tmp_path / "none") in err


# --- the random mode ----------------------------------------------------------------------------


def test_random_mode_is_deterministic_and_covers_every_function() -> None:
    first = fuzz.random_records(3, 5)
    assert first == fuzz.random_records(3, 5)
    assert first != fuzz.random_records(3, 6)
    assert {r["manifest"]["function"] for r in first} == set(handlers.HANDLERS)
    assert len(first) == 3 * (len(handlers.HANDLERS) + len(fuzz.EXTENDED))
    e1 = [r for r in first if r["manifest"]["case"].split(".")[1].startswith("random_e1_")]
    assert {r["manifest"]["suite"] for r in e1} == {"extensions"} and len(e1) == 6
    assert fuzz.random_records(3, 5, ["control_step", "trial"]) == [
        r for r in first if r["manifest"]["function"] in ("control_step", "trial") and r not in e1
    ]  # without a function of the extensions suite, the paper's random cases only


@pytest.mark.slow
def test_random_mode_passes_the_reference_and_catches_a_variant(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    records = fuzz.random_records(40, 0)
    assert failures(harness.run(records, in_process)) == {}
    _flush_by_magnitude(monkeypatch)  # the reference broken: random flushes of x < 0 differ
    failed = failures(harness.run(records, in_process))
    assert failed and {name.split(".")[0] for name in failed} <= {"flush_to_zero"}


def test_cli_random_mode(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["conformance", "--program", REFERENCE, "--random", "3", "--suite", "graph"]
    assert cli.main(argv) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "6 passed, 0 failed"
    assert cli.main([*argv[:4], "0"]) == 2
    assert cli.main([*argv, "--vectors", "."]) == 2


@pytest.mark.skipif(NODE is None, reason="node is not installed")
@pytest.mark.slow
def test_javascript_port_passes_random_cases() -> None:
    program = transport.Subprocess(f"{NODE} ports/js/main.js", timeout=600.0, cwd=REPO)
    try:
        outcomes = harness.run(fuzz.random_records(50, 1), program)
    finally:
        assert program.close() == 0
    assert failures(outcomes) == {}


# --- a hostile program, and hostile vector files (issue 15 item 6) ------------------------------


def _answering(output: str) -> str:
    """A program answering every request with ``{"id": ID, "output": OUTPUT}`` (raw text)."""
    return _program(
        "import json, sys\n"
        "for line in sys.stdin:\n"
        "    rid = json.dumps(json.loads(line)['id'])\n"
        f"    sys.stdout.write('{{\"id\": ' + rid + ', \"output\": ' + {output} + '}}\\n')\n"
        "    sys.stdout.flush()\n"
    )


@pytest.mark.parametrize(
    ("output", "problem"),
    [
        ("'[' * 200000 + ']' * 200000", "not JSON"),
        ("'9' * 5000", "not JSON"),
        ("json.dumps({'u64': '\\u00b2'})", "malformed output"),
        ("json.dumps({'runs': [[0, 100000000000]]})", "malformed output"),
        ("'[' * 100 + ']' * 100", "malformed output"),
    ],
)
def test_hostile_answers_fail_their_case(
    records: list[dict[str, Any]], output: str, problem: str
) -> None:
    program = transport.Subprocess(_answering(output), timeout=60.0)
    try:
        outcomes = harness.run(records[:2], program)
    finally:
        program.close()
    assert all(problem in (o.problem or "") for o in outcomes), [o.problem for o in outcomes]


def test_output_that_is_not_utf8_fails_one_case_quickly(records: list[dict[str, Any]]) -> None:
    code = (
        "import json, sys\n"
        "for k, line in enumerate(sys.stdin):\n"
        "    if k == 0:\n"
        "        sys.stdout.buffer.write(b'\\xff\\xfe\\n'); sys.stdout.flush(); continue\n"
        "    print(json.dumps({'id': json.loads(line)['id'], 'output': 0}), flush=True)\n"
    )
    program = transport.Subprocess(_program(code), timeout=120.0)
    start = time.monotonic()
    try:
        outcomes = harness.run(records[:2], program)
    finally:
        program.close()
    assert time.monotonic() - start < 30.0
    assert "not UTF-8" in (outcomes[0].problem or "")
    assert "not run" not in (outcomes[1].problem or "") and "exited" not in (
        outcomes[1].problem or ""
    )


@pytest.mark.slow
def test_a_background_child_holding_stdout_does_not_hang(records: list[dict[str, Any]]) -> None:
    program = transport.Subprocess("sh -c 'sleep 300 & exit 0'", timeout=120.0)
    start = time.monotonic()
    outcomes = harness.run(records[:2], program)
    assert program.close() == 0
    assert time.monotonic() - start < 30.0
    assert "exited" in (outcomes[0].problem or "")
    with pytest.raises(ProcessLookupError):  # close() ended the program's process group
        for _ in range(100):
            os.killpg(program._proc.pid, 0)
            time.sleep(0.05)


def test_a_program_that_never_reads_is_stopped() -> None:
    big = {**_record({"output": 1}), "input": {"x": "a" * 1_000_000}}  # more than a pipe buffer
    program = transport.Subprocess(_program("import time; time.sleep(3600)"), timeout=1.0)
    outcomes = harness.run([big, big], program)
    program.close()
    assert "no answer" in (outcomes[0].problem or "")


@pytest.mark.parametrize(
    ("argv", "files"),
    [
        (["--program", ""], {}),
        (["--program", "'unclosed"], {}),
        (["--program", REFERENCE, "--vectors", "{dir}"], {"rng.json": "not json"}),
        (["--program", REFERENCE, "--vectors", "{dir}"], {"rng.json": '{"cases": 3}'}),
        (
            ["--program", REFERENCE, "--vectors", "{dir}"],
            {"rng.json": json.dumps({"cases": [{"manifest": {"suite": "rng"}, "input": {}}]})},
        ),
        (["--program", REFERENCE, "--vectors", "{dir}/missing"], {}),
    ],
)
def test_harness_misuse_is_one_line_and_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], files: dict[str, str]
) -> None:
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    argv = [a.replace("{dir}", str(tmp_path)) for a in argv]
    assert cli.main(["conformance", *argv, "--suite", "rng"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("subgoal-rl: error:"), err


# --- the decoder on anything --------------------------------------------------------------------

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4)
    | st.dictionaries(st.sampled_from(["float", "u64", "runs", "x"]) | st.text(max_size=3),
                      inner, max_size=3),
    max_leaves=20,
)  # fmt: skip
tagged = st.one_of(
    st.builds(lambda v: {"float": v}, json_values),
    st.builds(lambda v: {"u64": v}, json_values),
    st.builds(lambda v: {"runs": v}, json_values),
    st.builds(lambda v, n: {"runs": [[v, n]]}, json_values, st.integers(-2, 10**12)),
    st.builds(lambda t: {"u64": t}, st.text(alphabet="0123456789²٣ -+", max_size=25)),
)


@given(st.one_of(json_values, tagged, st.lists(tagged, max_size=3)))
@pytest.mark.slow
def test_the_decoder_answers_or_raises_codec_error(value: Any) -> None:
    try:
        decoded = codec.decode(value)
    except codec.CodecError:
        return
    codec.encode(decoded) if not _has_big_int(decoded) else None  # encodable, or a big int


def _has_big_int(value: Any) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, int):
        return abs(value) > 2**53
    if isinstance(value, list):
        return any(_has_big_int(v) for v in value)
    if isinstance(value, dict):
        return any(_has_big_int(v) for v in value.values())
    return False


@given(st.text(max_size=200) | st.builds(json.dumps, json_values))
def test_judge_answers_every_line(line: str) -> None:
    outcome = harness.judge(_record({"output": 1}), line)
    assert outcome.problem is None or isinstance(outcome.problem, str)


def test_judge_on_a_response_with_a_matching_id_and_hostile_output() -> None:
    for output in ("[" * 100_000 + "]" * 100_000, "1" * 5000, '{"u64": "\u00b2"}'):
        line = '{"id": "d_circ.x", "output": ' + output + "}"
        assert harness.judge(_record({"output": 1}), line).problem is not None
