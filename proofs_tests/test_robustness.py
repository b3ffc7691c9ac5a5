"""Numerical robustness: no overflow, no NaN, no negative coefficient at the extremes.

The softmax draw never overflows for any finite action values (+-1e300 and the largest doubles
included) at any temperature, 1e-3 and 1e3 included; the coefficient control keeps every c_i and
d_i finite, >= 0 and never growing for rows of magnitude up to 1e300 and extreme but valid
parameters; and short learning trials at those parameters (beta near 0 and near 1, delta = 1,
temperature 1e-3 and 1e3, alpha = 1, gamma near 1) keep every table finite. Every numpy
floating-point overflow, invalid operation or division by zero raises here (``np.errstate``), on
top of pytest's warnings-as-errors.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from subgoal_rl import equations as eq
from subgoal_rl.control import Verdict, control_step
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import LearnConfig, TrialResult, run_trial
from subgoal_rl.rng import epsilon_greedy_draw, softmax_draw
from subgoal_rl.worlds import build_dynamics, load_world, parse_map
from subgoal_rl.worlds.dynamics import Dynamics

SMALLEST_NORMAL = 2.2250738585072014e-308
TINY = 5e-324
"""The smallest positive double (subnormal)."""
BELOW_ONE = 1.0 - 2.0**-53
"""The largest double below 1."""
BIG = 1e300

EXTREME_BETAS = [TINY, 1e-300, 1e-12, 0.5, 0.99, BELOW_ONE]
EXTREME_DELTAS = [TINY, 1e-300, 0.005, 0.01, 0.5, 1.0]
EXTREME_TEMPERATURES = [1e-3, 1e3, 1e-300, 1e300]


@pytest.fixture(autouse=True)
def _raise_on_floating_point_errors() -> Iterator[None]:
    """Make numpy raise on overflow, invalid operations and division by zero (not underflow)."""
    with np.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
        yield


# ---------------------------------------------------------------- the softmax draw

finite_values = st.one_of(
    st.sampled_from([BIG, -BIG, 1.7976931348623157e308, -1.7976931348623157e308, 0.0, TINY]),
    st.integers(-3, 3).map(float),
    st.floats(allow_nan=False, allow_infinity=False),
)
temperatures = st.one_of(
    st.sampled_from(EXTREME_TEMPERATURES),
    st.floats(TINY, 1.7976931348623157e308),
)
uniforms = st.integers(0, 2**53 - 1).map(lambda k: k * 2.0**-53)
"""Every uniform U = (z >> 11) * 2^-53 the generator can produce."""


@given(st.lists(finite_values, min_size=1, max_size=8), temperatures, uniforms)
def test_softmax_never_overflows(values: list[float], temperature: float, u: float) -> None:
    """For finite values the draw returns an action of positive Boltzmann weight, no error.

    With max subtraction every exponent (v_a - m) / T is <= 0 (possibly -inf when the
    difference overflows), so exp never overflows and the weight of the maximum is exactly 1.
    """
    a = softmax_draw(values, temperature, u)
    assert 0 <= a < len(values)
    m = max(values)
    assert math.exp((values[a] - m) / temperature) > 0.0


@given(
    st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=8),
    st.sampled_from([1e-3, 1e-300]),
    uniforms,
)
def test_softmax_at_low_temperature_is_greedy(
    values: list[float], temperature: float, u: float
) -> None:
    """At T = 1e-3, an action more than 1 below the maximum is never drawn (exp(-1000) = 0)."""
    spread = [v if v == max(values) else min(v, max(values) - 1.0) for v in values]
    a = softmax_draw(spread, temperature, u)
    assert spread[a] == max(spread)


@given(
    st.lists(st.sampled_from([BIG, -BIG]), min_size=1, max_size=8), st.sampled_from([1e3]), uniforms
)
def test_softmax_of_opposite_extremes(values: list[float], temperature: float, u: float) -> None:
    """Values +-1e300 at T = 1e3: only the +1e300 actions (or all, if none) can be drawn."""
    a = softmax_draw(values, temperature, u)
    assert values[a] == max(values)


@given(st.lists(finite_values, min_size=1, max_size=8), st.floats(0.0, 1.0), uniforms)
def test_epsilon_greedy_in_range(values: list[float], epsilon: float, u: float) -> None:
    """Epsilon-greedy returns an action index for any finite values and epsilon in [0, 1]."""
    a = epsilon_greedy_draw(values, epsilon, u)
    assert 0 <= a < len(values)
    if u >= epsilon:
        assert values[a] == max(values)


# ---------------------------------------------------------------- the coefficient control

row_values = st.one_of(
    st.sampled_from([BIG, -BIG, 0.0, 1.0, -1.0, TINY]),
    st.integers(-2, 2).map(float),
    st.floats(-BIG, BIG),
)
"""Action values up to 1e300 in magnitude: sums of up to 9 of them stay finite."""
coefficient_values = st.one_of(
    st.sampled_from([0.0, 1.0, TINY, SMALLEST_NORMAL, 1e-300]),
    st.floats(0.0, 1.0),
)


@st.composite
def control_cases(
    draw: st.DrawFn,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, SubgoalGraph, float, list[float]]:
    """One state's rows, coefficients, a random subgoal DAG and extreme valid parameters."""
    n = draw(st.integers(1, 4))
    actions = draw(st.integers(1, 5))
    names = [f"key{i + 1}" for i in range(n)]
    edges = [[i, j] for i in range(n) for j in range(i + 1, n) if draw(st.booleans())]
    graph = SubgoalGraph.from_indices(names, edges)
    q = np.array(draw(st.lists(row_values, min_size=actions, max_size=actions)))
    q_sub = np.array(
        [draw(st.lists(row_values, min_size=actions, max_size=actions)) for _ in range(n)]
    )
    c = np.array(draw(st.lists(coefficient_values, min_size=n, max_size=n)))
    d = np.array(draw(st.lists(coefficient_values, min_size=n, max_size=n)))
    beta = draw(st.sampled_from(EXTREME_BETAS))
    delta = draw(st.lists(st.sampled_from(EXTREME_DELTAS), min_size=n, max_size=n))
    return q, q_sub, c, d, graph, beta, delta


@given(control_cases())
def test_control_keeps_coefficients_finite_nonnegative_nonincreasing(
    case: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, SubgoalGraph, float, list[float]],
) -> None:
    """After one control step every c_i, d_i is finite, >= 0, <= before; d° is >= 0, never NaN.

    A coefficient the step changed is 0.0 or at least the smallest normal double (I-5).
    """
    q, q_sub, c, d, graph, beta, delta = case
    result = control_step(q, q_sub, c, d, graph, beta, delta)
    for new, old in ((result.c, c), (result.d, d)):
        assert np.isfinite(new).all()
        assert (new >= 0.0).all()
        assert (new <= old).all()
        changed = new != old
        assert ((new[changed] == 0.0) | (new[changed] >= SMALLEST_NORMAL)).all()
    for decision in result.decisions:
        if decision.verdict is Verdict.HARMFUL:
            assert decision.d_circ is not None
            assert not math.isnan(decision.d_circ) and decision.d_circ >= 0.0


@given(control_cases())
def test_composite_values_stay_finite(
    case: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, SubgoalGraph, float, list[float]],
) -> None:
    """Q_A (5) and every Q~_i (6) of rows up to 1e300 with coefficients in [0, 1] are finite."""
    q, q_sub, c, d, graph, _, _ = case
    assert np.isfinite(eq.composite_q(q, q_sub, c, d)).all()
    for i in range(graph.n):
        assert np.isfinite(eq.q_tilde(q, q_sub, c, d, graph.downstream(i))).all()


full_range = st.floats(allow_nan=False, allow_infinity=False)


@given(
    st.integers(1, 5).flatmap(
        lambda a: st.tuples(
            st.lists(full_range, min_size=a, max_size=a),
            st.lists(full_range, min_size=a, max_size=a),
        )
    ),
    st.one_of(coefficient_values, st.floats(0.0, 1.7976931348623157e308)),
    st.floats(0.0, 1.7976931348623157e308),
    st.sampled_from(EXTREME_DELTAS),
)
def test_d_circ_and_update_d_over_every_double(
    rows: tuple[list[float], list[float]], c_i: float, d_i: float, delta_i: float
) -> None:
    """For any finite rows, d° (15) is >= 0 or +inf, never NaN; d (16) stays in [0, d_i]."""
    q_i, q_tilde_i = (np.array(r) for r in rows)
    dc = eq.d_circ(q_i, q_tilde_i, c_i)
    assert not math.isnan(dc) and dc >= 0.0
    new = eq.update_d(d_i, dc, delta_i)
    assert math.isfinite(new) and 0.0 <= new <= d_i


@given(st.floats(0.0, 1.7976931348623157e308), st.sampled_from(EXTREME_BETAS))
def test_reduce_c_over_every_double(c_i: float, beta: float) -> None:
    """c := beta c (11) stays finite, in [0, c], and is 0.0 or normal (flush, I-5)."""
    new = eq.reduce_c(c_i, beta)
    assert 0.0 <= new <= c_i
    assert new == 0.0 or new >= SMALLEST_NORMAL


# ---------------------------------------------------------------- short learning trials

SMALL = "2.S.1\n##A##\n....G\n"
"""A small two-key world: key 1 opens the door, key 2 (the other way) opens nothing."""


@pytest.fixture(scope="module")
def small() -> Dynamics:
    """The dynamics of the small world."""
    return build_dynamics(parse_map(SMALL, "small"))


@pytest.fixture(scope="module")
def gw2() -> Dynamics:
    """The dynamics of grid world 2."""
    return load_world("gw2")


def check_trial(result: TrialResult, max_steps: int) -> None:
    """Every table and coefficient of a trial is finite; c, d are >= 0, flushed, non-increasing."""
    assert np.isfinite(result.q).all()
    assert np.isfinite(result.q_sub).all()
    for history in (result.c, result.d):
        assert np.isfinite(history).all()
        assert (history >= 0.0).all()
        assert ((history == 0.0) | (history >= SMALLEST_NORMAL)).all()
        assert (np.diff(history, axis=0) <= 0.0).all()
        assert (history <= 1.0).all()
    for length in result.greedy_lengths:
        assert length is None or 1 <= length <= max_steps


CORNERS = [
    {"beta": TINY},
    {"beta": 1e-12},
    {"beta": BELOW_ONE},
    {"temperature": 1e-3},
    {"temperature": 1e3},
    {"alpha": 1.0, "gamma": BELOW_ONE},
    {"alpha": 1e-300},
    {"beta": TINY, "temperature": 1e-3, "alpha": 1.0},
    {"beta": BELOW_ONE, "temperature": 1e3, "gamma": BELOW_ONE},
    {"selector": "epsilon-greedy", "epsilon": 0.0},
    {"selector": "epsilon-greedy", "epsilon": 1.0},
]
GRAPHS = ["key2 -> key1 -> F", "key1 -> key2 -> F", "key1 -> F; key2 -> F", "key2 -> F"]


@pytest.mark.parametrize("delta", [1.0, TINY])
@pytest.mark.parametrize(
    "corner", CORNERS, ids=lambda c: ",".join(f"{k}={v!r}" for k, v in c.items())
)
def test_extreme_parameters_small_world(
    small: Dynamics, corner: dict[str, object], delta: float
) -> None:
    """20 episodes on the small world with a wrong upstream key: everything finite and >= 0."""
    graph = SubgoalGraph.parse("key2 -> key1 -> F")
    config = LearnConfig(episodes=20, seed=3, delta=(delta, delta), **corner)  # type: ignore[arg-type]
    check_trial(run_trial(small, graph, config), config.max_steps)


@settings(max_examples=15)
@given(
    st.sampled_from(GRAPHS),
    st.sampled_from(EXTREME_BETAS),
    st.sampled_from(EXTREME_DELTAS),
    st.sampled_from(EXTREME_TEMPERATURES),
    st.sampled_from([1.0, 0.5, 0.05, 1e-300]),
    st.sampled_from([0.0, 0.9, BELOW_ONE]),
    st.sampled_from(["on", "c-only", "d-only"]),
    st.integers(0, 2**64 - 1),
)
def test_random_extreme_trials(
    small: Dynamics,
    gw2: Dynamics,
    graph_text: str,
    beta: float,
    delta: float,
    temperature: float,
    alpha: float,
    gamma: float,
    control: str,
    seed: int,
) -> None:
    """Random combinations of extreme parameters, on the small world and on gw2 (few episodes)."""
    graph = SubgoalGraph.parse(graph_text)
    for dynamics, episodes in ((small, 10), (gw2, 3)):
        config = LearnConfig(
            episodes=episodes,
            seed=seed,
            alpha=alpha,
            gamma=gamma,
            temperature=temperature,
            beta=beta,
            delta=(delta,) * graph.n,
            control=control,  # type: ignore[arg-type]
        )
        check_trial(run_trial(dynamics, graph, config), config.max_steps)
