"""Key/door grid worlds: ASCII map files, their loader and the dynamics tables."""

from subgoal_rl.worlds.dynamics import ACTIONS, Dynamics, build_dynamics, load_world
from subgoal_rl.worlds.maps import BUILTIN, BUILTIN_NAMES, COST_WORLDS, GridMap, load_map, parse_map

__all__ = [
    "ACTIONS",
    "BUILTIN",
    "BUILTIN_NAMES",
    "COST_WORLDS",
    "Dynamics",
    "GridMap",
    "build_dynamics",
    "load_map",
    "load_world",
    "parse_map",
]
