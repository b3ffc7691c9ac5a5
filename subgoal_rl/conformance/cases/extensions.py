"""The extensions suite: E-1 (:mod:`.e1`, with its two rejected candidates), E-2 (:mod:`.e2`)
and E-3 (:mod:`.e3`), in that order.

Each module builds its cases; the ``control_step`` and ``trial`` cases are moved into this
suite with the spec sections that state them.
"""

from __future__ import annotations

from subgoal_rl.conformance.cases.catalogue import Case
from subgoal_rl.conformance.cases.e1 import e1_cases
from subgoal_rl.conformance.cases.e2 import e2_cases
from subgoal_rl.conformance.cases.e3 import e3_cases

SUITE = "extensions"


def extension_cases() -> list[Case]:
    """Every case of the extensions suite, in a stable order: E-1, E-2, E-3."""
    return e1_cases(SUITE) + e2_cases(SUITE) + e3_cases(SUITE)
