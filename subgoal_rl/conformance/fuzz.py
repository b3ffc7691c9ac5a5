"""Random cases for the harness's random mode: N inputs per function, answered by the reference.

``subgoal-rl conformance --program CMD --random N --seed S`` runs what :func:`random_records`
builds: for every function of the vectors, N inputs drawn from a generator seeded with S
(random rows with ties, zeros and -0.0, random DAGs and graph texts, random maps, short
trials; in the extensions suite slipped actions of E-2, and control steps and trials under
the judgements of E-1 and the slip of E-2 too),
each with the reference's answer computed in this process. The records have the
layout of the stored vectors, so the harness sends and judges them in the same way.

Every input lies in its function's domain, or has exactly one fault (an unreachable goal, a
map over ``max_states``), so the order in which a port checks its inputs never matters.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from typing import Any

from subgoal_rl._version import SPEC_VERSION
from subgoal_rl.conformance import codec
from subgoal_rl.conformance.cases.catalogue import FUNCTIONS, Case
from subgoal_rl.conformance.cases.graph import random_dag
from subgoal_rl.conformance.codec import U64
from subgoal_rl.conformance.reference import answer
from subgoal_rl.equations import SMALLEST_NORMAL
from subgoal_rl.errors import SubgoalRLError
from subgoal_rl.worlds.dynamics import build_dynamics
from subgoal_rl.worlds.maps import parse_map

Rnd = random.Random
Input = dict[str, Any]


def value(rnd: Rnd) -> float:
    """One action value: small integers (ties), two-decimal values, zeros, -0.0, wide values."""
    kind = rnd.random()
    if kind < 0.3:
        return float(rnd.randint(-2, 2))
    if kind < 0.55:
        return round(rnd.uniform(-1.0, 1.0), 2)
    if kind < 0.6:
        return -0.0
    if kind < 0.95:
        return rnd.uniform(-10.0, 10.0)
    return rnd.choice([1e-300, -1e-300, 1e300, -1e300, 5e-324])


def row(rnd: Rnd, actions: int) -> list[float]:
    """A row of action values."""
    return [value(rnd) for _ in range(actions)]


def coefficient(rnd: Rnd) -> float:
    """A coefficient in [0, 1]: 0, 1, tiny, or uniform."""
    kind = rnd.random()
    if kind < 0.15:
        return 0.0
    if kind < 0.35:
        return 1.0
    if kind < 0.45:
        return SMALLEST_NORMAL * rnd.choice([0.5, 1.0, 1.5, 100.0])
    return rnd.random()


def unit_open(rnd: Rnd) -> float:
    """A value in (0, 1)."""
    return rnd.choice([0.5, 0.99, 0.01, 0.9]) if rnd.random() < 0.3 else rnd.uniform(1e-3, 0.999)


def uniform(rnd: Rnd) -> float:
    """A uniform U: a multiple of 2^-53 in [0, 1)."""
    return rnd.getrandbits(53) * 2.0**-53


def graph(rnd: Rnd, names: list[str]) -> Input:
    """A random valid DAG on ``names`` (``{subgoals, edges}``, edges into F explicit)."""
    dag = random_dag(rnd, len(names))
    rename = dict(zip(dag["subgoals"], names, strict=True))
    rename["F"] = "F"
    edges = [[rename[u], rename[v]] for u, v in dag["edges"]]
    rnd.shuffle(edges)
    return {"subgoals": list(names), "edges": edges}


def graph_text(rnd: Rnd, spec: Input) -> str:
    """A graph text of ``spec``: one chain per edge, random separators and spaces."""
    chains = [f"{u}{rnd.choice([' -> ', '->', '  ->  '])}{v}" for u, v in spec["edges"]]
    return rnd.choice(["; ", ";", "\n", " ;\n"]).join(chains)


def grid(rnd: Rnd) -> list[str]:
    """A small random map: walls, S, G, up to three keys and their doors (may be unsolvable)."""
    width, height = rnd.randint(2, 7), rnd.randint(1, 5)
    cells = [["#" if rnd.random() < 0.2 else "." for _ in range(width)] for _ in range(height)]
    free = [(x, y) for y in range(height) for x in range(width)]
    rnd.shuffle(free)
    keys = sorted(rnd.sample(range(1, 4), rnd.randint(0, min(3, len(free) - 2))))
    marks = ["S", "G"] + [str(k) for k in keys]
    marks += [chr(64 + k) for k in keys if rnd.random() < 0.5 and len(free) > len(marks)]
    for mark, (x, y) in zip(marks, free, strict=False):
        cells[y][x] = mark
    lines = ["".join(r) for r in cells]
    if rnd.random() < 0.6:
        lines = ["#" * (width + 2)] + [f"#{line}#" for line in lines] + ["#" * (width + 2)]
    if rnd.random() < 0.2:
        lines.insert(rnd.randint(0, len(lines)), rnd.choice(["; a comment", "", "  ", "\t"]))
    return lines


def solvable_grid(rnd: Rnd) -> tuple[list[str], int, list[int]]:
    """A random map whose goal is reachable: its lines, its state count and its keys."""
    while True:
        lines = grid(rnd)
        try:
            dyn = build_dynamics(parse_map("\n".join(lines), "map"))
        except SubgoalRLError:
            continue
        return lines, dyn.n_states, list(dyn.grid.key_ids)


def _rows_case(rnd: Rnd) -> tuple[list[float], list[list[float]], list[float], list[float]]:
    actions, n = rnd.randint(1, 5), rnd.randint(0, 3)
    q = row(rnd, actions)
    q_sub = [row(rnd, actions) for _ in range(n)]
    return q, q_sub, [coefficient(rnd) for _ in range(n)], [coefficient(rnd) for _ in range(n)]


def _pair(rnd: Rnd) -> Input:
    actions = rnd.randint(1, 5)
    q_i = row(rnd, actions)
    q_tilde = row(rnd, actions) if rnd.random() < 0.7 else [v + 0.0 for v in q_i]
    return {"q_i": q_i, "q_tilde_i": q_tilde}


def _q_learning_update(rnd: Rnd) -> Input:
    terminal = rnd.random() < 0.2
    return {
        "q_sa": value(rnd),
        "reward": rnd.choice([-1.0, 0.0, 1.0, value(rnd)]),
        "q_next": None if terminal else row(rnd, rnd.randint(1, 5)),
        "alpha": rnd.choice([1.0, 0.05, unit_open(rnd)]),
        "gamma": rnd.choice([0.0, 0.9, unit_open(rnd)]),
    }


def _composite_q(rnd: Rnd) -> Input:
    q, q_sub, c, d = _rows_case(rnd)
    return {"q": q, "q_sub": q_sub, "c": c, "d": d}


def _q_tilde(rnd: Rnd) -> Input:
    inp = _composite_q(rnd)
    n = len(inp["c"])
    inp["downstream"] = rnd.sample(range(n), rnd.randint(0, n))
    return inp


def _c_i(rnd: Rnd) -> float:
    return coefficient(rnd) if rnd.random() < 0.8 else rnd.uniform(0.0, 5.0)


def _subgoal_graph(rnd: Rnd) -> Input:
    names = [f"g{k}" for k in range(rnd.randint(0, 6))]
    rnd.shuffle(names)
    return graph(rnd, names)


def _control_step(rnd: Rnd) -> Input:
    n, actions = rnd.randint(1, 4), rnd.randint(1, 4)
    return {
        "q_s": row(rnd, actions),
        "q_sub_s": [row(rnd, actions) for _ in range(n)],
        "c": [coefficient(rnd) for _ in range(n)],
        "d": [coefficient(rnd) for _ in range(n)],
        "graph": graph(rnd, [f"s{k}" for k in range(n)]),
        "beta": unit_open(rnd),
        "delta": [rnd.choice([1.0, 0.01, unit_open(rnd)]) for _ in range(n)],
        "update_c": rnd.random() < 0.8,
        "update_d": rnd.random() < 0.8,
    }


SEED_EDGES: tuple[int | U64, ...] = (0, 2**53 - 1, 2**53, U64(0), U64(2**53), U64(2**64 - 1))
"""Seeds on the edges of the encoding: the largest plain one, 2^53 (refused plain, a
ParameterError; carried by the tag), the largest u64."""


def _seed(rnd: Rnd, plain: int) -> int | U64:
    """A seed: a u64 tag, the plain integer ``plain``, or one in ten an edge of the encoding."""
    if rnd.random() < 0.1:
        return rnd.choice(SEED_EDGES)
    return U64(rnd.getrandbits(64)) if rnd.random() < 0.7 else plain


def _splitmix64(rnd: Rnd) -> Input:
    return {"seed": _seed(rnd, rnd.getrandbits(52)), "count": rnd.randint(0, 12)}


def _draw_values(rnd: Rnd) -> list[float]:
    return [v if abs(v) < 1e100 else 0.0 for v in row(rnd, rnd.randint(1, 6))]


def _draw_u(rnd: Rnd) -> float:
    """The uniform of a draw; one in thirty-three is NaN, the single fault of its input."""
    return math.nan if rnd.random() < 0.03 else uniform(rnd)


def _softmax_draw(rnd: Rnd) -> Input:
    temperature = rnd.choice([0.1, 1.0, 0.01, rnd.uniform(0.01, 10.0)])
    return {"values": _draw_values(rnd), "temperature": temperature, "u": _draw_u(rnd)}


def _epsilon_greedy_draw(rnd: Rnd) -> Input:
    epsilon = rnd.choice([0.0, 1.0, 0.1, rnd.random()])
    return {"values": _draw_values(rnd), "epsilon": epsilon, "u": _draw_u(rnd)}


def _dynamics(rnd: Rnd) -> Input:
    return {"map": grid(rnd), "max_states": rnd.choice([1 << 22, 1 << 22, 60])}


def _greedy_rollout(rnd: Rnd) -> Input:
    lines, n_states, _ = solvable_grid(rnd)
    n = rnd.randint(0, 2)

    def table() -> list[list[float]]:
        return [[float(rnd.randint(-1, 1)) for _ in range(4)] for _ in range(n_states)]

    return {
        "map": lines,
        "q": table(),
        "q_sub": [table() for _ in range(n)],
        "c": [coefficient(rnd) for _ in range(n)],
        "d": [coefficient(rnd) for _ in range(n)],
        "max_steps": rnd.randint(1, 40),
    }


def _trial(rnd: Rnd) -> Input:
    lines, _, keys = solvable_grid(rnd)
    names = [f"key{k}" for k in rnd.sample(keys, rnd.randint(0, len(keys)))]
    spec = graph(rnd, names)
    episodes = rnd.randint(1, 6)
    delta: list[float] | None = [rnd.choice([0.01, 0.005, unit_open(rnd)]) for _ in names]
    if rnd.random() < 0.3:
        delta = None
    return {
        "map": lines,
        "subgoals": spec["subgoals"],
        "edges": spec["edges"],
        "alpha": rnd.choice([0.05, 0.5, 1.0]),
        "gamma": rnd.choice([0.9, 0.5, 0.0]),
        "temperature": rnd.choice([0.1, 1.0, 0.05]),
        "beta": rnd.choice([0.99, 0.5]),
        "delta": delta,
        "max_steps": rnd.randint(3, 60),
        "seed": _seed(rnd, rnd.randint(0, 10**6)),
        "episodes": episodes,
        "max_episodes": None if rnd.random() < 0.6 else episodes + rnd.randint(0, 15),
        "control": rnd.choice(["on", "on", "off", "c-only", "d-only"]),
        "selector": rnd.choice(["softmax", "softmax", "epsilon-greedy"]),
        "epsilon": rnd.choice([0.1, 0.0, 1.0, rnd.random()]),
        "tables": rnd.random() < 0.3,
    }


def _goal_q_tilde(rnd: Rnd) -> Input:
    inp = _q_tilde(rnd)
    return {
        "q_f_s": inp["q"],
        "q_sub_s": inp["q_sub"],
        "c": inp["c"],
        "d": inp["d"],
        "downstream": inp["downstream"],
    }


def _with_judgement(rnd: Rnd, inp: Input) -> Input:
    """A ``control_step`` input under a judgement of E-1 (or the paper's, with or without keys).

    One in twenty has the single fault of a missing or a stray ``q_f_s``, one in thirty-three
    that of a null ``judgement`` (with no ``q_f_s``).
    """
    judgement = rnd.choice(["goal", "goal", "goal", "informed", "moved", "paper"])
    uses_goal = judgement in ("goal", "informed")
    if rnd.random() < 0.05:
        uses_goal = not uses_goal
    q_f_s = row(rnd, len(inp["q_s"])) if uses_goal else None
    if rnd.random() < 0.03:
        return {**inp, "judgement": None, "q_f_s": None}
    return {**inp, "judgement": judgement, "q_f_s": q_f_s}


def _with_extension(rnd: Rnd, inp: Input) -> Input:
    """A ``trial`` input with an extension of E-1; one in thirty has a bad list instead.

    Three in five also have a slip (E-2), which can be the one fault of an input with a good
    list: one in thirty of them lies outside [0, 1). One in three asks for the verdict counts
    of E-3 (``verdicts``). One in thirty-three of the inputs without a fault gets one: a null
    ``extensions``, ``slip`` or ``verdicts`` (null is not absent).
    """
    extensions = [rnd.choice(["E-1", "E-1", "E-1-informed", "E-1-moved"])]
    bad_list = rnd.random() < 0.03
    if bad_list:
        extensions = rnd.choice([["E-2"], ["E-1", "E-1-moved"]])
    out = {**inp, "extensions": extensions}
    faulty = bad_list or inp["seed"] == 2**53
    if rnd.random() >= 0.4:
        p = _slip(rnd)
        if not bad_list and rnd.random() < 1 / 30:
            p = rnd.choice([1.0, -0.1, 1.5])
            faulty = True
        if rnd.random() < 0.2:
            out["extensions"] = []
        out["slip"] = p
    if rnd.random() < 1 / 3:
        out["verdicts"] = True
    if not faulty and rnd.random() < 0.03:
        out[rnd.choice(["extensions", "slip", "verdicts"])] = None
    return out


def _harm_share(rnd: Rnd) -> Input:
    """Eq. (E-3.1): counts 0, small, large (up to 2^53 - 1 each, so that the sum can pass 2^53
    and be rounded), one in twenty negative."""

    def count() -> int:
        return rnd.choice(
            [0, 0, 1, rnd.randint(0, 100), rnd.randint(0, 2**52), rnd.randint(0, 2**53 - 1)]
        )

    inp = {"redundant": count(), "harmful": count()}
    if rnd.random() < 0.05:
        inp[rnd.choice(["redundant", "harmful"])] = -rnd.randint(1, 10)
    return inp


def _slip(rnd: Rnd) -> float:
    """A slip probability in [0, 1): 0 (and -0.0), tiny, the usual, near 1, or uniform."""
    return rnd.choice(
        [0.0, -0.0, 0.1, 0.2, 0.5, 2.0**-55, 2.0**-53, 1.0 - 2.0**-53, rnd.random(), rnd.random()]
    )


def _slipped_action(rnd: Rnd) -> Input:
    """Eq. (E-2.1): u often at a threshold or one ulp below it."""
    p = _slip(rnd)
    t1, t2 = 1.0 - p, 1.0 - 0.5 * p
    u = rnd.choice([uniform(rnd), uniform(rnd), t1, t2, 1.0 - 2.0**-53, 0.0])
    if (rnd.random() < 0.3 and u > 0.0) or u >= 1.0:
        u = math.nextafter(u, 0.0)
    return {"action": rnd.randint(0, 3), "p": p, "u": u}


def _outcome_draw(rnd: Rnd) -> Input:
    """Eq. (E-2.3): rows with zeros and FrozenLake's thirds; u often at a running sum or one
    ulp below it; now and then one fault (a row with no positive probability, u = 1)."""
    probabilities = [
        rnd.choice([0.0, 0.1, 0.5, 1.0, 1.0 / 3.0, rnd.random(), rnd.random()])
        for _ in range(rnd.randint(1, 6))
    ]
    if not any(p > 0.0 for p in probabilities) and rnd.random() < 0.8:
        probabilities[rnd.randrange(len(probabilities))] = 0.25
    sums, total = [], 0.0
    for p in probabilities:
        total += p
        sums.append(total)
    u = rnd.choice([uniform(rnd), uniform(rnd), *sums, 1.0 - 2.0**-53, 0.0])
    if (rnd.random() < 0.3 and u > 0.0) or u >= 1.0:
        u = math.nextafter(u, 0.0)
    if rnd.random() < 0.03 and any(p > 0.0 for p in probabilities):
        u = 1.0
    return {"probabilities": probabilities, "u": u}


EXTENDED: dict[str, Callable[[Rnd, Input], Input]] = {
    "control_step": _with_judgement,
    "trial": _with_extension,
}
"""The random cases of the extensions suite: inputs of these functions with those of E-1
(and, for ``trial``, often a ``slip`` of E-2).

They are cases of their own (``FUNCTION.random_e1_S_K``, suite ``extensions``), drawn from
generators of their own, and made whenever a function of the extensions suite is selected:
the paper's random cases are those drawn before E-1 existed, and a port of the paper alone
passes ``--suite`` any of the paper's suites.
"""

GENERATORS: dict[str, Callable[[Rnd], Input]] = {
    "q_learning_update": _q_learning_update,
    "composite_q": _composite_q,
    "q_tilde": _q_tilde,
    "downstream_greedy_action": lambda rnd: {"q_tilde_i": row(rnd, rnd.randint(1, 6))},
    "subgoal_greedy_action": lambda rnd: {"q_i": row(rnd, rnd.randint(1, 6))},
    "preconditions_hold": _pair,
    "conflict_actions": _pair,
    "is_redundant": _pair,
    "is_harmful": _pair,
    "reduce_c": lambda rnd: {"c_i": _c_i(rnd), "beta": unit_open(rnd)},
    "d_circ": lambda rnd: {**_pair(rnd), "c_i": _c_i(rnd)},
    "update_d": lambda rnd: {
        "d_i": _c_i(rnd),
        "d_circ_i": rnd.choice([float("inf"), _c_i(rnd), rnd.uniform(0.0, 3.0)]),
        "delta_i": rnd.choice([1.0, 0.01, unit_open(rnd)]),
    },
    "flush_to_zero": lambda rnd: {
        "x": rnd.choice([coefficient(rnd), value(rnd), -coefficient(rnd)])
    },
    "subgoal_graph": _subgoal_graph,
    "parse_graph": lambda rnd: {"text": graph_text(rnd, _subgoal_graph(rnd)) or "none"},
    "control_step": _control_step,
    "splitmix64": _splitmix64,
    "softmax_draw": _softmax_draw,
    "epsilon_greedy_draw": _epsilon_greedy_draw,
    "dynamics": _dynamics,
    "greedy_rollout": _greedy_rollout,
    "trial": _trial,
    "goal_q_tilde": _goal_q_tilde,
    "informed_preconditions_hold": lambda rnd: {
        "q_i": (pair := _pair(rnd))["q_i"],
        "q_f_tilde_i": pair["q_tilde_i"],
    },
    "moved_preconditions_hold": _pair,
    "slipped_action": _slipped_action,
    "outcome_draw": _outcome_draw,
    "harm_share": _harm_share,
}
"""One input generator per function of the vectors."""


def random_cases(count: int, seed: int, functions: list[str] | None = None) -> list[Case]:
    """``count`` random cases of every function (or of ``functions``), deterministic in ``seed``.

    Args:
        count: inputs per function (>= 1).
        seed: the seed of the generator (any int).
        functions: the functions to draw for (default: all, in the order of the suites); with
            one of the extensions suite, also the cases of :data:`EXTENDED`.

    Returns:
        The cases, named ``FUNCTION.random_S_K`` (and ``FUNCTION.random_e1_S_K``).
    """
    cases: list[Case] = []
    names = functions or list(FUNCTIONS)
    for name in names:
        rnd = random.Random(f"{seed}/{name}")
        for k in range(count):
            cases.append(
                Case(
                    name,
                    f"random_{seed}_{k}",
                    GENERATORS[name](rnd),
                    f"random input {k} of {name} (--random {count} --seed {seed})",
                )
            )
    if any(FUNCTIONS[name].suite == "extensions" for name in names):
        for name, extend in EXTENDED.items():
            rnd = random.Random(f"{seed}/{name}/E-1")
            for k in range(count):
                cases.append(
                    Case(
                        name,
                        f"random_e1_{seed}_{k}",
                        extend(rnd, GENERATORS[name](rnd)),
                        f"random input {k} of {name} under E-1 (--random {count} --seed {seed})",
                        in_suite="extensions",
                    )
                )
    return cases


def record(case: Case) -> dict[str, Any]:
    """A case as the harness reads it, with the reference's answer computed now.

    Raises:
        SubgoalRLError: the generated input cannot be encoded (a bug of a generator).
    """
    encoded = codec.encode(case.input)
    response = answer(case.function, encoded)
    out: dict[str, Any] = {"manifest": case.manifest(SPEC_VERSION), "input": encoded}
    if "output" in response:
        out["output"] = response["output"]
    else:
        out["error"] = response["error"].split(":", 1)[0]
    return out


def random_records(
    count: int, seed: int, functions: list[str] | None = None
) -> list[dict[str, Any]]:
    """The records of :func:`random_cases` (see :func:`record`)."""
    return [record(case) for case in random_cases(count, seed, functions)]
