"""The problems of the worked examples and of the baseline comparison, with their detectors.

A :class:`Problem` names an environment (made on demand), the detector of every subgoal that
its subgoal graphs use, the tabular state and actions, and its subgoal structures: ``correct``
(the subgoals a good teacher gives), ``wrong`` (a subgoal off the shortest path) and
``wrong-correct`` (the wrong one upstream of the correct ones, as the paper's Fig. 7 (d)).

- ``gw1`` ... ``gw2two``: the built-in worlds, subgoals ``keyK``; the environment is
  :class:`~subgoal_rl.gym.envs.GridWorldEnv` itself (the learner's 200-step cap is the
  registered ids' ``TimeLimit``; the wrappers would only cost time).
- ``taxi``: Gymnasium's ``Taxi-v4`` as registered (-1 a step, -10 an illegal pickup or
  drop-off, +20 the delivery). Subgoal ``pickup`` "the passenger gets into the taxi"; wrong
  subgoal ``depot`` "the taxi drives into a depot that is neither the passenger's nor the
  destination while the passenger waits".
- ``taxi-paper``: the same, its rewards mapped to the paper's convention (+1 the delivery,
  -1 an illegal action, 0 otherwise: the goal is the only positive reward).
- ``gw1-cost`` ... ``gw2two-cost``: those worlds with a step cost of 0.01 taken from every
  reward, for extension E-1 (``spec/extensions.md``). The environment is the world's
  :class:`~subgoal_rl.gym.envs.GridWorldEnv` in a ``TransformReward``; ``world`` names the
  built-in map of the same name (``!cost 0.01``), so the engines run every method but
  shaping from its tables, checked identical to the adapter on the environment.
- ``frozenlake8``: Gymnasium's ``FrozenLake-v1`` 8x8, slippery (each move goes the intended
  way or to either side, 1/3 each), with two wrappers (:func:`make_frozenlake`): a hole ends
  the episode as a truncation, and only the first reset takes the seed. Subgoal ``east``
  "the agent enters cell (3, 7)", on the east edge, where the optimal policy passes in about
  87 % of its episodes; wrong subgoal ``southwest`` "the agent enters cell (7, 0)", the
  bottom-left corner, which the optimal policy visits in 0.3 % of its episodes (both for
  the policy optimal at gamma 0.9). Stochastic: no optimal episode length; measured by the
  exact return of the greedy policy (:mod:`subgoal_rl.gym.evaluation`).
- ``doorkey5``, ``doorkey6``: Minigrid ``MiniGrid-DoorKey-5x5-v0`` / ``6x6``, tabular state
  (x, y, direction, carrying, door state) from the unwrapped env, actions left, right,
  forward, pickup, toggle. Subgoals ``key`` "the key is picked up", ``door`` "the door is
  opened"; wrong subgoal ``corner`` "the agent walks into the bottom-left cell (1, size-2)".

Every reset uses the run's seed, so each seed is one fixed layout (start, passenger and
destination; wall, door and key); FrozenLake's layout is fixed, and its seed is given once.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any, SupportsFloat

import gymnasium

from subgoal_rl.gym.adapter import Detector, Env, StateKey
from subgoal_rl.gym.envs import ENV_IDS, GridWorldEnv, key_detector
from subgoal_rl.worlds import BUILTIN, load_world

STRUCTURES = ("correct", "wrong", "wrong-correct")
"""The subgoal structures of every problem (a problem may lack some)."""


@dataclass(frozen=True)
class Problem:
    """One learning problem of the examples and baselines.

    Attributes:
        name: the short name (``gw2``, ``taxi``, ``doorkey5`` ...).
        title: a line for tables.
        make_env: makes a fresh environment.
        detectors: the detector of every subgoal name the structures use.
        structures: structure label -> subgoal graph text.
        wrong: the subgoal names that are wrong (off every shortest path).
        state_key: the tabular state, None for a Discrete observation.
        actions: the actions learnt over, None for all.
        episodes: the fixed horizon (c and d are reported after it).
        max_episodes: learning goes on past ``episodes`` until optimal, up to this many.
        world: the built-in world name, if it is one (then the reference engine runs every
            method but shaping; the adapter is checked identical to it there).
        stochastic: the environment's moves are random: no optimal episode length, every
            trial runs its ``episodes``.
    """

    name: str
    title: str
    make_env: Callable[[], Env]
    detectors: Mapping[str, Detector]
    structures: Mapping[str, str]
    wrong: tuple[str, ...]
    state_key: StateKey | None = None
    actions: tuple[int, ...] | None = None
    episodes: int = 300
    max_episodes: int = 3000
    world: str | None = field(default=None)
    stochastic: bool = False


TAXI_DEPOTS = ((0, 0), (0, 4), (4, 0), (4, 3))
"""The (row, column) of Taxi's depots R, G, Y, B (passenger location / destination 0..3)."""
IN_TAXI = 4
"""Taxi's passenger location while the passenger rides in the taxi."""


def taxi_decode(s: int) -> tuple[int, int, int, int]:
    """Taxi's state index as (taxi row, taxi column, passenger location, destination).

    The inverse of Taxi's ``((row * 5 + col) * 5 + passenger) * 4 + destination``.
    """
    s, destination = divmod(s, 4)
    s, passenger = divmod(s, 5)
    row, col = divmod(s, 5)
    return row, col, passenger, destination


def taxi_pickup(x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
    """Subgoal ``pickup``: the passenger gets into the taxi on this transition."""
    return taxi_decode(x)[2] != IN_TAXI and taxi_decode(x_next)[2] == IN_TAXI


def taxi_wrong_depot(x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
    """Wrong subgoal ``depot``: the taxi drives into a depot that is neither the passenger's
    nor the destination, while the passenger waits."""
    row, col, passenger, destination = taxi_decode(x_next)
    here = (row, col)
    return (
        passenger != IN_TAXI
        and here in TAXI_DEPOTS
        and here not in (TAXI_DEPOTS[passenger], TAXI_DEPOTS[destination])
        and taxi_decode(x)[:2] != here
    )


def paper_reward(reward: Any) -> float:
    """Taxi's rewards in the paper's convention: +20 -> 1.0, -10 -> -1.0, else 0.0."""
    return {20.0: 1.0, -10.0: -1.0}.get(float(reward), 0.0)


def make_taxi(paper_rewards: bool = False) -> Env:
    """Gymnasium's Taxi-v4 (200-step limit), optionally with :func:`paper_reward`."""
    env: Env = gymnasium.make("Taxi-v4")
    if paper_rewards:
        env = gymnasium.wrappers.TransformReward(env, paper_reward)
    return env


DOOR_OPEN, DOOR_CLOSED, DOOR_LOCKED = 0, 1, 2
DOORKEY_ACTIONS = (0, 1, 2, 3, 5)
"""Minigrid's left, right, forward, pickup and toggle (drop and done are not needed)."""


def doorkey_state(obs: Any, env: Any) -> Hashable:
    """The tabular state of a DoorKey env: (x, y, direction, carrying, door state).

    Read from the unwrapped env, not from the image; the door state is 0 open, 1 closed,
    2 locked. With the actions of :data:`DOORKEY_ACTIONS` the key is never dropped, so it is
    either carried or where the layout put it.
    """
    u = env.unwrapped
    door = next(obj for obj in u.grid.grid if obj is not None and obj.type == "door")
    state = DOOR_OPEN if door.is_open else DOOR_LOCKED if door.is_locked else DOOR_CLOSED
    x, y = (int(v) for v in u.agent_pos)
    return (x, y, int(u.agent_dir), u.carrying is not None, state)


def doorkey_key(x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
    """Subgoal ``key``: the key is picked up on this transition."""
    return not x[3] and bool(x_next[3])


def doorkey_door(x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
    """Subgoal ``door``: the door opens on this transition."""
    return bool(x[4] != DOOR_OPEN and x_next[4] == DOOR_OPEN)


def doorkey_corner(size: int) -> Detector:
    """Wrong subgoal ``corner``: the agent walks into the bottom-left cell (1, size - 2).

    That cell is in the key's room, the corner farthest from the goal; on seeds 0..9 of both
    sizes the shortest episode through it is 2 to 8 steps longer than the shortest one.

    Args:
        size: the grid size of the DoorKey env (5 or 6).

    Returns:
        The detector.
    """
    corner = (1, size - 2)

    def detect(x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
        return tuple(x_next[:2]) == corner and tuple(x[:2]) != corner

    return detect


def make_doorkey(size: int) -> Env:
    """Minigrid's ``MiniGrid-DoorKey-{size}x{size}-v0`` (importing minigrid registers it)."""
    importlib.import_module("minigrid")
    env: Env = gymnasium.make(f"MiniGrid-DoorKey-{size}x{size}-v0")
    return env


def _world_problem(world: str) -> Problem:
    dyn = load_world(world)
    keys = {f"key{k}": key_detector(k) for k in dyn.grid.key_ids}
    if world == "gw1":
        structures = {"correct": "key1 -> key2 -> F"}
        wrong: tuple[str, ...] = ()
    else:
        structures = {
            "correct": "key1 -> F",
            "wrong": "key2 -> F",
            "wrong-correct": "key2 -> key1 -> F",
        }
        wrong = ("key2",)
    episodes, max_episodes = (2000, 20000) if world == "gw1" else (1000, 3000)
    return Problem(
        name=world,
        title=f"{world} ({ENV_IDS[world]})",
        make_env=lambda: GridWorldEnv(world),
        detectors=keys,
        structures=structures,
        wrong=wrong,
        episodes=episodes,
        max_episodes=max_episodes,
        world=world,
    )


STEP_COST = 0.01
"""The step cost of the ``-cost`` variants of the built-in worlds (subtracted from every reward;
the ``!cost 0.01`` of their maps ``gw1-cost.txt`` ...)."""


def make_costly_world(world: str) -> Env:
    """A built-in world's :class:`GridWorldEnv` with :data:`STEP_COST` taken from every reward.

    Moves then give -0.01, bumps -1.01 and entering the goal 0.99: the optimal path is the
    paper's, but Q is negative wherever it learnt only costs (``spec/extensions.md``, E-1).
    """
    env: Env = gymnasium.wrappers.TransformReward(GridWorldEnv(world), _minus_step_cost)
    return env


def _minus_step_cost(reward: SupportsFloat) -> float:
    return float(reward) - STEP_COST


def _costly_problem(world: str) -> Problem:
    plain = _world_problem(world)
    return replace(
        plain,
        name=f"{world}-cost",
        title=f"{plain.title}, {STEP_COST} a step",
        make_env=partial(make_costly_world, world),
        world=f"{world}-cost",
    )


def _taxi_problem(paper_rewards: bool) -> Problem:
    return Problem(
        name="taxi-paper" if paper_rewards else "taxi",
        title="Taxi-v4, paper reward convention" if paper_rewards else "Taxi-v4",
        make_env=lambda: make_taxi(paper_rewards),
        detectors={"pickup": taxi_pickup, "depot": taxi_wrong_depot},
        structures={
            "correct": "pickup -> F",
            "wrong": "depot -> F",
            "wrong-correct": "depot -> pickup -> F",
        },
        wrong=("depot",),
    )


def _doorkey_problem(size: int) -> Problem:
    return Problem(
        name=f"doorkey{size}",
        title=f"MiniGrid-DoorKey-{size}x{size}-v0",
        make_env=lambda: make_doorkey(size),
        detectors={"key": doorkey_key, "door": doorkey_door, "corner": doorkey_corner(size)},
        structures={
            "correct": "key -> door -> F",
            "wrong": "corner -> F",
            "wrong-correct": "corner -> key -> door -> F",
        },
        wrong=("corner",),
        state_key=doorkey_state,
        actions=DOORKEY_ACTIONS,
        max_episodes=1500,
    )


class HolesTruncate(gymnasium.Wrapper[Any, Any, Any, Any]):
    """A termination without reward (a hole of FrozenLake) is reported as a truncation.

    The adapter reads a termination as reaching the goal (the greedy rollout's success, r_F of
    E-1). Learning is unchanged: no step starts in a hole, so its rows stay zero, and the
    bootstrap of a truncation, r + gamma max_a Q(hole, a) = r + 0.0, is the terminal target r.
    """

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """``env.step``; terminated with reward 0 becomes truncated."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated and float(reward) == 0.0:
            return obs, reward, False, True, info
        return obs, reward, terminated, truncated, info


class SeedOnce(gymnasium.Wrapper[Any, Any, Any, Any]):
    """Only the first reset takes its seed: the environment's random stream then runs on.

    The adapter resets every episode with the run's seed (one fixed layout per run); for an
    environment with random moves that would replay the same random numbers every episode.
    """

    def __init__(self, env: Env) -> None:
        """Wrap ``env``."""
        super().__init__(env)
        self._seeded = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        """``env.reset`` with ``seed`` the first time, without it afterwards."""
        first, self._seeded = not self._seeded, True
        return self.env.reset(seed=seed if first else None, options=options)


FROZENLAKE_EAST = 3 * 8 + 7
"""Cell (row 3, column 7) of FrozenLake 8x8: subgoal ``east``."""
FROZENLAKE_SOUTHWEST = 7 * 8 + 0
"""Cell (row 7, column 0) of FrozenLake 8x8: the wrong subgoal ``southwest``."""


def cell_detector(cell: int) -> Detector:
    """A subgoal "the agent enters ``cell``" of a toy-text environment with integer states."""

    def detect(x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
        return int(x_next) == cell and int(x) != cell

    return detect


def make_frozenlake() -> Env:
    """FrozenLake-v1 8x8, slippery, with :class:`HolesTruncate` and :class:`SeedOnce`."""
    env: Env = gymnasium.make("FrozenLake-v1", map_name="8x8", is_slippery=True)
    return SeedOnce(HolesTruncate(env))


def _frozenlake_problem() -> Problem:
    return Problem(
        name="frozenlake8",
        title="FrozenLake-v1 8x8, slippery",
        make_env=make_frozenlake,
        detectors={
            "east": cell_detector(FROZENLAKE_EAST),
            "southwest": cell_detector(FROZENLAKE_SOUTHWEST),
        },
        structures={
            "correct": "east -> F",
            "wrong": "southwest -> F",
            "wrong-correct": "southwest -> east -> F",
        },
        wrong=("southwest",),
        episodes=3000,
        max_episodes=3000,
        stochastic=True,
    )


PROBLEMS: dict[str, Callable[[], Problem]] = {
    **{world: partial(_world_problem, world) for world in BUILTIN},
    "taxi": partial(_taxi_problem, False),
    "taxi-paper": partial(_taxi_problem, True),
    "doorkey5": partial(_doorkey_problem, 5),
    "doorkey6": partial(_doorkey_problem, 6),
    **{f"{world}-cost": partial(_costly_problem, world) for world in BUILTIN},
    "frozenlake8": _frozenlake_problem,
}
"""Every problem by name (made on demand: Minigrid is imported only for DoorKey)."""
