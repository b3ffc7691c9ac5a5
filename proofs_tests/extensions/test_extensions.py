"""Extensions E-1 and E-2 (``spec/extensions.md``): the judgement against Q_F, and the slip.

Checks, each named by the equation or claim:
- (E-1.1)-(E-1.2) and the E-1 judgement: a control step under E-1 is the paper's control step
  with Q_F(s, .) in the place of Q(s, .), and it does not read Q(s, .) at all (so it is the
  same under any reward scale);
- on the paper's worlds (rewards +1 at the goal, -1 for a bump, 0 otherwise) Q <= Q_F and
  Q_F >= 0 after every trial (P-58), so (9) holding implies E-1's precondition holding (P-59);
- the compiled engine and the Gymnasium adapter are bit-identical to the reference under E-1;
- with the extension off nothing changes: no ``extensions`` key in any JSON, and the paper's
  results (the golden files and vectors are checked by their own tests);
- the configuration and engine rules of the extensions;
- on Taxi-v4 as registered (-1 a step) the control acts under E-1 and not without it;
- E-2, the slip: both engines alike under it, p = 0 is the paper, bad p refused.
"""

from __future__ import annotations

import re
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import equations as eq
from subgoal_rl import extensions as ext
from subgoal_rl import fast, records
from subgoal_rl.config import EXTENSIONS, Judgement, LearnConfig
from subgoal_rl.control import ControlResult, Verdict, control_step
from subgoal_rl.engine import resolve
from subgoal_rl.engine import run as engine_run
from subgoal_rl.errors import ArrayError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import run_trial
from subgoal_rl.trials.jobs import Job
from subgoal_rl.worlds import load_world

from ..conftest import REPO, budget
from ..engines.test_fast import assert_identical, bits
from ..strategies import (
    ControlCase,
    TrialCase,
    action_vectors,
    control_cases,
    positive_values,
    trial_cases,
)


def _step(
    case: ControlCase, judgement: Judgement, q_s: np.ndarray, q_f_s: np.ndarray | None
) -> ControlResult:
    _, q_sub, c, d, graph, beta, delta = case
    return control_step(q_s, q_sub, c, d, graph, beta, delta, judgement=judgement, q_f_s=q_f_s)


def _same(a: ControlResult, b: ControlResult) -> bool:
    return bits(a.c) == bits(b.c) and bits(a.d) == bits(b.d) and a.decisions == b.decisions


GoalCase = tuple[ControlCase, np.ndarray, np.ndarray]


@st.composite
def goal_cases(draw: st.DrawFn, graphs: st.SearchStrategy[SubgoalGraph] | None = None) -> GoalCase:
    """A control case, a Q_F row and a second, unrelated Q row of the same length."""
    case = draw(control_cases(graphs))
    a = case[0].shape[0]
    return case, draw(action_vectors(a)), draw(action_vectors(a))


@given(goal_cases())
def test_e1_is_the_paper_control_with_q_f_in_place_of_q(data: GoalCase) -> None:
    """Eq. (E-1.2): control_step(judgement="goal", q_s, q_f_s) == control_step(q_f_s as Q)."""
    case, q_f, _ = data
    assert _same(_step(case, "goal", case[0], q_f), _step(case, "paper", q_f, None))


@given(goal_cases())
def test_e1_does_not_read_q(data: GoalCase) -> None:
    """Eq. (E-1.2): the judgement of E-1 is the same for any Q(s, .), so any reward scale."""
    case, q_f, other_q = data
    assert _same(_step(case, "goal", case[0], q_f), _step(case, "goal", other_q, q_f))


@given(goal_cases(st.just(SubgoalGraph.parse("key1 -> F"))))
def test_informed_candidate_moves_only_the_precondition(data: GoalCase) -> None:
    """Eq. (E-1.3), one subgoal: judged iff (9) holds on Q~^F_0 = Q_F; then the verdict and d°
    are those of the paper's rows Q~_0 = Q."""
    case, q_f, _ = data
    q_s, q_sub = case[0], case[1]
    informed = _step(case, "informed", q_s, q_f)
    (decision,) = informed.decisions
    judged = decision.verdict is not Verdict.PRECONDITIONS_FAILED
    assert judged == ext.informed_preconditions_hold(q_sub[0], q_f)
    if judged:
        empty = not eq.conflict_actions(q_sub[0], q_s)
        assert decision.verdict is (Verdict.REDUNDANT if empty else Verdict.HARMFUL)
        if not empty:
            assert decision.d_circ == eq.d_circ(q_sub[0], q_s, float(case[2][0]))


@given(st.integers(1, 6).flatmap(lambda a: st.tuples(action_vectors(a), action_vectors(a))))
def test_moved_candidate_is_a_nonzero_row(pair: tuple[np.ndarray, np.ndarray]) -> None:
    """Eq. (E-1.4): exists a: Q_i > 0, and Q~_i has an entry other than 0 (its initial value)."""
    q_i, qt = pair
    assert ext.moved_preconditions_hold(q_i, qt) == (q_i.max() > 0 and bool((qt != 0).any()))


def test_goal_reward_is_one_exactly_on_reaching_f() -> None:
    """Eq. (E-1.1): r_F is 1.0 on the transition that reaches F, else 0.0."""
    assert ext.goal_reward(True) == 1.0 and ext.goal_reward(False) == 0.0


@budget(0.3)
@given(trial_cases(max_episodes=8, max_steps=40))
def test_q_at_most_q_f_on_the_paper_worlds(case: TrialCase) -> None:
    # P-E1-3: with r <= r_F on every transition (+1 entering the goal, -1 a bump, 0 otherwise),
    # Q <= Q_F and Q_F >= 0 elementwise, so (9) on Q~_i implies (9) on Q~^F_i.
    cfg = replace(case.config, extensions=("E-1",))
    result = run_trial(case.dynamics, case.graph, cfg)
    assert result.q_f is not None
    assert (result.q_f >= 0.0).all()
    assert (result.q <= result.q_f).all()


@budget(0.3)
@given(trial_cases(max_episodes=8, max_steps=40))
def test_q_equals_q_f_off_the_bumps_on_the_paper_worlds(case: TrialCase) -> None:
    # On every map of worlds.md Q and Q_F differ only in the entries of bumps (-1, stay):
    # a move that is not a bump has r = r_F, and the max of a row is never a bump's entry.
    cfg = replace(case.config, extensions=("E-1",))
    result = run_trial(case.dynamics, case.graph, cfg)
    assert result.q_f is not None
    moves = case.dynamics.reward >= 0.0
    assert bits(result.q[moves]) == bits(result.q_f[moves])


@st.composite
def rows_below_goal(draw: st.DrawFn) -> tuple[ControlCase, np.ndarray]:
    """A control case and a Q_F row >= its Q row elementwise (Q plus a non-negative term)."""
    case = draw(control_cases())
    a = case[0].shape[0]
    extra = draw(action_vectors(a, positive_values | st.just(0.0)))
    return case, case[0] + extra


@given(rows_below_goal())
def test_paper_precondition_implies_e1s_below_q_f(data: tuple[ControlCase, np.ndarray]) -> None:
    # P-59: Q <= Q_F elementwise gives Q~_i <= Q~^F_i, so (9) on Q~_i implies (9) on Q~^F_i.
    (q_s, q_sub, c, d, graph, _, _), q_f = data
    assert (q_f >= q_s).all()
    for i in range(graph.n):
        down = graph.downstream(i)
        qt = eq.q_tilde(q_s, q_sub, c, d, down)
        qf = ext.goal_q_tilde(q_f, q_sub, c, d, down)
        assert (qt <= qf).all()
        if eq.preconditions_hold(q_sub[i], qt):
            assert ext.informed_preconditions_hold(q_sub[i], qf)


@budget(0.3)
@given(trial_cases(max_episodes=8, max_steps=40))
def test_fast_engine_identical_under_e1(case: TrialCase) -> None:
    cfg = replace(case.config, extensions=("E-1",))
    ref, got = (
        run_trial(case.dynamics, case.graph, cfg),
        fast.run_trial(case.dynamics, case.graph, cfg),
    )
    assert_identical(ref, got)
    assert ref.q_f is not None and got.q_f is not None
    assert bits(ref.q_f) == bits(got.q_f)


@budget(0.2)
@given(trial_cases(max_episodes=6, max_steps=30))
def test_e1_off_learns_no_goal_table(case: TrialCase) -> None:
    # Off by default: no Q_F, and the trial is the paper's (the extension is not on the path).
    assert run_trial(case.dynamics, case.graph, case.config).q_f is None


def test_paper_config_json_has_no_extensions_key() -> None:
    # Off by default, byte-identical records and cache keys: the field is left out of JSON.
    paper = records.to_json(LearnConfig())
    assert "extensions" not in paper
    assert "extensions" not in Job("gw2", "key1 -> F", LearnConfig()).describe()["config"]
    on = records.to_json(LearnConfig(extensions=("E-1",)))
    assert on["extensions"] == ["E-1"]
    assert records.from_json(LearnConfig, on) == LearnConfig(extensions=("E-1",))
    assert records.from_json(LearnConfig, paper) == LearnConfig()


@pytest.mark.parametrize(
    ("extensions", "message"),
    [
        (("E-2",), "^extensions must be among"),
        ("E-1", "^extensions must be a tuple"),
        (None, "^extensions must be a tuple"),
        ({"E-1"}, "^extensions must be a tuple"),
        (("E-1", "E-1-moved"), "^extensions can hold one E-1 variant only"),
        ((1,), "^extensions must be among"),
    ],
)
def test_bad_extensions_are_refused(extensions: object, message: str) -> None:
    graph = SubgoalGraph.parse("key1 -> F")
    with pytest.raises(ParameterError, match=message):
        LearnConfig(extensions=extensions).checked(graph)  # type: ignore[arg-type]


def test_the_spec_names_each_extension_and_its_judgement() -> None:
    """spec/extensions.md's names of the E-1 variants, as a user types them, select the
    judgement the spec gives each, and the code knows no other name."""
    text = (REPO / "spec" / "extensions.md").read_text(encoding="utf-8")
    named = dict(re.findall(r"`(goal|informed|moved)`\s+\(`?(E-1[a-z-]*)`?\)", text))
    by_name = {name: judgement for judgement, name in named.items()}
    assert len(by_name) == 3
    assert set(EXTENSIONS) == set(by_name)
    graph = SubgoalGraph.parse("key1 -> F")
    for name, judgement in by_name.items():
        assert LearnConfig(extensions=(name,)).checked(graph).judgement == judgement


def test_engines_of_the_extensions() -> None:
    # E-1 runs on both engines; its rejected candidates on the reference engine only.
    assert resolve("fast", ("E-1",)) == "fast"
    assert resolve("auto", ("E-1-moved",)) == "reference"
    with pytest.raises(ParameterError, match="reference engine only"):
        resolve("fast", ("E-1-informed",))
    dyn, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> F")
    with pytest.raises(ParameterError, match="reference engine only"):
        fast.run_trial(dyn, graph, LearnConfig(episodes=1, extensions=("E-1-moved",)))
    for name in EXTENSIONS:
        ref = run_trial(dyn, graph, LearnConfig(episodes=3, extensions=(name,)))
        assert_identical(ref, engine_run(dyn, graph, LearnConfig(episodes=3, extensions=(name,))))


def test_control_step_refuses_a_missing_or_stray_goal_row() -> None:
    q, graph = np.array([0.3, 0.1]), SubgoalGraph.parse("key1 -> F")
    args = (q, np.array([[0.1, 0.5]]), np.ones(1), np.ones(1), graph, 0.99, [0.01])
    with pytest.raises(ParameterError, match="need q_f_s"):
        control_step(*args, judgement="goal")
    with pytest.raises(ParameterError, match="uses no Q_F"):
        control_step(*args, q_f_s=q)
    with pytest.raises(ParameterError, match=r"^judgement must be one of"):
        control_step(*args, judgement="E-1")  # type: ignore[arg-type]


def test_gym_adapter_identical_to_the_reference_under_e1() -> None:
    gymnasium = pytest.importorskip("gymnasium")
    from subgoal_rl.gym.adapter import learn
    from subgoal_rl.gym.envs import ENV_IDS, key_detector

    for world, text in [("gw2", "key1 -> key2 -> F"), ("gw3", "key1 -> F; key2 -> F")]:
        graph = SubgoalGraph.parse(text)
        dyn = load_world(world)
        cfg = LearnConfig(episodes=40, seed=3, extensions=("E-1",))
        ref = run_trial(dyn, graph, cfg)
        env = gymnasium.make(ENV_IDS[world])
        got = learn(
            env,
            graph,
            {n: key_detector(int(n[3:])) for n in graph.subgoals},
            cfg,
            optimal_length=dyn.optimal_length,
        )
        env.close()
        assert got.greedy_lengths == ref.greedy_lengths
        assert bits(got.c) == bits(ref.c) and bits(got.d) == bits(ref.d)


def test_taxi_as_registered_the_control_acts_only_under_e1() -> None:
    # The finding: under -1 a step (9) almost never holds, so d stays 1; E-1 acts.
    pytest.importorskip("gymnasium")
    from subgoal_rl.audit.gym_trials import run_request
    from subgoal_rl.audit.trials import TrialRequest

    d = {}
    for extensions in ((), ("E-1",)):
        cfg = LearnConfig(episodes=300, seed=0, extensions=extensions)
        d[extensions] = run_request("taxi", TrialRequest("depot -> F", cfg, False)).d
    assert (d[()] == 1.0).all()
    assert d[("E-1",)][-1, 0] < 1e-2


# --- E-2: slip ------------------------------------------------------------------------------


@budget(0.3)
@given(trial_cases(max_episodes=6, max_steps=30), st.sampled_from([0.05, 0.1, 0.5]))
def test_fast_engine_identical_under_slip(case: TrialCase, slip: float) -> None:
    """Eq. (E-2.1): one more uniform per step, drawn after the action's; both engines alike."""
    cfg = replace(case.config, slip=slip)
    assert_identical(
        run_trial(case.dynamics, case.graph, cfg), fast.run_trial(case.dynamics, case.graph, cfg)
    )


def test_slip_zero_is_the_paper_and_is_left_out_of_json() -> None:
    dyn, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> key2 -> F")
    paper = run_trial(dyn, graph, LearnConfig(episodes=30, seed=4))
    assert_identical(paper, run_trial(dyn, graph, LearnConfig(episodes=30, seed=4, slip=0.0)))
    assert "slip" not in records.to_json(LearnConfig(slip=0.0))
    assert records.to_json(LearnConfig(slip=0.1))["slip"] == 0.1


def test_slip_changes_the_trial() -> None:
    # The slip is applied: the same seed with p = 0.1 learns differently.
    dyn, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> F")
    paper = run_trial(dyn, graph, LearnConfig(episodes=30, seed=4))
    slipped = run_trial(dyn, graph, LearnConfig(episodes=30, seed=4, slip=0.1))
    assert paper.steps != slipped.steps or bits(paper.q) != bits(slipped.q)


@pytest.mark.parametrize("slip", [-0.1, 1.0, float("nan"), True])
def test_bad_slip_is_refused(slip: object) -> None:
    with pytest.raises(ParameterError, match=r"^slip must"):
        LearnConfig(slip=slip).checked(SubgoalGraph.parse("none"))  # type: ignore[arg-type]


def test_slip_needs_the_four_grid_actions() -> None:
    pytest.importorskip("gymnasium")
    from subgoal_rl.audit.gym_trials import run_request
    from subgoal_rl.audit.trials import TrialRequest

    cfg = LearnConfig(episodes=1, seed=0, slip=0.1)
    with pytest.raises(ParameterError, match="needs the 4 grid actions, not 6"):
        run_request("taxi", TrialRequest("pickup -> F", cfg, False))


@pytest.mark.parametrize(
    ("function", "second"),
    [
        (ext.moved_preconditions_hold, "q_tilde_i"),
        (ext.informed_preconditions_hold, "q_tilde_i"),
    ],
)
def test_candidate_preconditions_name_the_bad_row(function: Any, second: str) -> None:
    # The errors name the row at fault (the argument checks of (E-1.3) and (E-1.4)).
    good, bad = np.array([0.5, 0.1]), np.array([0.5, float("nan")])
    with pytest.raises(ArrayError, match=r"^q_i "):
        function(bad, good)
    with pytest.raises(ArrayError, match=rf"^{second} "):
        function(good, bad)
    with pytest.raises(ArrayError, match=rf"^q_i has 2 actions but {second} has 1"):
        function(good, np.array([0.5]))


@given(goal_cases())
def test_moved_candidate_judges_where_its_precondition_holds(data: GoalCase) -> None:
    """Eq. (E-1.4): under "moved" a subgoal is judged iff (E-1.4) holds on its Q~_i (I-6)."""
    case, _, _ = data
    q_s, q_sub, _, _, graph, _, _ = case
    result = _step(case, "moved", q_s, None)
    c, d = case[2].copy(), case[3].copy()
    for decision in result.decisions:
        i = decision.subgoal
        qt = eq.q_tilde(q_s, q_sub, c, d, graph.downstream(i))
        judged = decision.verdict is not Verdict.PRECONDITIONS_FAILED
        assert judged == ext.moved_preconditions_hold(q_sub[i], qt)
        c[i], d[i] = result.c[i], result.d[i]  # the coefficients as updated in this step (I-6)


def test_control_step_names_a_bad_goal_row() -> None:
    q, graph = np.array([0.3, 0.1]), SubgoalGraph.parse("key1 -> F")
    args = (q, np.array([[0.1, 0.5]]), np.ones(1), np.ones(1), graph, 0.99, [0.01])
    with pytest.raises(ArrayError, match=r"^q_f_s must hold finite values"):
        control_step(*args, judgement="goal", q_f_s=np.array([0.2, float("nan")]))
    with pytest.raises(ArrayError, match=r"^q_s has 2 actions but q_f_s has 3"):
        control_step(*args, judgement="goal", q_f_s=np.zeros(3))
