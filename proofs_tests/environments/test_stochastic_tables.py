"""A stochastic transition table on the tabulated path (E-2.3): the outcome draw and its trials.

The outcome draw :func:`subgoal_rl.rng.outcome_draw` is checked for its properties and against
the kernel's inlined copy. A trial on FrozenLake's table (``P``, slippery) is run twice: by the
compiled kernel (:func:`subgoal_rl.gym.compiled.run_tables`) and by the reference loop
(:func:`subgoal_rl.loop.run_episodes`) stepping a world that draws each outcome with the same
rule. The reference loop draws U' after the action's U only for slip (E-2.1), so its
``slipped_action`` is replaced by a stand-in that hands U' to the world and executes the chosen
action: the loop then draws U, U' at every step, as the rule says. The two must agree bit for
bit, and the outcomes drawn must have P's frequencies.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

import subgoal_rl
from subgoal_rl import loop
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ArrayError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import compiled
from subgoal_rl.gym.adapter import EnvState, Tables, shaping_bonus, tabular_key
from subgoal_rl.gym.detectors import Enters
from subgoal_rl.gym.tabulate import EnvTables, Outcomes, tabulate
from subgoal_rl.rng import SplitMix64, outcome_draw

from .test_tabulate import _Coin

LAKE = "FrozenLake-v1"
DETECTORS = {"mid": Enters(10), "corner": Enters(3)}
"""Subgoals on FrozenLake 4x4: cell 10 lies on the way to the goal (15), cell 3 does not."""

ONE_ULP_BELOW_1 = math.nextafter(1.0, 0.0)

probability = st.one_of(
    st.just(0.0), st.just(1.0), st.floats(0.0, 1.0), st.sampled_from([1 / 3, 0.1, 0.5, 5e-324])
)
rows = st.lists(probability, min_size=1, max_size=8).filter(lambda p: any(x > 0.0 for x in p))
uniforms = st.one_of(
    st.integers(0, 2**53 - 1).map(lambda k: k * 2.0**-53), st.floats(0.0, ONE_ULP_BELOW_1)
)


def _sums(p: list[float]) -> list[float]:
    """The running sums S_k of (E-2.3), left to right."""
    out, total = [], 0.0
    for x in p:
        total += x
        out.append(total)
    return out


@given(rows, uniforms, uniforms)
@example([0.1] * 10, ONE_ULP_BELOW_1, 0.0)  # the sum rounds to 0.9999999999999999: fallback
@example([0.0, 1.0, 0.0], 0.0, ONE_ULP_BELOW_1)  # zeros around the one outcome
def test_the_outcome_draw_is_the_first_running_sum_above_u(
    p: list[float], u: float, v: float
) -> None:
    """Eq. (E-2.3): the outcome is in range, of positive probability, the lowest k with
    u < S_k (else the last positive one), and non-decreasing in u."""
    k = outcome_draw(p, u)
    assert 0 <= k < len(p) and p[k] > 0.0
    sums = _sums(p)
    above = [j for j, s in enumerate(sums) if u < s]
    assert k == (above[0] if above else max(j for j, x in enumerate(p) if x > 0.0))
    low, high = sorted((u, v))
    assert outcome_draw(p, low) <= outcome_draw(p, high)


@given(rows, uniforms, st.integers(0, 3))
@example([0.1] * 10, ONE_ULP_BELOW_1, 2)
@example([1.0], 0.0, 0)
def test_the_kernels_outcome_draw_is_the_reference(p: list[float], u: float, pad: int) -> None:
    """Eq. (E-2.3): the compiled copy (on a row padded with zeros, as the tables are) draws the
    reference's outcome."""
    padded = np.array([*p, *([0.0] * pad)])
    assert compiled._outcome(padded, u) == outcome_draw(p, u) == outcome_draw(padded.tolist(), u)


def test_the_outcome_draws_edges_and_errors() -> None:
    """Eq. (E-2.3) on its edges: u at a running sum goes to the next outcome (strict <)."""
    assert outcome_draw([0.5, 0.5], math.nextafter(0.5, 0.0)) == 0
    assert outcome_draw([0.5, 0.5], 0.5) == 1
    assert outcome_draw([0.0, 0.25, 0.0, 0.75, 0.0], ONE_ULP_BELOW_1) == 3
    assert outcome_draw([1.0], ONE_ULP_BELOW_1) == 0
    for bad in ([], [[0.5]], [0.0, 0.0], [-0.1, 1.0], [1.5], [math.nan, 1.0], [math.inf]):
        with pytest.raises(ArrayError, match=r"^probabilities "):
            outcome_draw(bad, 0.5)
    for u in (1.0, -0.5, math.nan):
        with pytest.raises(ParameterError):
            outcome_draw([1.0], u)


class DrawnWorld:
    """A stochastic table as a :class:`~subgoal_rl.loop.World` of the reference loop.

    A learning step's outcome is drawn with the U' that :func:`catch` was handed; a step of a
    greedy walk's with the rollouts' generator, seeded with ``seed`` at every reset. The
    learning steps' draws are kept, as (state, action column, outcome).
    """

    def __init__(self, tables: EnvTables, seed: int, shaping_gamma: float | None) -> None:
        assert tables.outcomes is not None
        self.tables, self.out, self.seed = tables, tables.outcomes, seed
        self.shaping_gamma = shaping_gamma
        self.pending: float | None = None
        self.drawn: list[tuple[int, int, int]] = []
        self.s, self.rollout = tables.start, SplitMix64(seed)

    def reset(self) -> EnvState:
        self.s, self.rollout = self.tables.start, SplitMix64(self.seed)
        return self.tables.states[self.s]

    def catch(self, action: int, p: float, u: float, *, check: bool = True) -> int:
        """A stand-in of ``slipped_action``: keep U' for the step, execute ``action``."""
        self.pending = u
        return action

    def step(self, action: int) -> loop.Transition[EnvState]:
        s, out = self.s, self.out
        learning = self.pending is not None
        u = self.pending if self.pending is not None else self.rollout.uniform()
        self.pending = None
        k = outcome_draw(out.probability[s, action].tolist(), u)
        if learning:
            self.drawn.append((s, action, k))
        s2, real = int(out.next_state[s, action, k]), float(out.reward[s, action, k])
        done, hits = bool(out.terminated[s, action, k]), int(out.hits[s, action, k])
        learnt = real
        if self.shaping_gamma is not None:
            m = int(self.tables.mask[s])
            learnt += shaping_bonus(m, m | hits, done, self.shaping_gamma)
        self.s = s2
        return loop.Transition(self.tables.states[s2], learnt, real, done, False, hits)


def lake_tables(graph: SubgoalGraph, max_steps: int = 100) -> EnvTables:
    """The tables of FrozenLake 4x4 (slippery), read from its ``P``."""
    env = gymnasium.make(LAKE)
    detectors = [DETECTORS[name] for name in graph.subgoals]
    key = tabular_key(env, None)
    return tabulate(env, graph.subgoals, detectors, key, (0, 1, 2, 3), 0, max_steps)


def reference_trial(
    tables: EnvTables, graph: SubgoalGraph, cfg: LearnConfig, shaping: bool, mp: Any
) -> tuple[loop.EpisodeLog, Tables, DrawnWorld]:
    """The trial by the reference loop on a :class:`DrawnWorld` (seed = the reset seed)."""
    world = DrawnWorld(tables, cfg.seed, cfg.gamma if shaping else None)
    mp.setattr(loop, "slipped_action", world.catch)
    n = 0 if shaping else graph.n
    learnt = Tables(n, len(tables.actions), shaping=shaping)
    checked = LearnConfig(**{**cfg.__dict__, "slip": 0.5}).checked(graph)
    log = loop.run_episodes(world, learnt, n, graph, checked, None)
    return log, learnt, world


@pytest.mark.parametrize(
    ("subgoals", "extensions", "shaping"),
    [("mid -> F", (), False), ("corner -> mid -> F", ("E-1",), False), ("mid -> F", (), True)],
)
def test_a_trial_on_the_table_is_the_reference_loops(
    subgoals: str, extensions: tuple[str, ...], shaping: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Eq. (E-2.3): the kernel's trial on FrozenLake's table is the reference loop's with the
    same draws, bit for bit: c, d, Q, every Q_i (rows in order), lengths, returns, steps,
    verdicts and the walks through each subgoal."""
    graph = SubgoalGraph.parse(subgoals)
    tables = lake_tables(graph)
    cfg = LearnConfig(seed=0, episodes=100, max_steps=100, extensions=extensions, temperature=1.0)
    got = compiled.run_tables(tables, graph, cfg, shaping=shaping, rollout_seed=0)
    log, learnt, world = reference_trial(tables, graph, cfg, shaping, monkeypatch)
    want = loop.episodes_of(log, 0 if shaping else graph.n)
    assert got.greedy_lengths == want["greedy_lengths"] and got.steps == want["steps"]
    assert any(length is not None for length in got.greedy_lengths)
    assert got.returns == log.returns and got.first_arrival == want["first_arrival"]
    for x, y in [(got.c, want["c"]), (got.d, want["d"]), (got.verdicts, want["verdicts"])]:
        assert x.tobytes() == np.asarray(y).tobytes()
    assert got.q_states == list(learnt.q.states) and got.q.tobytes() == learnt.q.trimmed().tobytes()
    for q_sub, table in zip(got.q_sub, learnt.q_sub, strict=True):
        assert q_sub.tobytes() == table.trimmed().tobytes()
    if not shaping:
        c, d = got.c[-1], got.d[-1]
        walks = [loop.subgoal_walk(world, learnt, c, d, i, 100) for i in range(graph.n)]
        assert list(compiled.table_walks(tables, got, 100, 0)) == walks


def test_the_outcomes_drawn_have_the_probabilities_of_p(monkeypatch: pytest.MonkeyPatch) -> None:
    """Eq. (E-2.3): over a 1500-episode trial on FrozenLake 4x4 (seed 0) each outcome of each
    (state, action) stepped at least 200 times is drawn with P's probability, within Hoeffding's
    bound t = sqrt(ln(2 M / 0.001) / (2 n)) (M outcomes tested: all of them within it has
    probability >= 0.999 for independent draws); the kernel's trial has the same steps."""
    graph = SubgoalGraph.parse("mid -> F")
    tables = lake_tables(graph)
    cfg = LearnConfig(seed=0, episodes=1500, max_steps=100, temperature=1.0)
    log, _, world = reference_trial(tables, graph, cfg, False, monkeypatch)
    assert compiled.run_tables(tables, graph, cfg, rollout_seed=0).steps == log.steps
    out = tables.outcomes
    assert out is not None
    counts: dict[tuple[int, int], list[int]] = {}
    for s, a, k in world.drawn:
        counts.setdefault((s, a), [0] * out.probability.shape[2])[k] += 1
    tested = {key: c for key, c in counts.items() if sum(c) >= 200}
    m = sum(int((out.probability[key] > 0).sum()) for key in tested)
    assert len(tested) >= 10 and m >= 30
    for (s, a), c in tested.items():
        n = sum(c)
        bound = math.sqrt(math.log(2 * m / 0.001) / (2 * n))
        for k, p in enumerate(out.probability[s, a].tolist()):
            assert abs(c[k] / n - p) <= bound, ((s, a), k, c, p, bound)
            assert p > 0.0 or c[k] == 0


def test_frozenlakes_outcomes_are_ps() -> None:
    """The tables hold P's outcomes of positive probability in P's order, per (x, mask)."""
    graph = SubgoalGraph.parse("mid -> F")
    tables = lake_tables(graph)
    out = tables.outcomes
    assert isinstance(out, Outcomes) and out.probability.shape[2] == 3
    table = gymnasium.make(LAKE).unwrapped.P  # type: ignore[attr-defined]
    for s, (x, mask) in enumerate(tables.states):
        if tables.next_state[s, 0] < 0:
            continue
        for a in range(4):
            listed = [o for o in table[x][a] if o[0] > 0]
            for k, (p, x2, reward, term) in enumerate(listed):
                s2 = int(out.next_state[s, a, k])
                assert out.probability[s, a, k] == p and tables.states[s2][0] == x2
                assert out.reward[s, a, k] == reward and out.terminated[s, a, k] == term
                hit = x2 == 10 and x != 10 and not mask
                assert out.hits[s, a, k] == hit and tables.states[s2][1] == (mask | hit)
            assert not out.probability[s, a, len(listed) :].any()


def test_learn_on_frozenlake_runs_on_the_tabulated_path() -> None:
    trial = subgoal_rl.learn(gymnasium.make(LAKE), "mid -> F", detectors=DETECTORS, episodes=30)
    assert trial.path == "tabulated" and trial.episodes == 30
    again = subgoal_rl.learn(LAKE, "mid -> F", detectors=DETECTORS, episodes=30)
    assert again.d.tobytes() == trial.d.tobytes() and again.steps == trial.steps


class _BadP(gymnasium.Env[int, int]):
    """Two states whose P for state 0 sums to ``total``."""

    observation_space = gymnasium.spaces.Discrete(2)
    action_space = gymnasium.spaces.Discrete(1)

    def __init__(self, total: float) -> None:
        self.P = {
            0: {0: [(total / 2, 0, 0.0, False), (total / 2, 1, 1.0, True)]},
            1: {0: [(1.0, 1, 0.0, True)]},
        }

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        return 0, {}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        raise AssertionError("a stochastic P is read, not stepped")


def _learn(env: Any, **kwargs: Any) -> Any:
    cfg = LearnConfig(seed=0, episodes=2)
    return compiled.learn(env, SubgoalGraph.parse("none"), {}, cfg, **kwargs)


def test_what_cannot_be_tabulated_is_a_one_line_error() -> None:
    assert _learn(_BadP(1.0)).episodes == 2  # read from P: its step is never called
    cases = [
        (_BadP(0.9), {}, r"P for state 0, action 0 sum to 0\.9, not 1"),
        (_BadP(-1.0), {}, r"is not a list of \(probability, .*must lie in \[0\.0, 1\.0\]"),
        (gymnasium.make(LAKE), {"state_key": lambda o, e: o}, "state_key is not applied"),
        (_Coin(), {}, "cannot tabulate _Coin"),  # stochastic without P
    ]
    for env, kwargs, message in cases:
        with pytest.raises(ParameterError, match=message) as caught:
            _learn(env, **kwargs)
        assert "\n" not in str(caught.value)


_probabilities = st.one_of(
    st.just(1.0),
    st.just(1),
    st.just(np.float64(1.0)),
    st.just(True),
    st.floats(allow_nan=True, allow_infinity=True),
)


@given(st.lists(st.tuples(_probabilities, st.just(0), st.just(0.0), st.just(False)), max_size=3))
@example([(1.0, 0, 0.0, False)])
def test_a_certain_row_of_p_is_checked_as_every_other_row(
    row: list[tuple[Any, int, float, bool]],
) -> None:
    """The shortcut for a row of one outcome of probability 1.0 (tabulate._certain, which
    skips the conversions) returns what the full check returns, and refuses what it refuses."""
    from subgoal_rl.gym import tabulate as tab

    env = _BadP(1.0)

    def checked(shortcut: bool) -> Any:
        saved = tab._certain
        tab._certain = saved if shortcut else (lambda outcomes: False)  # type: ignore[assignment]
        try:
            return tab._p_row(env, 0, 0, row)
        except ParameterError as err:
            return str(err)
        finally:
            tab._certain = saved  # type: ignore[assignment]

    assert checked(True) == checked(False)
    if len(row) == 1 and type(row[0][0]) is float and row[0][0] == 1.0:
        assert tab._certain(row)
