"""Every function and procedure of the test vectors, as a function of its decoded JSON input.

Each handler takes the decoded ``input`` object of a case (see :mod:`.codec`) and returns the
Python value of its ``output``; documented input errors propagate as the
:class:`~subgoal_rl.errors.SubgoalRLError` subclass whose name is the case's expected error.
The handlers only translate: every computation is the reference's own function.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, cast

import numpy as np

from subgoal_rl import equations as eq
from subgoal_rl import extensions as ext
from subgoal_rl import rng
from subgoal_rl.config import LearnConfig, default_delta
from subgoal_rl.conformance.codec import U64, Runs
from subgoal_rl.control import control_step
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import GOAL, SubgoalGraph
from subgoal_rl.learner import greedy_rollout, run_trial
from subgoal_rl.rng import SplitMix64, epsilon_greedy_draw, softmax_draw, to_uniform
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds import slip
from subgoal_rl.worlds.dynamics import DEFAULT_MAX_STATES, Dynamics, build_dynamics
from subgoal_rl.worlds.maps import parse_map

Input = Mapping[str, Any]
Handler = Callable[[Input], Any]


def _arr(value: Any) -> FloatArray:
    """Pass a decoded list on unchanged: the reference function validates it (check=True)."""
    return cast(FloatArray, value)


def _rows(inp: Input, key: str, width_of: str) -> FloatArray:
    """The (n, A) rows ``inp[key]``; an empty list means n = 0 rows of len(inp[width_of])."""
    rows = inp[key]
    if isinstance(rows, list) and not rows and isinstance(inp[width_of], list):
        return np.zeros((0, len(inp[width_of])))
    return _arr(rows)


def _graph(spec: Input) -> SubgoalGraph:
    """The graph of ``{"subgoals": [names], "edges": [[upstream, downstream], ...]}``."""
    return SubgoalGraph(spec["subgoals"], [tuple(edge) for edge in spec["edges"]])


def _world(lines: Sequence[str], max_states: int = DEFAULT_MAX_STATES) -> Dynamics:
    """The dynamics of a map given as the lines of its file."""
    return build_dynamics(parse_map("\n".join(lines), "map"), max_states)


def _graph_output(graph: SubgoalGraph) -> dict[str, Any]:
    """The ``subgoal_graph`` output: names, R_i, the update order, edges, default delta."""
    into_goal = {u for u, v in graph.digraph.edges if v == GOAL}
    return {
        "subgoals": list(graph.subgoals),
        "downstream": [sorted(graph.downstream(i)) for i in range(graph.n)],
        "update_order": list(graph.update_order()),
        "edges": [list(e) for e in graph.edges()],
        "to_goal": [i for i, name in enumerate(graph.subgoals) if name in into_goal],
        "default_delta": list(default_delta(graph)),
    }


def q_learning_update(inp: Input) -> float:
    """Eq. (3)/(4): ``{q_sa, reward, q_next (null: terminal), alpha, gamma}``."""
    q_next = inp["q_next"]
    return eq.q_learning_update(
        inp["q_sa"],
        inp["reward"],
        None if q_next is None else _arr(q_next),
        inp["alpha"],
        inp["gamma"],
    )


def composite_q(inp: Input) -> FloatArray:
    """Eq. (5): ``{q, q_sub, c, d}``."""
    return eq.composite_q(_arr(inp["q"]), _rows(inp, "q_sub", "q"), _arr(inp["c"]), _arr(inp["d"]))


def q_tilde(inp: Input) -> FloatArray:
    """Eq. (6): ``{q, q_sub, c, d, downstream}``."""
    return eq.q_tilde(
        _arr(inp["q"]), _rows(inp, "q_sub", "q"), _arr(inp["c"]), _arr(inp["d"]), inp["downstream"]
    )


def downstream_greedy_action(inp: Input) -> int:
    """Eq. (7): ``{q_tilde_i}``."""
    return eq.downstream_greedy_action(_arr(inp["q_tilde_i"]))


def subgoal_greedy_action(inp: Input) -> int:
    """Eq. (8): ``{q_i}``."""
    return eq.subgoal_greedy_action(_arr(inp["q_i"]))


def preconditions_hold(inp: Input) -> bool:
    """Eq. (9): ``{q_i, q_tilde_i}``."""
    return eq.preconditions_hold(_arr(inp["q_i"]), _arr(inp["q_tilde_i"]))


def conflict_actions(inp: Input) -> list[int]:
    """A_i(s) of Eq. (15): ``{q_i, q_tilde_i}``."""
    return list(eq.conflict_actions(_arr(inp["q_i"]), _arr(inp["q_tilde_i"])))


def is_redundant(inp: Input) -> bool:
    """Eq. (10) under (9): ``{q_i, q_tilde_i}``."""
    return eq.is_redundant(_arr(inp["q_i"]), _arr(inp["q_tilde_i"]))


def is_harmful(inp: Input) -> bool:
    """Eq. (12) under (9): ``{q_i, q_tilde_i}``."""
    return eq.is_harmful(_arr(inp["q_i"]), _arr(inp["q_tilde_i"]))


def reduce_c(inp: Input) -> float:
    """Eq. (11): ``{c_i, beta}``."""
    return eq.reduce_c(inp["c_i"], inp["beta"])


def d_circ(inp: Input) -> float:
    """Eq. (15): ``{q_i, q_tilde_i, c_i}``."""
    return eq.d_circ(_arr(inp["q_i"]), _arr(inp["q_tilde_i"]), inp["c_i"])


def update_d(inp: Input) -> float:
    """Eq. (16): ``{d_i, d_circ_i, delta_i}``."""
    return eq.update_d(inp["d_i"], inp["d_circ_i"], inp["delta_i"])


def flush_to_zero(inp: Input) -> float:
    """The flush of Eqs. (11)(16): ``{x}``."""
    return eq.flush_to_zero(inp["x"])


def subgoal_graph(inp: Input) -> dict[str, Any]:
    """R_i, the update order and the default delta of ``{subgoals, edges}`` (name pairs)."""
    return _graph_output(_graph(inp))


def parse_graph(inp: Input) -> dict[str, Any]:
    """The graph of a text such as ``"key1 -> key2 -> F; key3 -> F"``: ``{text}``."""
    return _graph_output(SubgoalGraph.parse(inp["text"]))


def control(inp: Input) -> dict[str, Any]:
    """One step of Fig. 3: ``{q_s, q_sub_s, c, d, graph, beta, delta, update_c, update_d}``.

    The cases of the extensions suite add ``judgement`` (``"paper"``, ``"goal"``,
    ``"informed"``, ``"moved"``) and ``q_f_s`` (the row Q_F(s, .), or null); without them the
    judgement is the paper's.
    """
    q_f_s = inp.get("q_f_s")
    result = control_step(
        _arr(inp["q_s"]),
        _rows(inp, "q_sub_s", "q_s"),
        _arr(inp["c"]),
        _arr(inp["d"]),
        _graph(inp["graph"]),
        inp["beta"],
        inp["delta"],
        update_c=inp["update_c"],
        update_d=inp["update_d"],
        judgement=inp.get("judgement", "paper"),
        q_f_s=None if q_f_s is None else _arr(q_f_s),
    )
    decisions = [
        {"subgoal": dec.subgoal, "verdict": dec.verdict.value, "d_circ": dec.d_circ}
        for dec in result.decisions
    ]
    return {"c": result.c, "d": result.d, "decisions": decisions}


PLAIN_INT_LIMIT = 2**53 - 1
"""The largest plain JSON integer of the encoding: a parser that reads JSON numbers as binary64
cannot tell 2^53 from 2^53 + 1, so 2^53 and above travel as the u64 tag (seeds) or not at all."""


def seed_value(value: Any) -> int:
    """A seed given as a plain JSON integer in 0 .. 2^53 - 1 or as ``{"u64": DECIMAL}``.

    Args:
        value: the decoded ``seed`` of a request.

    Returns:
        The seed as an int (0 .. 2^64 - 1).

    Raises:
        ParameterError: neither form, a negative integer, or a plain integer of 2^53 or more.
    """
    if isinstance(value, U64):
        return value.value
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= PLAIN_INT_LIMIT:
        raise ParameterError(
            'seed must be an integer in 0 .. 2^53 - 1 or {"u64": DECIMAL} (0 .. 2^64 - 1), '
            f"got {value!r}"
        )
    return value


def plain_count(name: str, value: Any) -> int:
    """A count given as a plain JSON integer in 0 .. 2^53 - 1 (not a float, not a tag).

    Raises:
        ParameterError: not a plain integer, negative, or 2^53 or more.
    """
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= PLAIN_INT_LIMIT:
        raise ParameterError(f"{name} must be an integer in 0 .. 2^53 - 1, got {value!r}")
    return value


def flag(inp: Input, name: str) -> bool:
    """An optional boolean input: absent is false; anything but true or false (null included)
    is refused.

    Raises:
        ParameterError: present and not a bool.
    """
    value = inp.get(name, False)
    if not isinstance(value, bool):
        raise ParameterError(f"{name} must be true or false, got {value!r}")
    return value


def splitmix64(inp: Input) -> dict[str, Any]:
    """``count`` outputs of splitmix64 from ``seed`` (u64 or int), their uniforms, the state."""
    seed, count = seed_value(inp["seed"]), inp["count"]
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise ParameterError(f"count must be an integer >= 0, got {count!r}")
    rng = SplitMix64(seed)
    outputs = [rng.next_u64() for _ in range(count)]
    return {
        "outputs": [U64(z) for z in outputs],
        "uniforms": [to_uniform(z) for z in outputs],
        "state": U64(rng.state),
    }


def softmax(inp: Input) -> int:
    """The softmax draw: ``{values, temperature, u}``."""
    return softmax_draw(inp["values"], inp["temperature"], inp["u"])


def epsilon_greedy(inp: Input) -> int:
    """The epsilon-greedy draw: ``{values, epsilon, u}``."""
    return epsilon_greedy_draw(inp["values"], inp["epsilon"], inp["u"])


def dynamics(inp: Input) -> dict[str, Any]:
    """The full transition tables of a map: ``{map (lines), max_states}``."""
    dyn = _world(inp["map"], inp["max_states"])
    return {
        "width": dyn.grid.width,
        "height": dyn.grid.height,
        "key_ids": list(dyn.grid.key_ids),
        "n_states": dyn.n_states,
        "start": dyn.start,
        "optimal_length": dyn.optimal_length,
        "next_state": dyn.next_state,
        "reward": dyn.reward,
        "terminal": dyn.terminal,
        "picked": dyn.picked,
    }


def rollout(inp: Input) -> int | None:
    """The greedy rollout of the protocol: ``{map, q, q_sub, c, d, max_steps}`` (tables)."""
    dyn = _world(inp["map"])
    q = np.asarray(inp["q"], dtype=np.float64)
    q_sub = np.asarray(inp["q_sub"], dtype=np.float64).reshape(-1, dyn.n_states, dyn.n_actions)
    c = np.asarray(inp["c"], dtype=np.float64)
    d = np.asarray(inp["d"], dtype=np.float64)
    return greedy_rollout(dyn, q, q_sub, c, d, inp["max_steps"])


def trial(inp: Input) -> dict[str, Any]:
    """A whole learning trial (see ``spec/vectors/README.md`` for the fields).

    The cases of the extensions suite may add ``extensions`` (E-1) and ``slip`` (E-2, the
    slip probability p); without them the trial is the paper's. With ``verdicts`` true the
    output has the verdict counts of E-3: one ``[R_i, H_i]`` per subgoal.
    """
    dyn = _world(inp["map"])
    graph = _graph({"subgoals": inp["subgoals"], "edges": inp["edges"]})
    config = LearnConfig(
        episodes=inp["episodes"],
        seed=seed_value(inp["seed"]),
        alpha=inp["alpha"],
        gamma=inp["gamma"],
        temperature=inp["temperature"],
        beta=inp["beta"],
        delta=inp["delta"],
        max_steps=inp["max_steps"],
        control=inp["control"],
        selector=inp["selector"],
        epsilon=inp["epsilon"],
        max_episodes=inp["max_episodes"],
        extensions=inp.get("extensions", ()),
        slip=inp.get("slip", 0.0),
    )
    tables, verdicts = flag(inp, "tables"), flag(inp, "verdicts")
    result = run_trial(dyn, graph, config)
    out: dict[str, Any] = {
        "first_arrival": result.first_arrival,
        "first_optimal": result.first_optimal,
        "optimal_length": result.optimal_length,
        "greedy_lengths": Runs(tuple(result.greedy_lengths)),
        "c": Runs(tuple(result.c.tolist())),
        "d": Runs(tuple(result.d.tolist())),
        "steps": result.steps,
    }
    if tables:
        out["q"] = result.q
        out["q_sub"] = result.q_sub
        if result.q_f is not None:
            out["q_f"] = result.q_f
    if verdicts:
        out["verdicts"] = result.verdicts.tolist()
    return out


def goal_q_tilde(inp: Input) -> FloatArray:
    """Eq. (E-1.2): ``{q_f_s, q_sub_s, c, d, downstream}``."""
    return ext.goal_q_tilde(
        _arr(inp["q_f_s"]),
        _rows(inp, "q_sub_s", "q_f_s"),
        _arr(inp["c"]),
        _arr(inp["d"]),
        inp["downstream"],
    )


def informed_preconditions_hold(inp: Input) -> bool:
    """Eq. (E-1.3): ``{q_i, q_f_tilde_i}``."""
    return ext.informed_preconditions_hold(_arr(inp["q_i"]), _arr(inp["q_f_tilde_i"]))


def moved_preconditions_hold(inp: Input) -> bool:
    """Eq. (E-1.4): ``{q_i, q_tilde_i}``."""
    return ext.moved_preconditions_hold(_arr(inp["q_i"]), _arr(inp["q_tilde_i"]))


def slipped_action(inp: Input) -> int:
    """Eq. (E-2.1): ``{action, p, u}``, the action executed under slip probability p."""
    return slip.slipped_action(inp["action"], inp["p"], inp["u"])


def outcome_draw(inp: Input) -> int:
    """Eq. (E-2.3): ``{probabilities, u}``, the outcome drawn."""
    return rng.outcome_draw(inp["probabilities"], inp["u"])


def harm_share(inp: Input) -> float | None:
    """Eq. (E-3.1): ``{redundant, harmful}``, the share of harmful verdicts (null: none)."""
    return ext.harm_share(
        plain_count("redundant", inp["redundant"]), plain_count("harmful", inp["harmful"])
    )


HANDLERS: dict[str, Handler] = {
    "q_learning_update": q_learning_update,
    "composite_q": composite_q,
    "q_tilde": q_tilde,
    "downstream_greedy_action": downstream_greedy_action,
    "subgoal_greedy_action": subgoal_greedy_action,
    "preconditions_hold": preconditions_hold,
    "conflict_actions": conflict_actions,
    "is_redundant": is_redundant,
    "is_harmful": is_harmful,
    "reduce_c": reduce_c,
    "d_circ": d_circ,
    "update_d": update_d,
    "flush_to_zero": flush_to_zero,
    "subgoal_graph": subgoal_graph,
    "parse_graph": parse_graph,
    "control_step": control,
    "splitmix64": splitmix64,
    "softmax_draw": softmax,
    "epsilon_greedy_draw": epsilon_greedy,
    "dynamics": dynamics,
    "greedy_rollout": rollout,
    "trial": trial,
    "goal_q_tilde": goal_q_tilde,
    "informed_preconditions_hold": informed_preconditions_hold,
    "moved_preconditions_hold": moved_preconditions_hold,
    "slipped_action": slipped_action,
    "outcome_draw": outcome_draw,
    "harm_share": harm_share,
}
"""The function name of a request -> its handler."""
