"""Declarative subgoal detectors for the common cases, so that most users write no function.

A detector is ``(x, action, x_next, info) -> bool``: does this transition achieve the subgoal
(:data:`subgoal_rl.gym.adapter.Detector`)? ``x`` is the tabular observation. Three cases cover
most tasks:

- :class:`Enters`: the agent enters a cell (``x_next`` is in it, ``x`` is not);
- :class:`InfoKey`: a key of the step's ``info`` (equal to a value, or true);
- :class:`Becomes`: a predicate of the observation becomes true (false on ``x``, true on
  ``x_next``).

Each is a frozen dataclass, so it pickles (for process pools and Dask) and prints as written.
A subgoal is achieved at most once an episode whatever its detector says (the adapter's mask).
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any


class Truthy(enum.Enum):
    """The ``value`` of an :class:`InfoKey` that fires on any true value (it pickles)."""

    ANY = "any true value"


def _identity(x: Any) -> Any:
    return x


@dataclass(frozen=True)
class Enters:
    """The agent enters ``cell``: ``where(x_next) == cell`` and ``where(x) != cell``.

    Attributes:
        cell: the cell (an integer state of a toy-text env, a position tuple ...).
        where: the cell of a tabular observation (default: the observation itself), e.g.
            ``operator.itemgetter(0, 1)`` for an (x, y, ...) state.
    """

    cell: Hashable
    where: Callable[[Any], Any] = _identity

    def __call__(self, x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
        """Whether this transition enters the cell."""
        return bool(self.where(x_next) == self.cell and self.where(x) != self.cell)


@dataclass(frozen=True)
class InfoKey:
    """The step's ``info`` has ``key``: equal to ``value`` if given, else true.

    Attributes:
        key: the key of ``info`` (a missing key never fires).
        value: the value it must equal (default: any true value).
    """

    key: str
    value: Any = Truthy.ANY

    def __call__(self, x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
        """Whether ``info[key]`` is there and equals ``value`` (is true, without one)."""
        if self.key not in info:
            return False
        got = info[self.key]
        return bool(got) if self.value is Truthy.ANY else bool(got == self.value)

    def __repr__(self) -> str:
        """``InfoKey('key')`` or ``InfoKey('key', value)``."""
        tail = "" if self.value is Truthy.ANY else f", {self.value!r}"
        return f"InfoKey({self.key!r}{tail})"


@dataclass(frozen=True)
class Becomes:
    """A predicate of the tabular observation becomes true: false on ``x``, true on ``x_next``.

    Attributes:
        predicate: ``x -> bool``.
    """

    predicate: Callable[[Any], bool]

    def __call__(self, x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
        """Whether the predicate is false before the transition and true after it."""
        return bool(self.predicate(x_next)) and not self.predicate(x)
