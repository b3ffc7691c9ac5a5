"""What a case is: the suites, the known wrong readings, the functions and their spec sections."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

SUITES: tuple[str, ...] = (
    "equations",
    "graph",
    "control",
    "rng",
    "dynamics",
    "protocol",
    "trials",
    "extensions",
)
"""The suites in the order a port implements them (``extensions``: the opt-in E-1, E-2, last)."""

VARIANTS: tuple[str, ...] = (
    "highest-index-ties",
    "preconditions-skipped",
    "reciprocal-d-circ",
    "upstream-first",
    "greedy-cap-200",
    "stop-while-optimal",
    "flush-by-magnitude",
    "space-line-is-row",
    "cost-spares-bumps",
    "goal-chain-refused",
    "cr-splits-chains",
    "draws-unchecked",
    "seed-one-form",
    "delta-null-refused",
    "plain-seed-to-2-64",
    "draw-u-nan-accepted",
    "goal-precondition-only",
    "goal-d-circ-on-q",
    "moved-q-i-nonzero",
    "goal-reward-on-truncation",
    "goal-truncation-terminal",
    "slip-drawn-first",
    "slip-drawn-at-zero",
    "slip-perpendiculars-swapped",
    "slip-updates-executed",
    "slip-thresholds-inclusive",
    "slip-threshold-sum",
    "slip-interval-low",
    "outcome-draw-inclusive",
    "outcome-fallback-listed",
    "share-unjudged-zero",
    "verdicts-count-unjudged",
)
"""Known wrong readings; a case's ``catches`` lists the ones it is built to expose."""


@dataclass(frozen=True)
class Info:
    """Where a function is specified: its suite, equations and spec sections (FILE#ANCHOR)."""

    suite: str
    equations: tuple[str, ...]
    spec: tuple[str, ...]
    interpretations: tuple[str, ...] = ()


FUNCTIONS: dict[str, Info] = {
    "q_learning_update": Info(
        "equations", ("(3)", "(4)"), ("learning#eq-3", "learning#eq-4"), ("I-1", "I-14")
    ),
    "composite_q": Info("equations", ("(5)",), ("composite#eq-5", "numerics"), ("I-14",)),
    "q_tilde": Info("equations", ("(6)",), ("composite#eq-6", "numerics"), ("I-8", "I-14")),
    "downstream_greedy_action": Info("equations", ("(7)",), ("judgement#eq-7", "numerics")),
    "subgoal_greedy_action": Info("equations", ("(8)",), ("judgement#eq-8", "numerics")),
    "preconditions_hold": Info("equations", ("(9)",), ("judgement#eq-9",), ("I-3",)),
    "conflict_actions": Info(
        "equations", ("(15)",), ("coefficients#eq-15", "judgement#eq-12"), ("I-3",)
    ),
    "is_redundant": Info("equations", ("(9)", "(10)"), ("judgement#eq-10",), ("I-3",)),
    "is_harmful": Info("equations", ("(9)", "(12)"), ("judgement#eq-12",), ("I-3",)),
    "reduce_c": Info("equations", ("(11)",), ("coefficients#eq-11", "numerics"), ("I-5",)),
    "d_circ": Info("equations", ("(13)", "(14)", "(15)"), ("coefficients#eq-15",), ("I-4",)),
    "update_d": Info("equations", ("(16)",), ("coefficients#eq-16", "numerics"), ("I-4", "I-5")),
    "flush_to_zero": Info("equations", ("(11)", "(16)"), ("numerics",), ("I-5",)),
    "subgoal_graph": Info(
        "graph",
        ("(6)",),
        ("order#r_i", "order#the-update-order", "learner#default-delta-i-9"),
        ("I-6", "I-8", "I-9"),
    ),
    "parse_graph": Info("graph", ("(6)",), ("order#the-graph", "notation"), ("I-6", "I-8", "I-9")),
    "control_step": Info(
        "control",
        ("Fig. 3", "(6)", "(9)", "(10)", "(11)", "(12)", "(15)", "(16)"),
        ("order#the-control-step-fig-3", "judgement", "coefficients"),
        ("I-3", "I-4", "I-6"),
    ),
    "splitmix64": Info(
        "rng", (), ("randomness#splitmix64-i-11", "randomness#the-uniform"), ("I-11",)
    ),
    "softmax_draw": Info("rng", (), ("randomness#the-softmax-draw-i-11",), ("I-11",)),
    "epsilon_greedy_draw": Info("rng", (), ("randomness#epsilon-greedy-i-15",), ("I-15",)),
    "dynamics": Info("dynamics", (), ("worlds#map-files", "worlds#dynamics"), ("I-10", "I-16")),
    "greedy_rollout": Info("protocol", ("(5)",), ("protocol#greedy-rollout-i-12",), ("I-12",)),
    "trial": Info(
        "trials",
        ("(3)", "(4)", "(5)", "(6)", "(9)", "(10)", "(11)", "(12)", "(15)", "(16)", "Fig. 3"),
        ("learner#one-learning-step-at-s_t-fig-3", "protocol#the-measures", "randomness"),
        ("I-1", "I-2", "I-6", "I-7", "I-10", "I-11", "I-12", "I-13", "I-14", "I-16"),
    ),
    "goal_q_tilde": Info(
        "extensions", ("(E-1.2)",), ("extensions#eq-e-12", "numerics"), ("I-8", "I-14")
    ),
    "informed_preconditions_hold": Info(
        "extensions", ("(E-1.3)",), ("extensions#eq-e-13", "judgement#eq-9"), ("I-3",)
    ),
    "moved_preconditions_hold": Info(
        "extensions", ("(E-1.4)",), ("extensions#eq-e-14", "judgement#eq-9"), ("I-3",)
    ),
    "slipped_action": Info(
        "extensions", ("(E-2.1)",), ("extensions#eq-e-21", "randomness#the-uniform")
    ),
    "outcome_draw": Info(
        "extensions",
        ("(E-2.3)",),
        ("extensions#eq-e-23", "extensions#a-known-stochastic-transition-table-the-outcome-draw"),
    ),
    "harm_share": Info("extensions", ("(E-3.1)",), ("extensions#eq-e-31",)),
}
"""Every function a vector names, with where the spec states it."""


@dataclass(frozen=True)
class Case:
    """One test vector before its expected result is computed."""

    function: str
    name: str
    input: dict[str, Any]
    description: str
    interpretations: tuple[str, ...] = ()
    catches: tuple[str, ...] = ()
    equations: tuple[str, ...] = ()
    in_suite: str = ""
    spec: tuple[str, ...] = ()
    raw: tuple[tuple[str, Any], ...] = ()
    """Input fields stored as given, not encoded: plain JSON integers beyond the encoding's
    range (2^53 and above), which only a case about that range sends."""

    @property
    def info(self) -> Info:
        """The function's :class:`Info`."""
        return FUNCTIONS[self.function]

    @property
    def suite(self) -> str:
        """The suite the case belongs to: its function's, unless the case names another.

        The extensions suite holds ``control_step`` and ``trial`` cases of its own (with the
        inputs ``judgement``, ``q_f_s`` and ``extensions``), apart from the paper's suites.
        """
        return self.in_suite or self.info.suite

    @property
    def full_name(self) -> str:
        """The case name, unique across suites: ``function.name``."""
        return f"{self.function}.{self.name}"

    def manifest(self, spec_version: str) -> dict[str, Any]:
        """The case's manifest (every list sorted or in the spec's order)."""
        interps = sorted(
            set(self.info.interpretations) | set(self.interpretations), key=interpretation_order
        )
        return {
            "case": self.full_name,
            "suite": self.suite,
            "function": self.function,
            "equations": list(self.equations or self.info.equations),
            "interpretations": interps,
            "spec": [spec_link(name) for name in self.spec or self.info.spec],
            "spec_version": spec_version,
            "catches": list(self.catches),
            "description": self.description,
        }


def interpretation_order(name: str) -> tuple[int, int]:
    """Sort key of an interpretation id: I-1 .. I-18, then E-I1, E-I2, ... of the extensions."""
    if name.startswith("E-I"):
        return (1, int(name[3:]))
    return (0, int(name.split("-")[1]))


def spec_link(name: str) -> str:
    """``spec/FILE.md`` or ``spec/FILE.md#ANCHOR`` for ``FILE`` or ``FILE#ANCHOR``."""
    file, _, anchor = name.partition("#")
    return f"spec/{file}.md" + (f"#{anchor}" if anchor else "")


def moved_into(
    suite: str, cases: list[Case], spec: tuple[str, ...], equations: tuple[str, ...]
) -> list[Case]:
    """Cases of another suite's function (``control_step``, ``trial``) moved into ``suite``,
    with the spec sections that state them (and ``equations`` where a case names none)."""
    return [
        replace(case, in_suite=suite, spec=spec, equations=case.equations or equations)
        for case in cases
    ]
