"""Numerical robustness: no overflow, no NaN, no negative coefficient at the extremes.

The coefficient control keeps every c_i and d_i finite, >= 0 and never growing for rows of
magnitude up to 1e300 and extreme but valid parameters; and short learning trials at those
parameters (beta near 0 and near 1, delta = 1, temperature 1e-3 and 1e3, alpha = 1, gamma near
1) keep every table finite. Every numpy floating-point overflow, invalid operation or division
by zero raises here (``np.errstate``), on top of pytest's warnings-as-errors. The softmax and
epsilon-greedy draws at the extremes are in ``test_rng.py``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import equations as eq
from subgoal_rl.config import LearnConfig
from subgoal_rl.control import Verdict, control_step
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult, run_trial
from subgoal_rl.worlds import build_dynamics, load_world, parse_map
from subgoal_rl.worlds.dynamics import Dynamics

from .. import strategies as strat
from ..conftest import budget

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


# The softmax and epsilon-greedy draws at the extremes are checked in test_rng.py.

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


extreme_control_cases = strat.control_cases(
    graphs=strat.index_ordered_graphs(1, 4),
    max_actions=5,
    elements=row_values,
    coefs=coefficient_values,
    beta_values=st.sampled_from(EXTREME_BETAS),
    delta_values=st.sampled_from(EXTREME_DELTAS),
    shaped=False,
)
"""One state's rows, coefficients, a random subgoal DAG and extreme valid parameters."""


@given(extreme_control_cases)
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


@given(extreme_control_cases)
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


@budget(0.05)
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
