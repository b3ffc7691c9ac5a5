"""Checks of parameter domains and array shapes, done once at the boundary of the public API.

The domains are those of ``spec/numerics.md``; each failed check raises a typed error that
names the parameter, its value and what would be valid.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from subgoal_rl.errors import ArrayError, ParameterError

FloatArray = npt.NDArray[np.float64]


def real(name: str, value: object) -> float:
    """Return ``value`` as a finite float, or raise :class:`ParameterError`."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise ParameterError(f"{name} must be a real number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ParameterError(f"{name} must be finite, got {x!r}")
    return x


def in_interval(
    name: str, value: object, low: float, high: float, *, low_open: bool, high_open: bool
) -> float:
    """Return ``value`` as a float if it lies in the interval, else raise ParameterError."""
    x = real(name, value)
    below = x <= low if low_open else x < low
    above = x >= high if high_open else x > high
    if below or above:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        high_text = "inf" if math.isinf(high) else repr(high)
        raise ParameterError(f"{name} must lie in {left}{low!r}, {high_text}{right}, got {x!r}")
    return x


def alpha(value: object) -> float:
    """The learning rate: 0 < alpha <= 1."""
    return in_interval("alpha", value, 0.0, 1.0, low_open=True, high_open=False)


def gamma(value: object) -> float:
    """The discount factor: 0 <= gamma < 1."""
    return in_interval("gamma", value, 0.0, 1.0, low_open=False, high_open=True)


def beta(value: object) -> float:
    """The redundancy reduction factor of Eq. (11): 0 < beta < 1."""
    return in_interval("beta", value, 0.0, 1.0, low_open=True, high_open=True)


def delta(value: object, name: str = "delta") -> float:
    """A harm reduction rate of Eq. (16): 0 < delta_i <= 1."""
    return in_interval(name, value, 0.0, 1.0, low_open=True, high_open=False)


def temperature(value: object) -> float:
    """The softmax temperature: T > 0."""
    return in_interval("temperature", value, 0.0, math.inf, low_open=True, high_open=True)


def coefficient(name: str, value: object) -> float:
    """A coefficient c_i or d_i: finite and >= 0."""
    return in_interval(name, value, 0.0, math.inf, low_open=False, high_open=True)


def deltas(values: Sequence[object], n: int) -> tuple[float, ...]:
    """One delta_i per subgoal, each in (0, 1]."""
    if len(values) != n:
        raise ParameterError(f"delta must have one value per subgoal ({n}), got {len(values)}")
    return tuple(delta(v, f"delta[{i}]") for i, v in enumerate(values))


def values(name: str, array: object, ndim: int) -> FloatArray:
    """Return ``array`` as a finite float64 array of ``ndim`` dimensions, or raise ArrayError."""
    try:
        a = np.asarray(array, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ArrayError(f"{name} must be an array of real numbers: {exc}") from None
    if a.ndim != ndim:
        raise ArrayError(f"{name} must have {ndim} dimension(s), got shape {a.shape}")
    if a.shape[-1] == 0:
        raise ArrayError(f"{name} must hold at least one action, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise ArrayError(f"{name} must hold finite values only (no NaN or inf)")
    return a


def same_length(name: str, a: FloatArray, other_name: str, other: FloatArray) -> None:
    """Raise ArrayError unless two action vectors have the same number of actions."""
    if a.shape[-1] != other.shape[-1]:
        raise ArrayError(f"{name} has {a.shape[-1]} actions but {other_name} has {other.shape[-1]}")


def coefficients(name: str, array: object, n: int) -> FloatArray:
    """Return the coefficient vector c or d of n subgoals, finite and >= 0."""
    try:
        a = np.asarray(array, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ArrayError(f"{name} must be an array of real numbers: {exc}") from None
    if a.shape != (n,):
        raise ArrayError(f"{name} must have shape ({n},), got {a.shape}")
    if not np.isfinite(a).all() or (a < 0.0).any():
        raise ParameterError(f"{name} must be finite and >= 0, got {a.tolist()!r}")
    return a


def rows(
    q: object, q_sub: object, c: object, d: object
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Validate one state's rows: q (A,), q_sub (n, A), c and d (n,)."""
    qa = values("q", q, 1)
    qs = values("q_sub", q_sub, 2)
    same_length("q_sub", qs, "q", qa)
    n = qs.shape[0]
    return qa, qs, coefficients("c", c, n), coefficients("d", d, n)
