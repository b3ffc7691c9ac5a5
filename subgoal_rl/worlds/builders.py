"""Worlds of any size, for the scaling study: a corridor of K keys in series and open rooms.

A corridor is stitched from the ASCII tiles below, laid side by side inside a wall boundary:
the start tile, K room tiles, the goal tile. Tile legend: ``#`` wall, ``.`` floor, ``S`` start,
``G`` goal, ``k`` the key of its room, ``D`` the door of its room (opened by that key only);
the rooms' keys are numbered 1, 2, ... from the left. A corridor is a :class:`GridMap` rather
than a map file because the map format writes keys 1-9 only. An open room is a map text.
"""

from __future__ import annotations

from collections.abc import Sequence

from subgoal_rl.errors import MapError
from subgoal_rl.worlds.maps import GridMap

Tile = tuple[str, ...]
"""The rows of a tile, all of one height across the tiles of a world."""

CORRIDOR_START: Tile = ("...", ".S.", "...")
"""The corridor's first tile: the start in the middle of three columns."""

CORRIDOR_ROOM: Tile = ("...#", ".k.D", "...#")
"""One room: three columns with the key in the middle, then a wall column holding the door."""

CORRIDOR_GOAL: Tile = ("..", ".G", "..")
"""The corridor's last tile: the goal in the middle row, next to the east wall."""

_FLOOR = str.maketrans("SGkD", "....")
"""Every mark of a tile is a floor cell of the grid (its meaning is in the GridMap fields)."""


def stitch(name: str, tiles: Sequence[Tile]) -> GridMap:
    """Lay tiles side by side, west to east, inside a wall boundary.

    Args:
        name: the world's name.
        tiles: the tiles, each with the same number of rows; one ``S`` and one ``G`` in all.

    Returns:
        The grid: tile cell (x, y) of the j-th column of the strip is grid cell (1 + j, 1 + y);
        each tile holding a ``k`` adds the next key id, which opens that tile's ``D`` cells.

    Raises:
        MapError: no start or no goal among the tiles.
    """
    start = goal = None
    keys: dict[int, tuple[int, int]] = {}
    doors: dict[tuple[int, int], frozenset[int]] = {}
    x0, key = 1, 0
    for tile in tiles:
        key += any("k" in row for row in tile)
        for y, row in enumerate(tile, start=1):
            for dx, mark in enumerate(row):
                cell = (x0 + dx, y)
                if mark == "S":
                    start = cell
                elif mark == "G":
                    goal = cell
                elif mark == "k":
                    keys[key] = cell
                elif mark == "D":
                    doors[cell] = frozenset({key})
        x0 += len(tile[0])
    if start is None or goal is None:
        raise MapError(f"{name}: the tiles need one start 'S' and one goal 'G'")
    inner = ["".join(tile[y] for tile in tiles).translate(_FLOOR) for y in range(len(tiles[0]))]
    wall = "#" * (x0 + 1)
    rows = (wall, *(f"#{row}#" for row in inner), wall)
    return GridMap(name=name, rows=rows, start=start, goal=goal, keys=keys, doors=doors, text="")


def corridor_world(keys: int) -> GridMap:
    """A corridor with ``keys`` keys in series: key k lies in room k, before door k (key k opens).

    Three rows inside the boundary: the start at the left, then K rooms (:data:`CORRIDOR_ROOM`),
    then the goal; 4K + 7 columns in all. The state space is 2^K * width * 5 cells, so K is
    bounded by the memory of the K + 1 tables: (K + 1) * 2^K * cells * 4 actions * 8 bytes.
    """
    return stitch(f"corridor{keys}", [CORRIDOR_START, *[CORRIDOR_ROOM] * keys, CORRIDOR_GOAL])


def open_map(size: int) -> str:
    """A size x size room (walls around it), start at the top left, goal at the bottom right."""
    inner = size - 2
    rows = ["#" * size]
    for y in range(inner):
        row = ["."] * inner
        if y == 0:
            row[0] = "S"
        if y == inner - 1:
            row[-1] = "G"
        rows.append("#" + "".join(row) + "#")
    rows.append("#" * size)
    return "\n".join(rows) + "\n"
