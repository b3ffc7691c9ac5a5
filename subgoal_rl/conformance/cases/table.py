"""Tables of cases: rows over a base input, from which :class:`~.model.Case` objects are built.

In the manner of consensus-specs' test generators, a suite module states, per function under
test, a table of rows (name, input, description, the wrong readings it catches); error cases
are (field, bad value, kind of error) rows over a valid base input. :func:`build` turns the
tables into cases, in table and row order.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from subgoal_rl import equations as eq
from subgoal_rl.conformance.cases.catalogue import Case

Input = Mapping[str, Any]
"""A case input, or the part of one that a row sets over its table's base."""

PARAMETER = "ParameterError"
ARRAY = "ArrayError"
GRAPH = "GraphError"
MAP = "MapError"
CODEC = "CodecError"

TIES: tuple[str, ...] = ("highest-index-ties",)
PRECONDITIONS: tuple[str, ...] = ("preconditions-skipped",)
RECIPROCAL: tuple[str, ...] = ("reciprocal-d-circ",)
UPSTREAM: tuple[str, ...] = ("upstream-first",)
CAP_200: tuple[str, ...] = ("greedy-cap-200",)
WHILE_OPTIMAL: tuple[str, ...] = ("stop-while-optimal",)
FLUSH_MAGNITUDE: tuple[str, ...] = ("flush-by-magnitude",)
SPACE_ROW: tuple[str, ...] = ("space-line-is-row",)
COST_BUMPS: tuple[str, ...] = ("cost-spares-bumps",)
GOAL_CHAIN: tuple[str, ...] = ("goal-chain-refused",)
CR_SPLITS: tuple[str, ...] = ("cr-splits-chains",)
UNCHECKED: tuple[str, ...] = ("draws-unchecked",)
SEED_FORM: tuple[str, ...] = ("seed-one-form",)
DELTA_NULL: tuple[str, ...] = ("delta-null-refused",)
PLAIN_SEED: tuple[str, ...] = ("plain-seed-to-2-64",)
NAN_U: tuple[str, ...] = ("draw-u-nan-accepted",)

SN = eq.SMALLEST_NORMAL
INF = math.inf
NAN = math.nan


@dataclass(frozen=True)
class Row:
    """One case: the fields it sets over its table's base, what it checks, what it catches."""

    name: str
    overrides: Input
    description: str
    catches: tuple[str, ...] = ()
    interpretations: tuple[str, ...] = ()
    equations: tuple[str, ...] = ()

    def case(self, function: str, base: Input) -> Case:
        """The case of ``function`` this row makes over ``base``."""
        return Case(
            function,
            self.name,
            copy.deepcopy({**base, **self.overrides}),
            self.description,
            interpretations=self.interpretations,
            catches=self.catches,
            equations=self.equations,
        )


@dataclass(frozen=True)
class Bad:
    """One error case: the base with ``field`` set to ``value`` (and ``also`` set too).

    Its description is ``"<kind>: <what>"``, the kind being the error the input must raise.
    """

    name: str
    field: str
    value: Any
    kind: str
    what: str
    also: Input | None = None
    catches: tuple[str, ...] = ()
    raw: bool = False
    """``value`` is stored as given (a plain integer the encoding cannot carry, 2^53 or more)."""

    def case(self, function: str, base: Input) -> Case:
        """The case of ``function`` this row makes over ``base``."""
        value = None if self.raw else self.value
        inp = copy.deepcopy({**base, self.field: value, **(self.also or {})})
        raw = ((self.field, self.value),) if self.raw else ()
        what = f"{self.kind}: {self.what}"
        return Case(function, self.name, inp, what, catches=self.catches, raw=raw)


@dataclass(frozen=True)
class Table:
    """The rows of one function under test over a common base input.

    Every case gets its own deep copy of its input, so the tables can be shared constants.
    """

    function: str
    base: Input
    rows: Sequence[Row | Bad]

    def cases(self) -> list[Case]:
        """The cases of the rows, in order."""
        return [row.case(self.function, self.base) for row in self.rows]


def build(tables: Sequence[Table]) -> list[Case]:
    """The cases of every table, in table and row order.

    Args:
        tables: the tables of one suite.

    Returns:
        The cases, ready for :mod:`~subgoal_rl.conformance.generate`.
    """
    return [case for table in tables for case in table.cases()]
