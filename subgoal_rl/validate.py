"""Checks of parameter domains and array shapes, done once at the boundary of the public API.

The domains are those of ``spec/numerics.md``; each failed check raises a typed error that
names the parameter, its value and what would be valid (the catalogue is ``docs/errors.md``).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from typing import Any, TypeGuard

import numpy as np
import numpy.typing as npt

from subgoal_rl.errors import ArrayError, GraphError, ParameterError

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

_SHAPES = {1: "(A,)", 2: "(n, A)"}
"""The layout of action-value arrays by dimension: one state's row, or one row per subgoal."""

_MAX_SHOWN = 60
"""Longest repr of an offending value quoted in a message."""


def _shown(value: object) -> str:
    """The repr of an offending value on one line (an array's rows joined), cut to length."""
    text = repr(value)
    if "\n" in text:
        text = " ".join(text.split())
    return text if len(text) <= _MAX_SHOWN else text[: _MAX_SHOWN - 3] + "..."


def _is_real(value: object) -> TypeGuard[int | float | np.floating[Any] | np.integer[Any]]:
    """Whether ``value`` is an int or float (numpy scalars included), not a bool."""
    return not isinstance(value, bool | np.bool_) and isinstance(
        value, int | float | np.floating | np.integer
    )


def shown(value: object) -> str:
    """An offending value as the messages quote it: its repr, on one line, at most 60 chars.

    Args:
        value: any value.

    Returns:
        The text to put in a message.
    """
    return _shown(value)


def real(name: str, value: object, valid: str = "") -> float:
    """Return ``value`` as a finite float, or raise :class:`ParameterError`.

    Args:
        name: the parameter's name, for the message.
        value: an int or float (bool is refused; numpy scalars are accepted).
        valid: the valid range in words (e.g. ``"in (0.0, 1.0]"``), for the message.

    Returns:
        ``float(value)``.

    Raises:
        ParameterError: not a real number, NaN, an infinity, or an int too large for a float.
    """
    domain = f"a finite real number {valid}".rstrip()
    if not _is_real(value):
        raise ParameterError(
            f"{name} must be {domain}, got {_shown(value)} of type {type(value).__name__}"
        )
    try:
        x = float(value)
    except OverflowError:
        raise ParameterError(f"{name} must be {domain}, got an int too large for a float") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} must be {domain}, got {x!r}")
    return x


def interval_text(low: float, high: float, *, low_open: bool, high_open: bool) -> str:
    """The interval as text, e.g. ``(0.0, 1.0]`` or ``(0.0, inf)``.

    Args:
        low: the lower bound.
        high: the upper bound (may be +inf).
        low_open: whether ``low`` itself is excluded.
        high_open: whether ``high`` itself is excluded.

    Returns:
        The interval in the usual notation, as the messages print it.
    """
    left = "(" if low_open else "["
    right = ")" if high_open else "]"
    high_text = "inf" if math.isinf(high) else repr(high)
    return f"{left}{low!r}, {high_text}{right}"


def in_interval(
    name: str, value: object, low: float, high: float, *, low_open: bool, high_open: bool
) -> float:
    """Return ``value`` as a float if it lies in the interval, else raise ParameterError.

    Args:
        name: the parameter's name, for the message.
        value: the value to check.
        low: the lower bound.
        high: the upper bound (may be +inf).
        low_open: whether ``low`` itself is excluded.
        high_open: whether ``high`` itself is excluded.

    Returns:
        ``float(value)``.

    Raises:
        ParameterError: not a finite real number, or outside the interval.
    """
    domain = interval_text(low, high, low_open=low_open, high_open=high_open)
    x = real(name, value, f"in {domain}")
    below = x <= low if low_open else x < low
    above = x >= high if high_open else x > high
    if below or above:
        raise ParameterError(f"{name} must lie in {domain}, got {x!r}")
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


def d_circ(value: object) -> float:
    """d°_i of Eq. (15) as an input of Eq. (16): >= 0, +inf allowed, rounded to binary64 (N-1)."""
    if isinstance(value, bool) or not (isinstance(value, int | float) and value >= 0.0):
        raise ParameterError(f"d_circ_i must be >= 0 (+inf allowed), got {value!r}")
    return float(value)


MAX_COUNT = (1 << 62) - 1
"""The largest count (episodes, max_episodes, max_steps) accepted: 2**62 - 1, which the
compiled engine's 64-bit counters hold with room for the sums it forms."""

SEED_LIMIT = 1 << 64
"""Seeds are below 2**64: the generator's state is one 64-bit word (``spec/randomness.md``)."""


def positive_int(name: str, value: object, *, at_most: int | None = None) -> int:
    """A count (episodes, steps, states): an integer >= 1, numpy integers included, not a bool.

    Args:
        name: the parameter's name, for the message.
        value: the value to check.
        at_most: the largest count accepted (:data:`MAX_COUNT` for the engines' counters).

    Raises:
        ParameterError: not an integer >= 1, or above ``at_most``.
    """
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ParameterError(f"{name} must be an integer >= 1, got {_shown(value)}")
    if at_most is not None and value > at_most:
        raise ParameterError(
            f"{name} must be at most 2**62 - 1 = {at_most} (the engines' 64-bit counters), "
            f"got {_shown(value)}"
            if at_most == MAX_COUNT
            else f"{name} must be at most {at_most}, got {_shown(value)}"
        )
    return int(value)


def count(name: str, value: object) -> int:
    """A tally: an integer >= 0, numpy integers included, not a bool.

    Raises:
        ParameterError: not an integer >= 0.
    """
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise ParameterError(f"{name} must be an integer >= 0, got {_shown(value)}")
    return int(value)


def seed(value: object) -> int:
    """A trial's seed: an integer in 0..2**64 - 1 (not a bool; numpy integers accepted).

    Raises:
        ParameterError: not an integer, negative, or 2**64 or more (which would wrap).
    """
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
        raise ParameterError(f"seed must be an integer >= 0, got {_shown(value)}")
    if value >= SEED_LIMIT:
        raise ParameterError(
            f"seed must be below 2**64 = {SEED_LIMIT} (one 64-bit word), got {_shown(value)}"
        )
    return int(value)


MAX_SEEDS = 1_000_000
"""The most seeds one run takes (``--seeds``, an audit's ``seeds``): their list is built
before the first trial."""


def seeds(value: int | Sequence[int]) -> tuple[int, ...]:
    """Seeds given as a count n (seeds 0..n-1) or as a non-empty list of distinct seeds."""
    if isinstance(value, bool):
        raise ParameterError(f"seeds must be a count or a list of seeds, got {value!r}")
    if isinstance(value, int):
        if value < 1:
            raise ParameterError(f"seeds must be >= 1, got {value}")
        if value > MAX_SEEDS:
            raise ParameterError(f"seeds must be <= {MAX_SEEDS}, got {value}")
        return tuple(range(value))
    if isinstance(value, str | bytes) or not isinstance(value, Iterable):
        raise ParameterError(
            f"seeds must be a count or a list of seeds, got {type(value).__name__}"
        )
    values = tuple(itertools.islice(value, MAX_SEEDS + 1))
    if len(values) > MAX_SEEDS:
        raise ParameterError(f"seeds must be at most {MAX_SEEDS} seeds, got more")
    for item in values:
        seed(item)
    if not values or len(set(values)) != len(values):
        shown = repr(values) if len(values) <= 20 else f"{len(values)} seeds"
        raise ParameterError(f"seeds must be a non-empty list of distinct seeds, got {shown}")
    return values


def deltas(values: object, n: int) -> tuple[float, ...]:
    """One delta_i per subgoal, each in (0, 1] (Eq. (16)).

    Args:
        values: a sequence (list, tuple or 1-d array) of n numbers.
        n: the number of subgoals.

    Returns:
        The rates as a tuple of floats.

    Raises:
        ParameterError: not a sequence, the wrong length, or a rate outside (0, 1].
    """
    if isinstance(values, np.ndarray) and values.ndim == 1:
        items: Sequence[object] = values.tolist()
    elif isinstance(values, Sequence) and not isinstance(values, str | bytes):
        items = values
    else:
        raise ParameterError(
            f"delta must be a sequence of {n} number(s) in (0.0, 1.0], one per subgoal, "
            f"got {_shown(values)}"
        )
    if len(items) != n:
        raise ParameterError(
            f"delta must have one value per subgoal: {n} value(s) for {n} subgoal(s), "
            f"got {len(items)}: {_shown(list(items))}"
        )
    return tuple(delta(v, f"delta[{i}]") for i, v in enumerate(items))


def require_subgoals(n: int, what: str) -> None:
    """Raise GraphError when a use that needs at least one subgoal gets the empty graph.

    Args:
        n: the number of subgoals of the graph.
        what: the use, e.g. ``"the audit"``, for the message.

    Raises:
        GraphError: ``n`` is 0.
    """
    if n < 1:
        raise GraphError(
            f"{what} needs at least one subgoal, got the empty graph; give e.g. 'key1 -> F'"
        )


def _as_float_array(name: str, array: object, layout: str) -> FloatArray:
    """Convert to float64, refusing strings, booleans, complex numbers and ragged nesting.

    Raises:
        ArrayError: ``array`` is not an array (or nesting) of real numbers.
    """
    problem = ""
    try:
        raw = np.asarray(array)
        odd = [x for x in raw.flat if not _is_real(x)] if raw.dtype.kind == "O" else []
        if raw.dtype.kind in "bcSUVMm":
            problem = f" (dtype {raw.dtype})"
        elif odd:
            problem = f" (holds {_shown(odd[0])} of type {type(odd[0]).__name__})"
        else:
            return raw.astype(np.float64, copy=False)
    except (TypeError, ValueError, OverflowError) as exc:
        problem = f": {str(exc).split('. ')[0]}"
    raise ArrayError(
        f"{name} must be an array of real numbers of shape {layout}, got {_shown(array)}{problem}"
    )


def _first_bad(name: str, a: FloatArray, bad: npt.NDArray[np.bool_]) -> str:
    """``name[i] = value`` (or ``name[i, j]``) of the first flagged entry."""
    index = tuple(int(k) for k in np.argwhere(bad)[0])
    return f"{name}[{', '.join(map(str, index))}] = {float(a[index])!r}"


def values(name: str, array: object, ndim: int) -> FloatArray:
    """Return ``array`` as a finite float64 array of ``ndim`` dimensions, or raise ArrayError.

    Args:
        name: the argument's name, for the message.
        array: action values: one state's row (ndim 1, shape (A,)) or one row per subgoal
            (ndim 2, shape (n, A)).
        ndim: 1 or 2.

    Returns:
        The array as float64 (a copy only if a conversion was needed).

    Raises:
        ArrayError: not real numbers, the wrong number of dimensions, no action, NaN or inf.
    """
    layout = _SHAPES.get(ndim, f"of {ndim} dimensions")
    a = _as_float_array(name, array, layout)
    if a.ndim != ndim:
        raise ArrayError(f"{name} must have shape {layout} ({ndim}-d), got shape {a.shape}")
    if a.shape[-1] == 0:
        raise ArrayError(f"{name} must hold at least one action (A >= 1), got shape {a.shape}")
    finite = np.isfinite(a)
    if not finite.all():
        where = _first_bad(name, a, ~finite)
        raise ArrayError(f"{name} must hold finite values only (no NaN or inf), got {where}")
    return a


def same_length(name: str, a: FloatArray, other_name: str, other: FloatArray) -> None:
    """Raise ArrayError unless two action vectors have the same number of actions.

    Raises:
        ArrayError: the last axes of ``a`` and ``other`` differ in length.
    """
    if a.shape[-1] != other.shape[-1]:
        raise ArrayError(
            f"{name} has {a.shape[-1]} actions but {other_name} has {other.shape[-1]}; "
            f"both must have the same number of actions A (the last axis)"
        )


def coefficients(name: str, array: object, n: int) -> FloatArray:
    """Return the coefficient vector c or d of n subgoals, finite and >= 0.

    Args:
        name: ``"c"`` or ``"d"``, for the message.
        array: the coefficients, one per subgoal.
        n: the number of subgoals.

    Returns:
        The coefficients as float64.

    Raises:
        ArrayError: not real numbers, or not of shape (n,).
        ParameterError: a NaN, infinite or negative coefficient.
    """
    a = _as_float_array(name, array, f"({n},)")
    if a.shape != (n,):
        raise ArrayError(
            f"{name} must have shape ({n},), one coefficient per subgoal, got shape {a.shape}"
        )
    bad = ~np.isfinite(a) | (a < 0.0)
    if bad.any():
        raise ParameterError(
            f"{name} must hold finite coefficients >= 0, got {_first_bad(name, a, bad)}"
        )
    return a


def rows(
    q: object, q_sub: object, c: object, d: object, names: tuple[str, str] = ("q", "q_sub")
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Validate one state's rows: q (A,), q_sub (n, A), c and d (n,).

    ``names`` are the caller's names of q and q_sub, used in the messages.

    Raises:
        ArrayError: a wrong shape, NaN or inf in q or q_sub.
        ParameterError: a NaN, infinite or negative coefficient.
    """
    q_name, q_sub_name = names
    qa = values(q_name, q, 1)
    qs = values(q_sub_name, q_sub, 2)
    same_length(q_sub_name, qs, q_name, qa)
    n = qs.shape[0]
    return qa, qs, coefficients("c", c, n), coefficients("d", d, n)
