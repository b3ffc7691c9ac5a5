"""Checks of the slip (extension E-2) and of the exact values on the known tables.

``subgoal_rl.worlds.slip``: the sampling rule (thresholds 1.0 - p and 1.0 - 0.5 * p), its
outcome frequencies on a fine grid of u, and the tables of the three outcomes.
``subgoal_rl.worlds.evaluation``: with p = 0 the exact values equal the closed forms of a
shortest path (gamma^(L-1)) on the built-in worlds; with p > 0 the exact return of a policy is
checked against a Monte Carlo estimate by sampling (within 5 standard errors); the optimal
return dominates every policy, satisfies the Bellman optimality equation and never exceeds the
return without slip; the absorption probabilities match a closed form on a trap world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from subgoal_rl.errors import ArrayError, ParameterError
from subgoal_rl.worlds import BUILTIN, Dynamics, build_dynamics, load_world, parse_map
from subgoal_rl.worlds.evaluation import (
    action_values,
    greedy_policy,
    optimal_policy,
    optimal_return,
    policy_expected_steps,
    policy_goal_probability,
    policy_return,
    reachable_states,
    solve_optimal,
)
from subgoal_rl.worlds.slip import (
    outcome_distribution,
    slip_probability,
    slipped_action,
    slipped_actions,
    thresholds,
)

from ..conftest import budget
from ..strategies import World, worlds

GAMMA = 0.9
OPPOSITE = {0: 2, 1: 3, 2: 0, 3: 1}
"""The opposite of each action (north/south, east/west)."""

actions = st.integers(0, 3)
unit_draws = st.one_of(
    st.sampled_from([0.0, 0.5, float(np.nextafter(1.0, 0.0))]),
    st.floats(0.0, 1.0, exclude_max=True),
)
"""A uniform draw u in [0, 1), its ends often."""
slips = st.one_of(
    st.sampled_from([0.0, 0.1, 0.3, 0.5]),
    st.floats(0.0, 1.0, exclude_max=True),
)
"""A slip probability p in [0, 1)."""
gammas = st.one_of(st.sampled_from([0.0, 0.5, 0.9]), st.floats(0.0, 0.95))
"""Discount factors whose solves stay well conditioned (cond <= 39)."""


def _random_dynamics(text: str) -> Dynamics:
    """The tables of a random map text."""
    return build_dynamics(parse_map(text, "random"))


def _random_policy(dyn: Dynamics, seed: int) -> np.ndarray:
    """One uniformly random action per state, from a seeded generator."""
    return np.random.default_rng(seed).integers(0, 4, dyn.n_states, dtype=np.int64)


# ---------------------------------------------------------------- the sampling rule


@given(actions, unit_draws)
def test_slipped_action_with_p_zero_is_the_identity_for_every_u(action: int, u: float) -> None:
    """Eq. (E-2.1): p = 0 executes the intended action for every u in [0, 1) (no special case)."""
    assert slipped_action(action, 0.0, u) == action


@given(actions, slips, unit_draws)
def test_slipped_action_never_executes_the_opposite_action(a: int, p: float, u: float) -> None:
    """Eq. (E-2.1): the executed action is the intended or a perpendicular one, never opposite."""
    executed = slipped_action(a, p, u)
    assert executed != OPPOSITE[a]
    assert executed in (a, (a + 1) % 4, (a + 3) % 4)


GRID = 1 << 14
"""Points of the grid of u: k / GRID for k in 0..GRID-1 (exact in binary64)."""


@given(actions, slips)
@example(0, 0.0)
@example(1, 0.5)
def test_slipped_action_frequencies_on_a_grid_of_u_are_one_minus_p_and_half_p(
    a: int, p: float
) -> None:
    """Eq. (E-2.1): on a grid of u of spacing h the frequencies are 1-p, p/2, p/2 (+- h)."""
    grid = np.arange(GRID, dtype=np.float64) / GRID
    executed = np.array([slipped_action(a, p, float(u), check=False) for u in grid])
    freq = [float(np.mean(executed == (a + k) % 4)) for k in (0, 1, 3)]
    h = 1.0 / GRID
    assert abs(freq[0] - (1.0 - p)) <= h
    assert abs(freq[1] - 0.5 * p) <= h
    assert abs(freq[2] - 0.5 * p) <= h
    assert sum(freq) == 1.0


@given(actions, slips)
def test_slipped_action_switches_exactly_at_the_two_thresholds(a: int, p: float) -> None:
    """Eq. (E-2.1): u < 1.0 - p intended; u < 1.0 - 0.5 * p clockwise; beyond, the other."""
    t1, t2 = thresholds(p)
    assert (t1, t2) == (1.0 - p, 1.0 - 0.5 * p)
    below = float(np.nextafter(t1, 0.0))
    assert slipped_action(a, p, below) == a
    if t1 < 1.0:
        assert slipped_action(a, p, t1) == ((a + 1) % 4 if t1 < t2 else (a + 3) % 4)
    if t2 < 1.0:
        assert slipped_action(a, p, t2) == (a + 3) % 4
        if float(np.nextafter(t2, 0.0)) >= t1:
            assert slipped_action(a, p, float(np.nextafter(t2, 0.0))) == (a + 1) % 4


@given(st.lists(st.tuples(actions, unit_draws), min_size=0, max_size=30), slips)
def test_slipped_actions_is_slipped_action_elementwise(
    pairs: list[tuple[int, float]], p: float
) -> None:
    """E-2: the array form gives the executed action of the scalar rule, entry by entry."""
    a = np.array([x for x, _ in pairs], dtype=np.int64)
    u = np.array([y for _, y in pairs], dtype=np.float64)
    expected = [slipped_action(int(x), p, float(y)) for x, y in zip(a, u, strict=True)]
    assert slipped_actions(a, p, u).tolist() == expected


# ---------------------------------------------------------------- the outcome tables


@budget(0.2)
@given(worlds(), slips)
def test_outcome_tables_list_the_three_executed_actions_and_their_probabilities(
    world: World, p: float
) -> None:
    """E-2: outcome j of (s, a) is the table entry of (a + (0, 1, 3)[j]) % 4, prob 1-p, p/2, p/2."""
    dyn = _random_dynamics(world.text)
    tables = outcome_distribution(dyn, p)
    n = dyn.n_states
    assert tables.executed.tolist() == [[a, (a + 1) % 4, (a + 3) % 4] for a in range(4)]
    assert tables.probability.tolist() == [1.0 - p, 0.5 * p, 0.5 * p]
    assert abs(float(tables.probability.sum()) - 1.0) <= 2.0**-52
    for name in ("next_state", "reward", "terminal", "picked"):
        table = getattr(tables, name)
        assert table.shape == (n, 4, 3)
        base = getattr(dyn, name)
        for a in range(4):
            for j, k in enumerate((0, 1, 3)):
                assert np.array_equal(table[:, a, j], base[:, (a + k) % 4])
    expected = sum(tables.probability[j] * tables.reward[:, :, j] for j in range(3))
    assert np.allclose(tables.expected_reward(), expected, rtol=0.0, atol=1e-15)


# ---------------------------------------------------------------- p = 0: shortest paths


def _steps_to_goal(dyn: Dynamics) -> np.ndarray:
    """The fewest steps from each state into the goal (inf if none), by backward relaxation."""
    d = np.where(dyn.terminal.any(axis=1), 1.0, np.inf)
    while True:
        via = np.where(dyn.terminal, 1.0, 1.0 + d[dyn.next_state]).min(axis=1)
        grown = np.minimum(d, via)
        if np.array_equal(grown, d):
            return d
        d = grown


def _shortest_path_policy(dyn: Dynamics) -> np.ndarray:
    """The lowest action that decreases the distance to the goal by one, in every state."""
    d = _steps_to_goal(dyn)
    after = np.where(dyn.terminal, 0.0, d[dyn.next_state])
    good = after == d[:, None] - 1.0
    return np.argmax(good, axis=1).astype(np.int64)


WORLDS = (*BUILTIN, "gw2@one-key", "gw2@keys-stay")
"""The five built-in worlds and the other two readings of I-10 on gw2."""


@pytest.mark.parametrize("name", WORLDS)
def test_without_slip_a_shortest_path_policy_returns_gamma_to_the_length_minus_one(
    name: str,
) -> None:
    """Eq. (E-2.2), p = 0: a shortest path of L steps returns gamma^(L-1) (+1.0 at the end)."""
    dyn = load_world(name)
    policy = _shortest_path_policy(dyn)
    length = dyn.optimal_length
    assert _steps_to_goal(dyn)[dyn.start] == length
    assert policy_return(dyn, policy, 0.0, GAMMA) == pytest.approx(GAMMA ** (length - 1), 1e-12)
    assert policy_goal_probability(dyn, policy, 0.0) == 1.0
    assert policy_expected_steps(dyn, policy, 0.0) == pytest.approx(length, rel=1e-12)


@pytest.mark.parametrize("name", WORLDS)
def test_without_slip_the_optimal_return_is_gamma_to_the_optimal_length_minus_one(
    name: str,
) -> None:
    """E-2, p = 0: v*(start) = gamma^(optimal_length - 1), and the optimal policy attains it."""
    dyn = load_world(name)
    expected = GAMMA ** (dyn.optimal_length - 1)
    solution = solve_optimal(dyn, 0.0, GAMMA)
    assert solution.value == pytest.approx(expected, rel=1e-12)
    assert optimal_return(dyn, 0.0, GAMMA) == solution.value
    policy = optimal_policy(dyn, 0.0, GAMMA)
    assert policy_expected_steps(dyn, policy, 0.0) == pytest.approx(dyn.optimal_length, 1e-12)


# ---------------------------------------------------------------- p > 0: Monte Carlo


@dataclass(frozen=True)
class Sample:
    """Monte Carlo episodes of a policy: returns, whether each reached the goal, lengths."""

    returns: np.ndarray
    reached: np.ndarray
    steps: np.ndarray


def _simulate(
    dyn: Dynamics,
    policy: np.ndarray,
    p: float,
    gamma: float,
    episodes: int,
    horizon: int,
    seed: int,
) -> Sample:
    """Run ``episodes`` episodes side by side for at most ``horizon`` steps, one u per step."""
    rng = np.random.default_rng(seed)
    s = np.full(episodes, dyn.start, dtype=np.int64)
    alive = np.ones(episodes, dtype=np.bool_)
    returns = np.zeros(episodes)
    steps = np.zeros(episodes, dtype=np.int64)
    discount = 1.0
    for _ in range(horizon):
        if not alive.any():
            break
        a = slipped_actions(policy[s], p, rng.random(episodes))
        returns += np.where(alive, discount * dyn.reward[s, a], 0.0)
        steps += alive
        alive &= ~dyn.terminal[s, a]
        s = dyn.next_state[s, a]
        discount *= gamma
    return Sample(returns, ~alive, steps)


EPISODES = 4000
HORIZON = 400
"""gamma^400 / (1 - gamma) < 1e-17 for gamma = 0.9: the truncation bias of the returns."""


@budget(0.05)
@given(worlds(), st.sampled_from([0.1, 0.3]), st.integers(0, 2**32 - 1))
def test_the_exact_return_agrees_with_monte_carlo_sampling(
    world: World, p: float, seed: int
) -> None:
    """Eq. (E-2.2), checked by sampling: policy_return within 5 standard errors of the mean.

    Also the goal probability: the fraction of episodes ending within the horizon is at most
    it (+5 SE) and, when every reachable state can terminate, at least it - E[T] / horizon
    (Markov's inequality) - 5 SE.
    """
    dyn = _random_dynamics(world.text)
    policy = _random_policy(dyn, seed)
    sample = _simulate(dyn, policy, p, GAMMA, EPISODES, HORIZON, seed)
    bias = GAMMA**HORIZON / (1.0 - GAMMA)
    se = float(sample.returns.std(ddof=1)) / math.sqrt(EPISODES)
    exact = policy_return(dyn, policy, p, GAMMA)
    assert abs(float(sample.returns.mean()) - exact) <= 5.0 * se + bias + 1e-12
    h = policy_goal_probability(dyn, policy, p)
    frac = float(sample.reached.mean())
    se_h = math.sqrt(max(frac * (1.0 - frac), 1e-12) / EPISODES)
    assert frac <= h + 5.0 * se_h + 1e-12
    mean_steps = policy_expected_steps(dyn, policy, p)
    if math.isfinite(mean_steps):
        assert frac >= h - mean_steps / HORIZON - 5.0 * se_h - 1e-12


# ---------------------------------------------------------------- optimality


@budget(0.2)
@given(worlds(), slips, gammas, st.integers(0, 2**32 - 1))
def test_the_optimal_return_dominates_the_return_of_any_policy(
    world: World, p: float, gamma: float, seed: int
) -> None:
    """Eq. (E-2.2): optimal_return >= a random policy's return; the optimal policy attains it."""
    dyn = _random_dynamics(world.text)
    best = optimal_return(dyn, p, gamma)
    assert best >= policy_return(dyn, _random_policy(dyn, seed), p, gamma) - 1e-12
    attained = policy_return(dyn, optimal_policy(dyn, p, gamma), p, gamma)
    assert attained == pytest.approx(best, rel=0.0, abs=1e-12)


@budget(0.2)
@given(worlds(), slips, gammas)
def test_the_optimal_values_satisfy_the_bellman_optimality_equation(
    world: World, p: float, gamma: float
) -> None:
    """E-2: v*(s) = max_a [r(s, a) + gamma E v*(s')] to 1e-12 on every reachable state."""
    dyn = _random_dynamics(world.text)
    solution = solve_optimal(dyn, p, gamma)
    tables = outcome_distribution(dyn, p)
    states = solution.states
    assert np.array_equal(states, reachable_states(tables))
    q = action_values(tables, solution.values, gamma)[states]
    assert np.all(np.isfinite(q))
    assert np.max(np.abs(q.max(axis=1) - solution.values[states])) <= 1e-12
    assert np.array_equal(q, solution.q[states])
    chosen = q[np.arange(states.size), solution.policy[states]]
    assert np.all(chosen >= q.max(axis=1) - 1e-12)


@budget(0.2)
@given(worlds(), slips, gammas)
def test_policy_iteration_from_the_expected_rewards_reaches_the_same_optimum(
    world: World, p: float, gamma: float
) -> None:
    """E-2: without the warm start (many rounds of policy iteration) v* is the same to 1e-12."""
    dyn = _random_dynamics(world.text)
    cold = solve_optimal(dyn, p, gamma, warm_sweeps=0)
    warm = solve_optimal(dyn, p, gamma)
    states = warm.states
    assert np.max(np.abs(cold.values[states] - warm.values[states])) <= 1e-12
    tables = outcome_distribution(dyn, p)
    q = action_values(tables, cold.values, gamma)[states]
    assert np.max(np.abs(q.max(axis=1) - cold.values[states])) <= 1e-12


@budget(0.2)
@given(worlds(), slips, gammas)
def test_slip_never_raises_the_optimal_return(world: World, p: float, gamma: float) -> None:
    """E-2: v*_p(start) <= v*_0(start): a slipping agent controls less than a sure-footed one."""
    dyn = _random_dynamics(world.text)
    assert optimal_return(dyn, p, gamma) <= optimal_return(dyn, 0.0, gamma) + 1e-12


@given(st.lists(st.lists(st.integers(-2, 2).map(float), min_size=4, max_size=4), min_size=1))
def test_greedy_policy_takes_the_lowest_index_among_tied_maxima(rows: list[list[float]]) -> None:
    """E-2: greedy_policy(q)[s] is the first a with q[s, a] = max_b q[s, b]."""
    expected = [row.index(max(row)) for row in rows]
    assert greedy_policy(np.array(rows)).tolist() == expected


# ---------------------------------------------------------------- absorption: closed forms


TRAP = "S.G\n...\n"
"""A trap under the policy below: from the bottom row it never goes back up."""


def _trap_policy(dyn: Dynamics) -> np.ndarray:
    """East on the top row, south (a bump; the slips move along the row) on the bottom row."""
    policy = np.zeros(dyn.n_states, dtype=np.int64)
    for x in range(3):
        policy[dyn.state_index(x, 0)] = 1
        policy[dyn.state_index(x, 1)] = 2
    return policy


@given(slips)
def test_a_trap_gives_the_closed_form_goal_probability_and_infinite_steps(p: float) -> None:
    """E-2: the trap world enters the goal with probability ((1-p)/(1-p/2))^2; steps inf if p>0."""
    dyn = build_dynamics(parse_map(TRAP, "trap"))
    policy = _trap_policy(dyn)
    closed_form = ((1.0 - p) / (1.0 - 0.5 * p)) ** 2
    assert policy_goal_probability(dyn, policy, p) == pytest.approx(closed_form, abs=1e-12)
    steps = policy_expected_steps(dyn, policy, p)
    # a p so small that 0.5 * p rounds to 0.0 (p = 5e-324) gives the slips probability 0.0
    assert steps == (2.0 if 0.5 * p == 0.0 else math.inf)


@given(slips, gammas)
def test_a_policy_that_never_moves_never_reaches_the_goal(p: float, gamma: float) -> None:
    """E-2: bumping forever returns -1/(1-gamma), reaches the goal with probability 0."""
    dyn = build_dynamics(parse_map("S.G\n", "row"))
    policy = np.full(dyn.n_states, 3, dtype=np.int64)  # west; the slips bump north and south
    assert policy_return(dyn, policy, p, gamma) == pytest.approx(-1.0 / (1.0 - gamma), 1e-12)
    assert policy_goal_probability(dyn, policy, p) == 0.0
    assert policy_expected_steps(dyn, policy, p) == math.inf


# ---------------------------------------------------------------- validation


BAD_P = [-0.1, 1.0, math.nan, math.inf, True, "0.1", None]


@pytest.mark.parametrize("p", BAD_P, ids=repr)
def test_a_slip_probability_outside_zero_one_raises_parameter_error(p: object) -> None:
    """E-2: p must be a finite real number (not a bool) with 0 <= p < 1, everywhere."""
    dyn = build_dynamics(parse_map("S.G\n", "row"))
    policy = np.zeros(dyn.n_states, dtype=np.int64)
    calls = [
        lambda: slip_probability(p),
        lambda: slipped_action(0, p, 0.5),  # type: ignore[arg-type]
        lambda: slipped_actions(np.zeros(1, dtype=np.int64), p, np.zeros(1)),  # type: ignore[arg-type]
        lambda: outcome_distribution(dyn, p),  # type: ignore[arg-type]
        lambda: policy_return(dyn, policy, p, 0.9),  # type: ignore[arg-type]
        lambda: policy_goal_probability(dyn, policy, p),  # type: ignore[arg-type]
        lambda: policy_expected_steps(dyn, policy, p),  # type: ignore[arg-type]
        lambda: optimal_return(dyn, p, 0.9),  # type: ignore[arg-type]
    ]
    for call in calls:
        with pytest.raises(ParameterError, match=r"^p must "):
            call()


def test_the_messages_name_the_value_and_the_range() -> None:
    """E-2: the messages say p's valid range [0.0, 1.0) and the offending value."""
    with pytest.raises(ParameterError, match=r"^p must lie in \[0\.0, 1\.0\), got 1\.0$"):
        slip_probability(1.0)
    with pytest.raises(ParameterError, match=r"got True of type bool$"):
        slip_probability(True)
    with pytest.raises(ParameterError, match=r"got nan$"):
        slip_probability(math.nan)
    assert slip_probability(0) == 0.0 and isinstance(slip_probability(np.float32(0.5)), float)


@pytest.mark.parametrize(
    ("action", "u"), [(-1, 0.5), (4, 0.5), (True, 0.5), (1.0, 0.5), (0, 1.0), (0, -0.1)]
)
def test_slipped_action_refuses_a_bad_action_or_draw(action: object, u: object) -> None:
    """E-2: the action must be an integer in 0..3 and u must lie in [0, 1)."""
    with pytest.raises(ParameterError):
        slipped_action(action, 0.1, u)  # type: ignore[arg-type]


def test_bad_policies_and_gammas_are_refused() -> None:
    """E-2: a policy of the wrong shape, dtype or actions raises ArrayError; gamma 1.0 too."""
    dyn = build_dynamics(parse_map("S.G\n", "row"))
    n = dyn.n_states
    for policy in (np.zeros(n + 1, dtype=np.int64), np.zeros(n), np.full(n, 4), [0] * (n - 1)):
        with pytest.raises(ArrayError):
            policy_return(dyn, policy, 0.1, 0.9)
    with pytest.raises(ParameterError, match=r"^gamma must lie in"):
        policy_return(dyn, np.zeros(n, dtype=np.int64), 0.1, 1.0)
    with pytest.raises(ParameterError, match=r"^gamma must lie in"):
        optimal_return(dyn, 0.1, 1.0)
    with pytest.raises(ParameterError, match=r"^tol must"):
        optimal_return(dyn, 0.1, 0.9, tol=-1.0)
    with pytest.raises(ParameterError, match=r"^warm_sweeps must"):
        solve_optimal(dyn, 0.1, 0.9, warm_sweeps=-1)
    with pytest.raises(ArrayError):
        greedy_policy(np.array([[0.0, math.nan]]))


def test_slipped_actions_refuses_bad_arrays() -> None:
    """Eq. (E-2.1), the array form: shapes, actions and draws are checked, each by name."""
    a, u = np.array([0, 1, 2, 3]), np.array([0.1, 0.2, 0.3, 0.4])
    with pytest.raises(ArrayError, match=r"^actions has shape \(4,\) but u has shape \(3,\)"):
        slipped_actions(a, 0.1, u[:3])
    for bad in (np.array([0, 1, 2, 4]), np.array([-1, 1, 2, 3])):
        with pytest.raises(ArrayError, match=r"^actions must lie in 0\.\.3"):
            slipped_actions(bad, 0.1, u)
    for draw in (1.0, -0.1, float("nan"), 2.0):
        with pytest.raises(ArrayError, match=r"^u must lie in \[0\.0, 1\.0\)"):
            slipped_actions(a, 0.1, np.array([0.1, 0.2, 0.3, draw]))
    with pytest.raises(ParameterError, match=r"^u must"):
        slipped_action(0, 0.1, 1.0)


def test_slipped_actions_switch_exactly_at_the_thresholds() -> None:
    """Eq. (E-2.1), the array form: u = t1 slips clockwise and u = t2 counter-clockwise."""
    t1, t2 = thresholds(0.1)
    u = np.array([np.nextafter(t1, 0.0), t1, np.nextafter(t2, 0.0), t2])
    assert slipped_actions(np.zeros(4, dtype=np.int64), 0.1, u).tolist() == [0, 1, 1, 3]


def test_expected_reward_weighs_each_outcome_by_its_probability() -> None:
    """Eq. (E-2.2)'s r_pi: r(s, a) = (1-p) r(s, a) + p/2 r(s, a+1) + p/2 r(s, a+3)."""
    dyn = load_world("gw3")
    tables = outcome_distribution(dyn, 0.3)
    r = dyn.reward
    want = 0.7 * r + 0.15 * np.roll(r, -1, axis=1) + 0.15 * np.roll(r, -3, axis=1)
    assert np.allclose(tables.expected_reward(), want, rtol=0, atol=1e-15)
    assert not np.allclose(np.roll(r, -1, axis=1), np.roll(r, -3, axis=1))


def test_slip_tables_are_frozen_and_need_four_actions() -> None:
    """Eq. (E-2.1): the tables are immutable, and a world without 4 actions is refused."""
    import dataclasses

    dyn = load_world("gw2")
    tables = outcome_distribution(dyn, 0.1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        tables.p = 0.2  # type: ignore[misc]
    three = dataclasses.replace(
        dyn,
        next_state=dyn.next_state[:, :3],
        reward=dyn.reward[:, :3],
        terminal=dyn.terminal[:, :3],
        picked=dyn.picked[:, :3],
    )
    with pytest.raises(ArrayError, match=r"^the slip needs 4 actions .* got 3"):
        outcome_distribution(three, 0.1)
