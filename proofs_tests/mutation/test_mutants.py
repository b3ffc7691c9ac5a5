"""Tests that kill the mutants the rest of the suite let survive (``docs/mutation.md``).

Each test names the mutant(s) it was written for in a comment (module:line of the mutation
run recorded in ``proofs_tests/mutation/results.json``); the docstring says what is checked.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any, ClassVar

import numpy as np
import pytest

from subgoal_rl import equations as eq
from subgoal_rl import loop, rng
from subgoal_rl.config import LearnConfig
from subgoal_rl.control import Decision, Verdict, control_step
from subgoal_rl.errors import ArrayError, GraphError, MapError, ParameterError
from subgoal_rl.graph import MAX_SUBGOALS, SubgoalGraph, _shown
from subgoal_rl.learner import greedy_path, greedy_rollout, run_trial, subgoal_walks
from subgoal_rl.rng import softmax_draw
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds import Dynamics, build_dynamics, load_world, parse_map

from ..conftest import REPO

# --------------------------------------------------------------------------- equations


def test_check_false_skips_every_check_down_to_the_helpers() -> None:
    """equations: check=False validates nothing, not even in the helpers it calls (9)(10)(12)(15).

    Q_i(s, .) = [1, +inf] is refused by every checking call; with check=False the verdicts
    and d° are computed as written (the +inf difference takes the halving path of d°).
    """
    # equations.py:273/274 (is_redundant), 297/298 (is_harmful), 352 (d_circ): check=False
    # passed on to preconditions_hold / conflict_actions.
    q_i, qt = np.array([1.0, math.inf]), np.array([1.0, 0.0])
    assert eq.preconditions_hold(q_i, qt, check=False) is True
    assert eq.conflict_actions(q_i, qt, check=False) == (1,)
    assert eq.is_redundant(q_i, qt, check=False) is False
    assert eq.is_harmful(q_i, qt, check=False) is True
    assert eq.d_circ(q_i, qt, 1.0, check=False) == 0.0


def test_flush_to_zero_takes_every_real_number_type() -> None:
    """equations: flush_to_zero takes an int and numpy scalars as it takes a float (N-4); only
    what is not one real number (None, a string, a container, an array, a bool) is refused."""
    # equations.py:43 (flush_to_zero): `type(x) is not float and (...)` -> `or`.
    assert eq.flush_to_zero(1) == 1
    assert eq.flush_to_zero(np.int64(0)) == 0
    assert eq.flush_to_zero(np.float64(0.5)) == 0.5
    assert eq.flush_to_zero(np.float64(1e-310)) == 0.0
    with pytest.raises(ParameterError, match=r"got bool$"):
        eq.flush_to_zero(True)  # type: ignore[arg-type]


# --------------------------------------------------------------------------- control


def test_verdict_values_are_the_strings_of_the_conformance_vectors() -> None:
    """control: Verdict.value is the wire format of the control.json vectors, every one used."""
    # control.py:21-23: "preconditions_failed" / "redundant" / "harmful" -> "XX".
    vectors = REPO / "subgoal_rl" / "conformance" / "vectors"
    cases = json.loads((vectors / "control.json").read_text(encoding="utf-8"))
    used = {
        dec["verdict"]
        for case in cases["cases"]
        for dec in case.get("output", {}).get("decisions", [])
    }
    assert [v.value for v in Verdict] == ["preconditions_failed", "redundant", "harmful"]
    assert used == {v.value for v in Verdict}
    assert {Verdict(v) for v in used} == set(Verdict)


def test_control_results_are_frozen_and_hashable() -> None:
    """control: Decision and ControlResult are immutable values (frozen dataclasses)."""
    # control.py:26 / :35: @dataclass(frozen=True) -> frozen=False.
    graph = SubgoalGraph.parse("key1 -> F")
    result = control_step(
        np.array([1.0, 0.0]), np.array([[0.5, 0.1]]), np.ones(1), np.ones(1), graph, 0.5, [1.0]
    )
    decision = result.decisions[0]
    assert decision == Decision(0, Verdict.REDUNDANT)
    assert hash(decision) == hash(Decision(0, Verdict.REDUNDANT))
    with pytest.raises(dataclasses.FrozenInstanceError):
        decision.verdict = Verdict.HARMFUL  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.c = np.zeros(1)  # type: ignore[misc]
    assert decision.verdict is Verdict.REDUNDANT and result.c.tolist() == [0.5]


def test_control_step_check_false_validates_nothing() -> None:
    """control: check=False skips validation in every equation it calls (Fig. 3).

    Redundant: Q(s, .) = [+inf, 0] and beta = 2 are refused by the checking calls; unchecked,
    key1's Q~ = Q peaks at action 0 where Q_1 peaks, so c := 2 c (Eq. (11) as written).
    Harmful: Q_1 = [0, 1] prefers action 1, d° = +inf (halving path), delta = 2 is never
    checked and d stays (Eq. (16): d <= d°).
    """
    # control.py:95/96/98/100/103/105: check=False -> check=True in q_tilde,
    # preconditions_hold, conflict_actions, reduce_c, d_circ and update_d.
    graph = SubgoalGraph.parse("key1 -> F")
    q = np.array([math.inf, 0.0])
    redundant, harmful = np.array([[0.5, 0.1]]), np.array([[0.0, 1.0]])
    with pytest.raises(ArrayError):
        control_step(q, redundant, np.ones(1), np.ones(1), graph, 0.5, [1.0])
    result = control_step(q, redundant, np.ones(1), np.ones(1), graph, 2.0, [2.0], check=False)
    assert result.decisions == (Decision(0, Verdict.REDUNDANT),)
    assert result.c.tolist() == [2.0] and result.d.tolist() == [1.0]
    result = control_step(q, harmful, np.ones(1), [3.0], graph, 2.0, [2.0], check=False)
    assert result.decisions == (Decision(0, Verdict.HARMFUL, math.inf),)
    assert result.c.tolist() == [1.0] and result.d.tolist() == [3.0]


# --------------------------------------------------------------------------- graph


def test_graph_nodes_are_in_index_order_whatever_the_edge_order() -> None:
    """graph: F then the subgoals in index order are the DiGraph's nodes; cycles read so."""
    # graph.py:55: g.add_nodes_from(self._names) -> pass (nodes would follow the edges).
    g = SubgoalGraph.from_indices(["a", "b"], [[1, 0]])
    assert list(g.digraph.nodes) == ["F", "a", "b"]
    with pytest.raises(GraphError, match=r"cycle: a -> b -> a\Z"):
        SubgoalGraph.from_indices(["a", "b"], [[1, 0], [0, 1]])


def test_blank_chains_are_skipped_not_ending_the_text() -> None:
    """graph: blank chains (";;", blank lines, a trailing ";") are skipped, later chains read."""
    # graph.py:86/87: `if not chain.strip(): continue` deleted, or continue -> break.
    g = SubgoalGraph.parse("key1 -> F;;\n\n key2 -> F;\n")
    assert g == SubgoalGraph.parse("key1 -> F; key2 -> F")
    assert g.subgoals == ("key1", "key2")


def test_digraph_is_a_copy_and_edges_are_the_sorted_subgoal_pairs() -> None:
    """graph: digraph is a fresh copy with F; edges() lists the subgoal pairs, sorted, no F."""
    # graph.py:149 (digraph -> None / pass), 172/173 (edges() -> None, v != GOAL -> ==).
    g = SubgoalGraph.parse("key3 -> key2 -> F; key1 -> key2")
    assert g.subgoals == ("key3", "key2", "key1")
    assert g.edges() == ((0, 1), (2, 1))
    dg = g.digraph
    assert set(dg.edges) == {("key3", "key2"), ("key2", "F"), ("key1", "key2")}
    dg.remove_node("F")
    assert "F" in g.digraph.nodes and g.edges() == ((0, 1), (2, 1))
    assert SubgoalGraph.parse("key1 -> F").edges() == ()


def test_to_text_is_canonical() -> None:
    """graph: to_text's exact output (printed by the CLI): joins by lowest key, then the rest."""
    # graph.py:231/232 (`if not joins: break` deleted, break -> continue), 233 (min -> max).
    assert SubgoalGraph(["a", "b", "c"], [("a", "c"), ("c", "F"), ("b", "F")]).to_text() == (
        "a -> c -> F; b -> F"
    )
    assert SubgoalGraph.parse("a -> F; b -> a; b -> F").to_text() == "a -> F; b -> a; b -> F"
    assert SubgoalGraph.parse("a -> b -> F").to_text() == "a -> b -> F"


def test_graph_equality_and_hash() -> None:
    """graph: == compares names and edges (NotImplemented for a non-graph); equal hash equal."""
    # graph.py:241/242 (the isinstance guard deleted, NotImplemented -> None), 243 (and -> or),
    # 246 (__hash__ -> None).
    g = SubgoalGraph.parse("a -> F; b -> F")
    assert g.__eq__("a -> F; b -> F") is NotImplemented
    assert (g == "a -> F; b -> F") is False and (g != 5) is True
    assert g != SubgoalGraph.parse("a -> b -> F")  # same names, other edges
    assert g != SubgoalGraph.parse("b -> F; a -> F")  # same edges, other indices
    same = SubgoalGraph.from_edges([("a", "F"), ("b", "F")])
    assert g == same and hash(g) == hash(same) and len({g, same}) == 1


def test_graph_repr_evaluates_back() -> None:
    """graph: repr is the parse call that rebuilds an equal graph."""
    # graph.py:249: __repr__ -> None / pass.
    g = SubgoalGraph.parse("key1 -> key2 -> F")
    assert repr(g) == "SubgoalGraph.parse('key1 -> key2 -> F')"
    assert eval(repr(g), {"SubgoalGraph": SubgoalGraph}) == g


def test_invalid_names_are_refused_by_every_constructor() -> None:
    """graph: names are checked by from_edges, from_indices and the constructor, not only parse."""
    # graph.py:260: _check_names' `_check_name(name)` -> pass.
    for build in (
        lambda: SubgoalGraph.from_edges([("bad name", "F")]),
        lambda: SubgoalGraph.from_indices(["1key"], []),
        lambda: SubgoalGraph(["key-1"], [("key-1", "F")]),
    ):
        with pytest.raises(GraphError, match="invalid subgoal name"):
            build()


# --------------------------------------------------------------------------- rng


def test_softmax_falls_back_to_the_last_action_only_when_no_running_sum_exceeds_u_tot() -> None:
    """rng: the fallback "a_t = A - 1 if there is none" of spec/randomness.md.

    For U in [0, 1) some running sum always exceeds U * tot (U * tot < tot in binary64, and
    the last running sum is tot itself), so the action of weight 0 at the end is never drawn;
    the fallback is reached only when the comparison fails, as at U = 1.0 or with NaN weights.
    """
    # rng.py:77: `return len(weights) - 1` -> None / pass / len + 1 / len - 2.
    values = [0.0, 0.0, -1e6]  # the last action has weight exp(-1e7) = 0.0
    assert softmax_draw(values, 0.1, 1.0 - 2.0**-53) == 1
    assert softmax_draw(values, 0.1, 1.0, check=False) == 2
    assert softmax_draw([math.nan, 0.0, 0.0], 0.1, 0.5, check=False) == 2


# --------------------------------------------------------------------------- dynamics


def test_dynamics_is_frozen_with_four_actions() -> None:
    """dynamics: Dynamics is an immutable value; every table has shape (n_states, 4)."""
    # dynamics.py:31 (frozen=True -> False), 61 (n_actions -> None / pass / shape[2]),
    # 105-107 (reward / terminal / picked tables of 5 columns).
    dyn = build_dynamics(parse_map("S.G\n"))
    assert dyn.n_actions == 4 and isinstance(dyn.n_actions, int)
    assert dyn.n_states == 3
    for table in (dyn.next_state, dyn.reward, dyn.terminal, dyn.picked):
        assert table.shape == (3, 4)
    with pytest.raises(dataclasses.FrozenInstanceError):
        dyn.start = 1  # type: ignore[misc]


def test_max_states_one_is_a_valid_bound() -> None:
    """dynamics: max_states = 1 is an accepted bound (>= 1) that a 3-state map exceeds."""
    # dynamics.py:92: `max_states < 1` -> `max_states <= 1`.
    grid = parse_map("S.G\n")
    with pytest.raises(MapError, match="more than max_states=1"):
        build_dynamics(grid, 1)
    assert build_dynamics(grid, 3).n_states == 3
    with pytest.raises(ParameterError):
        build_dynamics(grid, 0)


def test_a_step_cost_comes_off_every_reward() -> None:
    """dynamics: a map's ``!cost C`` makes every reward of the tables r - C, in binary64, and
    changes no other table (``spec/worlds.md``, step cost)."""
    # dynamics.py:270: `rew -= np.float64(grid.step_cost)` -> pass.
    plain = build_dynamics(parse_map("#S.1.G#\n"))
    costly = build_dynamics(parse_map("!cost 0.25\n#S.1.G#\n"))
    assert costly.reward.tobytes() == (plain.reward - 0.25).tobytes()
    assert costly.next_state.tobytes() == plain.next_state.tobytes()
    assert costly.terminal.tobytes() == plain.terminal.tobytes()
    assert set(costly.reward.ravel()) == {-1.0 - 0.25, 0.0 - 0.25, 1.0 - 0.25}  # wall, step, goal


# --------------------------------------------------------------------------- learner


def _corridor_q(dyn: Dynamics, moves: dict[int, int]) -> FloatArray:
    """A Q table whose greedy action at cell x of the corridor is moves[x] (else north)."""
    q = np.zeros((dyn.n_states, dyn.n_actions))
    for x, a in moves.items():
        q[dyn.state_index(x, 0), a] = 1.0
    return q


def test_greedy_path_stops_at_the_first_repeated_state() -> None:
    """learner: the greedy path (I-12) fails at the first state visited twice, start or not."""
    # loop.greedy_walk: the `step.state in seen` check and `seen.add(state)`.
    dyn = build_dynamics(parse_map("S..G\n"))
    s0, s1, s2 = (dyn.state_index(x, 0) for x in range(3))
    none = np.zeros((0, dyn.n_states, 4))
    empty = np.zeros(0)
    # All zeros: north into the wall, back at the start at once.
    q = np.zeros((dyn.n_states, 4))
    assert greedy_path(dyn, q, none, empty, empty, 50) == ([s0], False)
    # east, east, then west: x = 1 is visited twice.
    q = _corridor_q(dyn, {0: 1, 1: 1, 2: 3})
    assert greedy_path(dyn, q, none, empty, empty, 50) == ([s0, s1, s2], False)
    assert greedy_rollout(dyn, q, none, empty, empty, 50) is None
    # east all the way: the goal in 3 steps; fewer steps allowed fail.
    q = _corridor_q(dyn, {0: 1, 1: 1, 2: 1})
    assert greedy_path(dyn, q, none, empty, empty, 50) == ([s0, s1, s2], True)
    assert greedy_rollout(dyn, q, none, empty, empty, 3) == 3
    assert greedy_path(dyn, q, none, empty, empty, 2) == ([s0, s1, s2], False)
    assert greedy_rollout(dyn, q, none, empty, empty, 2) is None


def test_learn_config_defaults_are_the_papers_and_frozen() -> None:
    """learner: LearnConfig() holds the paper's parameters (Section 3.1) and is immutable."""
    # config.LearnConfig: frozen=True -> False, and the default values.
    cfg = LearnConfig()
    assert (cfg.episodes, cfg.seed, cfg.max_steps, cfg.max_episodes) == (1000, 0, 200, None)
    assert (cfg.alpha, cfg.gamma, cfg.temperature, cfg.beta) == (0.05, 0.9, 0.1, 0.99)
    assert (cfg.control, cfg.selector, cfg.epsilon, cfg.delta) == ("on", "softmax", 0.1, None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.seed = 1  # type: ignore[misc]


def test_invalid_max_episodes_is_named_in_the_error() -> None:
    """learner: a max_episodes below 1 is a ParameterError that names max_episodes."""
    # config.LearnConfig.checked: validate.positive_int("max_episodes", ...) -> "XX".
    graph = SubgoalGraph.parse("none")
    with pytest.raises(ParameterError, match=r"^max_episodes must be an integer >= 1, got 0$"):
        LearnConfig(max_episodes=0).checked(graph)


def test_trial_result_repr_leaves_out_the_tables() -> None:
    """learner: repr(TrialResult) shows the protocol fields, not the Q and Q_i tables."""
    # learner.TrialResult: field(repr=False) -> repr=True for q and q_sub.
    dyn = build_dynamics(parse_map("S.G\n"))
    result = run_trial(dyn, SubgoalGraph.parse("none"), LearnConfig(episodes=1, seed=0))
    text = repr(result)
    assert text.startswith("TrialResult(first_arrival=") and "steps=" in text
    assert "q=" not in text and "q_sub=" not in text
    # ... and q_f, the goal table of E-1, once there is one.
    e1 = run_trial(dyn, SubgoalGraph.parse("none"), LearnConfig(episodes=1, extensions=("E-1",)))
    assert e1.q_f is not None and "q_f=" not in repr(e1)


def test_greedy_path_takes_the_tables_as_they_are() -> None:
    """learner: greedy_path does not validate: a -inf entry simply loses every argmax (Eq. (5))."""
    # loop.greedy_walk: eq.composite_q(..., check=False) -> check=True (refuses -inf).
    dyn = build_dynamics(parse_map("S.G\n"))
    q = np.zeros((dyn.n_states, 4))
    q[:, 0] = -math.inf  # north masked: the lowest remaining argmax is east
    path, reached = greedy_path(dyn, q, np.zeros((0, dyn.n_states, 4)), np.zeros(0), np.zeros(0), 9)
    assert (path, reached) == ([dyn.state_index(0, 0), dyn.state_index(1, 0)], True)


def test_progress_is_called_after_every_episode() -> None:
    """learner: run_trial's progress callback gets each 1-based episode number, in order."""
    # loop.run_episodes: `if progress is not None: progress(episode)` deleted.
    dyn = build_dynamics(parse_map("S.G\n"))
    seen: list[int] = []
    graph = SubgoalGraph.parse("none")
    result = run_trial(dyn, graph, LearnConfig(episodes=3), progress=seen.append)
    assert seen == [1, 2, 3] == list(range(1, result.episodes + 1))


def test_d_circ_keeps_the_first_of_two_tied_zero_ratios() -> None:
    """Eq. (15), I-4: the minimum is taken with a strict <, so a later ratio -0.0 does not
    replace an earlier +0.0 (it can arise: -0.0 - +0.0 = -0.0, P-26); d° is +0.0."""
    q_i = np.array([0.0, 1.0, 1.0])
    q_tilde_i = np.array([-0.0, -0.0, 0.0])
    d_circ = eq.d_circ(q_i, q_tilde_i, 1.0)
    assert d_circ == 0.0
    assert math.copysign(1.0, d_circ) == 1.0


# ------------------------------------------------------------- graph, rng and dynamics again


def test_a_graph_may_have_exactly_max_subgoals() -> None:
    """graph: MAX_SUBGOALS subgoals are accepted, one more is refused (the bound is inclusive)."""
    names = [f"s{i}" for i in range(MAX_SUBGOALS + 1)]
    at_max = SubgoalGraph(names[:-1], [(s, "F") for s in names[:-1]])
    assert at_max.n == MAX_SUBGOALS
    with pytest.raises(GraphError, match=r"^the subgoal graph has 1001 subgoals, more than"):
        SubgoalGraph(names, [(s, "F") for s in names])


def test_graph_constructors_refuse_malformed_names_and_edges() -> None:
    """graph: a string of names (from_indices too) and an edge of three are GraphErrors."""
    with pytest.raises(GraphError, match=r"^the subgoal names must be a sequence of strings"):
        SubgoalGraph.from_indices("ab", [])
    with pytest.raises(GraphError, match=r"^an edge must be a pair \(upstream, downstream\)"):
        SubgoalGraph(["a"], [("a", "F", "x")])


def test_graph_messages_cut_long_values_at_sixty_characters() -> None:
    """graph: an offending value's repr is quoted whole up to 60 characters, else cut to 57 + ..."""
    whole, cut = "x" * 58, "x" * 59
    assert _shown(whole) == repr(whole)
    assert _shown(cut) == repr(cut)[:57] + "..."
    assert len(_shown(cut)) == 60


def test_splitmix64_takes_every_64_bit_state() -> None:
    """rng: the largest state, 2^64 - 1, is a valid splitmix64 state; 2^64 is not."""
    assert rng.splitmix64_next(rng.MASK64)[0] == rng.splitmix64_next(
        rng.MASK64, check=False
    )[0]
    with pytest.raises(ParameterError):
        rng.splitmix64_next(rng.MASK64 + 1)


def test_draw_errors_name_the_argument_they_blame() -> None:
    """rng (N-7): each refused draw argument is named at the start of its message."""
    with pytest.raises(ParameterError, match=r"^u must lie in \[0\.0, 1\.0\)"):
        softmax_draw([0.0], 0.1, 1.0)
    with pytest.raises(ArrayError, match=r"^values must hold at least one action"):
        softmax_draw([], 0.1, 0.5)
    with pytest.raises(ParameterError, match=r"^epsilon must lie in \[0\.0, 1\.0\]"):
        rng.epsilon_greedy_draw([0.0], 1.5, 0.5)


def test_an_unreachable_goal_is_a_map_error() -> None:
    """dynamics: the breadth-first search ends, with MapError, when the goal cannot be reached."""
    with pytest.raises(MapError, match=r"the goal is unreachable from the start"):
        build_dynamics(parse_map("S#G\n"))
    with pytest.raises(MapError, match=r"the goal is unreachable from the start"):
        build_dynamics(parse_map("S..\n###\n..G\n"))


def test_the_reference_walks_are_the_adapters() -> None:
    """learner: after a trial, subgoal_walks gives per subgoal the walk the adapter takes
    through it on the Gymnasium environment, with the same final tables, c and d."""
    # learner.py:176 (subgoal_walks): `world = GridWorld(...)` -> pass.
    pytest.importorskip("gymnasium")
    from subgoal_rl.gym import GridWorldEnv
    from subgoal_rl.gym.adapter import learn
    from subgoal_rl.gym.envs import key_detectors

    dyn, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> key2 -> F")
    cfg = LearnConfig(episodes=200, seed=7)
    ref = run_trial(dyn, graph, cfg)
    got = learn(GridWorldEnv(dyn), graph, key_detectors(graph, dyn), cfg)
    walks = subgoal_walks(dyn, graph, ref.q, ref.q_sub, ref.c[-1], ref.d[-1], cfg.max_steps)
    assert walks == got.walks
    assert len(walks) == 2 and any(w is not None for w in walks)


# --------------------------------------------------------------------------- loop


class _Fork:
    """A world of four states: from 0, action 0 reaches subgoal 0 in one step (state 1) and
    action 1 goes round by state 2 to state 3, which achieves it too; states 1 and 3 end the
    episode on any action."""

    moves: ClassVar[dict[tuple[int, int], tuple[int, int]]] = {
        (0, 0): (1, 1), (0, 1): (2, 0), (2, 0): (3, 1), (2, 1): (3, 1)
    }
    state = 0

    def reset(self) -> int:
        self.state = 0
        return 0

    def step(self, action: int) -> loop.Transition[int]:
        if self.state in (1, 3):
            return loop.Transition(9, 1.0, 1.0, True, False, 0)
        self.state, hits = self.moves[(self.state, action)]
        return loop.Transition(self.state, 0.0, 0.0, False, False, hits)


class _ForkTables:
    """Q prefers action 0 everywhere; Q_0 prefers action 1 at the start, so that a walk led by
    Q_0 goes round by state 2."""

    def peek(self, state: int) -> tuple[FloatArray, FloatArray]:
        q_sub = [[0.0, 1.0]] if state == 0 else [[1.0, 0.0]]
        return np.array([1.0, 0.0]), np.array(q_sub)


def test_the_subgoal_walk_is_the_greedy_walk_when_that_achieves_the_subgoal() -> None:
    """loop: a greedy walk on Q_A that achieves I_i is the walk through I_i (2 steps here),
    not the longer walk led by Q_i (3 steps), which is taken only when the greedy one fails."""
    # loop.py:268 (subgoal_walk): the first walk's `lead=False` -> `lead=True`.
    c, d = np.zeros(1), np.zeros(1)
    tables: Any = _ForkTables()
    assert loop.subgoal_walk(_Fork(), tables, c, d, 0, 10) == 2
    assert loop._walk(_Fork(), tables, c, d, 0, 10, lead=True) == 3
