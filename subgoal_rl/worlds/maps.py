"""ASCII map files of key/door grid worlds (legend in ``spec/worlds.md``).

``#`` wall, ``.`` floor, ``S`` start, ``G`` goal (the paper's F), a digit ``k`` the cell of key
k (1-9), an uppercase letter a door (``A`` opens with key 1, ``B`` with key 2, ...). A line
``!door A 1 2`` sets which keys open a door; a line ``!cost 0.01`` sets the step cost, taken
from the reward of every transition (at most one such line; 0 without one). Lines starting
with ``;`` are comments. Cells
outside the map are walls (the boundary). Lines end with ``\\n``, ``\\r\\n`` or ``\\r``.

A key that opens no door is allowed (it is a wrong key, like key 2 of ``gw2``); a door that no
key on the map opens is an error. Every error is a :class:`~subgoal_rl.errors.MapError` whose
message starts with ``FILE:LINE:COLUMN:`` (or ``FILE:LINE:``, ``FILE:`` when no single cell is
to blame) and says what would be valid; the catalogue is ``docs/errors.md``.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import stat
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from subgoal_rl.errors import MapError

BUILTIN = ("gw1", "gw2", "gw2x", "gw3", "gw2two")
"""The built-in worlds, reconstructions of the paper's Figs. 4, 6 and 8 (``spec/worlds.md``)."""

COST_WORLDS = tuple(f"{world}-cost" for world in BUILTIN)
"""The built-in worlds with a step cost of 0.01 (``!cost 0.01``), for extension E-1: each is
the map of the world without ``-cost`` plus that line. Not among :data:`BUILTIN`, the paper's
worlds."""

BUILTIN_NAMES = BUILTIN + COST_WORLDS
"""Every name :func:`load_map` loads as a built-in world."""

_CELLS = frozenset("#.123456789ABCDEFGHIJKLMNOPQRSTUVWXYZ")
"""Valid cells: S and G are start and goal, every other uppercase letter a door."""

_DOOR_LETTERS = "ABCDEFHIJKLMNOPQRTUVWXYZ"
"""The door letters: A-Z except S (the start) and G (the goal)."""

_KEY_DIGITS = "123456789"

_VALID_CELLS = "valid: # . S G, digits 1-9 for keys, A-Z for doors"

_LINE_BREAK = re.compile(r"\r\n|\r|\n")

_DIRECTIVE = "'!door LETTER KEY [KEY ...]'"

_COST_DIRECTIVE = "'!cost C'"

_DIRECTIVES = f"{_DIRECTIVE} and {_COST_DIRECTIVE}"

_COST = re.compile(r"[0-9]+(\.[0-9]+)?")
"""A step cost: a plain decimal, no sign, no exponent (Python's float() and JavaScript's
Number() read it as the same binary64, the nearest one)."""

_COST_FORM = "digits, optionally a point and more digits, as 0.01 or 2; no sign, no exponent"

MAX_MAP_BYTES = 8 * 2**20
"""The largest map file (8 MiB), checked before it is read: the largest map the default state
budget allows, 2048 x 2048 cells without keys, is 4 198 400 bytes with its line ends; the cap
leaves room for comments and CRLF. A map text given to :func:`parse_map` is held to the same
number of characters."""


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
    step_cost: float = 0.0
    """The cost C of a step, taken from the reward of every transition (``!cost C``; 0.0)."""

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


def display_name(name: str) -> str:
    """The file or world name as printed in error messages: as is, or quoted if unprintable.

    Quoting an empty name or one holding a newline or other control character keeps every
    message on one line (the command line prints it as one line on stderr).

    Args:
        name: a file path, world name or ``<map>``.

    Returns:
        ``name`` itself when it is non-empty and printable, else its ``repr``.
    """
    return name if name and name.isprintable() else repr(name)


def split_lines(text: str) -> list[str]:
    """Split a map text into lines at ``\\n``, ``\\r\\n`` or ``\\r`` (no other separator).

    Other control characters (form feed, ``\\x1c``, ``\\u2028`` ...) stay inside their line,
    where the parser reports them as unknown characters at their real line and column.

    Args:
        text: the file's content.

    Returns:
        The lines without their line breaks; no final empty line after a trailing break.
    """
    lines = _LINE_BREAK.split(text)
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def _tokens(line: str) -> list[tuple[int, str]]:
    """The tokens of a line, separated by ASCII spaces and tabs, with their 1-based columns."""
    return [(m.start() + 1, m.group()) for m in re.finditer(r"[^ \t]+", line)]


@dataclass
class _Directives:
    """What the directive lines of a map set: the doors' keys and the step cost."""

    doors: dict[str, tuple[frozenset[int], int]] = field(default_factory=dict)
    """Door letter -> (the keys that open it, the line of its ``!door``)."""
    cost: tuple[float, int] | None = None
    """(the step cost, the line of its ``!cost``), or None without a ``!cost`` line."""


def _parse_directive(line: str, where: str, number: int, directives: _Directives) -> None:
    """Parse one ``!door`` or ``!cost`` line into ``directives``.

    Raises:
        MapError: an unknown directive, a separator other than ASCII spaces and tabs, or a
            malformed ``!door`` or ``!cost`` line.
    """
    for col, ch in enumerate(line, start=1):
        if ch.isspace() and ch not in " \t":
            shown = (
                _COST_DIRECTIVE
                if line.startswith("!cost")
                else _DIRECTIVE
                if line.startswith("!door")
                else f"{_DIRECTIVE} or {_COST_DIRECTIVE}"
            )
            raise MapError(
                f"{where}:{col}: {ch!r} (U+{ord(ch):04X}) is not a field separator; separate "
                f"the fields of {shown} with ASCII spaces"
            )
    tokens = _tokens(line)
    col, word = tokens[0]
    if word == "!cost":
        _parse_cost(line, tokens, where, number, directives)
    elif word == "!door":
        _parse_door(line, tokens, where, number, directives.doors)
    else:
        raise MapError(
            f"{where}:{col}: unknown directive {word!r}; the only directives are {_DIRECTIVES}"
        )


def _parse_cost(
    line: str, tokens: list[tuple[int, str]], where: str, number: int, directives: _Directives
) -> None:
    """Parse one ``!cost C`` line into ``directives.cost``.

    Raises:
        MapError: no cost or more than one field after ``!cost``, a cost that is not a plain
            decimal, one too large to be finite in binary64, or a second ``!cost`` line.
    """
    if len(tokens) != 2:
        raise MapError(
            f"{where}: expected {_COST_DIRECTIVE} with one cost C ({_COST_FORM}), got {line!r}"
        )
    col, token = tokens[1]
    if _COST.fullmatch(token) is None:
        raise MapError(f"{where}:{col}: step cost {token!r} is not a plain decimal ({_COST_FORM})")
    cost = float(token)
    if cost == math.inf:
        digits = len(token.partition(".")[0])
        raise MapError(
            f"{where}:{col}: step cost of {digits} digits before the point is not finite in "
            "binary64 (it rounds to inf); a cost must be below 1.8e308"
        )
    if directives.cost is not None:
        first = directives.cost[1]
        raise MapError(
            f"{where}: '!cost' is given twice (first on line {first}); a map has one step cost"
        )
    directives.cost = (cost, number)


def _parse_door(
    line: str,
    tokens: list[tuple[int, str]],
    where: str,
    number: int,
    doors_spec: dict[str, tuple[frozenset[int], int]],
) -> None:
    """Parse one ``!door LETTER KEY [KEY ...]`` line into ``doors_spec`` (letter -> keys, line).

    Raises:
        MapError: missing fields, a letter that is not a door, a key id that is not a digit
            1-9, a key id given twice, or a door given twice.
    """
    if len(tokens) < 3:
        raise MapError(f"{where}: expected {_DIRECTIVE} with at least one key, got {line!r}")
    col, letter = tokens[1]
    if len(letter) != 1 or letter not in _DOOR_LETTERS:
        raise MapError(
            f"{where}:{col}: {letter!r} is not a door letter "
            "(doors are A-Z except S, the start, and G, the goal)"
        )
    keys = set()
    for col, token in tokens[2:]:
        if len(token) != 1 or token not in _KEY_DIGITS:
            raise MapError(f"{where}:{col}: key id {token!r} of door {letter} is not a digit 1-9")
        if int(token) in keys:
            raise MapError(f"{where}:{col}: key {token} of door {letter} is given twice")
        keys.add(int(token))
    if letter in doors_spec:
        first = doors_spec[letter][1]
        raise MapError(f"{where}: door {letter} is given twice (first on line {first})")
    doors_spec[letter] = (frozenset(keys), number)


def parse_map(text: str, name: str = "<map>") -> GridMap:
    """Parse the text of a map file.

    Args:
        text: the file's content.
        name: the file name or world name, used in error messages.

    Returns:
        The parsed map.

    Raises:
        MapError: empty map, ragged rows, unknown character, no or several starts or goals,
            a key twice, a door that no key opens, or a malformed ``!door`` or ``!cost`` line
            (a second ``!cost`` line, a cost not a plain decimal or not finite); the message
            names the file, line and column.
    """
    shown = display_name(name)
    if len(text) > MAX_MAP_BYTES:
        raise MapError(
            f"{shown}: the map text has {len(text)} characters, more than the {MAX_MAP_BYTES} "
            "a map may have (MAX_MAP_BYTES, 8 MiB)"
        )
    rows: list[str] = []
    row_lines: list[int] = []
    directives = _Directives()
    for number, line in enumerate(split_lines(text), start=1):
        where = f"{shown}:{number}"
        if line.startswith(";") or not line.strip():
            continue
        if line.startswith("!"):
            _parse_directive(line, where, number, directives)
            continue
        for col, ch in enumerate(line, start=1):
            if ch not in _CELLS:
                hint = (
                    "a byte-order mark: save the file as UTF-8 without BOM"
                    if ch == "\ufeff"
                    else _VALID_CELLS
                )
                raise MapError(f"{where}:{col}: unknown map character {ch!r} ({hint})")
        if rows and len(line) != len(rows[0]):
            width = len(rows[0])
            raise MapError(
                f"{where}:{min(len(line), width) + 1}: ragged row of {len(line)} cells, but the "
                f"first row (line {row_lines[0]}) has {width}; every row must have {width} cells"
            )
        rows.append(line)
        row_lines.append(number)
    if not rows:
        raise MapError(
            f"{shown}: the map is empty: no grid rows, only blank, ';' comment or directive lines "
            "(a map needs rows of # . S G 1-9 A-Z cells with one S and one G)"
        )
    cost = 0.0 if directives.cost is None else directives.cost[0]
    return _assemble(name, tuple(rows), row_lines, directives.doors, text, cost)


def _assemble(
    name: str,
    rows: tuple[str, ...],
    row_lines: list[int],
    doors_spec: dict[str, tuple[frozenset[int], int]],
    text: str,
    step_cost: float,
) -> GridMap:
    """Locate start, goal, keys and doors in the rows and check them against each other."""
    shown = display_name(name)
    found: dict[str, list[tuple[int, int]]] = {}
    for y, row in enumerate(rows):
        if not row.strip("#."):
            continue  # walls and floor only: nothing to locate
        for x, ch in enumerate(row):
            if ch not in "#.":
                found.setdefault(ch, []).append((x, y))

    def places(cells: list[tuple[int, int]]) -> str:
        return ", ".join(f"line {row_lines[y]} column {x + 1}" for x, y in cells)

    for mark, what in (("S", "start"), ("G", "goal")):
        cells = found.get(mark, [])
        if len(cells) != 1:
            raise MapError(
                f"{shown}: a map needs exactly one {what} {mark!r}, found {len(cells)}"
                + (f" ({places(cells)})" if cells else "")
            )
    keys: dict[int, tuple[int, int]] = {}
    for digit in _KEY_DIGITS:
        cells = found.get(digit, [])
        if len(cells) > 1:
            raise MapError(
                f"{shown}: key {digit} appears {len(cells)} times ({places(cells)}); "
                "each key may appear once"
            )
        if cells:
            keys[int(digit)] = cells[0]
    doors: dict[tuple[int, int], frozenset[int]] = {}
    for letter in sorted(ch for ch in found if ch in _DOOR_LETTERS):
        spec = doors_spec.get(letter)
        openers = frozenset({ord(letter) - ord("A") + 1}) if spec is None else spec[0]
        if not openers & keys.keys():
            x, y = found[letter][0]
            raise MapError(
                f"{shown}:{row_lines[y]}:{x + 1}: no key on the map opens door {letter} "
                f"(it opens with key(s) {sorted(openers)}; keys on the map: {sorted(keys)}); "
                f"add one of those keys, or a '!door {letter} K' line naming a key on the map"
            )
        for cell in found[letter]:
            doors[cell] = openers
    unused = sorted(
        (number, letter) for letter, (_, number) in doors_spec.items() if letter not in found
    )
    if unused:
        number, letter = unused[0]
        raise MapError(
            f"{shown}:{number}: '!door' line for door {letter}, which is not on the map "
            "(remove the line or put the door on the map)"
        )
    return GridMap(name, rows, found["S"][0], found["G"][0], keys, doors, text, step_cost)


def walled(grid: GridMap, key: int) -> GridMap:
    """The map with key ``key`` out of reach: its cell a wall, and so every door only it opens.

    The audit's avoidance trial (``docs/audit.md``) learns on it: every path of this map is a
    path of ``grid`` that never picks up the key, and every such path of ``grid`` is one of
    this map. A door that other keys open too keeps them.

    Args:
        grid: the parsed map.
        key: a key id on the map.

    Returns:
        The map parsed from the derived text, named ``"<name> without key <key>"``: the
        ``!cost`` and ``;`` lines kept, one ``!door`` line per remaining door letter.

    Raises:
        MapError: ``key`` is not on the map.
    """
    if key not in grid.keys:
        raise MapError(
            f"{display_name(grid.name)}: no key {key} on the map (keys: {list(grid.key_ids)})"
        )
    closed = {cell for cell, openers in grid.doors.items() if openers <= {key}}
    walls = closed | {grid.keys[key]}
    rows = [
        "".join("#" if (x, y) in walls else ch for x, ch in enumerate(row))
        for y, row in enumerate(grid.rows)
    ]
    letters = {
        grid.rows[y][x]: sorted(openers - {key})
        for (x, y), openers in grid.doors.items()
        if (x, y) not in closed
    }
    kept = [line for line in split_lines(grid.text) if line.startswith((";", "!cost"))]
    doors = [f"!door {letter} {' '.join(map(str, ks))}" for letter, ks in sorted(letters.items())]
    return parse_map("\n".join([*kept, *doors, *rows]) + "\n", f"{grid.name} without key {key}")


def _decode(data: bytes, shown: str) -> str:
    """Decode a map file's bytes as UTF-8.

    Raises:
        MapError: non-UTF-8 bytes, with the line and column of the first bad byte.
    """
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = split_lines(data[: exc.start].decode("utf-8") + "|")
        line, col = len(before), len(before[-1])
        raise MapError(
            f"{shown}:{line}:{col}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
            f"{exc.start}); save the map as UTF-8"
        ) from None


def _too_large(shown: str, size: int) -> str:
    """The message of a map file over :data:`MAX_MAP_BYTES` (``size`` bytes, or more)."""
    return (
        f"{shown}: the map file has {size} bytes, more than the {MAX_MAP_BYTES} a map may have "
        "(MAX_MAP_BYTES, 8 MiB); it was not read"
    )


def _file_kind(mode: int) -> str:
    """What a file that is not a regular file is, in words (``FIFO``, ``device`` ...)."""
    if stat.S_ISFIFO(mode):
        return "FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "device"
    if stat.S_ISSOCK(mode):
        return "socket"
    return "special file"


_BUILTIN_LIST = f"{', '.join(BUILTIN)}; with a step cost: {', '.join(COST_WORLDS)}"
"""The built-in world names, as error messages list them."""


def load_map(source: str | Path) -> GridMap:
    """Load a built-in world by name (``gw1`` ...) or a map file by path.

    Args:
        source: a name in :data:`BUILTIN` or :data:`COST_WORLDS`, or the path of a map file.

    Returns:
        The parsed map, named ``source``.

    Raises:
        MapError: unknown world name, unreadable file, non-UTF-8 bytes, or an invalid map.
    """
    if isinstance(source, str) and source in BUILTIN_NAMES:
        text = (
            resources.files("subgoal_rl.worlds").joinpath(f"maps/{source}.txt").read_text("utf-8")
        )
        return parse_map(text, source)
    shown = display_name(str(source))
    if not str(source):
        raise MapError(f"{shown}: no map file or world name given (built-in: {_BUILTIN_LIST})")
    path = Path(source)
    try:
        info = path.stat()
        mode = info.st_mode
        if stat.S_ISDIR(mode):
            raise MapError(f"{shown}: is a directory, not a map file (built-in: {_BUILTIN_LIST})")
        if not stat.S_ISREG(mode):
            raise MapError(
                f"{shown}: is not a regular file (a {_file_kind(mode)}); give a map file "
                f"or a built-in world (built-in: {_BUILTIN_LIST})"
            )
        if info.st_size > MAX_MAP_BYTES:
            raise MapError(_too_large(shown, info.st_size))
        with path.open("rb") as file:
            data = file.read(MAX_MAP_BYTES + 1)  # the file may have grown since
        if len(data) > MAX_MAP_BYTES:
            raise MapError(_too_large(shown, len(data)))
    except MapError:
        raise
    except FileNotFoundError:
        if path.is_symlink():
            raise MapError(
                f"{shown}: a symbolic link to a file that does not exist "
                f"({display_name(os.readlink(path))})"
            ) from None
        raise MapError(
            f"{shown}: no such map file, and not a built-in world (built-in: {_BUILTIN_LIST})"
        ) from None
    except OSError as exc:
        raise MapError(f"{shown}: cannot read the map file: {exc.strerror}") from None
    except ValueError:
        raise MapError(f"{shown}: not a file name: it holds a NUL character") from None
    return parse_map(_decode(data, shown), str(path))
