"""The compiled engine is bit-identical to the reference engine (float64 bits, no tolerance).

Checks: :func:`subgoal_rl.fast.run_trial` runs the loop of :func:`subgoal_rl.learner.run_trial`
exactly: splitmix64 (I-11), the softmax and epsilon-greedy draws (I-11, I-15), Eqs. (3)(4)
with the virtual reward (I-1, I-2, I-13), Eq. (5), the control of Fig. 3 in update order with
Eqs. (6)-(16) (I-3, I-4, I-5, I-6, I-7), the greedy protocol with loop detection (I-12) and the
episodes / max_episodes rule: on hypothesis-built random key/door worlds with random subgoal
DAGs over their keys, on long runs of the built-in worlds into the flush-to-zero regime, and on
the golden trajectories. Also: the engine selection of :mod:`subgoal_rl.engine`.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st

from subgoal_rl import equations as eq
from subgoal_rl import fast
from subgoal_rl.config import LearnConfig
from subgoal_rl.control import Verdict, control_step
from subgoal_rl.engine import (
    choose_numba_cache,
    fast_available,
    numba_cache_folder,
    resolve,
    run,
)
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult, run_trial
from subgoal_rl.rng import SplitMix64, epsilon_greedy_draw, softmax_draw
from subgoal_rl.worlds import load_world

from ..conftest import budget
from ..strategies import ControlCase, TrialCase, control_cases, dags, trial_cases


def bits(a: np.ndarray) -> bytes:
    """The raw float64 bytes of an array: equality of these is bit equality."""
    return np.ascontiguousarray(a, dtype=np.float64).tobytes()


def assert_identical(ref: TrialResult, got: TrialResult) -> None:
    """Every field of two trial results is equal, floats bit for bit (the verdict counts of
    spec/extensions.md, E-3, included)."""
    assert got.steps == ref.steps
    assert got.greedy_lengths == ref.greedy_lengths
    assert got.first_arrival == ref.first_arrival
    assert got.first_optimal == ref.first_optimal
    assert got.optimal_length == ref.optimal_length
    assert got.c.shape == ref.c.shape and got.d.shape == ref.d.shape
    assert bits(got.c) == bits(ref.c), "c after some episode differs"
    assert bits(got.d) == bits(ref.d), "d after some episode differs"
    assert got.q.shape == ref.q.shape and got.q_sub.shape == ref.q_sub.shape
    assert bits(got.q) == bits(ref.q), "Q differs"
    assert bits(got.q_sub) == bits(ref.q_sub), "some Q_i differs"
    assert got.verdicts.dtype == ref.verdicts.dtype == np.int64
    assert got.verdicts.tolist() == ref.verdicts.tolist(), "the verdict counts (E-3) differ"


# --- random worlds, built so that the goal is reachable (strategies.trial_cases) ---------------


def _run_both(
    case: TrialCase, config: LearnConfig | None = None
) -> tuple[TrialResult, TrialResult]:
    cfg = case.config if config is None else config
    ref = run_trial(case.dynamics, case.graph, cfg)
    got = fast.run_trial(case.dynamics, case.graph, cfg)
    _events(case, ref)
    return ref, got


def _events(case: TrialCase, result: TrialResult) -> None:
    """Label what a case exercised (``--hypothesis-show-statistics``)."""
    event(f"subgoals: {case.graph.n}, edges between subgoals: {len(case.graph.edges())}")
    event(f"control {case.config.control}, selector {case.config.selector}")
    if result.c.size:
        event(f"some c reduced: {bool((result.c < 1.0).any())}")
        event(f"some d reduced: {bool((result.d < 1.0).any())}")
        flushed = bool((result.c == 0.0).any() or (result.d == 0.0).any())
        event(f"some c or d flushed to 0: {flushed}")
    event(f"goal reached by a greedy rollout: {result.first_arrival is not None}")
    event(f"a greedy rollout failed: {None in result.greedy_lengths}")


@budget(0.5)
@given(trial_cases(max_episodes=6, max_steps=30))
def test_random_worlds_identical_after_every_episode(case: TrialCase) -> None:
    # Q and Q_i after episode k are the final tables of the same trial cut at k episodes.
    for k in range(1, case.config.episodes + 1):
        ref, got = _run_both(case, replace(case.config, episodes=k))
        assert_identical(ref, got)


@budget(0.5)
@given(trial_cases(max_episodes=80, max_steps=60))
def test_random_worlds_identical_longer_trials(case: TrialCase) -> None:
    # c, d and the greedy length after every episode; Q and Q_i at the end.
    ref, got = _run_both(case)
    assert_identical(ref, got)


@budget(0.2)
@given(trial_cases(max_episodes=4, max_steps=30), st.integers(0, 12))
def test_random_worlds_identical_with_max_episodes(case: TrialCase, extra: int) -> None:
    # Learning goes on past `episodes` until the greedy path is optimal or max_episodes.
    cfg = replace(case.config, max_episodes=case.config.episodes + extra)
    ref, got = _run_both(case, cfg)
    assert_identical(ref, got)
    assert ref.episodes == got.episodes


@budget(0.1)
@given(trial_cases(max_episodes=10, max_steps=20), st.integers(1, 4))
def test_chunked_kernel_calls_and_progress(case: TrialCase, chunk: int) -> None:
    # The kernel runs episodes in chunks; neither the chunk size nor progress changes a bit.
    ref = run_trial(case.dynamics, case.graph, case.config)
    seen: list[int] = []
    old = fast.CHUNK_EPISODES, fast.PROGRESS_CHUNK_EPISODES
    try:
        fast.CHUNK_EPISODES = fast.PROGRESS_CHUNK_EPISODES = chunk
        got = fast.run_trial(case.dynamics, case.graph, case.config)
        with_progress = fast.run_trial(case.dynamics, case.graph, case.config, progress=seen.append)
    finally:
        fast.CHUNK_EPISODES, fast.PROGRESS_CHUNK_EPISODES = old
    assert_identical(ref, got)
    assert_identical(ref, with_progress)
    assert seen == list(range(1, ref.episodes + 1))


@given(st.integers(0, 2**64 - 1))
def test_kernel_splitmix64_matches_rng(seed: int) -> None:
    rng = SplitMix64(seed)
    state = seed
    for _ in range(5):
        new_state, u = fast._splitmix64(np.uint64(state))
        assert u == rng.uniform()
        state = int(new_state)
        assert state == rng.state


@given(st.data())
def test_downstream_arrays_are_the_graphs_r_i(data: st.DataObject) -> None:
    graph = data.draw(dags()).graph
    ptr, idx = fast.downstream_arrays(graph)
    assert ptr.shape == (graph.n + 1,) and ptr[0] == 0
    for i in range(graph.n):
        assert idx[ptr[i] : ptr[i + 1]].tolist() == sorted(graph.downstream(i))


# --- long runs on the built-in worlds ---------------------------------------------------------

LONG_RUNS = [
    # (world, subgoals, config, the subgoals whose c must have flushed to 0.0)
    ("gw2", "key1 -> key2 -> F", LearnConfig(episodes=200, seed=1, beta=0.9), (0, 1)),
    ("gw3", "key1 -> F", LearnConfig(episodes=300, seed=1, beta=0.9), (0,)),
    ("gw2x", "key2 -> key1 -> F", LearnConfig(episodes=150, seed=3, control="d-only"), ()),
    ("gw2two", "key1 -> F; key2 -> F", LearnConfig(episodes=150, seed=2, control="c-only"), ()),
    ("gw2", "key1 -> key2 -> F", LearnConfig(episodes=100, seed=4, control="off"), ()),
    ("gw1", "none", LearnConfig(episodes=2000, seed=5), ()),
    (
        "gw1",
        "key1 -> key2 -> F",
        LearnConfig(episodes=60, seed=6, selector="epsilon-greedy", max_episodes=120),
        (),
    ),
]


@pytest.mark.parametrize(
    ("world", "subgoals", "config", "flushed"),
    LONG_RUNS,
    ids=[f"{w}-{s}-{c.episodes}-{c.control}-{c.selector}" for w, s, c, _ in LONG_RUNS],
)
@pytest.mark.slow
def test_long_runs_on_builtin_worlds(
    world: str, subgoals: str, config: LearnConfig, flushed: tuple[int, ...]
) -> None:
    dynamics = load_world(world)
    graph = SubgoalGraph.parse(subgoals)
    ref = run_trial(dynamics, graph, config)
    got = fast.run_trial(dynamics, graph, config)
    assert_identical(ref, got)
    for i in flushed:  # the flush-to-zero regime (I-5) was reached, and identically
        assert got.c[-1, i] == 0.0
        first = int(np.argmax(got.c[:, i] == 0.0))
        assert 0.0 < got.c[first - 1, i] < 1e-300 if first > 0 else True


@pytest.mark.slow
def test_flush_regime_reaches_zero_weights_in_the_sums() -> None:
    # With c flushed, the zero terms of Eq. (5)(6) are still added: bit-identical, and the
    # trial goes on for hundreds of episodes after the flush.
    dynamics, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> F; key2 -> F")
    config = LearnConfig(episodes=400, seed=0, beta=0.5)
    ref, got = run_trial(dynamics, graph, config), fast.run_trial(dynamics, graph, config)
    assert_identical(ref, got)
    zero = np.flatnonzero((got.c == 0.0).all(axis=1))
    assert zero.size > 0 and zero[0] < 300


# --- the inline equations against equations.py, on every binary64 input of their domains ----
#
# Not only the values a trial reaches: raw bit patterns (every finite double is drawn with
# positive probability), signed zeros, subnormals, 2^-1022 and its neighbours, +-MAX and, where
# the domain allows, +inf. Each kernel is called on one-row tables (s = 0, i = 0).

MAX = sys.float_info.max
EDGES = (
    0.0, -0.0, 5e-324, -5e-324, 2.0**-1022, -(2.0**-1022), math.nextafter(2.0**-1022, 0.0),
    math.nextafter(2.0**-1022, 1.0), 1.0, -1.0, 0.5, MAX, -MAX, math.nextafter(MAX, 0.0),
    MAX / 2, -MAX / 2,
)  # fmt: skip


def _double(bits64: int) -> float:
    return float(np.array([bits64], dtype=np.uint64).view(np.float64)[0])


HUGE = st.floats(min_value=2.0**1022, max_value=MAX)  # differences of these can overflow
FINITE = st.one_of(
    st.integers(0, 2**64 - 1).map(_double).filter(math.isfinite),
    st.sampled_from(EDGES),
    st.floats(allow_nan=False, allow_infinity=False),
    HUGE,
    HUGE.map(lambda x: -x),
)
NON_NEGATIVE = FINITE.map(abs)  # -0.0 included (abs keeps no sign), as the domain's >= 0
UNIT = st.one_of(FINITE.map(lambda x: abs(x) % 1.0), st.sampled_from((0.0, 0.5, 1 - 2**-53)))


def _rows(n: int, n_actions: int) -> st.SearchStrategy[np.ndarray]:
    return st.lists(FINITE, min_size=n * n_actions, max_size=n * n_actions).map(
        lambda xs: np.array(xs, dtype=np.float64).reshape(n, n_actions)
    )


def _same(x: float, y: float) -> bool:
    """Bit equality, except that two NaNs count as equal (the spec fixes no NaN payload)."""
    return (math.isnan(x) and math.isnan(y)) or bits(np.array([x])) == bits(np.array([y]))


@st.composite
def _pairs(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    """Q_i(s, .) and Q~_i(s, .): finite rows of 1..6 actions."""
    two = draw(st.integers(1, 6).flatmap(lambda k: _rows(2, k)))
    return two[0], two[1]


@given(_pairs(), NON_NEGATIVE)
def test_kernel_d_circ_is_equations_d_circ(pair: tuple[np.ndarray, np.ndarray], c_i: float) -> None:
    # Eqs. (7)(9)(15): a~*, the preconditions, A_i(s) non-empty and d° (overflow halving, N-6).
    q_i, qt = pair
    star = fast._argmax(qt)
    assert star == eq.downstream_greedy_action(qt)
    fast_pre = fast._sub_row_max(q_i.reshape(1, 1, -1), 0, 0) > 0.0 and qt[star] > 0.0
    assert fast_pre == eq.preconditions_hold(q_i, qt)
    harmful, m = fast._conflict(q_i.reshape(1, 1, -1), 0, 0, qt, star)
    assert harmful == bool(eq.conflict_actions(q_i, qt))
    assert _same(fast._d_circ(m, c_i), eq.d_circ(q_i, qt, c_i))


def test_kernel_d_circ_on_the_overflowing_row() -> None:
    # Q_i = [-MAX, MAX], Q~_i = [MAX, -MAX]: both differences overflow; halved, the ratio is 1.
    q_i, qt = np.array([-MAX, MAX]), np.array([MAX, -MAX])
    harmful, m = fast._conflict(q_i.reshape(1, 1, -1), 0, 0, qt, fast._argmax(qt))
    assert harmful and fast._d_circ(m, 1.0) == eq.d_circ(q_i, qt, 1.0) == 1.0


@given(NON_NEGATIVE, st.one_of(NON_NEGATIVE, st.just(math.inf)), FINITE)
def test_kernel_update_d_is_equations_update_d(d_i: float, d_circ: float, x: float) -> None:
    delta_i = 1.0 if x == 0.0 else (abs(x) % 1.0 or 1.0)  # (0, 1]
    assert _same(fast._update_d(d_i, d_circ, delta_i), eq.update_d(d_i, d_circ, delta_i))


@given(NON_NEGATIVE, UNIT.filter(lambda b: b > 0.0))
def test_kernel_reduce_c_is_equations_reduce_c(c_i: float, beta: float) -> None:
    assert _same(fast._reduce_c(c_i, beta), eq.reduce_c(c_i, beta))


@st.composite
def _sums(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[int]]:
    """q (A,), q_sub (n, A), c, d (n,) and a subset of 0..n-1, every value finite."""
    n, n_actions = draw(st.integers(0, 4)), draw(st.integers(1, 5))
    q = draw(_rows(1, n_actions))[0]
    q_sub = draw(_rows(n, n_actions))
    c = np.array(draw(st.lists(NON_NEGATIVE, min_size=n, max_size=n)), dtype=np.float64)
    d = np.array(draw(st.lists(NON_NEGATIVE, min_size=n, max_size=n)), dtype=np.float64)
    return q, q_sub, c, d, draw(st.lists(st.sampled_from(range(n)), unique=True)) if n else []


@given(_sums())
def test_kernel_sums_are_equations_sums(case: tuple) -> None:  # type: ignore[type-arg]
    # Eqs. (5)(6) with any finite c, d >= 0: overflow to +-inf and the NaN of P-10 included.
    q, q_sub, c, d, down = case
    tables = q.reshape(1, -1), q_sub.reshape(len(c), 1, len(q))
    ptr = np.array([0, len(down)], dtype=np.int64)
    idx = np.array(sorted(down), dtype=np.int64)
    got, got_tilde = np.empty_like(q), np.empty_like(q)
    with np.errstate(all="ignore"):  # c_i d_i may overflow: equations.py warns, the kernel not
        w = c * d  # as the engine keeps it
        want = eq.composite_q(q, q_sub, c, d)
        want_tilde = eq.q_tilde(q, q_sub, c, d, down)
    fast._composite(got, *tables, w, 0)
    fast._q_tilde(got_tilde, tables[0], tables[1], w, ptr, idx, 0, 0)
    assert all(_same(x, y) for x, y in zip(got.tolist(), want.tolist(), strict=True))
    assert all(_same(x, y) for x, y in zip(got_tilde.tolist(), want_tilde.tolist(), strict=True))


@st.composite
def _row_maps(draw: st.DrawFn) -> tuple[np.ndarray, ...]:
    """Tables indexed as the tabulated path's: q (R, A) and its row r; q_sub (n, 2X, A), the
    state's x row and its mask; finite c, d >= 0."""
    n, n_actions = draw(st.integers(0, 3)), draw(st.integers(1, 5))
    n_q, n_x = draw(st.integers(1, 3)), draw(st.integers(1, 3))
    q = draw(_rows(n_q, n_actions))
    q_sub = draw(_rows(n * 2 * n_x, n_actions)).reshape(n, 2 * n_x, n_actions)
    c = np.array(draw(st.lists(NON_NEGATIVE, min_size=n, max_size=n)), dtype=np.float64)
    d = np.array(draw(st.lists(NON_NEGATIVE, min_size=n, max_size=n)), dtype=np.float64)
    r, x = draw(st.integers(0, n_q - 1)), draw(st.integers(0, n_x - 1))
    return q, np.int64(r), q_sub, c, d, np.int64(x), np.int64(draw(st.integers(0, 7)))


@given(_row_maps())
def test_kernel_composite_rows_reads_the_tabulated_paths_rows(case: tuple[np.ndarray, ...]) -> None:
    # Eq. (5) on Q's row r and, for each i, Q_i's row of (x, bit i of the mask): 2 x + bit.
    q, r, q_sub, c, d, x, mask = case
    rows = np.array([q_sub[i, 2 * x + (mask >> i & 1)] for i in range(len(c))])
    with np.errstate(all="ignore"):  # c_i d_i may overflow: equations.py warns, the kernel not
        w = c * d
        want = eq.composite_q(q[r], rows.reshape(len(c), q.shape[1]), c, d)
    got = np.empty(q.shape[1])
    fast._composite_rows(got, q, r, q_sub, w, 2 * x, mask, False)
    assert all(_same(a, b) for a, b in zip(got.tolist(), want.tolist(), strict=True))


@given(_row_maps(), st.lists(st.booleans(), min_size=3, max_size=3), UNIT, UNIT)
def test_kernel_composite_rows_skips_zero_weights_without_changing_a_draw(
    case: tuple[np.ndarray, ...], zeroed: list[bool], u: float, epsilon: float
) -> None:
    # The tabulated path's Q_A (skip_zero): on a trial's domain (Q finite; Q_i, c_i and d_i
    # in [0, 1]) it is Eq. (5) over the terms with c_i d_i != 0, equal to Eq. (5) up to the
    # sign of a zero, and every draw on it is the draw on Eq. (5)'s.
    q, r, q_sub, c, d, x, mask = case
    q_sub = np.minimum(np.abs(q_sub), 1.0)
    c = np.where(np.array(zeroed[: len(c)], dtype=bool), 0.0, np.minimum(c, 1.0))
    d = np.minimum(d, 1.0)
    with np.errstate(under="ignore"):
        w = c * d
        rows = np.array([q_sub[i, 2 * x + (mask >> i & 1)] for i in range(len(c))])
        rows = rows.reshape(len(c), q.shape[1])
        kept = w != 0.0
        want = eq.composite_q(q[r], rows[kept], c[kept], d[kept])
        full = eq.composite_q(q[r], rows, c, d)
    event("a zero weight skipped" if not kept.all() else "no zero weight")
    got = np.empty(q.shape[1])
    fast._composite_rows(got, q, r, q_sub, w, 2 * x, mask, True)
    assert all(_same(a, b) for a, b in zip(got.tolist(), want.tolist(), strict=True))
    assert np.array_equal(got, full, equal_nan=True)
    for temperature in (1.0, 0.01):
        assert fast._softmax(got, np.empty(len(got)), temperature, u) == softmax_draw(
            full.tolist(), temperature, u, check=False
        )
    assert fast._epsilon_greedy_draw(got, epsilon, u) == epsilon_greedy_draw(
        full.tolist(), epsilon, u, check=False
    )
    assert fast._argmax(got) == fast._argmax(full)


@given(
    st.integers(1, 6).flatmap(lambda k: _rows(1, k)),
    st.floats(min_value=5e-324, max_value=MAX),
    UNIT,
)
def test_kernel_softmax_is_rng_softmax_draw(
    values: np.ndarray, temperature: float, u: float
) -> None:
    # I-11: max subtracted, the C library's exp, ascending sums, the strict < search.
    row = values[0]
    assert fast._softmax(row, np.empty(len(row)), temperature, u) == softmax_draw(
        row.tolist(), temperature, u
    )


@given(st.integers(1, 6).flatmap(lambda k: _rows(1, k)), UNIT | st.just(1.0), UNIT)
def test_kernel_epsilon_greedy_is_rng_epsilon_greedy(
    values: np.ndarray, epsilon: float, u: float
) -> None:
    row = values[0]
    assert fast._epsilon_greedy_draw(row, epsilon, u) == epsilon_greedy_draw(
        row.tolist(), epsilon, u
    )


@given(
    control_cases(elements=FINITE, coefs=UNIT | st.just(1.0), beta_values=UNIT.filter(bool)),
    st.booleans(),
    st.booleans(),
)
def test_kernel_control_is_control_step(case: ControlCase, update_c: bool, update_d: bool) -> None:
    # Fig. 3 whole, on any finite rows, with c, d in [0, 1] where the control keeps them (P-18,
    # P-33): beyond [0, 1], c_j d_j can overflow and Q~_j be NaN, which no argmax is defined on.
    q, q_sub, c, d, graph, beta, delta = case
    delta = [x if x > 0.0 else 1.0 for x in delta]
    with np.errstate(all="ignore"):  # Q~_i may overflow: equations.py warns, the kernel not
        want = control_step(q, q_sub, c, d, graph, beta, delta, update_c=update_c,
                            update_d=update_d)  # fmt: skip
    ptr, idx = fast.downstream_arrays(graph)
    got_c, got_d, n_actions = c.copy(), d.copy(), len(q)
    tally = np.zeros((graph.n, 2), dtype=np.int64)
    fast._control(
        0, q.reshape(1, -1), q_sub.reshape(graph.n, 1, n_actions), got_c, got_d, c * d,
        np.array(graph.update_order(), dtype=np.int64), ptr, idx, beta,
        np.array(delta, dtype=np.float64), update_c, update_d, np.empty(n_actions), tally,
    )  # fmt: skip
    assert bits(got_c) == bits(want.c) and bits(got_d) == bits(want.d)
    for decision in want.decisions:
        verdict = decision.verdict
        assert tally[decision.subgoal].tolist() == [
            int(verdict is Verdict.REDUNDANT),
            int(verdict is Verdict.HARMFUL),
        ]


# --- the golden trajectories ------------------------------------------------------------------

# --- engine selection -------------------------------------------------------------------------


def test_auto_is_fast_when_numba_imports() -> None:
    assert fast_available()
    assert resolve("auto") == "fast"
    assert resolve("fast") == "fast"
    assert resolve("reference") == "reference"


def test_without_numba_auto_falls_back_with_one_notice_and_fast_is_an_error() -> None:
    script = (
        "import sys\n"
        "sys.modules['numba'] = None\n"  # makes `import numba` raise ImportError
        "from subgoal_rl import engine\n"
        "from subgoal_rl.errors import ParameterError\n"
        "from subgoal_rl.graph import SubgoalGraph\n"
        "from subgoal_rl.learner import LearnConfig\n"
        "from subgoal_rl.worlds import load_world\n"
        "w, g = load_world('gw2'), SubgoalGraph.parse('key1 -> F')\n"
        "a = engine.run(w, g, LearnConfig(episodes=2), engine='auto')\n"
        "b = engine.run(w, g, LearnConfig(episodes=2), engine='auto')\n"
        "print(engine.resolve('auto'), a.steps == b.steps)\n"
        "try:\n"
        "    engine.resolve('fast')\n"
        "except ParameterError as exc:\n"
        "    print('error:', exc)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    )
    out = proc.stdout.splitlines()
    assert out[0] == "reference True"
    assert out[1].startswith("error: ") and "numba" in out[1] and "--engine reference" in out[1]
    notices = [line for line in proc.stderr.splitlines() if "reference engine" in line]
    assert len(notices) == 1 and "numba" in notices[0]


# --- numba's cache ----------------------------------------------------------------------------


def test_numba_cache_folder_is_per_user_and_honours_xdg(tmp_path: Path) -> None:
    home = {"HOME": str(tmp_path)}
    assert numba_cache_folder(home) == tmp_path / ".cache" / "subgoal_rl" / "numba"
    xdg = {**home, "XDG_CACHE_HOME": str(tmp_path / "xdg")}
    assert numba_cache_folder(xdg) == tmp_path / "xdg" / "subgoal_rl" / "numba"
    relative = {**home, "XDG_CACHE_HOME": "relative/cache"}  # ignored, as XDG says
    assert numba_cache_folder(relative) == numba_cache_folder(home)


def test_choose_numba_cache_keeps_a_writable_user_choice(tmp_path: Path) -> None:
    mine = str(tmp_path / "mine")
    config = SimpleNamespace(CACHE_DIR=mine)
    assert choose_numba_cache(config) == mine
    assert vars(config) == {"CACHE_DIR": mine}


def test_choose_numba_cache_defaults_to_the_user_cache_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    (tmp_path / "blocked").write_text("a file, not a folder")
    ours = str(tmp_path / "subgoal_rl" / "numba")
    blocked = str(tmp_path / "blocked" / "x")
    for unset, notices in (("", []), (blocked, [f"NUMBA_CACHE_DIR ({blocked})"])):
        config = SimpleNamespace(CACHE_DIR=unset)  # unset, or a folder that cannot be made
        assert choose_numba_cache(config) == ours
        assert vars(config) == {"CACHE_DIR": ours}
        err = capsys.readouterr().err.splitlines()
        assert len(err) == len(notices) and all(n in e for n, e in zip(notices, err, strict=True))


def test_choose_numba_cache_falls_back_to_a_temporary_folder_with_a_notice(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("not a folder")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "file"))
    config = SimpleNamespace(CACHE_DIR="")
    folder = Path(choose_numba_cache(config))
    assert folder.is_dir() and not folder.is_relative_to(tmp_path)
    assert capsys.readouterr().err.splitlines() == [
        "subgoal-rl: numba cannot write its cache in the user's cache folder; "
        "caching the compiled engine in a temporary folder for this run"
    ]


@pytest.mark.slow
def test_the_compiled_engine_caches_outside_the_package(tmp_path: Path) -> None:
    """A fresh process compiles into $XDG_CACHE_HOME/subgoal_rl/numba, so nothing is written
    into an installed package (where pip's uninstall would leave it)."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    subprocess.run(
        [sys.executable, "-m", "subgoal_rl", "learn", "--episodes", "2", "--max-episodes", "2",
         "--subgoals", "key1 -> F", "--engine", "fast"],
        capture_output=True, check=True, timeout=600, env={**env, "XDG_CACHE_HOME": str(tmp_path)},
    )  # fmt: skip
    cached = list((tmp_path / "subgoal_rl" / "numba").rglob("*.nbi"))
    assert cached and all(path.parent.name.startswith("subgoal_rl_") for path in cached)


def test_unknown_engine_is_a_parameter_error() -> None:
    with pytest.raises(ParameterError, match="engine must be one of"):
        run(load_world("gw2"), SubgoalGraph.parse("none"), LearnConfig(), engine="gpu")


def test_run_with_keys_is_run_trial_with_the_keys_given() -> None:
    dynamics, config = load_world("gw2"), LearnConfig(episodes=60, seed=3)
    named = SubgoalGraph.parse("key2 -> key1 -> F")
    free = SubgoalGraph.parse("far -> near -> F")
    assert_identical(
        fast.run_trial(dynamics, named, config), fast.run_with_keys(dynamics, free, config, (2, 1))
    )
    for bad in ((1, 3), (1,), (1, 2, 2)):
        with pytest.raises(GraphError, match="one key of the map per subgoal"):
            fast.run_with_keys(dynamics, free, config, bad)


def test_fast_validates_like_the_reference() -> None:
    dynamics, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> F")
    for bad in (LearnConfig(alpha=0.0), LearnConfig(episodes=0), LearnConfig(delta=(0.1, 0.2))):
        with pytest.raises(ParameterError) as ref_exc:
            run_trial(dynamics, graph, bad)
        with pytest.raises(ParameterError) as fast_exc:
            fast.run_trial(dynamics, graph, bad)
        assert str(fast_exc.value) == str(ref_exc.value)
