"""The reference engine: one learning trial of controlled subgoal use, built from the spec.

One learning step at s_t, in this order (``spec/learner.md``):

1. a_t by softmax on Q_A(s_t, .) (5) with one splitmix64 uniform;
2. step the world;
3. update Q(s_t, a_t) by (3) with the real reward;
4. update each Q_i(s_t, a_t), i ascending, by (4) with the virtual reward r_i = 1.0 on the
   transition that achieves subgoal i, else 0.0 (no bootstrap on entering the goal);
5. the coefficient control at s_t (Fig. 3, :func:`subgoal_rl.control.control_step`).

After every episode a greedy rollout on Q_A measures the learnt path (``spec/protocol.md``).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from subgoal_rl import equations as eq
from subgoal_rl import validate
from subgoal_rl.control import control_step
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.rng import SplitMix64, epsilon_greedy_draw, softmax_draw
from subgoal_rl.validate import FloatArray
from subgoal_rl.worlds.dynamics import Dynamics

Control = Literal["on", "off", "c-only", "d-only"]
Selector = Literal["softmax", "epsilon-greedy"]
CONTROLS: tuple[Control, ...] = ("on", "off", "c-only", "d-only")
SELECTORS: tuple[Selector, ...] = ("softmax", "epsilon-greedy")
_KEY_NAME = re.compile(r"key([1-9])\Z")


@dataclass(frozen=True)
class LearnConfig:
    """The parameters of one trial (defaults: the paper's, Section 3.1).

    ``episodes`` episodes are run; if ``max_episodes`` is larger, learning goes on past
    ``episodes`` until the greedy path is optimal or ``max_episodes`` is reached.
    ``delta=None`` takes :func:`default_delta` of the graph.
    """

    episodes: int = 1000
    seed: int = 0
    alpha: float = 0.05
    gamma: float = 0.9
    temperature: float = 0.1
    beta: float = 0.99
    delta: tuple[float, ...] | None = None
    max_steps: int = 200
    control: Control = "on"
    selector: Selector = "softmax"
    epsilon: float = 0.1
    max_episodes: int | None = None

    def checked(self, graph: SubgoalGraph) -> LearnConfig:
        """Return a copy with every parameter validated and delta filled in.

        Raises:
            ParameterError: a parameter outside its domain, or delta of the wrong length.
        """
        episodes = _positive_int("episodes", self.episodes)
        max_episodes = (
            episodes
            if self.max_episodes is None
            else _positive_int("max_episodes", self.max_episodes)
        )
        if max_episodes < episodes:
            raise ParameterError(f"max_episodes ({max_episodes}) must be >= episodes ({episodes})")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.control not in CONTROLS:
            raise ParameterError(f"control must be one of {CONTROLS}, got {self.control!r}")
        if self.selector not in SELECTORS:
            raise ParameterError(f"selector must be one of {SELECTORS}, got {self.selector!r}")
        delta = default_delta(graph) if self.delta is None else self.delta
        return LearnConfig(
            episodes=episodes,
            seed=self.seed,
            alpha=validate.alpha(self.alpha),
            gamma=validate.gamma(self.gamma),
            temperature=validate.temperature(self.temperature),
            beta=validate.beta(self.beta),
            delta=validate.deltas(delta, graph.n),
            max_steps=_positive_int("max_steps", self.max_steps),
            control=self.control,
            selector=self.selector,
            epsilon=validate.in_interval(
                "epsilon", self.epsilon, 0.0, 1.0, low_open=False, high_open=False
            ),
            max_episodes=max_episodes,
        )


def _positive_int(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ParameterError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def default_delta(graph: SubgoalGraph) -> tuple[float, ...]:
    """The paper's delta_i (interpretation I-9): 0.01 halved once per subgoal downstream in series.

    0.01 for a subgoal with no downstream subgoal (single, parallel, or last in series) and
    0.01 * 0.5^k for one whose longest downstream chain has k subgoals (0.005 for the upstream
    subgoal of two in series, as in Sections 3.1-3.3).
    """
    depth: dict[int, int] = {}
    for i in graph.update_order():
        depth[i] = max((depth[j] + 1 for j in graph.downstream(i)), default=0)
    return tuple(0.01 * 0.5 ** depth[i] for i in range(graph.n))


def subgoal_keys(graph: SubgoalGraph, dynamics: Dynamics) -> tuple[int, ...]:
    """The key id of each subgoal named ``keyK`` ("key K picked up").

    Raises:
        GraphError: a subgoal name that is not ``key1``..``key9``, or a key not on the map.
    """
    keys = []
    for name in graph.subgoals:
        match = _KEY_NAME.match(name)
        if match is None:
            raise GraphError(f"subgoal {name!r} is not of the form keyK (K = 1..9)")
        k = int(match.group(1))
        if k not in dynamics.grid.keys:
            raise GraphError(
                f"subgoal {name!r}: there is no key {k} on map {dynamics.grid.name} "
                f"(keys: {list(dynamics.grid.key_ids)})"
            )
        keys.append(k)
    return tuple(keys)


@dataclass
class TrialResult:
    """What one trial produced (episodes are 1-based in ``first_*``).

    Attributes:
        first_arrival: the first episode whose greedy rollout reached the goal, or None.
        first_optimal: the first episode whose greedy rollout had the optimal length, or None.
        optimal_length: the shortest path length of the world.
        greedy_lengths: the greedy rollout length after each episode (None: failed).
        c: c after each episode, shape (episodes, n).
        d: d after each episode, shape (episodes, n).
        steps: learning steps in all.
        q: the final Q table, shape (n_states, 4).
        q_sub: the final Q_i tables, shape (n, n_states, 4).
    """

    first_arrival: int | None
    first_optimal: int | None
    optimal_length: int
    greedy_lengths: list[int | None]
    c: FloatArray
    d: FloatArray
    steps: int
    q: FloatArray = field(repr=False)
    q_sub: FloatArray = field(repr=False)

    @property
    def episodes(self) -> int:
        """The number of episodes run."""
        return len(self.greedy_lengths)


def greedy_path(
    dynamics: Dynamics,
    q: FloatArray,
    q_sub: FloatArray,
    c: FloatArray,
    d: FloatArray,
    max_steps: int,
) -> tuple[list[int], bool]:
    """The greedy path on Q_A from the start: the states visited and whether it reached the goal.

    Greedy = argmax of Q_A, lowest index on ties; at most ``max_steps`` steps; no learning, no
    random draws. A state visited twice means a loop (the policy is deterministic), so the
    path stops there and fails (protocol, interpretation I-12).
    """
    nxt = dynamics.next_state
    term = dynamics.terminal
    s = dynamics.start
    path = [s]
    seen = {s}
    for _ in range(max_steps):
        a = int(np.argmax(eq.composite_q(q[s], q_sub[:, s], c, d, check=False)))
        if term[s, a]:
            return path, True
        s = int(nxt[s, a])
        if s in seen:
            return path, False
        seen.add(s)
        path.append(s)
    return path, False


def greedy_rollout(
    dynamics: Dynamics,
    q: FloatArray,
    q_sub: FloatArray,
    c: FloatArray,
    d: FloatArray,
    max_steps: int,
) -> int | None:
    """The length of the greedy path on Q_A (steps to the goal), or None if it fails (I-12)."""
    path, reached = greedy_path(dynamics, q, q_sub, c, d, max_steps)
    return len(path) if reached else None


def run_trial(
    dynamics: Dynamics,
    graph: SubgoalGraph,
    config: LearnConfig,
    *,
    progress: Callable[[int], None] | None = None,
) -> TrialResult:
    """Run one learning trial with the reference engine.

    Args:
        dynamics: the world's tables.
        graph: the subgoal graph (subgoals named keyK).
        config: the parameters.
        progress: called with the 1-based episode number after each episode.

    Returns:
        The trial's results.

    Raises:
        ParameterError: invalid parameters.
        GraphError: a subgoal that is not a key on this map.
    """
    cfg = config.checked(graph)
    keys = subgoal_keys(graph, dynamics)
    n, n_states = graph.n, dynamics.n_states
    q = np.zeros((n_states, dynamics.n_actions))
    q_sub = np.zeros((n, n_states, dynamics.n_actions))
    c = np.ones(n)
    d = np.ones(n)
    rng = SplitMix64(cfg.seed)
    select = selector(cfg)
    nxt = dynamics.next_state.tolist()
    rew = dynamics.reward.tolist()
    term = dynamics.terminal.tolist()
    picked = dynamics.picked.tolist()
    delta = cfg.delta or ()
    controlled = n > 0 and cfg.control != "off"
    c_hist: list[FloatArray] = []
    d_hist: list[FloatArray] = []
    lengths: list[int | None] = []
    steps = 0
    first_arrival = first_optimal = None
    episode = 0
    max_episodes = cfg.max_episodes or cfg.episodes
    while episode < cfg.episodes or (first_optimal is None and episode < max_episodes):
        s = dynamics.start
        for _ in range(cfg.max_steps):
            a = select(eq.composite_q(q[s], q_sub[:, s], c, d, check=False).tolist(), rng.uniform())
            s2, done, k = nxt[s][a], term[s][a], picked[s][a]
            q[s, a] = eq.q_learning_update(
                q[s, a], rew[s][a], None if done else q[s2], cfg.alpha, cfg.gamma, check=False
            )
            for i in range(n):
                q_sub[i, s, a] = eq.q_learning_update(
                    q_sub[i, s, a],
                    1.0 if k == keys[i] else 0.0,
                    None if done else q_sub[i, s2],
                    cfg.alpha,
                    cfg.gamma,
                    check=False,
                )
            if controlled:
                result = control_step(
                    q[s],
                    q_sub[:, s],
                    c,
                    d,
                    graph,
                    cfg.beta,
                    delta,
                    update_c=cfg.control != "d-only",
                    update_d=cfg.control != "c-only",
                    check=False,
                )
                c, d = result.c, result.d
            steps += 1
            s = s2
            if done:
                break
        episode += 1
        c_hist.append(c.copy())
        d_hist.append(d.copy())
        length = greedy_rollout(dynamics, q, q_sub, c, d, cfg.max_steps)
        lengths.append(length)
        if length is not None and first_arrival is None:
            first_arrival = episode
        if length == dynamics.optimal_length and first_optimal is None:
            first_optimal = episode
        if progress is not None:
            progress(episode)
    return TrialResult(
        first_arrival=first_arrival,
        first_optimal=first_optimal,
        optimal_length=dynamics.optimal_length,
        greedy_lengths=lengths,
        c=np.array(c_hist).reshape(episode, n),
        d=np.array(d_hist).reshape(episode, n),
        steps=steps,
        q=q,
        q_sub=q_sub,
    )


def selector(cfg: LearnConfig) -> Callable[[Sequence[float], float], int]:
    """The action selector of a config: (Q_A row, uniform) -> action (I-11 or I-15)."""
    if cfg.selector == "softmax":
        temperature = cfg.temperature
        return lambda values, u: softmax_draw(values, temperature, u)
    epsilon = cfg.epsilon
    return lambda values, u: epsilon_greedy_draw(values, epsilon, u)
