"""Generated key/door tasks for the audit benchmark: maps as text, graphs, and their families.

A task is a map of two or three rooms and the subgoal graphs audited on it. Every draw comes
from :class:`~subgoal_rl.rng.SplitMix64` seeded by the task's generator seed, so a task is the
same on every platform and Python version. The ground truth of each subgoal is not decided
here: :mod:`subgoal_rl.audit.truth` computes it from the map's state graph.

The families (``docs/audit.md``, "The audit benchmark"):

- ``detour``: key 1 opens the door to the goal room; key 2 opens nothing and lies ``D`` steps
  off every shortest path, ``D`` drawn from :data:`DETOURS`. Graphs: key 2 alone, upstream,
  downstream and in parallel of key 1, and key 1 alone.
- ``wrong-door``: as ``detour``, but key 2 opens a door into a dead-end closet.
- ``needed``: one key on every shortest path (it opens the door to the goal room).
- ``on-path``: key 2 opens nothing but lies on a shortest path (redundant, not wrong).
- ``series``: three rooms; key 1 opens the first door and key 2 the second.
- ``parallel``: two keys open the same door; key 2 lies at least 2 steps farther.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from subgoal_rl.errors import ParameterError
from subgoal_rl.rng import SplitMix64
from subgoal_rl.worlds.dynamics import build_dynamics
from subgoal_rl.worlds.maps import parse_map

FAMILIES: tuple[str, ...] = ("detour", "wrong-door", "needed", "on-path", "series", "parallel")
"""The task families, in report order."""

DETOURS: tuple[int, ...] = (2, 4, 6, 8)
"""The detours (steps) of the wrong key of the ``detour`` and ``wrong-door`` families."""

WRONG_GRAPHS: tuple[str, ...] = (
    "key2 -> F",
    "key2 -> key1 -> F",
    "key1 -> key2 -> F",
    "key1 -> F; key2 -> F",
    "key1 -> F",
)
"""The graphs of a task with a correct key 1 and a second key 2."""


@dataclass(frozen=True)
class Task:
    """A generated task.

    Attributes:
        name: ``FAMILY-SEED``, the file stem of its map.
        family: one of :data:`FAMILIES`.
        seed: the generator seed.
        text: the map text (``spec/worlds.md`` legend).
        graphs: the subgoal graphs audited on it.
    """

    name: str
    family: str
    seed: int
    text: str
    graphs: tuple[str, ...]


class _Draw:
    """Integer draws from SplitMix64 (the multiply-shift map of a uniform in [0, 1))."""

    def __init__(self, seed: int) -> None:
        self._rng = SplitMix64(seed)

    def below(self, n: int) -> int:
        """An integer in [0, n)."""
        return min(int(self._rng.uniform() * n), n - 1)

    def between(self, low: int, high: int) -> int:
        """An integer in [low, high]."""
        return low + self.below(high - low + 1)

    def cell(self, cells: Sequence[tuple[int, int]]) -> tuple[int, int]:
        """One of ``cells``."""
        return cells[self.below(len(cells))]


class _Canvas:
    """A rectangle of walls to carve rooms, doors and items into."""

    def __init__(self, width: int, height: int) -> None:
        self.rows = [["#"] * width for _ in range(height)]

    def room(self, x0: int, y0: int, x1: int, y1: int) -> list[tuple[int, int]]:
        """Carve floor in [x0, x1] x [y0, y1] and return its cells, row by row."""
        cells = [(x, y) for y in range(y0, y1 + 1) for x in range(x0, x1 + 1)]
        for x, y in cells:
            self.rows[y][x] = "."
        return cells

    def put(self, cell: tuple[int, int], ch: str) -> None:
        """Set one cell."""
        self.rows[cell[1]][cell[0]] = ch

    def free(self, cells: Sequence[tuple[int, int]]) -> list[tuple[int, int]]:
        """The cells of ``cells`` that are still floor."""
        return [(x, y) for x, y in cells if self.rows[y][x] == "."]

    def text(self, directives: Sequence[str] = ()) -> str:
        """The map text, directives first."""
        return "".join(f"{d}\n" for d in directives) + "".join(
            "".join(row) + "\n" for row in self.rows
        )


@dataclass
class _Rooms:
    """Two rooms side by side (the left holds S, the right G) and a wall between them."""

    canvas: _Canvas
    left: list[tuple[int, int]]
    right: list[tuple[int, int]]
    height: int
    wall_x: int


def _two_rooms(draw: _Draw, closet: bool = False) -> _Rooms:
    """Two rooms 4-7 wide, 4-6 high, a wall column between; S, G and the door A placed."""
    w1, w2, h = draw.between(4, 7), draw.between(4, 7), draw.between(4, 6)
    extra = 2 if closet else 0
    canvas = _Canvas(w1 + w2 + 3, h + 2 + extra)
    left = canvas.room(1, 1, w1, h)
    right = canvas.room(w1 + 2, 1, w1 + w2 + 1, h)
    canvas.put((w1 + 1, draw.between(1, h)), "A")
    canvas.put(draw.cell(left), "S")
    canvas.put(draw.cell(right), "G")
    return _Rooms(canvas, left, right, h, w1 + 1)


def _detour(text: str, key: int) -> float:
    """The detour of a key on a map (by the ground truth's search)."""
    from subgoal_rl.audit.truth import key_truth

    return key_truth(build_dynamics(parse_map(text)), key).detour


def _detours(
    canvas: _Canvas, cells: Sequence[tuple[int, int]], ch: str, directives: Sequence[str] = ()
) -> dict[tuple[int, int], float]:
    """The detour of key ``ch`` placed on each free cell of ``cells`` (the canvas unchanged)."""
    out = {}
    for cell in canvas.free(cells):
        canvas.put(cell, ch)
        out[cell] = _detour(canvas.text(directives), int(ch))
        canvas.put(cell, ".")
    return out


def _place(
    draw: _Draw,
    canvas: _Canvas,
    options: dict[tuple[int, int], float],
    accept: Callable[[float], bool],
    ch: str,
) -> None:
    """Put ``ch`` on a cell drawn among the options whose detour is accepted.

    Raises:
        ParameterError: no option is accepted.
    """
    cells = [cell for cell, detour in options.items() if accept(detour)]
    if not cells:
        raise ParameterError(f"no cell for key {ch} meets the family's constraint")
    canvas.put(draw.cell(cells), ch)


def _wrong_key(draw: _Draw, closet: bool) -> str:
    rooms = _two_rooms(draw, closet)
    canvas = rooms.canvas
    canvas.put(draw.cell(canvas.free(rooms.left)), "1")
    directives: list[str] = []
    if closet:
        w1 = rooms.wall_x - 1
        canvas.room(1, rooms.height + 2, w1, rooms.height + 2)
        canvas.put((draw.between(1, w1), rooms.height + 1), "B")
    options = _detours(canvas, rooms.left + rooms.right, "2", directives)
    reachable = [d for d in DETOURS if d in options.values()]
    if not reachable:
        raise ParameterError(f"no cell gives key 2 a detour in {DETOURS}")
    target = reachable[draw.below(len(reachable))]
    _place(draw, canvas, options, lambda d: d == target, "2")
    return canvas.text(directives)


def _needed(draw: _Draw) -> str:
    rooms = _two_rooms(draw)
    rooms.canvas.put(draw.cell(rooms.canvas.free(rooms.left)), "1")
    return rooms.canvas.text()


def _between(a: tuple[int, int], b: tuple[int, int], c: tuple[int, int]) -> bool:
    """Whether c lies on a shortest walk from a to b in an open room (Manhattan distance)."""
    return abs(a[0] - c[0]) + abs(a[1] - c[1]) + abs(c[0] - b[0]) + abs(c[1] - b[1]) == abs(
        a[0] - b[0]
    ) + abs(a[1] - b[1])


def _on_path(draw: _Draw) -> tuple[str, tuple[str, ...]]:
    rooms = _two_rooms(draw)
    canvas = rooms.canvas
    key1 = draw.cell(canvas.free(rooms.left))
    canvas.put(key1, "1")
    start = next(c for c in rooms.left if canvas.rows[c[1]][c[0]] == "S")
    options = _detours(canvas, rooms.left, "2")
    _place(draw, canvas, options, lambda d: d == 0, "2")
    key2 = next(c for c in rooms.left if canvas.rows[c[1]][c[0]] == "2")
    first = "key2 -> key1 -> F" if _between(start, key1, key2) else "key1 -> key2 -> F"
    return canvas.text(), (first, "key2 -> F")


def _series(draw: _Draw) -> str:
    w = (draw.between(3, 5), draw.between(3, 5), draw.between(3, 5))
    h = draw.between(3, 5)
    canvas = _Canvas(sum(w) + 4, h + 2)
    x0 = (1, w[0] + 2, w[0] + w[1] + 3)
    rooms = [canvas.room(x0[r], 1, x0[r] + w[r] - 1, h) for r in range(3)]
    canvas.put((x0[1] - 1, draw.between(1, h)), "A")
    canvas.put((x0[2] - 1, draw.between(1, h)), "B")
    canvas.put(draw.cell(rooms[0]), "S")
    canvas.put(draw.cell(rooms[2]), "G")
    canvas.put(draw.cell(canvas.free(rooms[0])), "1")
    canvas.put(draw.cell(canvas.free(rooms[1])), "2")
    return canvas.text()


def _parallel(draw: _Draw) -> str:
    rooms = _two_rooms(draw)
    canvas = rooms.canvas
    canvas.put(draw.cell(canvas.free(rooms.left)), "1")
    directives = ["!door A 1 2"]
    options = _detours(canvas, rooms.left, "2", directives)
    _place(draw, canvas, options, lambda d: 2 <= d < float("inf"), "2")
    return canvas.text(directives)


_Builder = Callable[[_Draw], tuple[str, tuple[str, ...]]]


def _fixed(build: Callable[[_Draw], str], graphs: tuple[str, ...]) -> _Builder:
    return lambda draw: (build(draw), graphs)


_BUILDERS: dict[str, _Builder] = {
    "detour": _fixed(lambda draw: _wrong_key(draw, closet=False), WRONG_GRAPHS),
    "wrong-door": _fixed(lambda draw: _wrong_key(draw, closet=True), WRONG_GRAPHS),
    "needed": _fixed(_needed, ("key1 -> F",)),
    "on-path": _on_path,
    "series": _fixed(_series, ("key1 -> key2 -> F", "key1 -> F", "key2 -> F")),
    "parallel": _fixed(_parallel, ("key1 -> F; key2 -> F", "key2 -> key1 -> F", "key2 -> F")),
}


def generate(family: str, seed: int) -> Task:
    """The task of a family drawn with a generator seed.

    Args:
        family: one of :data:`FAMILIES`.
        seed: the generator seed (an integer in [0, 2^64)).

    Returns:
        The task: its map text and graphs.

    Raises:
        ParameterError: an unknown family, or a seed outside [0, 2^64).
    """
    if family not in _BUILDERS:
        raise ParameterError(f"family must be one of {', '.join(FAMILIES)}, got {family!r}")
    stream = seed * len(FAMILIES) + FAMILIES.index(family)
    text, graphs = _BUILDERS[family](_Draw(stream))
    return Task(f"{family}-{seed}", family, seed, text, graphs)


def generate_split(seeds: Sequence[int], families: Sequence[str] = FAMILIES) -> list[Task]:
    """The tasks of every family for each generator seed (family-major order)."""
    return [generate(f, s) for f in families for s in seeds]
