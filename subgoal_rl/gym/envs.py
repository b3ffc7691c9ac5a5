"""The key/door grid worlds as Gymnasium environments (``subgoal_rl/GW2-v0`` and the others).

The observation is the state index of :mod:`subgoal_rl.worlds.dynamics`,
``s = (mask * height + y) * width + x``, so a tabular learner on the environment and the
reference engine on the tables index the same states. Actions 0 north, 1 east, 2 south, 3 west.
Every transition is read from the dynamics tables: nothing about the world is re-implemented.
The registered ids wrap the environment in Gymnasium's ``TimeLimit`` of 200 steps
(truncation, not termination: interpretation I-13).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, SupportsFloat, cast

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import subgoal_keys
from subgoal_rl.worlds import BUILTIN, Dynamics, load_world

MAX_EPISODE_STEPS = 200
"""The step cap of an episode in the paper's protocol (Section 3.1)."""

NAMESPACE = "subgoal_rl"
ENV_IDS: dict[str, str] = {
    "gw1": "subgoal_rl/GW1-v0",
    "gw2": "subgoal_rl/GW2-v0",
    "gw2x": "subgoal_rl/GW2X-v0",
    "gw3": "subgoal_rl/GW3-v0",
    "gw2two": "subgoal_rl/GW2Two-v0",
}
"""The registered Gymnasium id of each built-in world."""

CELL_PIXELS = 16
"""The side of one grid cell in ``rgb_array`` frames."""

_COLOURS: dict[str, tuple[int, int, int]] = {
    "#": (64, 64, 64),
    ".": (255, 255, 255),
    "S": (200, 220, 255),
    "G": (80, 200, 80),
    "key": (240, 200, 0),
    "door": (150, 90, 40),
    "agent": (220, 30, 30),
}


def event_names(picked: int) -> tuple[str, ...]:
    """The subgoal events of a transition: ``("keyK",)`` when key K is picked up, else ``()``.

    Args:
        picked: the key id picked up on the transition (0: none), as in ``Dynamics.picked``.

    Returns:
        The names of the events, in the form the subgoal graphs use (``keyK``).
    """
    return (f"key{picked}",) if picked else ()


def state_info(dynamics: Dynamics, s: int, picked: int = 0) -> dict[str, Any]:
    """The ``info`` dict of state ``s``: position, keys held and the events of the transition.

    Args:
        dynamics: the world's tables.
        s: the state index (after the transition).
        picked: the key id picked up on the transition into ``s`` (0: none).

    Returns:
        ``{"position": (x, y), "keys": sorted key ids held, "picked": picked,
        "events": event_names(picked)}``.
    """
    x, y, keys = dynamics.decode(s)
    return {
        "position": (x, y),
        "keys": tuple(sorted(keys)),
        "picked": picked,
        "events": event_names(picked),
    }


def ansi_frame(dynamics: Dynamics, s: int) -> str:
    """The text picture of state ``s``: the map with ``@`` for the agent, held keys removed.

    Args:
        dynamics: the world's tables.
        s: the state index.

    Returns:
        The map rows, then a line ``keys held: ...``, each line ending with a newline.
    """
    x, y, keys = dynamics.decode(s)
    grid = dynamics.grid
    rows = [list(row) for row in grid.rows]
    for k in keys:
        kx, ky = grid.keys[k]
        rows[ky][kx] = "."
    rows[y][x] = "@"
    held = ", ".join(str(k) for k in sorted(keys)) or "none"
    return "".join("".join(row) + "\n" for row in rows) + f"keys held: {held}\n"


def rgb_frame(dynamics: Dynamics, s: int, cell: int = CELL_PIXELS) -> npt.NDArray[np.uint8]:
    """The picture of state ``s`` as an RGB array of shape (height*cell, width*cell, 3).

    Walls dark grey, floor white, start pale blue, goal green, keys not yet held yellow,
    doors brown, the agent a red square in the middle of its cell.

    Args:
        dynamics: the world's tables.
        s: the state index.
        cell: the side of one cell in pixels (>= 4).

    Returns:
        A fresh uint8 array.
    """
    x, y, keys = dynamics.decode(s)
    grid = dynamics.grid
    frame = np.empty((grid.height * cell, grid.width * cell, 3), dtype=np.uint8)
    for cy, row in enumerate(grid.rows):
        for cx, ch in enumerate(row):
            if ch.isdigit():
                colour = _COLOURS["." if int(ch) in keys else "key"]
            elif ch.isupper() and ch not in "SG":
                colour = _COLOURS["door"]
            else:
                colour = _COLOURS[ch]
            frame[cy * cell : (cy + 1) * cell, cx * cell : (cx + 1) * cell] = colour
    pad = cell // 4
    frame[y * cell + pad : (y + 1) * cell - pad, x * cell + pad : (x + 1) * cell - pad] = _COLOURS[
        "agent"
    ]
    return frame


class GridWorldEnv(gymnasium.Env[int, int]):
    """A key/door grid world of :mod:`subgoal_rl.worlds` as a Gymnasium environment.

    Observation: ``Discrete(n_states)``, the state index of the dynamics tables. Action:
    ``Discrete(4)`` (0 north, 1 east, 2 south, 3 west). Reward and termination are the
    tables' (+1.0 and terminated on entering the goal, -1.0 for a blocked move, else 0.0).
    ``info``: ``position`` (x, y), ``keys`` (sorted key ids held), ``picked`` (the key id
    picked up on this transition, 0 if none) and ``events`` (``("keyK",)`` or ``()``).
    The environment itself never truncates; the registered ids add a 200-step ``TimeLimit``.
    """

    metadata: dict[str, Any] = {"render_modes": ["ansi", "rgb_array"], "render_fps": 4}  # noqa: RUF012

    def __init__(self, world: str | Dynamics = "gw2", render_mode: str | None = None) -> None:
        """Build the environment of a world.

        Args:
            world: a built-in world name (``gw1`` ...), a map file path, or its dynamics.
            render_mode: None, ``"ansi"`` or ``"rgb_array"``.

        Raises:
            MapError: the world cannot be loaded.
            ParameterError: an unknown render mode.
        """
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ParameterError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self.dynamics = world if isinstance(world, Dynamics) else load_world(world)
        self.render_mode = render_mode
        self.observation_space = cast("spaces.Space[int]", spaces.Discrete(self.dynamics.n_states))
        self.action_space = cast("spaces.Space[int]", spaces.Discrete(self.dynamics.n_actions))
        self._next = self.dynamics.next_state.tolist()
        self._reward = self.dynamics.reward.tolist()
        self._terminal = self.dynamics.terminal.tolist()
        self._picked = self.dynamics.picked.tolist()
        self._infos: dict[tuple[int, int], dict[str, Any]] = {}
        self._s = self.dynamics.start

    @property
    def state(self) -> int:
        """The current state index."""
        return self._s

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        """Put the agent on the start cell with no keys.

        Args:
            seed: seeds ``np_random`` (the world itself is deterministic).
            options: unused.

        Returns:
            The start state index and its info.
        """
        super().reset(seed=seed)
        self._s = self.dynamics.start
        return self._s, self._info(self._s, 0)

    def _info(self, s: int, picked: int) -> dict[str, Any]:
        """A fresh copy of :func:`state_info` of (s, picked), computed once per pair."""
        info = self._infos.get((s, picked))
        if info is None:
            info = self._infos[s, picked] = state_info(self.dynamics, s, picked)
        return dict(info)

    def step(self, action: int) -> tuple[int, SupportsFloat, bool, bool, dict[str, Any]]:
        """Take one action.

        Args:
            action: 0 north, 1 east, 2 south, 3 west.

        Returns:
            (state index, reward, terminated, truncated=False, info).

        Raises:
            ParameterError: an action outside 0..3.
        """
        if not isinstance(action, int | np.integer) or not 0 <= action < self.dynamics.n_actions:
            raise ParameterError(
                f"action must be in 0..{self.dynamics.n_actions - 1}, got {action!r}"
            )
        s, a = self._s, int(action)
        self._s = self._next[s][a]
        picked = self._picked[s][a]
        return (
            self._s,
            self._reward[s][a],
            self._terminal[s][a],
            False,
            self._info(self._s, picked),
        )

    def render(self) -> str | npt.NDArray[np.uint8] | None:
        """The current frame: text for ``"ansi"``, an RGB array for ``"rgb_array"``, else None."""
        if self.render_mode == "ansi":
            return ansi_frame(self.dynamics, self._s)
        if self.render_mode == "rgb_array":
            return rgb_frame(self.dynamics, self._s)
        return None


def register_envs() -> tuple[str, ...]:
    """Register every built-in world with Gymnasium (idempotent: ids already there are kept).

    Returns:
        The registered ids, in the order of :data:`subgoal_rl.worlds.BUILTIN`.
    """
    for world in BUILTIN:
        env_id = ENV_IDS[world]
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="subgoal_rl.gym.envs:GridWorldEnv",
                kwargs={"world": world},
                max_episode_steps=MAX_EPISODE_STEPS,
            )
    return tuple(ENV_IDS[world] for world in BUILTIN)


def key_detector(key: int) -> Callable[[Any, int, Any, dict[str, Any]], bool]:
    """The detector of subgoal ``keyK``: the transition picks up key ``key`` (``info["picked"]``).

    Args:
        key: the key id K.

    Returns:
        ``(x, action, x_next, info) -> info["picked"] == key``.
    """

    def detect(x: Any, action: int, x_next: Any, info: dict[str, Any]) -> bool:
        return bool(info["picked"] == key)

    return detect


def key_detectors(
    graph: SubgoalGraph, dynamics: Dynamics
) -> dict[str, Callable[[Any, int, Any, dict[str, Any]], bool]]:
    """One key-pickup detector per subgoal ``keyK`` of the graph, for the adapter learner.

    Raises:
        GraphError: a subgoal that is not ``keyK`` or a key not on the map
            (:func:`subgoal_rl.learner.subgoal_keys`).
    """
    keys = subgoal_keys(graph, dynamics)
    return {name: key_detector(k) for name, k in zip(graph.subgoals, keys, strict=True)}
