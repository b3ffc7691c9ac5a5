"""The JSON encoding of the test vectors and of the conformance protocol.

Plain JSON carries integers (below 2^53 in magnitude), booleans, strings, null, lists and
objects. Three tagged objects, each with exactly one key, carry the rest exactly:

- ``{"float": TEXT}``: a binary64 number. TEXT is a decimal that parses (correctly rounded)
  to the number, the reference writes Python's shortest round-trip ``repr``; ``"inf"``,
  ``"-inf"`` and ``"nan"`` are the special values; ``"-0.0"`` keeps the sign of zero.
- ``{"u64": TEXT}``: an unsigned 64-bit integer as a decimal string (JSON numbers lose
  precision above 2^53 in many languages).
- ``{"runs": [[VALUE, COUNT], ...]}``: a list, run-length encoded: VALUE repeated COUNT times,
  in order (used for long per-episode histories; a program may answer with the plain list).

:func:`decode` also reads what a program under test answers, so it is bounded: nesting at
most :data:`MAX_DEPTH` deep, at most :data:`MAX_ITEMS` list items after run expansion (a run
of a list counts the list's items once per repetition, so nested runs multiply), u64 text of
ASCII digits only, float text that does not overflow binary64 (only ``"inf"`` is an
infinity), and an optional deadline. Anything else is a :class:`CodecError`, never another
exception. :func:`reject_constant` refuses the bare ``NaN`` and ``Infinity`` that Python's
``json.loads`` accepts and JSON does not have.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, NoReturn

import numpy as np

from subgoal_rl.errors import SubgoalRLError

FLOAT = "float"
U64_TAG = "u64"
RUNS = "runs"
_DECIMAL = re.compile(r"-?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?\Z", re.ASCII)
_SPECIAL = {"inf": math.inf, "-inf": -math.inf, "nan": math.nan}
_MAX_U64 = (1 << 64) - 1
_U64_TEXT = re.compile(r"[0-9]{1,20}\Z")

MAX_DEPTH = 64
"""The deepest nesting of lists and objects :func:`decode` accepts (the vectors need 5)."""

MAX_ITEMS = 4_000_000
"""The most list items one :func:`decode` produces, runs expanded and multiplied (the vectors
need < 10^6)."""


class CodecError(SubgoalRLError):
    """A JSON value that does not follow the encoding (a malformed tagged object)."""


class DeadlineError(CodecError):
    """The deadline given to :func:`decode` passed before the value was decoded."""


@dataclass(frozen=True)
class U64:
    """An unsigned 64-bit integer, encoded as ``{"u64": "<decimal>"}``."""

    value: int


@dataclass(frozen=True)
class Runs:
    """A list to be encoded run-length (``{"runs": [[value, count], ...]}``)."""

    items: tuple[Any, ...]


def float_text(x: float) -> str:
    """The text of a float in the encoding: ``repr`` (shortest round trip), inf, -inf or nan.

    Args:
        x: any binary64 number.

    Returns:
        The TEXT of ``{"float": TEXT}``.
    """
    return "nan" if math.isnan(x) else repr(float(x))


def parse_float(text: object) -> float:
    """Parse the TEXT of ``{"float": TEXT}``.

    Args:
        text: a decimal such as ``"0.1"``, ``"-1e-300"``, ``"-0.0"``, or inf, -inf, nan.

    Returns:
        The float it denotes (decimal input is correctly rounded).

    Raises:
        CodecError: not a string of that form, or a decimal beyond binary64's range.
    """
    if not isinstance(text, str):
        raise CodecError(f"a float must be encoded as a string, got {_brief(text)}")
    if text in _SPECIAL:
        return _SPECIAL[text]
    if not _DECIMAL.match(text):
        raise CodecError(f"malformed float text {_brief(text)} (a decimal, inf, -inf or nan)")
    value = float(text)
    if math.isinf(value):
        raise CodecError(f'float text {_brief(text)} overflows binary64 (write "inf")')
    return value


def reject_constant(name: str) -> NoReturn:
    """Refuse a bare ``NaN``, ``Infinity`` or ``-Infinity`` (the ``parse_constant`` of json.loads).

    Args:
        name: the constant json.loads met.

    Raises:
        ValueError: always (a float is ``{"float": "nan"}``, never a bare constant).
    """
    raise ValueError(f'bare {name} is not JSON (floats are {{"float": TEXT}})')


def encode(value: Any) -> Any:
    """Turn a Python value into its JSON form (floats, u64 and runs tagged).

    Args:
        value: None, bool, int, float, str, U64, Runs, a numpy scalar or array, or a list,
            tuple or dict of these.

    Returns:
        A value that ``json.dumps`` writes exactly.

    Raises:
        CodecError: a value of another type, or an int too large for plain JSON.
    """
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        if abs(int(value)) > 2**53:
            raise CodecError(f"integer {int(value)} needs the u64 tag")
        return int(value)
    if isinstance(value, float | np.floating):
        return {FLOAT: float_text(float(value))}
    if isinstance(value, U64):
        if not 0 <= value.value <= _MAX_U64:
            raise CodecError(f"{value.value} is not an unsigned 64-bit integer")
        return {U64_TAG: str(value.value)}
    if isinstance(value, Runs):
        return {RUNS: [[item, count] for item, count in runs_of(encode(list(value.items)))]}
    if isinstance(value, np.ndarray):
        return encode(value.tolist())
    if isinstance(value, list | tuple):
        return [encode(v) for v in value]
    if isinstance(value, dict):
        return {str(k): encode(v) for k, v in value.items()}
    raise CodecError(f"cannot encode {type(value).__name__} value {value!r}")


def runs_of(items: Iterable[Any]) -> list[tuple[Any, int]]:
    """The maximal runs of equal consecutive JSON values: [(value, count), ...].

    Args:
        items: encoded JSON values (compared as JSON, so floats by their exact text).

    Returns:
        The runs, in order; their counts sum to the number of items.
    """
    runs: list[tuple[Any, int]] = []
    for item in items:
        if runs and runs[-1][0] == item:
            runs[-1] = (item, runs[-1][1] + 1)
        else:
            runs.append((item, 1))
    return runs


def decode(value: Any, deadline: float = math.inf) -> Any:
    """Turn a JSON value back into Python: tagged floats to float, u64 to U64, runs to lists.

    Args:
        value: a value as parsed by ``json.loads``.
        deadline: a ``time.monotonic()`` instant by which decoding must end (none by default).

    Returns:
        The decoded value (JSON objects become dicts, lists lists).

    Raises:
        CodecError: a malformed tagged object, nesting deeper than :data:`MAX_DEPTH`, or more
            than :data:`MAX_ITEMS` list items (runs expanded, nested runs multiplied).
        DeadlineError: the deadline passed first.
    """
    return _Decoder(deadline).decode(value, 0)[0]


def _brief(value: object) -> str:
    """A short repr of an offending value for a message."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


class _Decoder:
    """One decoding, with its budget of list items and its deadline.

    Each decoded value has a weight, the list items it stands for: a list its length plus its
    items' weights, an object its size plus its values' weights, a run of a value COUNT times
    COUNT times (1 + the value's weight), anything else 0. The budget is spent as weights
    become known and before a run is expanded, so a short answer cannot stand for a huge list.
    """

    def __init__(self, deadline: float) -> None:
        self.items = 0
        self.deadline = deadline

    def spend(self, n: int) -> None:
        """Spend ``n`` list items of the budget, and check the deadline."""
        self.items += n
        if self.items > MAX_ITEMS:
            raise CodecError(f"more than {MAX_ITEMS} list items (runs expanded)")
        if time.monotonic() > self.deadline:
            raise DeadlineError("the deadline passed while decoding")

    def decode(self, value: Any, depth: int) -> tuple[Any, int]:
        """Decode ``value`` found ``depth`` levels down; return it and its weight."""
        if depth > MAX_DEPTH:
            raise CodecError(f"nesting deeper than {MAX_DEPTH} levels")
        if isinstance(value, list):
            self.spend(len(value))
            out: list[Any] = []
            weight = len(value)
            for item in value:
                if isinstance(item, list | dict):
                    item, inner = self.decode(item, depth + 1)
                    weight += inner
                out.append(item)
            return out, weight
        if not isinstance(value, dict):
            return value, 0
        if len(value) == 1:
            ((key, inner),) = value.items()
            if key == FLOAT:
                return parse_float(inner), 0
            if key == U64_TAG:
                return U64(_parse_u64(inner)), 0
            if key == RUNS:
                return self.expand(inner, depth)
        self.spend(len(value))
        decoded: dict[str, Any] = {}
        weight = len(value)
        for key, item in value.items():
            decoded[key], inner = self.decode(item, depth + 1)
            weight += inner
        return decoded, weight

    def expand(self, runs: object, depth: int) -> tuple[list[Any], int]:
        """The list a ``runs`` tag stands for, and its weight."""
        if not isinstance(runs, list):
            raise CodecError(f"runs must be a list of [value, count] pairs, got {_brief(runs)}")
        out: list[Any] = []
        weight = 0
        for run in runs:
            ok = isinstance(run, list) and len(run) == 2
            count = run[1] if ok else None
            if not ok or isinstance(count, bool) or not isinstance(count, int) or count < 1:
                raise CodecError(f"a run must be [value, count >= 1], got {_brief(run)}")
            self.spend(count)
            item, inner = self.decode(run[0], depth + 2)
            self.spend((count - 1) * inner)  # decoding the item spent its weight once
            out.extend([item] * count)
            weight += count * (1 + inner)
        return out, weight


def _parse_u64(text: object) -> int:
    if not isinstance(text, str) or not _U64_TEXT.match(text) or int(text) > _MAX_U64:
        raise CodecError(f"a u64 must be a decimal string in 0..2^64-1, got {_brief(text)}")
    return int(text)
