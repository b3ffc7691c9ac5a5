"""The learning loop of controlled subgoal use, written once for every Python engine.

One learning step at s_t, in this order (``spec/learner.md``, interpretation I-7):

1. a_t by the selector on Q_A(s_t, .) (5) with one splitmix64 uniform;
2. step the world;
3. update Q(s_t, a_t) by (3) with the reward;
4. update each Q_i(s_t, a_t), i ascending, by (4) with the virtual reward r_i = 1.0 on the
   transition that achieves subgoal i, else 0.0 (no bootstrap on entering the goal);
5. the coefficient control at s_t (Fig. 3, :func:`subgoal_rl.control.control_step`).

With extension E-1 (``spec/extensions.md``) step 4 is followed by the update of Q_F(s_t, a_t)
by (4) with r_F of (E-1.1), and step 5 judges on Q~^F_i (E-1.2) in place of Q~_i. With
extension E-2 (slip p > 0) step 2 first draws a second uniform and steps the world with the
executed action of :func:`subgoal_rl.worlds.slip.slipped_action`; the updates of steps 3-4 are
at (s_t, a_t), the action chosen.

After every episode a greedy walk on Q_A measures the learnt path (``spec/protocol.md``,
I-12). What differs between the engines is only where the states come from (a
:class:`World`) and how the tables are indexed (:class:`Tables`): the reference engine
(:mod:`subgoal_rl.learner`) passes a grid world's tables, the Gymnasium adapter
(:mod:`subgoal_rl.gym.adapter`) an environment and tables that grow. The compiled engines
(numba, C, JavaScript) are deliberate copies, checked bit for bit against this loop.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any, Generic, NamedTuple, Protocol, TypeVar

import numpy as np

from subgoal_rl import equations as eq
from subgoal_rl import extensions as ext
from subgoal_rl.config import TrialConfig
from subgoal_rl.control import Verdict, control_step
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.rng import SplitMix64, epsilon_greedy_draw, softmax_draw
from subgoal_rl.validate import FloatArray, IntArray
from subgoal_rl.worlds.slip import N_ACTIONS, slipped_action

Rows = tuple[int, Sequence[int]]
"""Where a state's values are: its row in Q and its row in each Q_i."""
Progress = Callable[[int], None]
"""Called with the 1-based episode number after each episode."""
State = TypeVar("State", bound=Hashable)
"""A world's state: a grid world's state index, or an environment's (x, mask)."""
StateIn = TypeVar("StateIn", bound=Hashable, contravariant=True)


class Transition(NamedTuple, Generic[State]):
    """What one step of a world returned.

    Attributes:
        state: the next state (hashable; the greedy walk stops when one comes back).
        reward: the reward Q learns from.
        real: the world's own reward (differs from ``reward`` only for reward shaping).
        terminated: the episode ended in a terminal state (no bootstrap).
        truncated: the world cut the episode short (bootstrapped, I-13).
        hits: the subgoals achieved on this transition, bit i for subgoal i.
    """

    state: State
    reward: float
    real: float
    terminated: bool
    truncated: bool
    hits: int


class World(Protocol[State]):
    """Where the states come from: a fixed start and deterministic or stochastic steps."""

    def reset(self) -> State:
        """Start an episode and return its first state."""
        ...

    def step(self, action: int) -> Transition[State]:
        """Take action column ``action`` in the current state."""
        ...


class Tables(Protocol[StateIn]):
    """Q and the n tables Q_i, indexed by rows of states."""

    def rows(self, state: StateIn) -> Rows:
        """The rows of ``state`` (added, zero, if the tables grow and it is new)."""
        ...

    def values(self, rows: Rows) -> tuple[FloatArray, FloatArray]:
        """Q(s, .) of shape (A,) and Q_i(s, .) of shape (n, A) at the given rows."""
        ...

    def peek(self, state: StateIn) -> tuple[FloatArray, FloatArray]:
        """:meth:`values` of ``state`` without adding rows (zero rows where unseen)."""
        ...

    def arrays(self) -> tuple[FloatArray, Sequence[FloatArray]]:
        """Q and each Q_i as arrays of rows, to update in place."""
        ...


def selector(cfg: TrialConfig) -> Callable[[Sequence[float], float], int]:
    """The action selector of a config: (Q_A row, uniform) -> action (I-11 or I-15)."""
    if cfg.selector == "softmax":
        temperature = cfg.temperature
        return lambda values, u: softmax_draw(values, temperature, u, check=False)
    epsilon = cfg.epsilon
    return lambda values, u: epsilon_greedy_draw(values, epsilon, u, check=False)


def update_values(
    tables: Tables[State],
    rows: Rows,
    rows_next: Rows,
    action: int,
    step: Transition[State],
    cfg: TrialConfig,
) -> None:
    """Steps 3 and 4: Q(s, a) by Eq. (3) with the reward, then each Q_i(s, a) by Eq. (4).

    r_i = 1.0 if bit i of ``step.hits`` is set, else 0.0; no bootstrap when terminated.
    """
    (s, s_sub), (s2, s2_sub) = rows, rows_next
    done = step.terminated
    q, q_sub = tables.arrays()
    q[s, action] = eq.q_learning_update(
        q[s, action], step.reward, None if done else q[s2], cfg.alpha, cfg.gamma, check=False
    )
    for i, q_i in enumerate(q_sub):
        r, r2 = s_sub[i], s2_sub[i]
        q_i[r, action] = eq.q_learning_update(
            q_i[r, action],
            1.0 if step.hits >> i & 1 else 0.0,
            None if done else q_i[r2],
            cfg.alpha,
            cfg.gamma,
            check=False,
        )


class GoalTable:
    """Q_F of extension E-1: one row per row of Q, added (zero) as Q's rows are (E-1.1)."""

    def __init__(self, rows: int, n_actions: int) -> None:
        """A zero table of ``rows`` rows (as many as Q has now) and ``n_actions`` columns."""
        self.values = np.zeros((max(rows, 1), n_actions))

    def row(self, r: int) -> FloatArray:
        """Q_F's row r, a view (zero while never updated; the capacity doubles as needed)."""
        while r >= self.values.shape[0]:
            self.values = np.concatenate([self.values, np.zeros_like(self.values)])
        row: FloatArray = self.values[r]
        return row

    def update(
        self, rows: Rows, rows_next: Rows, action: int, terminated: bool, cfg: TrialConfig
    ) -> None:
        """Q_F(s, a) by Eq. (4) with r_F = :func:`~subgoal_rl.extensions.goal_reward`."""
        s, s2 = rows[0], rows_next[0]
        nxt = None if terminated else self.row(s2)
        row = self.row(s)  # after row(s2): a growth here must not leave ``row`` in the old array
        row[action] = eq.q_learning_update(
            row[action], ext.goal_reward(terminated), nxt, cfg.alpha, cfg.gamma, check=False
        )


def control(
    tables: Tables[State],
    rows: Rows,
    c: FloatArray,
    d: FloatArray,
    graph: SubgoalGraph,
    cfg: TrialConfig,
    goal: GoalTable | None = None,
    tally: IntArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Step 5: the control at s_t (Fig. 3) in the config's mode; c and d are not modified.

    ``goal`` is Q_F when the config's judgement needs it (extension E-1). ``tally``, shape
    (n, 2), counts each subgoal's verdicts in place: column 0 redundant (10), column 1
    harmful (12); a failed precondition (9) counts in neither.
    """
    q_s, q_sub_s = tables.values(rows)
    result = control_step(
        q_s,
        q_sub_s,
        c,
        d,
        graph,
        cfg.beta,
        cfg.delta,
        update_c=cfg.update_c,
        update_d=cfg.update_d,
        judgement=cfg.judgement,
        q_f_s=None if goal is None else goal.row(rows[0]),
        check=False,
    )
    if tally is not None:
        for decision in result.decisions:
            if decision.verdict is not Verdict.PRECONDITIONS_FAILED:
                tally[decision.subgoal, int(decision.verdict is Verdict.HARMFUL)] += 1
    return result.c, result.d


def greedy_walk(
    world: World[State], tables: Tables[State], c: FloatArray, d: FloatArray, max_steps: int
) -> tuple[list[State], bool]:
    """The greedy path on Q_A from the start: the states visited and whether it terminated.

    Greedy = argmax of Q_A (5), lowest index on ties; at most ``max_steps`` steps; no
    learning, no random draws, the tables do not grow. It fails on truncation, at the cap,
    or when a state comes back (a loop, for a deterministic world; I-12).
    """
    state = world.reset()
    path = [state]
    seen = {state}
    for _ in range(max_steps):
        q_s, q_sub_s = tables.peek(state)
        step = world.step(int(np.argmax(eq.composite_q(q_s, q_sub_s, c, d, check=False))))
        if step.terminated:
            return path, True
        if step.truncated or step.state in seen:
            return path, False
        state = step.state
        seen.add(state)
        path.append(state)
    return path, False


def greedy_length(
    world: World[State], tables: Tables[State], c: FloatArray, d: FloatArray, max_steps: int
) -> int | None:
    """The length (steps to termination) of the greedy walk, or None if it fails (I-12)."""
    path, reached = greedy_walk(world, tables, c, d, max_steps)
    return len(path) if reached else None


def subgoal_walk(
    world: World[State],
    tables: Tables[State],
    c: FloatArray,
    d: FloatArray,
    i: int,
    max_steps: int,
) -> int | None:
    """The steps of the walk through subgoal i: the greedy walk on Q_A (5) if it achieves I_i
    on its way to the end; otherwise greedy on Q_i until I_i is achieved, then greedy on Q_A
    until the episode ends.

    Lowest index on ties; at most ``max_steps`` steps in each walk; no learning, no random
    draws. A walk fails on truncation, at the cap, when a state comes back within a leg, or
    when the episode ends before I_i is achieved. Beside :func:`greedy_length`, it measures
    what following the subgoal costs: the audit's learnt detour (``docs/audit.md``).

    Args:
        world: the world (reset here, once or twice).
        tables: the learnt tables.
        c, d: the coefficients of Q_A.
        i: the subgoal's index.
        max_steps: the most steps of one walk.

    Returns:
        The number of steps to termination, or None if the walk fails.
    """
    greedy = _walk(world, tables, c, d, i, max_steps, lead=False)
    return greedy if greedy is not None else _walk(world, tables, c, d, i, max_steps, lead=True)


def _walk(
    world: World[State],
    tables: Tables[State],
    c: FloatArray,
    d: FloatArray,
    i: int,
    max_steps: int,
    *,
    lead: bool,
) -> int | None:
    """One walk of :func:`subgoal_walk`: led by Q_i until I_i (``lead``) or on Q_A throughout;
    its steps if it ends in termination after achieving I_i, else None."""
    state = world.reset()
    seen = {state}
    reached = False
    for steps in range(1, max_steps + 1):
        q_s, q_sub_s = tables.peek(state)
        by_subgoal = lead and not reached
        values = q_sub_s[i] if by_subgoal else eq.composite_q(q_s, q_sub_s, c, d, check=False)
        step = world.step(int(np.argmax(values)))
        achieved = reached or bool(step.hits >> i & 1)
        if step.terminated:
            return steps if achieved else None
        if step.truncated:
            return None
        if achieved and not reached and lead:
            seen = set()
        reached = achieved
        if step.state in seen:
            return None
        state = step.state
        seen.add(state)
    return None


class EpisodeLog:
    """The record of a trial's episodes and the rule of how many to run (``spec/protocol.md``).

    Attributes:
        c: c after each episode.
        d: d after each episode.
        lengths: the greedy length after each episode (None: failed).
        returns: the sum of the world's rewards in each learning episode.
        steps: learning steps in all.
        first_arrival: the first episode (1-based) whose greedy walk terminated, or None.
        first_optimal: the first episode whose greedy walk had the optimal length, or None
            (always None when the optimum is unknown).
        goal: the goal table Q_F of extension E-1 (None without it).
        verdicts: the control's verdicts per subgoal over the whole trial, shape (n, 2):
            column 0 redundant (10), column 1 harmful (12).
    """

    def __init__(
        self, cfg: TrialConfig, optimal_length: int | None, n: int, goal: GoalTable | None
    ) -> None:
        """An empty log for a trial of ``cfg`` with ``n`` subgoals and the goal table ``goal``
        (None without E-1); ``optimal_length`` None when unknown."""
        self._episodes = cfg.episodes
        self._max_episodes = cfg.max_episodes
        self.optimal_length = optimal_length
        self.c: list[FloatArray] = []
        self.d: list[FloatArray] = []
        self.lengths: list[int | None] = []
        self.returns: list[float] = []
        self.steps = 0
        self.first_arrival: int | None = None
        self.first_optimal: int | None = None
        self.goal = goal
        self.verdicts: IntArray = np.zeros((n, 2), dtype=np.int64)

    def running(self) -> bool:
        """Whether to run another episode: ``episodes`` in all, then on until optimal or cap."""
        done = len(self.lengths)
        return done < self._episodes or (self.first_optimal is None and done < self._max_episodes)

    def record(self, c: FloatArray, d: FloatArray, length: int | None, total: float) -> int:
        """Log one episode's end (copies of c and d) and return its 1-based number."""
        self.c.append(c.copy())
        self.d.append(d.copy())
        self.lengths.append(length)
        self.returns.append(total)
        episode = len(self.lengths)
        if length is not None and self.first_arrival is None:
            self.first_arrival = episode
        if (
            self.optimal_length is not None
            and length == self.optimal_length
            and self.first_optimal is None
        ):
            self.first_optimal = episode
        return episode

    def history(self, n: int) -> tuple[FloatArray, FloatArray]:
        """c and d after each episode, each of shape (episodes, n)."""
        episodes = len(self.lengths)
        return np.array(self.c).reshape(episodes, n), np.array(self.d).reshape(episodes, n)


@dataclass(frozen=True)
class Episodes:
    """What every engine's trial result has (episodes 1-based in ``first_*``).

    Attributes:
        first_arrival: the first episode whose greedy rollout reached the goal, or None.
        first_optimal: the first episode whose greedy rollout had the optimal length, or None.
        optimal_length: the shortest path length (None when unknown: the adapter only).
        greedy_lengths: the greedy rollout length after each episode (None: failed).
        c: c after each episode, shape (episodes, n).
        d: d after each episode, shape (episodes, n).
        steps: learning steps in all.
        verdicts: the control's verdicts per subgoal over the whole trial, int64, shape
            (n, 2): column 0 the redundant verdicts (10), column 1 the harmful ones (12)
            (``spec/extensions.md``, E-3).
    """

    first_arrival: int | None
    first_optimal: int | None
    optimal_length: int | None
    greedy_lengths: list[int | None]
    c: FloatArray
    d: FloatArray
    steps: int
    verdicts: IntArray = field(repr=False)

    @property
    def episodes(self) -> int:
        """The number of episodes run."""
        return len(self.greedy_lengths)


def episodes_of(log: EpisodeLog, n: int) -> dict[str, Any]:
    """The fields of :class:`Episodes` of a finished log with ``n`` subgoal columns."""
    c, d = log.history(n)
    return {
        "first_arrival": log.first_arrival,
        "first_optimal": log.first_optimal,
        "optimal_length": log.optimal_length,
        "greedy_lengths": log.lengths,
        "c": c,
        "d": d,
        "steps": log.steps,
        "verdicts": log.verdicts.copy(),
    }


def run_episodes(
    world: World[State],
    tables: Tables[State],
    n: int,
    graph: SubgoalGraph,
    cfg: TrialConfig,
    optimal_length: int | None,
    progress: Progress | None = None,
) -> EpisodeLog:
    """Run a trial's episodes: learning steps 1-5, then the greedy walk, until the rule stops.

    Args:
        world: the states and rewards.
        tables: Q and ``n`` tables Q_i, zero at the start.
        n: the number of subgoal tables (0: no Q_i and no control, as in reward shaping).
        graph: the subgoal graph of the control (``graph.n == n`` when ``n > 0``).
        cfg: the checked parameters.
        optimal_length: the shortest episode length, None when unknown.
        progress: called with the 1-based episode number after each episode.

    Returns:
        The log of the episodes.
    """
    c, d = np.ones(n), np.ones(n)
    rng = SplitMix64(cfg.seed)
    select = selector(cfg)
    controlled = n > 0 and cfg.controlled
    q_table = tables.arrays()[0]
    if cfg.slip and q_table.shape[1] != N_ACTIONS:
        raise ParameterError(
            f"slip (extension E-2) needs the {N_ACTIONS} grid actions, not {q_table.shape[1]}"
        )
    goal = GoalTable(*q_table.shape) if cfg.learns_goal else None
    log = EpisodeLog(cfg, optimal_length, n, goal)
    while log.running():
        rows = tables.rows(world.reset())
        total = 0.0
        for _ in range(cfg.max_steps):
            q_s, q_sub_s = tables.values(rows)
            a = select(eq.composite_q(q_s, q_sub_s, c, d, check=False).tolist(), rng.uniform())
            step = world.step(
                slipped_action(a, cfg.slip, rng.uniform(), check=False) if cfg.slip else a
            )
            rows_next = tables.rows(step.state)
            total += step.real
            update_values(tables, rows, rows_next, a, step, cfg)
            if goal is not None:
                goal.update(rows, rows_next, a, step.terminated, cfg)
            if controlled:
                c, d = control(tables, rows, c, d, graph, cfg, goal, log.verdicts)
            log.steps += 1
            rows = rows_next
            if step.terminated or step.truncated:
                break
        episode = log.record(c, d, greedy_length(world, tables, c, d, cfg.max_steps), total)
        if progress is not None:
            progress(episode)
    return log
