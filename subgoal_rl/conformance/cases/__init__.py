"""The inputs of every test-vector suite, each with its manifest (spec, equations, I-n ids).

The cases are constructed, not sampled: each one puts a rule on its edge (a tie, an empty
A_i(s), c_i = 0, the flush boundary, failing preconditions, an invalid parameter). Where a
case needs numbers on which two readings of a rule differ in the last bit, a short
deterministic search finds them (:mod:`.witnesses`). Expected outputs are not here:
:mod:`~subgoal_rl.conformance.generate` computes them with the reference
(:mod:`~subgoal_rl.conformance.handlers`).

Each suite is a module of tables, one table of rows per function under test (:mod:`.table`),
after consensus-specs' test generators: :mod:`.equations`, :mod:`.graph`, :mod:`.control`,
:mod:`.rng`, :mod:`.dynamics`, :mod:`.protocol`, :mod:`.trials` and :mod:`.extensions`
(extension E-1). :mod:`.catalogue` defines :class:`Case` and the functions' spec sections;
:mod:`.maps` the small maps.
"""

from __future__ import annotations

from subgoal_rl.conformance.cases.catalogue import FUNCTIONS, SUITES, VARIANTS, Case, Info
from subgoal_rl.conformance.cases.control import control_cases
from subgoal_rl.conformance.cases.dynamics import dynamics_cases
from subgoal_rl.conformance.cases.equations import equation_cases
from subgoal_rl.conformance.cases.extensions import extension_cases
from subgoal_rl.conformance.cases.graph import graph_cases
from subgoal_rl.conformance.cases.maps import (
    CORRIDOR,
    KEY_DOOR,
    NO_BORDER,
    PICKUP,
    SERIES,
    SERIES_DOORS,
    TWO_KEYS,
    WRONG_FIRST,
)
from subgoal_rl.conformance.cases.protocol import protocol_cases
from subgoal_rl.conformance.cases.rng import rng_cases
from subgoal_rl.conformance.cases.table import INF, NAN, SN
from subgoal_rl.conformance.cases.trials import PAPER_GRAPHS, trial_cases

__all__ = [
    "CORRIDOR",
    "FUNCTIONS",
    "INF",
    "KEY_DOOR",
    "NAN",
    "NO_BORDER",
    "PAPER_GRAPHS",
    "PICKUP",
    "SERIES",
    "SERIES_DOORS",
    "SN",
    "SUITES",
    "TWO_KEYS",
    "VARIANTS",
    "WRONG_FIRST",
    "Case",
    "Info",
    "all_cases",
    "control_cases",
    "dynamics_cases",
    "equation_cases",
    "extension_cases",
    "graph_cases",
    "protocol_cases",
    "rng_cases",
    "trial_cases",
]


def all_cases() -> list[Case]:
    """Every case of every suite, in the stable order of :data:`SUITES`."""
    cases = (
        equation_cases()
        + graph_cases()
        + control_cases()
        + rng_cases()
        + dynamics_cases()
        + protocol_cases()
        + list(trial_cases())
        + extension_cases()
    )
    order = {suite: k for k, suite in enumerate(SUITES)}
    return sorted(cases, key=lambda case: order[case.suite])
