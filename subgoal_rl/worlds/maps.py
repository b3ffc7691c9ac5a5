"""ASCII map files of key/door grid worlds (legend in ``spec/worlds.md``).

``#`` wall, ``.`` floor, ``S`` start, ``G`` goal (the paper's F), a digit ``k`` the cell of key
k (1-9), an uppercase letter a door (``A`` opens with key 1, ``B`` with key 2, ...). A line
``!door A 1 2`` sets which keys open a door. Lines starting with ``;`` are comments. Cells
outside the map are walls (the boundary).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from subgoal_rl.errors import MapError

BUILTIN = ("gw1", "gw2", "gw2x", "gw3", "gw2two")
"""The built-in worlds, reconstructions of the paper's Figs. 4, 6 and 8 (``spec/worlds.md``)."""

_CELLS = frozenset("#.123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ")
"""Valid cells: S and G are start and goal, every other uppercase letter a door."""


@dataclass(frozen=True)
class GridMap:
    """A parsed map: the grid rows and where its start, goal, keys and doors are.

    Coordinates are (x, y) with x the column and y the row, both from 0 at the top left.
    """

    name: str
    rows: tuple[str, ...]
    start: tuple[int, int]
    goal: tuple[int, int]
    keys: dict[int, tuple[int, int]]
    doors: dict[tuple[int, int], frozenset[int]]
    text: str = field(repr=False, compare=False)

    @property
    def width(self) -> int:
        """The number of columns."""
        return len(self.rows[0])

    @property
    def height(self) -> int:
        """The number of rows."""
        return len(self.rows)

    @property
    def key_ids(self) -> tuple[int, ...]:
        """The key ids on the map, ascending; key_ids[b] is held iff bit b of the mask is set."""
        return tuple(sorted(self.keys))

    def is_wall(self, x: int, y: int) -> bool:
        """Whether (x, y) is a wall or outside the map."""
        return not (0 <= y < self.height and 0 <= x < self.width) or self.rows[y][x] == "#"

    @property
    def sha256(self) -> str:
        """The SHA-256 of the map text, for provenance."""
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()


def _parse_door_line(line: str, where: str, doors_spec: dict[str, frozenset[int]]) -> None:
    parts = line.split()
    if len(parts) < 3 or parts[0] != "!door" or len(parts[1]) != 1 or not parts[1].isupper():
        raise MapError(f"{where}: expected '!door LETTER KEY [KEY ...]', got {line!r}")
    try:
        keys = frozenset(int(p) for p in parts[2:])
    except ValueError:
        raise MapError(f"{where}: key ids must be digits 1-9, got {line!r}") from None
    if not all(1 <= k <= 9 for k in keys):
        raise MapError(f"{where}: key ids must be digits 1-9, got {line!r}")
    if parts[1] in doors_spec:
        raise MapError(f"{where}: door {parts[1]} is given twice")
    doors_spec[parts[1]] = keys


def parse_map(text: str, name: str = "<map>") -> GridMap:
    """Parse the text of a map file.

    Args:
        text: the file's content.
        name: the file name or world name, used in error messages.

    Returns:
        The parsed map.

    Raises:
        MapError: empty map, ragged rows, unknown character, no or several starts or goals,
            a door that no key opens, or a malformed ``!door`` line; with file, line, column.
    """
    rows: list[str] = []
    row_lines: list[int] = []
    doors_spec: dict[str, frozenset[int]] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.rstrip("\r")
        where = f"{name}:{number}"
        if line.startswith(";") or not line.strip():
            continue
        if line.startswith("!"):
            _parse_door_line(line, where, doors_spec)
            continue
        for col, ch in enumerate(line, start=1):
            if ch not in _CELLS:
                raise MapError(
                    f"{where}:{col}: unknown map character {ch!r} "
                    "(valid: # . S G, digits 1-9 for keys, A-Z for doors)"
                )
        if rows and len(line) != len(rows[0]):
            raise MapError(
                f"{where}: ragged row of {len(line)} cells; the first row has {len(rows[0])}"
            )
        rows.append(line)
        row_lines.append(number)
    if not rows:
        raise MapError(f"{name}: the map is empty (no grid rows)")
    return _assemble(name, tuple(rows), row_lines, doors_spec, text)


def _assemble(
    name: str,
    rows: tuple[str, ...],
    row_lines: list[int],
    doors_spec: dict[str, frozenset[int]],
    text: str,
) -> GridMap:
    found: dict[str, list[tuple[int, int]]] = {}
    for y, row in enumerate(rows):
        for x, ch in enumerate(row):
            found.setdefault(ch, []).append((x, y))
    for mark, what in (("S", "start"), ("G", "goal")):
        cells = found.get(mark, [])
        if len(cells) != 1:
            places = ", ".join(f"line {row_lines[y]} column {x + 1}" for x, y in cells)
            raise MapError(
                f"{name}: a map needs exactly one {what} {mark!r}, found {len(cells)}"
                + (f" ({places})" if places else "")
            )
    keys: dict[int, tuple[int, int]] = {}
    for digit in "123456789":
        cells = found.get(digit, [])
        if len(cells) > 1:
            raise MapError(f"{name}: key {digit} appears {len(cells)} times; each key once")
        if cells:
            keys[int(digit)] = cells[0]
    doors: dict[tuple[int, int], frozenset[int]] = {}
    for letter in sorted(ch for ch in found if ch.isupper() and ch not in "SG"):
        openers = doors_spec.get(letter, frozenset({ord(letter) - ord("A") + 1}))
        if not openers & keys.keys():
            raise MapError(
                f"{name}: no key on the map opens door {letter} (it opens with key(s) "
                f"{sorted(openers)}); add the key or a '!door {letter} K' line"
            )
        for cell in found[letter]:
            doors[cell] = openers
    unused = set(doors_spec) - set(found)
    if unused:
        raise MapError(f"{name}: '!door' line for door(s) {sorted(unused)} not on the map")
    return GridMap(name, rows, found["S"][0], found["G"][0], keys, doors, text)


def load_map(source: str | Path) -> GridMap:
    """Load a built-in world by name (``gw1`` ...) or a map file by path.

    Raises:
        MapError: unknown world name, unreadable file, non-UTF-8 bytes, or an invalid map.
    """
    if isinstance(source, str) and source in BUILTIN:
        text = (
            resources.files("subgoal_rl.worlds").joinpath(f"maps/{source}.txt").read_text("utf-8")
        )
        return parse_map(text, source)
    path = Path(source)
    if not path.is_file():
        raise MapError(
            f"{source}: no such map file, and not a built-in world (built-in: {', '.join(BUILTIN)})"
        )
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MapError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise MapError(f"{path}: cannot read: {exc.strerror}") from None
    return parse_map(text, str(path))
