"""The inputs of every test-vector suite, each with its manifest (spec, equations, I-n ids).

The cases are constructed, not sampled: each one puts a rule on its edge (a tie, an empty
A_i(s), c_i = 0, the flush boundary, failing preconditions, an invalid parameter). Where a
case needs numbers on which two readings of a rule differ in the last bit, a short
deterministic search finds them. Expected outputs are not here: :mod:`.generate` computes them
with the reference (:mod:`.functions`).
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from subgoal_rl import equations as eq
from subgoal_rl.conformance.codec import U64
from subgoal_rl.graph import PRESETS, SubgoalGraph
from subgoal_rl.learner import default_delta
from subgoal_rl.worlds.maps import BUILTIN, load_map

SUITES: tuple[str, ...] = ("equations", "graph", "control", "rng", "dynamics", "protocol", "trials")
"""The suites in the order a port implements them."""

VARIANTS: tuple[str, ...] = (
    "highest-index-ties",
    "preconditions-skipped",
    "reciprocal-d-circ",
    "upstream-first",
)
"""Known wrong readings; a case's ``catches`` lists the ones it is built to expose."""

SN = eq.SMALLEST_NORMAL
INF = math.inf
NAN = math.nan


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
    equations: tuple[str, ...] = field(default=())

    @property
    def info(self) -> Info:
        """The function's :class:`Info`."""
        return FUNCTIONS[self.function]

    @property
    def suite(self) -> str:
        """The suite the case belongs to."""
        return self.info.suite

    @property
    def full_name(self) -> str:
        """The case name, unique across suites: ``function.name``."""
        return f"{self.function}.{self.name}"

    def manifest(self, spec_version: str) -> dict[str, Any]:
        """The case's manifest (every list sorted or in the spec's order)."""
        interps = sorted(
            set(self.info.interpretations) | set(self.interpretations),
            key=lambda s: int(s.split("-")[1]),
        )
        return {
            "case": self.full_name,
            "suite": self.suite,
            "function": self.function,
            "equations": list(self.equations or self.info.equations),
            "interpretations": interps,
            "spec": [_spec_link(name) for name in self.info.spec],
            "spec_version": spec_version,
            "catches": list(self.catches),
            "description": self.description,
        }


def _spec_link(name: str) -> str:
    """``spec/FILE.md`` or ``spec/FILE.md#ANCHOR`` for ``FILE`` or ``FILE#ANCHOR``."""
    file, _, anchor = name.partition("#")
    return f"spec/{file}.md" + (f"#{anchor}" if anchor else "")


def _c(function: str, name: str, inp: dict[str, Any], description: str, **kw: Any) -> Case:
    return Case(function, name, inp, description, **kw)


# ---------------------------------------------------------------------------------------------
# equations


def _search(predicate: Callable[[random.Random], Any | None], seed: int) -> Any:
    """The first non-None value of ``predicate`` over a seeded random stream."""
    rnd = random.Random(seed)
    for _ in range(100_000):
        found = predicate(rnd)
        if found is not None:
            return found
    raise RuntimeError("no case found")  # pragma: no cover - the searches succeed quickly


def _q_learning_order(rnd: random.Random) -> dict[str, Any] | None:
    """A case where q + alpha*(target - q) != (1 - alpha)*q + alpha*target."""
    q_sa, reward = rnd.uniform(-1, 1), rnd.choice((0.0, 1.0, -1.0))
    q_next = [rnd.uniform(-1, 1) for _ in range(4)]
    target = reward + 0.9 * max(q_next)
    if q_sa + 0.05 * (target - q_sa) == (1 - 0.05) * q_sa + 0.05 * target:
        return None
    return {"q_sa": q_sa, "reward": reward, "q_next": q_next, "alpha": 0.05, "gamma": 0.9}


def _product_order(rnd: random.Random) -> dict[str, Any] | None:
    """A composite case where (c*d)*q_i != c*(d*q_i) and the sum order matters."""
    q = [rnd.uniform(-1, 1) for _ in range(4)]
    q_sub = [[rnd.uniform(-1, 1) for _ in range(4)] for _ in range(3)]
    c = [rnd.uniform(0, 1) for _ in range(3)]
    d = [rnd.uniform(0, 1) for _ in range(3)]
    ok = any(
        (c[i] * d[i]) * q_sub[i][a] != c[i] * (d[i] * q_sub[i][a])
        for i in range(3)
        for a in range(4)
    )
    reverse = list(q)
    for i in (2, 1, 0):
        reverse = [v + (c[i] * d[i]) * q_sub[i][a] for a, v in enumerate(reverse)]
    forward = eq.composite_q(np.array(q), np.array(q_sub), np.array(c), np.array(d)).tolist()
    return {"q": q, "q_sub": q_sub, "c": c, "d": d} if ok and reverse != forward else None


def _update_d_order(rnd: random.Random) -> dict[str, Any] | None:
    """A case where (1 - delta)*d + delta*d_circ != d - delta*(d - d_circ)."""
    d, dc = rnd.uniform(0.5, 1), rnd.uniform(0, 0.5)
    if (1 - 0.01) * d + 0.01 * dc == d - 0.01 * (d - dc):
        return None
    return {"d_i": d, "d_circ_i": dc, "delta_i": 0.01}


def _reciprocal_c(q_i: list[float], q_tilde_i: list[float]) -> float:
    """The first c = 0.99^k for which m / c and (1/c) * m differ in the last bit."""
    m = eq.d_circ(np.array(q_i), np.array(q_tilde_i), 1.0)
    for k in range(1, 1000):
        c = 0.99**k
        if m / c != (1.0 / c) * m:
            return c
    raise RuntimeError("no such c")  # pragma: no cover


def equation_cases() -> list[Case]:
    """Every function of :mod:`subgoal_rl.equations` on its edge cases."""
    cases: list[Case] = []
    add = cases.append
    qn = [0.1, 0.7, -0.2, 0.3]

    # (3)(4)
    f = "q_learning_update"
    base: dict[str, Any] = {"q_sa": 0.5, "reward": 0.0, "q_next": qn, "alpha": 0.05, "gamma": 0.9}
    add(_c(f, "bootstrap", base, "r + gamma max_b Q(s',b), zero reward"))
    add(
        _c(
            f,
            "terminal",
            {**base, "q_next": None, "reward": 1.0},
            "entering the goal: no bootstrap",
            interpretations=("I-2",),
        )
    )
    add(_c(f, "wall_penalty", {**base, "reward": -1.0}, "a move into a wall: reward -1"))
    add(
        _c(
            f,
            "negative_next",
            {**base, "q_next": [-0.3, -0.1, -0.7, -0.2]},
            "max of negative values",
        )
    )
    add(
        _c(
            f,
            "alpha_one_gamma_zero",
            {**base, "alpha": 1.0, "gamma": 0.0},
            "domain edges alpha = 1, gamma = 0",
        )
    )
    add(
        _c(
            f,
            "arithmetic_order",
            _search(_q_learning_order, 1),
            "q + alpha*(target - q), not (1-alpha)*q + alpha*target",
        )
    )
    for name, key, value, kind in (
        ("alpha_zero", "alpha", 0.0, "alpha must lie in (0, 1]"),
        ("alpha_above_one", "alpha", 1.5, "alpha must lie in (0, 1]"),
        ("gamma_one", "gamma", 1.0, "gamma must lie in [0, 1)"),
        ("gamma_negative", "gamma", -0.1, "gamma must lie in [0, 1)"),
        ("q_sa_nan", "q_sa", NAN, "q_sa must be finite"),
        ("reward_inf", "reward", INF, "the reward must be finite"),
    ):
        add(_c(f, name, {**base, key: value}, f"ParameterError: {kind}"))
    add(
        _c(
            f,
            "q_next_nan",
            {**base, "q_next": [0.1, NAN, 0.0, 0.0]},
            "ArrayError: NaN action value",
        )
    )
    add(_c(f, "q_next_empty", {**base, "q_next": []}, "ArrayError: no actions"))
    add(_c(f, "q_next_2d", {**base, "q_next": [[0.1, 0.2]]}, "ArrayError: not 1-d"))

    # (5)
    f = "composite_q"
    rows: dict[str, Any] = {
        "q": [0.5, -0.25, 0.125, 0.0],
        "q_sub": [[0.3, 0.1, 0.9, 0.2], [0.05, 0.6, 0.0, -0.4]],
        "c": [0.99, 0.5],
        "d": [0.75, 1.0],
    }
    add(_c(f, "two_subgoals", rows, "Q + sum c_i d_i Q_i"))
    add(_c(f, "no_subgoals", {"q": rows["q"], "q_sub": [], "c": [], "d": []}, "n = 0: Q_A = Q"))
    add(_c(f, "zero_coefficients", {**rows, "c": [0.0, 0.0]}, "c = 0: Q_A = Q exactly"))
    add(
        _c(
            f,
            "arithmetic_order",
            _search(_product_order, 2),
            "(c_i*d_i)*Q_i, summed in ascending i",
        )
    )
    add(
        _c(
            f,
            "q_sub_width",
            {**rows, "q_sub": [[0.3, 0.1, 0.9], [0.05, 0.6, 0.0]]},
            "ArrayError: Q_i rows of another width",
        )
    )
    add(_c(f, "c_length", {**rows, "c": [0.99]}, "ArrayError: c of the wrong length"))
    add(_c(f, "c_negative", {**rows, "c": [0.99, -0.5]}, "ParameterError: c_i < 0"))
    add(_c(f, "d_inf", {**rows, "d": [INF, 1.0]}, "ParameterError: d_i not finite"))
    add(_c(f, "d_nan", {**rows, "d": [1.0, NAN]}, "ParameterError: d_i NaN"))
    add(_c(f, "q_nan", {**rows, "q": [0.5, NAN, 0.125, 0.0]}, "ArrayError: NaN in Q"))
    add(
        _c(
            f,
            "q_sub_inf",
            {**rows, "q_sub": [[0.3, 0.1, INF, 0.2], [0.05, 0.6, 0.0, -0.4]]},
            "ArrayError: inf in Q_i",
        )
    )
    add(_c(f, "q_empty", {"q": [], "q_sub": [], "c": [], "d": []}, "ArrayError: no actions"))

    # (6)
    f = "q_tilde"
    three: dict[str, Any] = {
        "q": [0.2, 0.4, 0.1, 0.0],
        "q_sub": [[0.5, 0.1, 0.0, 0.2], [0.3, 0.2, 0.6, 0.1], [0.7, 0.0, 0.1, 0.4]],
        "c": [0.9, 0.8, 0.7],
        "d": [1.0, 0.6, 0.3],
    }
    add(
        _c(
            f,
            "one_downstream",
            {**three, "downstream": [1]},
            "Q~_0 with R_0 = {1}: Q_0 and Q_2 ignored",
        )
    )
    add(_c(f, "empty_downstream", {**three, "downstream": []}, "R_i empty: Q~_i = Q"))
    order = _search(_product_order, 3)
    add(
        _c(
            f,
            "ascending_sum",
            {**order, "downstream": [2, 0]},
            "R_i given as [2, 0] is summed ascending: 0 then 2",
        )
    )
    add(
        _c(
            f,
            "downstream_out_of_range",
            {**three, "downstream": [3]},
            "ArrayError: index outside 0..n-1",
        )
    )
    add(_c(f, "downstream_negative", {**three, "downstream": [-1]}, "ArrayError: negative index"))
    add(
        _c(f, "downstream_duplicate", {**three, "downstream": [1, 1]}, "ArrayError: repeated index")
    )
    add(
        _c(
            f,
            "c_negative",
            {**three, "c": [0.9, -0.1, 0.7], "downstream": [1]},
            "ParameterError: c_j < 0",
        )
    )

    # (7)(8)
    for f, key in (("downstream_greedy_action", "q_tilde_i"), ("subgoal_greedy_action", "q_i")):
        add(_c(f, "unique", {key: [0.1, 0.3, 0.9, 0.2]}, "the unique maximiser"))
        add(
            _c(
                f,
                "tie",
                {key: [0.5, 1.0, 1.0, 0.2]},
                "a tie: the lowest index",
                catches=("highest-index-ties",),
            )
        )
        add(
            _c(
                f,
                "all_equal",
                {key: [0.0, 0.0, 0.0, 0.0]},
                "all equal: action 0",
                catches=("highest-index-ties",),
            )
        )
        add(
            _c(
                f,
                "signed_zeros",
                {key: [-1.0, -0.0, 0.0, -2.0]},
                "-0.0 and 0.0 tie: the lowest",
                catches=("highest-index-ties",),
            )
        )
        add(_c(f, "negative", {key: [-0.5, -0.25, -0.75, -1.0]}, "negative values"))
        add(_c(f, "one_action", {key: [3.0]}, "a single action"))
        add(_c(f, "empty", {key: []}, "ArrayError: no actions"))
        add(_c(f, "nan", {key: [0.0, NAN]}, "ArrayError: NaN"))
        add(_c(f, "inf", {key: [INF, 1.0]}, "ArrayError: inf"))

    # (9)
    f = "preconditions_hold"
    add(
        _c(
            f,
            "both_positive",
            {"q_i": [0.0, 0.2, -0.1, 0.0], "q_tilde_i": [-0.3, 0.0, 0.1, 0.0]},
            "a positive entry in each",
        )
    )
    add(
        _c(
            f,
            "q_i_not_positive",
            {"q_i": [0.0, -0.2, -0.1, 0.0], "q_tilde_i": [0.3, 0.0, 0.1, 0.0]},
            "Q_i <= 0 everywhere",
        )
    )
    add(
        _c(
            f,
            "q_tilde_not_positive",
            {"q_i": [0.0, 0.2, 0.1, 0.0], "q_tilde_i": [-0.3, 0.0, -0.1, -0.0]},
            "Q~_i <= 0 everywhere",
        )
    )
    add(
        _c(
            f,
            "zero_is_not_positive",
            {"q_i": [0.0, 0.0, 0.0, 0.0], "q_tilde_i": [0.0, 0.0, 0.0, 0.0]},
            "all zero: the initial tables",
        )
    )
    add(
        _c(
            f,
            "subnormal_is_positive",
            {"q_i": [0.0, 5e-324, 0.0, 0.0], "q_tilde_i": [5e-324, 0.0, 0.0, 0.0]},
            "5e-324 > 0",
        )
    )
    add(
        _c(
            f,
            "length_mismatch",
            {"q_i": [0.1, 0.2], "q_tilde_i": [0.1, 0.2, 0.3]},
            "ArrayError: widths differ",
        )
    )
    add(_c(f, "nan", {"q_i": [0.1, NAN], "q_tilde_i": [0.1, 0.2]}, "ArrayError: NaN"))

    # A_i(s) of (15), (10), (12)
    judged = {
        "empty": (
            {"q_i": [0.6, 0.1, 0.3, 0.2], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]},
            "a~* maximises Q_i: A_i empty",
            (),
        ),
        "two_actions": (
            {"q_i": [0.1, 0.7, 0.2, 0.0], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]},
            "A_i = {1, 2}",
            (),
        ),
        "q_tilde_tie": (
            {"q_i": [0.2, 0.5, 0.1, 0.1], "q_tilde_i": [1.0, 1.0, 0.0, 0.0]},
            "Q~_i ties between 0 and 1: a~* = 0, so A_i = {1}",
            ("highest-index-ties",),
        ),
        "q_i_tie_with_star": (
            {"q_i": [0.5, 0.5, 0.2, 0.1], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]},
            "Q_i(a) = Q_i(a~*) is not a conflict (strict >)",
            (),
        ),
        "star_among_q_i_maximisers": (
            {"q_i": [0.5, 0.5, 0.2, 0.1], "q_tilde_i": [0.3, 0.9, 0.5, 0.1]},
            "argmax Q_i not unique, a~* = 1 is a maximiser: redundant (I-3), A_i empty",
            (),
        ),
        "negative_q_i": (
            {"q_i": [-0.5, -0.1, -0.2, -0.9], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]},
            "no positive Q_i: (9) fails; A_i = {1, 2} all the same",
            ("preconditions-skipped",),
        ),
        "q_tilde_not_positive": (
            {"q_i": [0.6, 0.1, 0.3, 0.2], "q_tilde_i": [-0.1, -0.3, -0.5, -0.2]},
            "no positive Q~_i: (9) fails; A_i empty",
            ("preconditions-skipped",),
        ),
    }
    for f in ("conflict_actions", "is_redundant", "is_harmful"):
        for name, (inp, text, catches) in judged.items():
            if f == "conflict_actions":
                catches = tuple(v for v in catches if v != "preconditions-skipped")
            elif f == "is_harmful" and name == "q_tilde_not_positive":
                catches = ()  # A_i is empty: harmful is False with or without (9)
            elif f == "is_redundant" and name == "negative_q_i":
                catches = ()  # A_i is non-empty: redundant is False with or without (9)
            add(_c(f, name, inp, text, catches=catches))
        add(
            _c(
                f,
                "length_mismatch",
                {"q_i": [0.1, 0.2], "q_tilde_i": [0.1, 0.2, 0.3]},
                "ArrayError: widths differ",
            )
        )
        add(_c(f, "inf", {"q_i": [0.1, 0.2], "q_tilde_i": [INF, 0.2]}, "ArrayError: inf"))

    # (11)
    f = "reduce_c"
    add(_c(f, "one", {"c_i": 1.0, "beta": 0.99}, "c := beta c"))
    add(_c(f, "zero", {"c_i": 0.0, "beta": 0.99}, "0 stays 0"))
    add(
        _c(
            f,
            "lands_on_smallest_normal",
            {"c_i": 2 * SN, "beta": 0.5},
            "beta c = 2^-1022 exactly: kept",
        )
    )
    add(
        _c(
            f,
            "below_smallest_normal",
            {"c_i": SN, "beta": 0.99},
            "beta c < 2^-1022: flushed to 0.0",
        )
    )
    half_down = math.nextafter(0.5, 0.0)
    add(
        _c(
            f,
            "rounds_up_to_normal",
            {"c_i": 2 * SN, "beta": half_down},
            "beta c = 2^-1022 - 2^-1075 rounds (to even) up to 2^-1022: kept",
        )
    )
    add(
        _c(
            f,
            "largest_subnormal",
            {"c_i": 2 * SN, "beta": math.nextafter(half_down, 0.0)},
            "beta c is the largest subnormal: flushed",
        )
    )
    add(
        _c(
            f,
            "subnormal_stall",
            {"c_i": 5e-324, "beta": 0.99},
            "without the flush beta * 5e-324 rounds back to 5e-324",
        )
    )
    for bad_name, bad_input, why in (
        ("beta_one", {"c_i": 1.0, "beta": 1.0}, "beta must lie in (0, 1)"),
        ("beta_zero", {"c_i": 1.0, "beta": 0.0}, "beta must lie in (0, 1)"),
        ("c_negative", {"c_i": -0.5, "beta": 0.99}, "c_i must be >= 0"),
        ("c_inf", {"c_i": INF, "beta": 0.99}, "c_i must be finite"),
        ("c_nan", {"c_i": NAN, "beta": 0.99}, "c_i must be finite"),
    ):
        add(_c(f, bad_name, bad_input, f"ParameterError: {why}"))

    # (15)
    f = "d_circ"
    harm = judged["two_actions"][0]
    add(_c(f, "minimum_over_two", {**harm, "c_i": 1.0}, "m = min of the two ratios, then m / c_i"))
    add(_c(f, "scaled_by_c", {**harm, "c_i": 0.25}, "m / c_i with c_i = 0.25"))
    add(
        _c(
            f,
            "reciprocal_differs",
            {**harm, "c_i": _reciprocal_c(harm["q_i"], harm["q_tilde_i"])},
            "m / c_i, which here differs from (1/c_i) * m in the last bit",
            catches=("reciprocal-d-circ",),
        )
    )
    add(_c(f, "empty_conflict", {**judged["empty"][0], "c_i": 1.0}, "A_i empty: +inf"))
    add(_c(f, "c_zero", {**harm, "c_i": 0.0}, "c_i = 0: +inf"))
    add(
        _c(
            f,
            "quotient_overflows",
            {"q_i": [0.0, 1e-300], "q_tilde_i": [1.0, 0.0], "c_i": 1e-10},
            "m / c_i overflows: +inf",
        )
    )
    add(
        _c(
            f,
            "ratio_overflows",
            {"q_i": [0.0, 1e-300], "q_tilde_i": [1e300, 0.0], "c_i": 1.0},
            "the ratio overflows: +inf",
        )
    )
    add(
        _c(
            f,
            "difference_overflows",
            {"q_i": [-1e308, 1e308], "q_tilde_i": [1e308, -1e308], "c_i": 1.0},
            "Q~_i(a~*) - Q~_i(a) overflows: both operands are halved first, ratio 1",
        )
    )
    add(
        _c(
            f,
            "zero_gap",
            {"q_i": [0.1, 0.3, 0.0, 0.0], "q_tilde_i": [1.0, 1.0, 0.0, 0.0], "c_i": 1.0},
            "Q~_i ties with a conflict action: d° = 0",
            catches=("highest-index-ties",),
        )
    )
    add(
        _c(
            f,
            "star_tie",
            {"q_i": [0.3, 0.1, 0.6, 0.0], "q_tilde_i": [0.8, 0.8, 0.2, 0.0], "c_i": 1.0},
            "a~* = 0 (lowest of the tie) fixes the ratios",
            catches=("highest-index-ties",),
        )
    )
    add(
        _c(
            f,
            "minimum_later",
            {"q_i": [0.0, 0.1, 0.9, 0.5], "q_tilde_i": [1.0, 0.5, 0.2, 0.9], "c_i": 0.5},
            "the minimum is at the last conflict action",
        )
    )
    add(_c(f, "c_negative", {**harm, "c_i": -1.0}, "ParameterError: c_i < 0"))
    add(_c(f, "c_inf", {**harm, "c_i": INF}, "ParameterError: c_i not finite"))
    add(_c(f, "nan", {"q_i": [0.1, NAN], "q_tilde_i": [0.1, 0.2], "c_i": 1.0}, "ArrayError: NaN"))
    add(
        _c(
            f,
            "length_mismatch",
            {"q_i": [0.1, 0.2], "q_tilde_i": [0.1, 0.2, 0.3], "c_i": 1.0},
            "ArrayError: widths differ",
        )
    )

    # (16)
    f = "update_d"
    add(
        _c(
            f,
            "moves_towards",
            {"d_i": 1.0, "d_circ_i": 0.5, "delta_i": 0.01},
            "d > d°: (1 - delta) d + delta d°",
        )
    )
    add(
        _c(
            f,
            "below_unchanged",
            {"d_i": 0.3, "d_circ_i": 0.5, "delta_i": 0.01},
            "d < d°: unchanged",
        )
    )
    add(
        _c(
            f,
            "equal_unchanged",
            {"d_i": 0.5, "d_circ_i": 0.5, "delta_i": 0.01},
            "d = d°: unchanged",
        )
    )
    add(
        _c(
            f,
            "inf_unchanged",
            {"d_i": 1.0, "d_circ_i": INF, "delta_i": 0.01},
            "d° = +inf: unchanged",
        )
    )
    add(_c(f, "towards_zero", {"d_i": 0.75, "d_circ_i": 0.0, "delta_i": 0.005}, "d° = 0"))
    add(_c(f, "delta_one", {"d_i": 0.75, "d_circ_i": 0.25, "delta_i": 1.0}, "delta = 1: d := d°"))
    add(
        _c(
            f,
            "arithmetic_order",
            _search(_update_d_order, 4),
            "(1 - delta)*d + delta*d°, not d - delta*(d - d°)",
        )
    )
    add(
        _c(
            f,
            "clamped_to_d",
            {"d_i": 1.5, "d_circ_i": float.fromhex("0x1.7ffffffffffffp+0"), "delta_i": 0.2},
            "N-9: unclamped, the sum rounds one ulp above d (0x1.8000000000001p+0); "
            "the clamp returns d",
        )
    )
    add(
        _c(
            f,
            "clamped_to_d_paper_delta",
            {
                "d_i": float.fromhex("0x1.724a02000001fp-1021"),
                "d_circ_i": float.fromhex("0x1.724a02000001dp-1021"),
                "delta_i": 0.01,
            },
            "N-9 with the paper's delta: delta d° is subnormal and the unclamped sum "
            "rounds above d (0x1.724a020000020p-1021); the clamp returns d",
        )
    )
    add(
        _c(
            f,
            "flush",
            {"d_i": SN, "d_circ_i": 0.0, "delta_i": 0.01},
            "(1 - delta) 2^-1022 is subnormal: 0.0",
        )
    )
    add(
        _c(
            f,
            "lands_on_smallest_normal",
            {"d_i": 2 * SN, "d_circ_i": 0.0, "delta_i": 0.5},
            "exactly 2^-1022: kept",
        )
    )
    for bad_name, bad_input, why in (
        ("delta_zero", {"d_i": 1.0, "d_circ_i": 0.5, "delta_i": 0.0}, "delta_i must lie in (0, 1]"),
        (
            "delta_above_one",
            {"d_i": 1.0, "d_circ_i": 0.5, "delta_i": 1.5},
            "delta_i must lie in (0, 1]",
        ),
        ("d_negative", {"d_i": -1.0, "d_circ_i": 0.5, "delta_i": 0.01}, "d_i must be >= 0"),
        ("d_inf", {"d_i": INF, "d_circ_i": 0.5, "delta_i": 0.01}, "d_i must be finite"),
        ("d_circ_negative", {"d_i": 1.0, "d_circ_i": -0.5, "delta_i": 0.01}, "d° must be >= 0"),
        ("d_circ_nan", {"d_i": 1.0, "d_circ_i": NAN, "delta_i": 0.01}, "d° must not be NaN"),
    ):
        add(_c(f, bad_name, bad_input, f"ParameterError: {why}"))

    # the flush itself
    f = "flush_to_zero"
    for name, x, text in (
        ("smallest_normal", SN, "2^-1022 is kept"),
        ("below_smallest_normal", math.nextafter(SN, 0.0), "the largest subnormal flushes"),
        ("smallest_subnormal", 5e-324, "5e-324 flushes"),
        ("above_smallest_normal", math.nextafter(SN, 1.0), "just above 2^-1022 is kept"),
        ("zero", 0.0, "0 stays 0"),
        ("one", 1.0, "1 stays 1"),
    ):
        add(_c(f, name, {"x": x}, text))
    return cases


# ---------------------------------------------------------------------------------------------
# graph


def _edges(text: str) -> dict[str, Any]:
    """The {subgoals, edges} input of a graph text (names in first appearance, name pairs)."""
    graph = SubgoalGraph.parse(text)
    pairs = sorted(
        graph.digraph.edges,
        key=lambda e: (graph.index(e[0]), graph.n if e[1] == "F" else graph.index(e[1])),
    )
    return {"subgoals": list(graph.subgoals), "edges": [list(e) for e in pairs]}


def _random_dag(rnd: random.Random, n: int) -> dict[str, Any]:
    """A random DAG on n subgoals whose indices are not a topological order."""
    names = [f"g{k}" for k in range(n)]
    rank = list(range(n))
    rnd.shuffle(rank)  # rank[i] < rank[j] allows i -> j
    edges: list[list[str]] = []
    for i in range(n):
        for j in range(n):
            if rank[i] < rank[j] and rnd.random() < 0.35:
                edges.append([names[i], names[j]])
    for i in range(n):
        if not any(e[0] == names[i] for e in edges) or rnd.random() < 0.2:
            edges.append([names[i], "F"])
    return {"subgoals": names, "edges": edges}


def graph_cases() -> list[Case]:
    """R_i, the update order and default delta of assorted DAGs; invalid graphs."""
    cases: list[Case] = []
    add = cases.append
    f = "subgoal_graph"
    add(_c(f, "empty", {"subgoals": [], "edges": []}, "no subgoals"))
    add(_c(f, "single", _edges("key1 -> F"), "one subgoal"))
    add(
        _c(
            f,
            "series",
            _edges("key1 -> key2 -> F"),
            "two in series: key2 first, delta 0.005 / 0.01",
            catches=("upstream-first",),
        )
    )
    add(_c(f, "parallel", _edges("key1 -> F; key2 -> F"), "two in parallel: lowest index first"))
    add(
        _c(
            f,
            "series_reversed_names",
            _edges("key2 -> key1 -> F"),
            "names in first appearance: key2 is subgoal 0",
            catches=("upstream-first",),
        )
    )
    add(
        _c(
            f,
            "lowest_available_first",
            {
                "subgoals": ["x0", "x1", "x2", "x3"],
                "edges": [["x0", "x2"], ["x1", "x3"], ["x2", "F"], ["x3", "F"]],
            },
            "order 2, 0, 3, 1: the lowest-index subgoal whose downstream is done",
            catches=("upstream-first",),
        )
    )
    add(
        _c(
            f,
            "diamond",
            _edges("a -> b -> d -> F; a -> c -> d"),
            "R_a = {b, c, d}; longest chain 2: delta 0.0025",
            catches=("upstream-first",),
        )
    )
    add(
        _c(
            f,
            "chain_with_shortcuts",
            _edges("a -> b -> c -> d -> F; a -> c; b -> d; a -> F"),
            "R_i is transitive reachability",
            catches=("upstream-first",),
        )
    )
    add(
        _c(
            f,
            "shortcut_to_goal",
            _edges("a -> b -> F; a -> F"),
            "an edge to F beside a path through b",
            catches=("upstream-first",),
        )
    )
    for k, n in enumerate((5, 6, 7, 7)):
        add(
            _c(
                f,
                f"random_dag_{k}",
                _random_dag(random.Random(100 + k), n),
                f"a random DAG on {n} subgoals",
                catches=("upstream-first",),
            )
        )
    for name, inp, text in (
        (
            "cycle",
            {"subgoals": ["a", "b"], "edges": [["a", "b"], ["b", "a"], ["b", "F"]]},
            "a cycle",
        ),
        ("self_loop", {"subgoals": ["a"], "edges": [["a", "a"], ["a", "F"]]}, "a self-loop"),
        (
            "goal_unreachable",
            {"subgoals": ["a", "b"], "edges": [["a", "F"]]},
            "F unreachable from b",
        ),
        (
            "edge_out_of_goal",
            {"subgoals": ["a"], "edges": [["a", "F"], ["F", "a"]]},
            "an edge out of F",
        ),
        (
            "unknown_name",
            {"subgoals": ["a"], "edges": [["a", "z"], ["a", "F"]]},
            "an edge to an unknown subgoal",
        ),
        ("duplicate_name", {"subgoals": ["a", "a"], "edges": [["a", "F"]]}, "a name given twice"),
        ("goal_as_subgoal", {"subgoals": ["F"], "edges": []}, "F named as a subgoal"),
        (
            "duplicate_edge",
            {"subgoals": ["a"], "edges": [["a", "F"], ["a", "F"]]},
            "an edge given twice",
        ),
        (
            "invalid_name",
            {"subgoals": ["1x"], "edges": [["1x", "F"]]},
            "a name that is not [A-Za-z_][A-Za-z0-9_]*",
        ),
    ):
        add(_c(f, name, inp, f"GraphError: {text}"))

    f = "parse_graph"
    for preset, text in PRESETS.items():
        series = ("upstream-first",) if text.count("->") > 1 else ()
        add(
            _c(
                f,
                f"preset_{preset.replace('-', '_')}",
                {"text": text},
                f"the paper's structure {preset}: {text}",
                catches=series,
            )
        )
    add(_c(f, "none", {"text": "none"}, "'none' is the empty graph"))
    add(_c(f, "none_upper", {"text": " None "}, "'none' in any case, spaces around"))
    add(_c(f, "empty_text", {"text": ""}, "'' is the empty graph"))
    add(
        _c(
            f,
            "newlines_and_spaces",
            {"text": "  b->a->F\n\nc ->  a ;"},
            "newline and ';' separate chains; spaces and empty chains are ignored",
            catches=("upstream-first",),
        )
    )
    add(
        _c(
            f,
            "first_appearance",
            {"text": "key3 -> key1 -> F; key2 -> key1"},
            "indices by first appearance: key3 0, key1 1, key2 2",
            catches=("upstream-first",),
        )
    )
    for name, text, what in (
        ("stands_alone", "key1", "a subgoal alone in a chain"),
        ("empty_node", "key1 -> -> F", "an empty node"),
        ("dead_end", "key1 -> key2", "key2 does not reach F"),
        ("self_loop", "key1 -> key1 -> F", "a self-loop"),
        ("out_of_goal", "F -> key1 -> F", "an edge out of F"),
        ("cycle", "a -> b -> F; b -> a", "a cycle"),
        ("bad_name", "key-1 -> F", "an invalid name"),
    ):
        add(_c(f, name, {"text": text}, f"GraphError: {what}"))
    return cases


# ---------------------------------------------------------------------------------------------
# control step


def _control(
    q_s: list[float],
    q_sub_s: list[list[float]],
    text: str,
    *,
    c: Sequence[float] | None = None,
    d: Sequence[float] | None = None,
    beta: float = 0.99,
    delta: Sequence[float] | None = None,
    update_c: bool = True,
    update_d: bool = True,
) -> dict[str, Any]:
    graph = _edges(text)
    n = len(graph["subgoals"])
    return {
        "q_s": q_s,
        "q_sub_s": q_sub_s,
        "c": list(c) if c is not None else [1.0] * n,
        "d": list(d) if d is not None else [1.0] * n,
        "graph": graph,
        "beta": beta,
        "delta": list(delta)
        if delta is not None
        else list(default_delta(SubgoalGraph.parse(text))),
        "update_c": update_c,
        "update_d": update_d,
    }


def control_cases() -> list[Case]:
    """One control step at constructed states: redundant, harmful, failing (9), order."""
    cases: list[Case] = []
    add = cases.append
    f = "control_step"
    q = [0.3, 0.1, 0.0, 0.0]
    redundant = [0.5, 0.1, 0.0, 0.0]
    harmful = [0.1, 0.6, 0.0, 0.0]
    add(
        _c(f, "redundant", _control(q, [redundant], "key1 -> F"), "A_0(s) empty: c[0] := beta c[0]")
    )
    add(
        _c(f, "harmful", _control(q, [harmful], "key1 -> F"), "A_0(s) = {1}: d[0] moves towards d°")
    )
    add(
        _c(
            f,
            "harmful_below_d_circ",
            _control(q, [harmful], "key1 -> F", d=[0.2]),
            "harmful but d[0] <= d°: unchanged",
        )
    )
    add(
        _c(
            f,
            "preconditions_fail_q_i",
            _control(q, [[-0.1, -0.2, 0.0, 0.0]], "key1 -> F"),
            "Q_0 <= 0: (9) fails, nothing changes",
            catches=("preconditions-skipped",),
        )
    )
    add(
        _c(
            f,
            "preconditions_fail_q_tilde",
            _control([-0.3, -0.1, -0.2, -0.4], [harmful], "key1 -> F"),
            "Q~_0 = Q <= 0: (9) fails, nothing changes",
            catches=("preconditions-skipped",),
        )
    )
    add(
        _c(
            f,
            "initial_zeros",
            _control([0.0] * 4, [[0.0] * 4, [0.0] * 4], "key1 -> key2 -> F"),
            "the all-zero start: (9) fails for both",
            catches=("preconditions-skipped",),
        )
    )
    add(
        _c(
            f,
            "order_changes_d_circ",
            _control(q, [harmful, redundant], "key1 -> key2 -> F", beta=0.5),
            "key2 (index 1) first: c[1] halves, so Q~_0 uses c[1] = 0.5 and d°_0 = 0.8 "
            "(1.2 with the old c[1])",
            catches=("upstream-first",),
        )
    )
    add(
        _c(
            f,
            "order_changes_verdict",
            _control(
                [0.5, 0.4, 0.0, 0.0],
                [[0.2, 0.1, 0.0, 0.0], [0.1, 0.3, 0.0, 0.0]],
                "key1 -> key2 -> F",
                delta=[0.01, 1.0],
            ),
            "key2 harmful, delta 1: d[1] := d° (about 0.5), after which a~*_0 = 0 and key1 is "
            "redundant; with the old d[1], a~*_0 = 1 and key1 is harmful",
            catches=("upstream-first", "highest-index-ties"),
        )
    )
    add(
        _c(
            f,
            "chain_of_three",
            _control(
                [0.2, 0.1, 0.05, 0.0],
                [[0.1, 0.4, 0.0, 0.0], [0.0, 0.2, 0.5, 0.0], [0.6, 0.1, 0.0, 0.0]],
                "a -> b -> c -> F",
                beta=0.5,
            ),
            "a -> b -> c: updated c, b, a, each Q~ from the coefficients already updated",
            catches=("upstream-first",),
        )
    )
    add(
        _c(
            f,
            "parallel",
            _control(q, [redundant, harmful], "key1 -> F; key2 -> F"),
            "parallel: R_i empty, each judged on Q",
        )
    )
    add(
        _c(
            f,
            "ties_in_q_tilde",
            _control([1.0, 1.0, 0.0, 0.0], [[0.2, 0.5, 0.1, 0.1]], "key1 -> F"),
            "Q~_0 ties: a~*_0 = 0 (lowest), so key1 is harmful",
            catches=("highest-index-ties",),
        )
    )
    harm = {"q_i": [0.1, 0.7, 0.2, 0.0], "q_tilde_i": [0.9, 0.3, 0.5, 0.1]}
    c_bit = _reciprocal_c(harm["q_i"], harm["q_tilde_i"])
    add(
        _c(
            f,
            "reciprocal_differs",
            _control(harm["q_tilde_i"], [harm["q_i"]], "key1 -> F", c=[c_bit]),
            "d° = m / c[0], which here differs from (1/c[0]) * m",
            catches=("reciprocal-d-circ",),
        )
    )
    add(
        _c(
            f,
            "c_zero_harmful",
            _control(q, [harmful], "key1 -> F", c=[0.0]),
            "c[0] = 0: d° = +inf, d[0] unchanged",
        )
    )
    add(
        _c(
            f,
            "flush_c",
            _control(q, [redundant], "key1 -> F", c=[SN]),
            "c[0] = 2^-1022 reduced: flushed to 0.0",
            interpretations=("I-5",),
        )
    )
    add(
        _c(
            f,
            "c_only",
            _control(q, [harmful], "key1 -> F", update_d=False),
            "update_d false: harmful recorded, d kept",
        )
    )
    add(
        _c(
            f,
            "d_only",
            _control(q, [redundant], "key1 -> F", update_c=False),
            "update_c false: redundant recorded, c kept",
        )
    )
    add(_c(f, "no_subgoals", _control(q, [], "none"), "n = 0: nothing to do"))
    for name, inp, text in (
        (
            "rows_mismatch",
            _control(q, [redundant, harmful], "key1 -> F") | {"c": [1.0, 1.0], "d": [1.0, 1.0]},
            "ArrayError: 2 rows, 1 subgoal",
        ),
        ("beta_one", _control(q, [redundant], "key1 -> F", beta=1.0), "ParameterError: beta = 1"),
        (
            "delta_length",
            _control(q, [redundant], "key1 -> F", delta=[0.01, 0.01]),
            "ParameterError: two deltas, one subgoal",
        ),
        (
            "delta_zero",
            _control(q, [redundant], "key1 -> F", delta=[0.0]),
            "ParameterError: delta[0] = 0",
        ),
        ("d_negative", _control(q, [redundant], "key1 -> F", d=[-1.0]), "ParameterError: d[0] < 0"),
        ("q_nan", _control([NAN, 0.1, 0.0, 0.0], [redundant], "key1 -> F"), "ArrayError: NaN in Q"),
        (
            "graph_cycle",
            _control(q, [redundant, harmful], "key1 -> F")
            | {
                "graph": {"subgoals": ["a", "b"], "edges": [["a", "b"], ["b", "a"], ["a", "F"]]},
                "c": [1.0, 1.0],
                "d": [1.0, 1.0],
                "delta": [0.01, 0.01],
            },
            "GraphError: a cycle",
        ),
    ):
        add(_c(f, name, inp, text))
    return cases


# ---------------------------------------------------------------------------------------------
# randomness


def _explore_edge() -> float:
    """The largest u < 0.1: u / 0.1 * 4 rounds to just below 4, so a = 3.

    In round-to-nearest u / epsilon * A never reaches A for u < epsilon; the clamp
    min(A - 1, ...) of I-15 is a guard that no vector can trigger.
    """
    return math.nextafter(0.1, 0.0)


def rng_cases() -> list[Case]:
    """splitmix64 outputs and uniforms, softmax draws, epsilon-greedy draws."""
    cases: list[Case] = []
    add = cases.append
    f = "splitmix64"
    for name, seed, count, text in (
        ("seed_0", 0, 8, "the first outputs for seed 0"),
        ("seed_7", 7, 64, "64 outputs for seed 7"),
        ("seed_large", 2**40 + 12345, 8, "a seed above 2^32"),
        ("seed_max", 2**64 - 1, 8, "seed 2^64 - 1: the state wraps"),
        ("seed_gamma", 0x9E3779B97F4A7C15, 4, "seed = the increment"),
        ("count_zero", 3, 0, "no outputs: the state is the seed"),
    ):
        add(_c(f, name, {"seed": U64(seed), "count": count}, text))

    f = "softmax_draw"
    flat = [0.0, 0.0, 0.0, 0.0]
    spread = [0.1, 0.35, 0.3, -0.2]
    for name, values, t, u, text in (
        ("flat_u_zero", flat, 0.1, 0.0, "u = 0: action 0"),
        ("flat_boundary", flat, 0.1, 0.25, "u * tot = w_0 exactly: strict <, so action 1"),
        (
            "flat_below_boundary",
            flat,
            0.1,
            math.nextafter(0.25, 0.0),
            "just below the boundary: action 0",
        ),
        ("flat_u_max", flat, 0.1, 1.0 - 2.0**-53, "the largest uniform: the last action"),
        ("spread_low", spread, 0.1, 0.05, "unequal weights, small u"),
        ("spread_mid", spread, 0.1, 0.5, "unequal weights, u = 0.5"),
        ("spread_high", spread, 0.1, 0.97, "unequal weights, large u"),
        (
            "max_subtraction",
            [1000.0, 999.0, 998.0, 1000.0],
            1.0,
            0.6,
            "exp(1000) overflows without subtracting the max",
        ),
        (
            "tiny_weights",
            [0.0, -80.0, -75.0, -200.0],
            0.1,
            0.999999999,
            "weights underflow to 0: never drawn",
        ),
        ("cold", [0.3, 0.31, 0.29, 0.0], 0.001, 0.9, "T = 0.001: nearly greedy"),
        ("hot", [0.3, 0.31, 0.29, 0.0], 100.0, 0.74, "T = 100: nearly uniform"),
        ("one_action", [0.5], 0.1, 0.7, "a single action"),
    ):
        add(_c(f, name, {"values": values, "temperature": t, "u": u}, text))

    f = "epsilon_greedy_draw"
    vals = [0.1, 0.4, 0.4, 0.2]
    for name, u, eps, text in (
        ("explore", 0.05, 0.1, "u < epsilon: a = floor(u / epsilon * A) = 2"),
        ("explore_edge", _explore_edge(), 0.1, "the largest u < epsilon"),
        ("explore_low_epsilon", 0.00999, 0.01, "u just below a small epsilon: the last action"),
        ("greedy_at_epsilon", 0.1, 0.1, "u = epsilon: greedy"),
        ("greedy_tie", 0.5, 0.1, "greedy with a tie: the lowest index"),
        ("epsilon_zero", 0.0, 0.0, "epsilon = 0: always greedy"),
        ("epsilon_one", 0.999, 1.0, "epsilon = 1: always explores"),
    ):
        add(_c(f, name, {"values": vals, "epsilon": eps, "u": u}, text))
    return cases


# ---------------------------------------------------------------------------------------------
# dynamics

CORRIDOR = ["#####", "#S.G#", "#####"]
KEY_DOOR = ["#######", "#S.1#G#", "#...A.#", "#######"]
TWO_KEYS = [
    "; door B opens with key 1 or key 2; door A (default) with key 1",
    "!door B 1 2",
    "#######",
    "#S2.#G#",
    "#.1.B.#",
    "#..A..#",
    "#######",
]
NO_BORDER = ["S.1", "..A", "..G"]
SERIES = ["#########", "#S.1.2.G#", "#########"]
SERIES_DOORS = ["#########", "#S1.A2BG#", "#########"]
PICKUP = ["######", "#S12G#", "######"]
WRONG_FIRST = ["#######", "#2....#", "#.S.1G#", "#######"]


def _builtin_lines(name: str) -> list[str]:
    return load_map(name).text.splitlines()


def dynamics_cases() -> list[Case]:
    """Small maps with their full transition tables; invalid maps."""
    cases: list[Case] = []
    add = cases.append
    f = "dynamics"
    big = 1 << 22
    for name, lines, text in (
        ("corridor", CORRIDOR, "no keys: walls -1, the goal +1 and terminal"),
        ("key_door", KEY_DOOR, "a door opened by key 1; the agent stands in the open door"),
        ("two_keys", TWO_KEYS, "a '!door' line, comments, keys picked in either order"),
        ("no_border", NO_BORDER, "cells outside the map are walls"),
        ("keys_in_series", SERIES, "two keys on the way: picked once each, kept"),
        ("adjacent_keys", PICKUP, "keys side by side: each picked on entering its cell"),
        ("gw2", _builtin_lines("gw2"), "the built-in world gw2"),
    ):
        add(_c(f, name, {"map": lines, "max_states": big}, text))
    for name, lines, text in (
        ("empty", ["; only a comment", ""], "no grid rows"),
        ("ragged", ["####", "#SG", "####"], "ragged rows"),
        ("unknown_char", ["#####", "#SxG#", "#####"], "an unknown character"),
        ("two_starts", ["#####", "#SSG#", "#####"], "two starts"),
        ("no_goal", ["####", "#S.#", "####"], "no goal"),
        ("key_twice", ["######", "#S11G#", "######"], "a key twice"),
        ("door_without_key", ["#####", "#SAG#", "#####"], "no key opens door A"),
        ("bad_door_line", ["!door A x", "######", "#S1AG#", "######"], "a malformed '!door' line"),
        (
            "door_line_unused",
            ["!door B 1", "######", "#S1.G#", "######"],
            "a '!door' line for a door not on the map",
        ),
        ("unreachable_goal", ["#####", "#S#G#", "#####"], "the goal is unreachable"),
    ):
        add(_c(f, name, {"map": lines, "max_states": big}, f"MapError: {text}"))
    add(
        _c(
            f,
            "too_many_states",
            {"map": SERIES, "max_states": 100},
            "MapError: 4 x 27 = 108 states > max_states 100",
        )
    )
    return cases


# ---------------------------------------------------------------------------------------------
# protocol


def _table(n_states: int, prefer: dict[int, int]) -> list[list[float]]:
    """A Q table of zeros with 1.0 at (s, prefer[s])."""
    return [[1.0 if prefer.get(s) == a else 0.0 for a in range(4)] for s in range(n_states)]


def protocol_cases() -> list[Case]:
    """The greedy rollout of the measurement protocol on hand-made tables."""
    cases: list[Case] = []
    add = cases.append
    f = "greedy_rollout"
    # CORRIDOR: 5 x 3 cells, no keys; start (1, 1) = state 6, then 7, goal at 8.
    east = _table(15, {6: 1, 7: 1})
    loop = _table(15, {6: 1, 7: 3})
    plain = {"map": CORRIDOR, "q_sub": [], "c": [], "d": [], "max_steps": 200}
    add(_c(f, "reaches_goal", plain | {"q": east}, "east twice: length 2"))
    add(
        _c(
            f,
            "all_zero",
            plain | {"q": _table(15, {})},
            "ties: north into the wall, a revisit: failed (null)",
        )
    )
    tie = _table(15, {7: 1})
    tie[6] = [1.0, 1.0, 0.0, 0.0]
    add(
        _c(
            f,
            "tie",
            plain | {"q": tie},
            "north and east tie at the start: north (lowest), a wall, failed",
            catches=("highest-index-ties",),
        )
    )
    add(_c(f, "loop", plain | {"q": loop}, "east then west: a state revisited, failed (null)"))
    add(
        _c(
            f,
            "step_cap",
            plain | {"q": east, "max_steps": 1},
            "the path needs 2 steps, the cap is 1: failed",
        )
    )
    add(
        _c(
            f,
            "step_cap_exact",
            plain | {"q": east, "max_steps": 2},
            "the cap equals the path length",
        )
    )
    # SERIES: 9 x 3 cells, keys 1 (x=3) and 2 (x=5); start state 10; goal at x=7.
    n = 4 * 27
    guide = _table(n, {})
    sub = [_table(n, {10: 1, 11: 1}), _table(n, {})]
    for mask, xs in ((1, (3, 4)), (3, (5, 6))):
        for x in xs:
            guide[(mask * 3 + 1) * 9 + x][1] = 1.0
    composite = {
        "map": SERIES,
        "q": guide,
        "q_sub": sub,
        "c": [1.0, 1.0],
        "d": [1.0, 1.0],
        "max_steps": 200,
    }
    add(
        _c(
            f,
            "composite_values",
            composite,
            "Q alone fails at the start; c[0] d[0] Q_0 leads to key 1",
            equations=("(5)",),
        )
    )
    add(
        _c(
            f,
            "composite_zero_coefficient",
            composite | {"c": [0.0, 1.0]},
            "c[0] = 0: Q_0 is ignored, failed",
        )
    )
    return cases


# ---------------------------------------------------------------------------------------------
# trials


def _trial(
    lines: Sequence[str],
    text: str,
    *,
    episodes: int,
    seed: int = 0,
    tables: bool = False,
    **params: Any,
) -> dict[str, Any]:
    graph = _edges(text)
    inp: dict[str, Any] = {
        "map": list(lines),
        "subgoals": graph["subgoals"],
        "edges": graph["edges"],
        "alpha": 0.05,
        "gamma": 0.9,
        "temperature": 0.1,
        "beta": 0.99,
        "delta": list(default_delta(SubgoalGraph.parse(text))),
        "max_steps": 200,
        "seed": seed,
        "episodes": episodes,
        "max_episodes": None,
        "control": "on",
        "selector": "softmax",
        "epsilon": 0.1,
        "tables": tables,
    }
    inp.update(params)
    return inp


PAPER_GRAPHS: dict[str, tuple[str, ...]] = {
    "gw1": ("none", "key1 -> key2 -> F"),
    "gw2": tuple(
        PRESETS[k] for k in ("correct", "wrong", "correct-wrong", "wrong-correct", "parallel")
    ),
    "gw2x": ("key1 -> F", "key2 -> key1 -> F"),
    "gw3": ("key1 -> F", "key1 -> F; key2 -> F"),
    "gw2two": ("key1 -> key2 -> F",),
}
"""The subgoal structures of the paper on each built-in world (Tables 1-5)."""


def _slug(text: str) -> str:
    return text.replace(" -> ", "_").replace("; ", "__").replace("none", "plain")


def trial_cases() -> Iterator[Case]:
    """Short trials on every built-in world, small worlds with tables, one long trial."""
    f = "trial"
    for world in BUILTIN:
        for k, text in enumerate(PAPER_GRAPHS[world]):
            yield _c(
                f,
                f"{world}_{_slug(text)}",
                _trial(_builtin_lines(world), text, episodes=30, seed=k),
                f"{world}, subgoals {text}, 30 episodes",
            )
    small: tuple[tuple[str, list[str], str, dict[str, Any], str], ...] = (
        ("corridor_plain", CORRIDOR, "none", {}, "plain Q-learning on the corridor"),
        ("key_door", KEY_DOOR, "key1 -> F", {}, "a correct subgoal behind no door"),
        ("series", SERIES, "key1 -> key2 -> F", {}, "two subgoals in series"),
        ("series_wrong_order", SERIES, "key2 -> key1 -> F", {}, "the series in the wrong order"),
        ("series_doors", SERIES_DOORS, "key1 -> key2 -> F", {}, "keys that open the doors"),
        (
            "two_keys_parallel",
            TWO_KEYS,
            "key1 -> F; key2 -> F",
            {},
            "two parallel subgoals, '!door' line",
        ),
        ("control_off", SERIES, "key2 -> key1 -> F", {"control": "off"}, "control off: c = d = 1"),
        ("c_only", SERIES, "key2 -> key1 -> F", {"control": "c-only"}, "control of c only"),
        ("d_only", SERIES, "key2 -> key1 -> F", {"control": "d-only"}, "control of d only"),
        (
            "epsilon_greedy",
            SERIES,
            "key1 -> key2 -> F",
            {"selector": "epsilon-greedy", "epsilon": 0.2},
            "epsilon-greedy selection (I-15)",
        ),
        (
            "truncated",
            SERIES,
            "key1 -> key2 -> F",
            {"max_steps": 5},
            "5-step episodes: truncation bootstraps (I-13)",
        ),
        (
            "no_border",
            NO_BORDER,
            "key1 -> F",
            {"gamma": 0.5, "alpha": 0.5, "temperature": 0.5},
            "other parameters",
        ),
    )
    for k, (name, lines, text, params, description) in enumerate(small):
        yield _c(
            f,
            name,
            _trial(lines, text, episodes=40, seed=11 + k, tables=True, **params),
            f"{description}; final Q and Q_i tables",
            interpretations=("I-15",) if "selector" in params else (),
        )
    yield _c(
        f,
        "series_order",
        _trial(WRONG_FIRST, "key2 -> key1 -> F", episodes=40, seed=0, tables=True),
        "a wrong subgoal upstream of the correct one: the control order changes c and d",
        catches=("upstream-first",),
    )
    yield _c(
        f,
        "max_episodes",
        _trial(_builtin_lines("gw2"), "key1 -> F", episodes=5, max_episodes=400, seed=3),
        "learning goes on past episodes until the greedy path is optimal",
    )
    yield _c(
        f,
        "seed_above_2_32",
        _trial(SERIES, "key1 -> key2 -> F", episodes=20, seed=2**40 + 12345, tables=True),
        "a seed above 2^32",
    )
    yield _c(
        f,
        "long_flush",
        _trial(_builtin_lines("gw2"), "key1 -> F", episodes=1100, seed=0),
        "gw2, correct subgoal, 1100 episodes: c_1 reaches the flush to 0.0 (I-5)",
        interpretations=("I-5",),
    )
    for name, params, text in (
        ("alpha_zero", {"alpha": 0.0}, "ParameterError: alpha = 0"),
        ("episodes_zero", {"episodes": 0}, "ParameterError: 0 episodes"),
        ("delta_length", {"delta": [0.01]}, "ParameterError: one delta, two subgoals"),
        ("unknown_control", {"control": "sometimes"}, "ParameterError: an unknown control"),
        ("negative_seed", {"seed": -1}, "ParameterError: seed < 0"),
    ):
        inp = _trial(SERIES, "key1 -> key2 -> F", episodes=3)
        inp.update(params)
        yield _c(f, name, inp, text)
    yield _c(
        f,
        "key_not_on_map",
        _trial(CORRIDOR, "key1 -> F", episodes=3),
        "GraphError: no key 1 on the map",
    )
    yield _c(
        f,
        "not_a_key",
        _trial(SERIES, "door -> F", episodes=3),
        "GraphError: a subgoal not named keyK",
    )
    bad_graph = _trial(SERIES, "key1 -> F", episodes=3) | {
        "edges": [["key1", "key1"], ["key1", "F"]]
    }
    yield _c(f, "graph_self_loop", bad_graph, "GraphError: a self-loop")
    yield _c(
        f, "bad_map", _trial(["#####", "#S.##", "#####"], "none", episodes=3), "MapError: no goal"
    )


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
    )
    order = {suite: k for k, suite in enumerate(SUITES)}
    return sorted(cases, key=lambda case: order[case.suite])
