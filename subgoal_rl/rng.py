"""Randomness a port can reproduce bit for bit: splitmix64, its uniforms, the softmax draw
and the outcome draw of a stochastic transition table (E-2.3)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from subgoal_rl import validate
from subgoal_rl.errors import ArrayError, ParameterError

MASK64 = (1 << 64) - 1
GOLDEN_GAMMA = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB
TWO_POW_MINUS_53 = 2.0**-53


def splitmix64_next(state: int, *, check: bool = True) -> tuple[int, int]:
    """Advance splitmix64 once: return (new state, output), all arithmetic mod 2^64.

    state += 0x9E3779B97F4A7C15; z = state; z = (z ^ z>>30) * 0xBF58476D1CE4E5B9;
    z = (z ^ z>>27) * 0x94D049BB133111EB; output = z ^ z>>31.

    Args:
        state: the generator state, an integer in 0 .. 2^64 - 1.
        check: validate ``state`` (N-7); the generator itself passes False.

    Returns:
        The new state and the 64-bit output.

    Raises:
        ParameterError: ``state`` is not an integer in 0 .. 2^64 - 1 (with ``check``).
    """
    if check and (
        isinstance(state, bool) or not isinstance(state, int) or not 0 <= state <= MASK64
    ):
        raise ParameterError(f"state must be an integer in 0 .. 2^64 - 1, got {state!r}")
    state = (state + GOLDEN_GAMMA) & MASK64
    z = state
    z = ((z ^ (z >> 30)) * MIX1) & MASK64
    z = ((z ^ (z >> 27)) * MIX2) & MASK64
    return state, z ^ (z >> 31)


def to_uniform(z: int) -> float:
    """The uniform in [0, 1) of one 64-bit output: U = (z >> 11) * 2^-53."""
    return (z >> 11) * TWO_POW_MINUS_53


class SeedTypeError(ParameterError, TypeError):
    """A seed that is not an int: a ParameterError (N-7), and a TypeError as it always was."""


class SplitMix64:
    """The splitmix64 generator seeded with the run's seed; one :meth:`uniform` per step."""

    def __init__(self, seed: int) -> None:
        """Seed the generator (the seed is taken mod 2^64).

        Raises:
            SeedTypeError: ``seed`` is not an int (bool refused).
        """
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise SeedTypeError(f"seed must be an int, got {seed!r}")
        self.state = seed & MASK64

    def next_u64(self) -> int:
        """The next 64-bit output."""
        self.state, z = splitmix64_next(self.state, check=False)
        return z

    def uniform(self) -> float:
        """The next uniform U in [0, 1)."""
        return to_uniform(self.next_u64())


def uniform_value(u: object) -> float:
    """A uniform U as an argument of the draws: a finite real in [0, 1) (N-7).

    Raises:
        ParameterError: not a real number, or outside [0, 1).
    """
    return validate.in_interval("u", u, 0.0, 1.0, low_open=False, high_open=True)


def _checked_values(values: Sequence[float]) -> list[float]:
    """The action values of a draw as Python floats: finite, 1-d, at least one (N-7).

    Raises:
        ArrayError: not a non-empty 1-d list of finite real numbers.
    """
    return [float(v) for v in validate.values("values", values, 1)]


def softmax_draw(
    values: Sequence[float], temperature: float, u: float, *, check: bool = True
) -> int:
    """Draw an action from the Boltzmann distribution of ``values`` with one uniform ``u``.

    m = max_a v_a; w_a = exp((v_a - m) / T) (C library exp); tot = sum of w in ascending a;
    the result is the lowest a with u * tot < w_0 + ... + w_a, or the last action if none.

    Args:
        values: the action values Q_A(s, .) as Python floats.
        temperature: T > 0, finite.
        u: a uniform in [0, 1).
        check: validate the arguments (N-7); the learning loop, which checked the temperature
            once and draws u from the generator, passes False.

    Returns:
        The drawn action index.

    Raises:
        ArrayError: ``values`` empty, not 1-d, or not finite (with ``check``).
        ParameterError: ``temperature`` not in (0, inf) or ``u`` not in [0, 1) (with ``check``).
    """
    if check:
        values = _checked_values(values)
        temperature = validate.temperature(temperature)
        u = uniform_value(u)
    m = max(values)
    weights = [math.exp((v - m) / temperature) for v in values]
    total = 0.0
    for w in weights:
        total += w
    threshold = u * total
    acc = 0.0
    for a, w in enumerate(weights):
        acc += w
        if threshold < acc:
            return a
    return len(weights) - 1


def epsilon_greedy_draw(
    values: Sequence[float], epsilon: float, u: float, *, check: bool = True
) -> int:
    """Epsilon-greedy with one uniform: explore iff u < epsilon, then a = floor(u / epsilon * A).

    Args:
        values: the action values Q_A(s, .).
        epsilon: exploration probability in [0, 1].
        u: a uniform in [0, 1).
        check: validate the arguments (N-7); the learning loop passes False.

    Returns:
        A uniformly drawn action when exploring, else the greedy action (lowest index on ties).

    Raises:
        ArrayError: ``values`` empty, not 1-d, or not finite (with ``check``).
        ParameterError: ``epsilon`` not in [0, 1] or ``u`` not in [0, 1) (with ``check``).
    """
    if check:
        values = _checked_values(values)
        epsilon = validate.in_interval(
            "epsilon", epsilon, 0.0, 1.0, low_open=False, high_open=False
        )
        u = uniform_value(u)
    n = len(values)
    if u < epsilon:
        return min(n - 1, int(u / epsilon * n))
    best = 0
    for a in range(1, n):
        if values[a] > values[best]:
            best = a
    return best


def outcome_probabilities(probabilities: Sequence[float]) -> list[float]:
    """The probabilities of an outcome draw as Python floats, checked (N-7).

    Raises:
        ArrayError: not a non-empty 1-d list of finite numbers, one outside [0, 1], or none
            positive.
    """
    p = [float(x) for x in validate.values("probabilities", probabilities, 1)]
    for k, x in enumerate(p):
        if not 0.0 <= x <= 1.0:
            raise ArrayError(f"probabilities must lie in [0.0, 1.0], got {x!r} at index {k}")
    if not any(x > 0.0 for x in p):
        raise ArrayError(f"probabilities must hold a positive one, got {p!r}")
    return p


def outcome_draw(probabilities: Sequence[float], u: float, *, check: bool = True) -> int:
    """The outcome of a stochastic transition drawn with one uniform, Eq. (E-2.3).

    S_0 = p_0, S_k = fl(S_{k-1} + p_k), the running sums in the order the outcomes are
    listed; the result is the lowest k with u < S_k (strict), or, if there is none (the sum
    rounds to at most u), the last k with p_k > 0. An outcome of probability 0 is never
    drawn: it leaves the sum as it is, so u < S_k would have held one outcome earlier.

    Args:
        probabilities: p_0 .. p_{K-1} of the K >= 1 outcomes, in their listed order, each in
            [0, 1], at least one positive; their sum is not checked.
        u: a uniform in [0, 1).
        check: validate the arguments (N-7).

    Returns:
        The index k of the drawn outcome, with p_k > 0.

    Raises:
        ArrayError: ``probabilities`` empty, not 1-d, not finite, one outside [0, 1], or none
            positive (with ``check``).
        ParameterError: ``u`` not in [0, 1) (with ``check``).
    """
    if check:
        probabilities = outcome_probabilities(probabilities)
        u = uniform_value(u)
    total = 0.0
    last = 0
    for k, p in enumerate(probabilities):
        total += p
        if u < total:
            return k
        if p > 0.0:
            last = k
    return last
