"""Property checks (samples) of the reproducible randomness (``spec/randomness.md``, I-11, I-15)."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.errors import ArrayError, ParameterError
from subgoal_rl.rng import (
    GOLDEN_GAMMA,
    MASK64,
    SplitMix64,
    epsilon_greedy_draw,
    softmax_draw,
    splitmix64_next,
    to_uniform,
)

from ..conftest import GOLDEN

U64 = st.integers(0, MASK64)
action_values = st.lists(
    st.one_of(st.integers(-3, 3).map(float), st.floats(-1e6, 1e6)), min_size=1, max_size=6
)
temperatures = st.one_of(st.sampled_from([0.1, 1.0, 1e-3, 1e3]), st.floats(1e-3, 1e3))
uniforms = st.integers(0, 2**53 - 1).map(lambda k: k * 2.0**-53)
"""Every value U = (z >> 11) * 2^-53 can take."""

BIG = 1e300
LARGEST = 1.7976931348623157e308
TINY = 5e-324
"""The smallest positive double (subnormal)."""
extreme_values = st.lists(
    st.one_of(
        st.sampled_from([BIG, -BIG, LARGEST, -LARGEST, 0.0, TINY]),
        st.integers(-3, 3).map(float),
        st.floats(allow_nan=False, allow_infinity=False),
    ),
    min_size=1,
    max_size=8,
)
"""Any finite action values, the extremes (+-1e300, +-the largest double) often."""
extreme_temperatures = st.one_of(
    st.sampled_from([1e-3, 1e3, 1e-300, 1e300]), st.floats(TINY, LARGEST)
)
"""Any temperature T > 0, the extremes often."""


def _mix(z: int) -> int:
    """The output function of splitmix64 (Vigna), written from the published constants."""
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) % 2**64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) % 2**64
    return z ^ (z >> 31)


def test_splitmix64_seed_0_gives_the_published_outputs() -> None:
    """I-11: the first five outputs and uniforms for seed 0 (golden file of an independent run)."""
    data = json.loads((GOLDEN / "splitmix64_seed0.json").read_text())
    rng = SplitMix64(0)
    outputs = [rng.next_u64() for _ in range(5)]
    assert [hex(z) for z in outputs] == data["outputs_hex"]
    assert outputs[0] == 0xE220A8397B1DCDAF
    assert [to_uniform(z) for z in outputs] == data["uniforms"]


@given(U64, st.integers(1, 50))
def test_splitmix64_state_walks_by_the_golden_gamma(seed: int, k: int) -> None:
    """I-11: after k draws the state is seed + k * 0x9E3779B97F4A7C15 mod 2^64; output = mix."""
    rng = SplitMix64(seed)
    for j in range(1, k + 1):
        z = rng.next_u64()
        assert rng.state == (seed + j * GOLDEN_GAMMA) % 2**64
        assert z == _mix(rng.state)
        assert 0 <= z <= MASK64
    assert splitmix64_next(seed) == (
        (seed + GOLDEN_GAMMA) % 2**64,
        _mix((seed + GOLDEN_GAMMA) % 2**64),
    )


@given(st.integers(-(2**70), 2**70))
def test_seeds_are_taken_mod_2_to_the_64(seed: int) -> None:
    """I-11: seeds differing by 2^64 give the same stream."""
    a, b = SplitMix64(seed), SplitMix64(seed + 2**64)
    assert [a.uniform() for _ in range(3)] == [b.uniform() for _ in range(3)]


@pytest.mark.parametrize("seed", [1.0, "0", True, None])
def test_a_seed_must_be_an_int(seed: object) -> None:
    """I-11: only integers seed the generator."""
    with pytest.raises(TypeError, match="seed"):
        SplitMix64(seed)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="seed"):
        SplitMix64(seed)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("call", "kind"),
    [
        (lambda: softmax_draw([0.0, 0.0], 0.0, 0.5), ParameterError),
        (lambda: softmax_draw([0.0, 0.0], math.inf, 0.5), ParameterError),
        (lambda: softmax_draw([0.0, 0.0], 0.1, 1.0), ParameterError),
        (lambda: softmax_draw([0.0, 0.0], 0.1, -0.0 - 1e-9), ParameterError),
        (lambda: softmax_draw([], 0.1, 0.5), ArrayError),
        (lambda: softmax_draw([math.nan, 0.0], 0.1, 0.5), ArrayError),
        (lambda: epsilon_greedy_draw([0.0, 0.0], 1.5, 0.5), ParameterError),
        (lambda: epsilon_greedy_draw([0.0, 0.0], math.nan, 0.5), ParameterError),
        (lambda: epsilon_greedy_draw([0.0, 0.0], 0.1, 1.0), ParameterError),
        (lambda: epsilon_greedy_draw([], 0.1, 0.5), ArrayError),
        (lambda: splitmix64_next(-1), ParameterError),
        (lambda: splitmix64_next(2**64), ParameterError),
    ],
)
def test_the_draws_check_their_arguments(call: Any, kind: type[Exception]) -> None:
    """N-7: the draws and one generator step refuse arguments outside their domains."""
    with pytest.raises(kind):
        call()


@given(
    st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=6),
    st.floats(1e-3, 1e3),
    st.floats(0.0, 1.0, exclude_max=True),
)
def test_unchecked_draws_are_the_checked_draws(
    values: list[float], parameter: float, u: float
) -> None:
    """N-7: ``check=False`` (the learning loop's call) changes no draw."""
    assert softmax_draw(values, parameter, u) == softmax_draw(values, parameter, u, check=False)
    epsilon = min(parameter, 1.0)
    assert epsilon_greedy_draw(values, epsilon, u) == epsilon_greedy_draw(
        values, epsilon, u, check=False
    )


@given(U64)
def test_uniform_is_the_top_53_bits(z: int) -> None:
    """I-11: U = (z >> 11) * 2^-53 exactly, in [0, 1), a multiple of 2^-53."""
    u = to_uniform(z)
    assert 0.0 <= u < 1.0
    assert u == (z >> 11) / 2**53
    assert (u * 2**53).is_integer()
    assert to_uniform(MASK64) == 1.0 - 2.0**-53
    assert to_uniform(2**11 - 1) == 0.0


def _cumulative(values: list[float], temperature: float) -> list[float]:
    m = max(values)
    acc, out = 0.0, []
    for v in values:
        acc += math.exp((v - m) / temperature)
        out.append(acc)
    return out


@given(action_values, temperatures, uniforms)
def test_softmax_draw_is_the_cumulative_search_with_strict_less(
    values: list[float], temperature: float, u: float
) -> None:
    """I-11: a = the lowest a with u * tot < w_0 + ... + w_a, w_a = exp((v_a - max) / T)."""
    cum = _cumulative(values, temperature)
    threshold = u * cum[-1]
    a = softmax_draw(values, temperature, u)
    assert 0 <= a < len(values)
    assert threshold < cum[a] or a == len(values) - 1
    assert all(cum[b] <= threshold for b in range(a))


@given(action_values, temperatures, uniforms, uniforms)
def test_softmax_draw_is_monotone_in_u(
    values: list[float], temperature: float, u1: float, u2: float
) -> None:
    """I-11: the cumulative search makes the action a non-decreasing function of U."""
    lo, hi = sorted((u1, u2))
    assert softmax_draw(values, temperature, lo) <= softmax_draw(values, temperature, hi)


@given(action_values, temperatures)
@pytest.mark.slow
def test_softmax_draw_frequencies_are_the_boltzmann_probabilities(
    values: list[float], temperature: float
) -> None:
    """I-11: over a grid of N uniforms, action a is drawn w_a / tot of the time (within 2/N)."""
    n = 2000
    counts = [0] * len(values)
    for k in range(n):
        counts[softmax_draw(values, temperature, k / n)] += 1
    m = max(values)
    w = [math.exp((v - m) / temperature) for v in values]
    for a in range(len(values)):
        assert abs(counts[a] / n - w[a] / sum(w)) <= 2.0 / n + 1e-12


@given(
    st.lists(
        st.one_of(st.integers(-3, 3).map(float), st.floats(-1e6, 1e6)), min_size=1, max_size=8
    ),
    st.sampled_from([1e-3, 1e-30, 1e-300]),
)
def test_softmax_draw_at_small_temperature_shares_between_the_maximal_actions(
    drawn: list[float], temperature: float
) -> None:
    """I-11: as T -> 0 only the maximal actions keep a weight and they share U equally.

    Every other action is put at least 1 below the maximum, so its weight exp(-1 / T) is 0.0
    for these T: it is never drawn, and the maximal actions (ties) share a grid of U exactly.
    """
    best = max(drawn)
    values = [v if v == best else min(v, best - 1.0) for v in drawn]
    ties = [a for a, v in enumerate(values) if v == best]
    n = 840
    counts = [0] * len(values)
    for k in range(n):
        counts[softmax_draw(values, temperature, k / n)] += 1
    for a, count in enumerate(counts):
        assert count == (n // len(ties) if a in ties else 0)


@given(
    st.one_of(action_values, extreme_values),
    st.one_of(temperatures, extreme_temperatures),
    uniforms,
)
def test_softmax_draw_never_overflows(values: list[float], temperature: float, u: float) -> None:
    """I-11, P-51: for any finite values and any T > 0 the draw returns an action, no error.

    With max subtraction every exponent (v_a - m) / T is <= 0 (-inf when the difference
    overflows), so exp never overflows: every weight is in [0, 1] and the maximal action's is
    exactly 1. The drawn action has a positive weight: the last-action fallback, which P-49
    allows to draw a weight 0, is not reached, since fl(U * tot) < tot for tot >= 1.
    """
    a = softmax_draw(values, temperature, u)
    assert 0 <= a < len(values)
    m = max(values)
    weights = [math.exp((v - m) / temperature) for v in values]
    assert all(0.0 <= w <= 1.0 for w in weights)
    assert weights[values.index(m)] == 1.0
    assert weights[a] > 0.0


@given(st.lists(st.sampled_from([BIG, -BIG]), min_size=1, max_size=8), uniforms)
def test_softmax_of_opposite_extremes(values: list[float], u: float) -> None:
    """I-11: values +-1e300 at T = 1e3: only the +1e300 actions (or all, if none) are drawn.

    Their difference 2e300 / 1e3 makes the weight of -1e300 exp(-2e297) = 0.
    """
    a = softmax_draw(values, 1e3, u)
    assert values[a] == max(values)


@given(st.one_of(action_values, extreme_values), st.floats(0.0, 1.0), uniforms)
def test_epsilon_greedy_uses_one_uniform(values: list[float], epsilon: float, u: float) -> None:
    """I-15: explore iff U < epsilon, then a = min(A - 1, floor(U / epsilon * A)); else greedy.

    For any finite values (the extremes included) and epsilon in [0, 1] the result is an
    action; the greedy branch takes the lowest-index maximum.
    """
    a = epsilon_greedy_draw(values, epsilon, u)
    n = len(values)
    assert 0 <= a < n
    if u < epsilon:
        assert a == min(n - 1, math.floor(u / epsilon * n))
    else:
        assert a == values.index(max(values))


@given(action_values, st.floats(0.01, 1.0))
def test_epsilon_greedy_explores_uniformly(values: list[float], epsilon: float) -> None:
    """I-15: over a grid of exploring uniforms each action is drawn 1/A of the time (+-2/N)."""
    n = 997
    counts = [0] * len(values)
    for k in range(n):
        counts[epsilon_greedy_draw(values, epsilon, epsilon * k / n)] += 1
    for c in counts:
        assert abs(c / n - 1 / len(values)) <= 2.0 / n
