"""The error catalogue of ``docs/errors.md``: every bad input and the error it must get.

Data, no tests: each :class:`Case` feeds one bad input to a function of ``subgoal_rl`` and
names the exact exception class and message; each :class:`CliCase` runs one command line that
must exit 2 with one line on stderr. ``test_errors.py`` runs every entry, and
:mod:`proofs_tests.tools.error_tables` renders the tables of ``docs/errors.md`` from them.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from subgoal_rl import engine, validate
from subgoal_rl import equations as eq
from subgoal_rl.config import LearnConfig
from subgoal_rl.control import control_step
from subgoal_rl.errors import (
    ArrayError,
    GraphError,
    MapError,
    ParameterError,
    SubgoalRLError,
)
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import subgoal_keys
from subgoal_rl.rng import epsilon_greedy_draw, softmax_draw
from subgoal_rl.worlds import load_map, load_world, parse_map

NAN = math.nan
INF = math.inf
BUILT_IN = (
    "(built-in: gw1, gw2, gw2x, gw3, gw2two; with a step cost: gw1-cost, gw2-cost, gw2x-cost, "
    "gw3-cost, gw2two-cost)"
)
ONE = SubgoalGraph.parse("key1 -> F")
"""A graph of one subgoal, for the parameter entries."""


@dataclass(frozen=True)
class Case:
    """One catalogue entry: calling ``call`` in a fresh folder raises ``raises(message)``."""

    id: str
    raises: type[SubgoalRLError]
    message: str
    call: Callable[[], object]
    input: str = ""
    """The "bad input" cell of docs/errors.md; empty for the entries written out here by hand,
    whose text is in :data:`INPUTS`."""


def map_file(content: str | bytes) -> Callable[[], object]:
    """Write ``bad.txt`` in the current folder and load it as a map."""

    def call() -> object:
        path = Path("bad.txt")
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8", newline="")
        return load_map("bad.txt")

    return call


def world_file(text: str, max_states: int | None = None) -> Callable[[], object]:
    """Write ``bad.txt`` and tabulate its dynamics (with the default or a given budget)."""

    def call() -> object:
        Path("bad.txt").write_text(text, encoding="utf-8")
        if max_states is None:
            return load_world("bad.txt")
        return load_world("bad.txt", max_states)

    return call


def big_map(keys: str, side: int) -> str:
    """A side x side floor map whose first row holds S, the given keys and G."""
    first = ("S" + keys + "G").ljust(side, ".")
    return "\n".join([first] + ["." * side] * (side - 1)) + "\n"


def special_file(make: Callable[[Path], object], name: str = "bad.txt") -> Callable[[], object]:
    """Make ``name`` with ``make`` (a FIFO, a symbolic link ...) and load it as a map."""

    def call() -> object:
        make(Path(name))
        return load_map(name)

    return call


def named_world(name: str, text: str) -> Callable[[], object]:
    """Write a map under an unprintable file name and tabulate its dynamics."""

    def call() -> object:
        Path(name).write_text(text, encoding="utf-8")
        return load_world(name)

    return call


def key_keys(graph: str) -> Callable[[], object]:
    """The key ids of a graph's subgoals on gw2."""
    return lambda: subgoal_keys(SubgoalGraph.parse(graph), load_world("gw2"))


def config(**kwargs: object) -> Callable[[], object]:
    """Check a LearnConfig for the one-subgoal graph."""
    return lambda: LearnConfig(**kwargs).checked(ONE)


MAP_VALID = "(valid: # . S G, digits 1-9 for keys, A-Z for doors)"
EMPTY = (
    "bad.txt: the map is empty: no grid rows, only blank, ';' comment or directive lines "
    "(a map needs rows of # . S G 1-9 A-Z cells with one S and one G)"
)
COST_FORM = "digits, optionally a point and more digits, as 0.01 or 2; no sign, no exponent"
NOT_DOOR = "is not a door letter (doors are A-Z except S, the start, and G, the goal)"

MAPS = [
    Case("map-empty", MapError, EMPTY, map_file("")),
    Case("map-no-rows", MapError, EMPTY, map_file("; only a comment\n\n!door A 1\n")),
    Case(
        "map-ragged-short",
        MapError,
        "bad.txt:2:5: ragged row of 4 cells, but the first row (line 1) has 5; "
        "every row must have 5 cells",
        map_file("#S.G#\n#..#\n"),
    ),
    Case(
        "map-ragged-long",
        MapError,
        "bad.txt:3:6: ragged row of 6 cells, but the first row (line 1) has 5; "
        "every row must have 5 cells",
        map_file("#S.G#\r\n#...#\r\n#....#\r\n"),
    ),
    Case(
        "map-no-start",
        MapError,
        "bad.txt: a map needs exactly one start 'S', found 0",
        map_file("#..G#\n"),
    ),
    Case(
        "map-two-starts",
        MapError,
        "bad.txt: a map needs exactly one start 'S', found 2 (line 1 column 2, line 3 column 2)",
        map_file("#S.G#\n; comment\n#S..#\n"),
    ),
    Case(
        "map-no-goal",
        MapError,
        "bad.txt: a map needs exactly one goal 'G', found 0",
        map_file("#S..#\n"),
    ),
    Case(
        "map-two-goals",
        MapError,
        "bad.txt: a map needs exactly one goal 'G', found 2 (line 1 column 3, line 1 column 4)",
        map_file("#SGG#\n"),
    ),
    Case(
        "map-unknown-character",
        MapError,
        f"bad.txt:2:3: unknown map character 'x' {MAP_VALID}",
        map_file("#S.G#\n#.x.#\n"),
    ),
    Case(
        "map-lowercase-door",
        MapError,
        f"bad.txt:1:3: unknown map character 'a' {MAP_VALID}",
        map_file("#SaG1#\n"),
    ),
    Case(
        "map-tab",
        MapError,
        f"bad.txt:1:3: unknown map character '\\t' {MAP_VALID}",
        map_file("#S\tG#\n"),
    ),
    Case(
        "map-form-feed",
        MapError,
        f"bad.txt:2:4: unknown map character '\\x0c' {MAP_VALID}",
        map_file("#S.G#\n#..\f#\n"),
    ),
    Case(
        "map-bom",
        MapError,
        "bad.txt:1:1: unknown map character '\\ufeff' "
        "(a byte-order mark: save the file as UTF-8 without BOM)",
        map_file("\ufeff#S.G#\n"),
    ),
    Case(
        "map-key-twice",
        MapError,
        "bad.txt: key 1 appears 2 times (line 1 column 3, line 1 column 5); "
        "each key may appear once",
        map_file("#S1.1G#\n"),
    ),
    Case(
        "map-door-no-key",
        MapError,
        "bad.txt:1:4: no key on the map opens door B (it opens with key(s) [2]; keys on the "
        "map: [1]); add one of those keys, or a '!door B K' line naming a key on the map",
        map_file("#S.B.G#\n#1....#\n"),
    ),
    Case(
        "map-door-keys-absent",
        MapError,
        "bad.txt:2:4: no key on the map opens door A (it opens with key(s) [5, 6]; keys on the "
        "map: [1]); add one of those keys, or a '!door A K' line naming a key on the map",
        map_file("!door A 5 6\n#S.A.G#\n#1....#\n"),
    ),
    Case(
        "map-directive-unknown",
        MapError,
        "bad.txt:1:1: unknown directive '!wall'; the only directives are "
        "'!door LETTER KEY [KEY ...]' and '!cost C'",
        map_file("!wall A 1\n#S1AG#\n"),
    ),
    Case(
        "map-directive-short",
        MapError,
        "bad.txt:1: expected '!door LETTER KEY [KEY ...]' with at least one key, got '!door A'",
        map_file("!door A\n#S1AG#\n"),
    ),
    Case(
        "map-directive-start",
        MapError,
        f"bad.txt:1:7: 'S' {NOT_DOOR}",
        map_file("!door S 1\n#S1AG#\n"),
    ),
    Case(
        "map-directive-goal",
        MapError,
        f"bad.txt:1:8: 'G' {NOT_DOOR}",
        map_file("!door  G 1\n#S1AG#\n"),
    ),
    Case(
        "map-directive-letter",
        MapError,
        f"bad.txt:1:7: 'AB' {NOT_DOOR}",
        map_file("!door AB 1\n#S1AG#\n"),
    ),
    Case(
        "map-directive-key-0",
        MapError,
        "bad.txt:1:11: key id '0' of door A is not a digit 1-9",
        map_file("!door A 1 0\n#S1AG#\n"),
    ),
    Case(
        "map-directive-key-10",
        MapError,
        "bad.txt:1:9: key id '10' of door A is not a digit 1-9",
        map_file("!door A 10\n#S1AG#\n"),
    ),
    Case(
        "map-directive-key-unicode",
        MapError,
        "bad.txt:1:9: key id '\u0661' of door A is not a digit 1-9",
        map_file("!door A \u0661\n#S1AG#\n"),
    ),
    Case(
        "map-directive-twice",
        MapError,
        "bad.txt:2: door A is given twice (first on line 1)",
        map_file("!door A 1\n!door A 1 2\n#S1AG#\n"),
    ),
    Case(
        "map-directive-unused",
        MapError,
        "bad.txt:1: '!door' line for door B, which is not on the map "
        "(remove the line or put the door on the map)",
        map_file("!door B 1\n#S1AG#\n"),
    ),
    Case(
        "map-not-utf8",
        MapError,
        "bad.txt:2:3: not UTF-8 text (byte 0xff at offset 8); save the map as UTF-8",
        map_file(b"#S.G#\n#.\xff.#\n"),
    ),
    Case(
        "map-latin1",
        MapError,
        "bad.txt:1:6: not UTF-8 text (byte 0xe9 at offset 5); save the map as UTF-8",
        map_file(b"; caf\xe9\n#S.G#\n"),
    ),
    Case(
        "map-no-such-file",
        MapError,
        f"nosuch.txt: no such map file, and not a built-in world {BUILT_IN}",
        lambda: load_map("nosuch.txt"),
    ),
    Case(
        "map-unknown-world",
        MapError,
        f"gw9: no such map file, and not a built-in world {BUILT_IN}",
        lambda: load_map("gw9"),
    ),
    Case(
        "map-directory",
        MapError,
        f"maps: is a directory, not a map file {BUILT_IN}",
        lambda: (Path("maps").mkdir(), load_map("maps")),
    ),
    Case(
        "map-no-name",
        MapError,
        f"'': no map file or world name given {BUILT_IN}",
        lambda: load_map(""),
    ),
    Case(
        "map-unprintable-name",
        MapError,
        f"'a\\nb': no such map file, and not a built-in world {BUILT_IN}",
        lambda: load_map("a\nb"),
    ),
    Case(
        "map-name-too-long",
        MapError,
        f"{'a' * 256}: cannot read the map file: File name too long",
        lambda: load_map("a" * 256),
    ),
    Case(
        "map-goal-unreachable",
        MapError,
        "bad.txt: the goal is unreachable from the start, even with every key: "
        "open a path of floor, keys and doors from S to G",
        world_file("#S#G#\n"),
    ),
    Case(
        "map-key-behind-its-door",
        MapError,
        "bad.txt: the goal is unreachable from the start, even with every key: "
        "open a path of floor, keys and doors from S to G",
        world_file("#SA1G#\n"),
    ),
    Case(
        "map-too-many-states",
        MapError,
        "bad.txt: 9 keys on 13x1 cells make 6656 states, more than max_states=1000 "
        "(the tables grow as 2^K)",
        world_file("#S123456789G#\n", max_states=1000),
    ),
    Case(
        "map-too-many-states-default",
        MapError,
        "bad.txt: 9 keys on 100x100 cells make 5120000 states, more than max_states=4194304 "
        "(the tables grow as 2^K)",
        world_file(big_map("123456789", 100)),
    ),
    Case(
        "map-max-states-not-int",
        ParameterError,
        "max_states must be an integer >= 1, got 'x'",
        world_file("#S.G#\n", max_states="x"),  # type: ignore[arg-type]
    ),
    Case(
        "map-fifo",
        MapError,
        f"bad.txt: is not a regular file (a FIFO); give a map file or a built-in world {BUILT_IN}",
        special_file(lambda path: os.mkfifo(path)),
        input="a FIFO (named pipe) given as the map: refused without opening it",
    ),
    Case(
        "map-device",
        MapError,
        f"/dev/zero: is not a regular file (a device); give a map file or a built-in world "
        f"{BUILT_IN}",
        lambda: load_map("/dev/zero"),
        input='`load_map("/dev/zero")`, a device',
    ),
    Case(
        "map-symlink-loop",
        MapError,
        "bad.txt: cannot read the map file: Too many levels of symbolic links",
        special_file(lambda path: path.symlink_to(path.name)),
        input="a symbolic link to itself",
    ),
    Case(
        "map-broken-symlink",
        MapError,
        "bad.txt: a symbolic link to a file that does not exist (nosuch.txt)",
        special_file(lambda path: path.symlink_to("nosuch.txt")),
        input="a symbolic link to `nosuch.txt`, which does not exist",
    ),
    Case(
        "map-unprintable-name-states",
        MapError,
        "'a\\nb.txt': 9 keys on 100x100 cells make 5120000 states, more than "
        "max_states=4194304 (the tables grow as 2^K)",
        named_world("a\nb.txt", big_map("123456789", 100)),
        input="9 keys on 100x100 cells in a file named `a\\nb.txt` (the name is quoted)",
    ),
    Case(
        "map-unprintable-name-unreachable",
        MapError,
        "'a\\nb.txt': the goal is unreachable from the start, even with every key: "
        "open a path of floor, keys and doors from S to G",
        named_world("a\nb.txt", "#S#G#\n"),
        input="`#S#G#` in a file named `a\\nb.txt` (the name is quoted)",
    ),
    Case(
        "map-name-nul",
        MapError,
        "'a\\x00b': not a file name: it holds a NUL character",
        lambda: load_map("a\0b"),
        input='`load_map("a\\0b")`',
    ),
    Case(
        "map-directive-key-repeated",
        MapError,
        "bad.txt:2:11: key 1 of door A is given twice",
        map_file("#S1AG#\n!door A 1 1 1\n"),
        input="`!door A 1 1 1`",
    ),
    Case(
        "map-directive-nbsp",
        MapError,
        "bad.txt:2:6: '\\xa0' (U+00A0) is not a field separator; separate the fields of "
        "'!door LETTER KEY [KEY ...]' with ASCII spaces",
        map_file("#S1AG#\n!door\u00a0A 1\n"),
        input="`!door` and `A` separated by a non-breaking space",
    ),
    Case(
        "map-cost-missing",
        MapError,
        f"bad.txt:1: expected '!cost C' with one cost C ({COST_FORM}), got '!cost'",
        map_file("!cost\n#SG#\n"),
        input="`!cost` without a cost",
    ),
    Case(
        "map-cost-two-fields",
        MapError,
        f"bad.txt:2: expected '!cost C' with one cost C ({COST_FORM}), got '!cost 0.01 0.02'",
        map_file("#SG#\n!cost 0.01 0.02\n"),
        input="`!cost 0.01 0.02`, two costs",
    ),
    Case(
        "map-cost-negative",
        MapError,
        f"bad.txt:1:7: step cost '-0.01' is not a plain decimal ({COST_FORM})",
        map_file("!cost -0.01\n#SG#\n"),
        input="`!cost -0.01`, a sign",
    ),
    Case(
        "map-cost-exponent",
        MapError,
        f"bad.txt:1:7: step cost '1e-2' is not a plain decimal ({COST_FORM})",
        map_file("!cost 1e-2\n#SG#\n"),
        input="`!cost 1e-2`, an exponent",
    ),
    Case(
        "map-cost-no-leading-digit",
        MapError,
        f"bad.txt:1:7: step cost '.5' is not a plain decimal ({COST_FORM})",
        map_file("!cost .5\n#SG#\n"),
        input="`!cost .5`, no digit before the point",
    ),
    Case(
        "map-cost-trailing-point",
        MapError,
        f"bad.txt:1:7: step cost '5.' is not a plain decimal ({COST_FORM})",
        map_file("!cost 5.\n#SG#\n"),
        input="`!cost 5.`, no digit after the point",
    ),
    Case(
        "map-cost-inf",
        MapError,
        f"bad.txt:1:7: step cost 'inf' is not a plain decimal ({COST_FORM})",
        map_file("!cost inf\n#SG#\n"),
        input="`!cost inf`",
    ),
    Case(
        "map-cost-unicode-digit",
        MapError,
        f"bad.txt:1:7: step cost '\u0661' is not a plain decimal ({COST_FORM})",
        map_file("!cost \u0661\n#SG#\n"),
        input="`!cost` and U+0661, an Arabic-Indic digit one",
    ),
    Case(
        "map-cost-overflow",
        MapError,
        "bad.txt:1:7: step cost of 310 digits before the point is not finite in binary64 "
        "(it rounds to inf); a cost must be below 1.8e308",
        map_file("!cost 2" + "0" * 309 + "\n#SG#\n"),
        input="`!cost 2000...0` (2 then 309 zeros)",
    ),
    Case(
        "map-cost-twice",
        MapError,
        "bad.txt:3: '!cost' is given twice (first on line 1); a map has one step cost",
        map_file("!cost 0.01\n#SG#\n!cost 0.01\n"),
        input="two `!cost 0.01` lines",
    ),
    Case(
        "map-cost-nbsp",
        MapError,
        "bad.txt:1:6: '\\xa0' (U+00A0) is not a field separator; separate the fields of "
        "'!cost C' with ASCII spaces",
        map_file("!cost\u00a00.01\n#SG#\n"),
        input="`!cost` and `0.01` separated by a non-breaking space",
    ),
    Case(
        "map-file-too-large",
        MapError,
        "bad.txt: the map file has 8388609 bytes, more than the 8388608 a map may have "
        "(MAX_MAP_BYTES, 8 MiB); it was not read",
        map_file("S" + "." * (8 * 2**20 - 2) + "G\n"),
        input="a map file of 8 MiB + 1 byte, a valid one-row map but for its size",
    ),
    Case(
        "map-text-too-large",
        MapError,
        "<map>: the map text has 8388609 characters, more than the 8388608 a map may have "
        "(MAX_MAP_BYTES, 8 MiB)",
        lambda: parse_map("S" + "." * (8 * 2**20 - 2) + "G\n"),
        input="`parse_map` of a text of 8 MiB + 1 characters",
    ),
]

GRAPHS = [
    Case(
        "graph-cycle",
        GraphError,
        "the subgoal graph has a cycle: key1 -> key2 -> key1",
        lambda: SubgoalGraph.parse("key1 -> key2 -> key1 -> F"),
    ),
    Case(
        "graph-self-loop",
        GraphError,
        "self-loop on subgoal 'key1'",
        lambda: SubgoalGraph.parse("key1 -> key1 -> F"),
    ),
    Case(
        "graph-unknown-subgoal",
        GraphError,
        "unknown subgoal 'key9' in edge 'key1' -> 'key9'",
        lambda: SubgoalGraph(["key1"], [("key1", "key9"), ("key1", "F")]),
    ),
    Case(
        "graph-unknown-index-name",
        GraphError,
        "unknown subgoal 'key2'; known: ['key1']",
        lambda: ONE.index("key2"),
    ),
    Case(
        "graph-not-a-key",
        GraphError,
        "subgoal 'door1' is not of the form keyK (K = 1..9)",
        key_keys("door1 -> F"),
    ),
    Case(
        "graph-key-not-on-map",
        GraphError,
        "subgoal 'key3': there is no key 3 on map gw2 (keys: [1, 2])",
        key_keys("key1 -> key3 -> F"),
    ),
    Case(
        "graph-invalid-name",
        GraphError,
        "invalid subgoal name 'key 1': use letters, digits and _",
        lambda: SubgoalGraph.parse("key 1 -> F"),
    ),
    Case(
        "graph-empty-name",
        GraphError,
        "empty subgoal name in chain 'key1 -> -> F'",
        lambda: SubgoalGraph.parse("key1 -> -> F"),
    ),
    Case(
        "graph-alone",
        GraphError,
        "subgoal 'key1' stands alone; write key1 -> F to say that it leads to the final goal",
        lambda: SubgoalGraph.parse("key1"),
    ),
    Case(
        "graph-duplicate-name",
        GraphError,
        "duplicate subgoal name 'key1'",
        lambda: SubgoalGraph(["key1", "key1"], [("key1", "F")]),
    ),
    Case(
        "graph-duplicate-edge",
        GraphError,
        "duplicate edge key1 -> F",
        lambda: SubgoalGraph.parse("key1 -> F; key1 -> F"),
    ),
    Case(
        "graph-goal-as-subgoal",
        GraphError,
        "'F' is the final goal and cannot be a subgoal",
        lambda: SubgoalGraph(["F"], []),
    ),
    Case(
        "graph-edge-out-of-goal",
        GraphError,
        "edge out of the final goal: F -> key2",
        lambda: SubgoalGraph.parse("key1 -> F -> key2"),
    ),
    Case(
        "graph-goal-unreachable",
        GraphError,
        "subgoal 'key2' does not reach the final goal F: no edge leaves it "
        "(write key2 -> F to say that it leads to the final goal)",
        lambda: SubgoalGraph.parse("key1 -> key2"),
    ),
    Case(
        "graph-not-text",
        GraphError,
        "a subgoal graph text must be a string, got None",
        lambda: SubgoalGraph.parse(None),
    ),
    Case(
        "graph-bad-index-edge",
        GraphError,
        "edge [0, 1] must be two indices in 0..0",
        lambda: SubgoalGraph.from_indices(["key1"], [[0, 1]]),
    ),
    Case(
        "graph-empty-downstream",
        GraphError,
        "the graph has no subgoals, so there is no subgoal index 0",
        lambda: SubgoalGraph.parse("none").downstream(0),
    ),
    Case(
        "graph-key-not-on-map-unprintable",
        GraphError,
        "subgoal 'key3': there is no key 3 on map 'a\\nb.txt' (keys: [1])",
        lambda: subgoal_keys(SubgoalGraph.parse("key3 -> F"), named_world("a\nb.txt", "#S1G#\n")()),
        input='`subgoal_keys(parse("key3 -> F"), ...)` on a map file named `a\\nb.txt`',
    ),
    Case(
        "graph-too-many-subgoals",
        GraphError,
        "the subgoal graph has 5000 subgoals, more than the 1000 allowed (the R_i sets cost "
        "O(n^2), and the default delta of a chain that long underflows to 0.0)",
        lambda: SubgoalGraph.parse(" -> ".join(f"k{i}" for i in range(5000)) + " -> F"),
        input="a chain of 5000 subgoals (refused before any graph work)",
    ),
    Case(
        "graph-names-a-string",
        GraphError,
        "the subgoal names must be a sequence of strings, got 5",
        lambda: SubgoalGraph(5, []),  # type: ignore[arg-type]
        input="`SubgoalGraph(5, [])`",
    ),
    Case(
        "graph-edges-not-iterable",
        GraphError,
        "the edges must be an iterable of pairs, got None",
        lambda: SubgoalGraph.from_edges(None),  # type: ignore[arg-type]
        input="`from_edges(None)`",
    ),
    Case(
        "graph-edge-not-a-pair",
        GraphError,
        "an edge must be a pair (upstream, downstream), got 'key1'",
        lambda: SubgoalGraph.from_edges(["key1"]),  # type: ignore[list-item]
        input='`from_edges(["key1"])`',
    ),
    Case(
        "graph-edge-name-not-text",
        GraphError,
        "edge ('key1', ['F']): a subgoal name is a string, got ['F'] of type list",
        lambda: SubgoalGraph(["key1"], [("key1", ["F"])]),  # type: ignore[list-item]
        input='`SubgoalGraph(["key1"], [("key1", ["F"])])`',
    ),
    Case(
        "graph-index-edge-float",
        GraphError,
        "edge [0, 1.0] must be two indices in 0..1",
        lambda: SubgoalGraph.from_indices(["key1", "key2"], [[0, 1.0]]),  # type: ignore[list-item]
        input='`from_indices(["key1", "key2"], [[0, 1.0]])`',
    ),
    Case(
        "graph-index-edge-not-a-pair",
        GraphError,
        "edge 3 must be two indices in 0..1",
        lambda: SubgoalGraph.from_indices(["key1", "key2"], [3]),  # type: ignore[list-item]
        input='`from_indices(["key1", "key2"], [3])`',
    ),
    Case(
        "graph-index-name-not-text",
        GraphError,
        "a subgoal name is a string, got ['key1'] of type list",
        lambda: ONE.index(["key1"]),  # type: ignore[arg-type]
        input='`parse("key1 -> F").index(["key1"])`',
    ),
    Case(
        "graph-empty-required",
        GraphError,
        "the audit needs at least one subgoal, got the empty graph; give e.g. 'key1 -> F'",
        lambda: validate.require_subgoals(SubgoalGraph.parse("none").n, "the audit"),
    ),
]


def interval_cases(name: str, domain: str, bad: list[float]) -> list[Case]:
    """Out-of-domain, NaN and infinite values of one LearnConfig parameter."""
    cases = [
        Case(
            f"param-{name}-{value!r}",
            ParameterError,
            f"{name} must lie in {domain}, got {value!r}",
            config(**{name: value}),
            f"`LearnConfig({name}={value!r}).checked(graph)`",
        )
        for value in bad
    ]
    for value in (NAN, INF, -INF):
        cases.append(
            Case(
                f"param-{name}-{value!r}",
                ParameterError,
                f"{name} must be a finite real number in {domain}, got {value!r}",
                config(**{name: value}),
                f"`LearnConfig({name}={value!r}).checked(graph)`",
            )
        )
    cases.append(
        Case(
            f"param-{name}-list",
            ParameterError,
            f"{name} must be a finite real number in {domain}, got [0.5] of type list",
            config(**{name: [0.5]}),
            f"`LearnConfig({name}=[0.5]).checked(graph)`",
        )
    )
    return cases



def api_cases() -> list[Case]:
    """Calls of the public API whose bad input would otherwise end in a bare exception (issue 29,
    point 11)."""
    from subgoal_rl import api
    from subgoal_rl.benchmark.suite import Plan
    from subgoal_rl.trials.pools import local_backend

    def audit(**kw: object) -> Callable[[], object]:
        args: dict[str, object] = {"seeds": 1, "episodes": 1, **kw}
        return lambda: api.audit_subgoals("gw2", "key1 -> F", **args)  # type: ignore[arg-type]

    def ftz(x: object) -> Callable[[], object]:
        return lambda: eq.flush_to_zero(x)  # type: ignore[arg-type]

    number = "flush_to_zero: x must be one real number (a float), got"
    return [
        Case("api-learn-extensions-none", ParameterError,
             "extensions must be a tuple of names, got None",
             lambda: api.learn("gw2", "key1 -> F", extensions=None, episodes=1),
             "`learn('gw2', 'key1 -> F', extensions=None)`"),
        Case("api-learn-progress", ParameterError, "progress must be a callable or None, got int",
             lambda: api.learn("gw2", "key1 -> F", progress=3, episodes=1),
             "`learn(..., progress=3)`"),
        Case("api-audit-seeds-none", ParameterError,
             "seeds must be a count or a list of seeds, got NoneType", audit(seeds=None),
             "`audit_subgoals('gw2', 'key1 -> F', seeds=None)`"),
        Case("api-audit-seeds-float", ParameterError,
             "seeds must be a count or a list of seeds, got float", audit(seeds=1.5),
             "`audit_subgoals(..., seeds=1.5)`"),
        Case("api-audit-seeds-huge", ParameterError, "seeds must be <= 1000000, got 10000000000",
             audit(seeds=10**10), "`audit_subgoals(..., seeds=10**10)` (the list is built first)"),
        Case("api-audit-bootstrap-negative", ParameterError,
             "bootstrap_seed must be an integer >= 0, got -1", audit(bootstrap_seed=-1),
             "`audit_subgoals(..., bootstrap_seed=-1)` (checked before any trial runs)"),
        Case("api-audit-bootstrap-text", ParameterError,
             "bootstrap_seed must be an integer >= 0, got 'x'", audit(bootstrap_seed="x"),
             "`audit_subgoals(..., bootstrap_seed='x')`"),
        Case("api-audit-resamples-zero", ParameterError,
             "resamples must be an integer 1..1000000, got 0", audit(resamples=0),
             "`audit_subgoals(..., resamples=0)`"),
        Case("api-audit-thresholds-text", ParameterError,
             "thresholds must be a Thresholds (subgoal_rl.audit.rule), got str",
             audit(thresholds="x"), "`audit_subgoals(..., thresholds='x')`"),
        Case("api-audit-config-text", ParameterError,
             "config must be a LearnConfig (subgoal_rl.config), got str", audit(config="x"),
             "`audit_subgoals(..., config='x')`"),
        Case("api-audit-workers-text", ParameterError,
             "workers must be an integer >= 1, got str", audit(workers="x"),
             "`audit_subgoals(..., workers='x')`"),
        Case("api-audit-workers-huge", ParameterError, "workers must be <= 256, got 1000000000",
             audit(workers=10**9), "`audit_subgoals(..., workers=10**9)`"),
        Case("api-audit-progress", ParameterError, "progress must be a callable or None, got int",
             audit(progress=3), "`audit_subgoals(..., progress=3)`"),
        Case("api-audit-unknown-option", ParameterError,
             "unknown option(s) foo of audit_subgoals; it takes backend, bootstrap_seed, cache, "
             "config, engine, progress, resamples, thresholds, trials, workers",
             audit(foo=3), "`audit_subgoals(..., foo=3)`"),
        Case("api-local-workers-huge", ParameterError, "workers must be <= 256, got 99999",
             lambda: local_backend(99999), "`trials.pools.local_backend(99999)`"),
        Case("api-bench-repeats-huge", ParameterError, "repeats must be <= 100, got 1000",
             lambda: Plan(repeats=1000), "`benchmark.suite.Plan(repeats=1000)`"),
        Case("api-bench-max-keys-huge", ParameterError, "max_keys must be <= 12, got 13",
             lambda: Plan(max_keys=13), "`benchmark.suite.Plan(max_keys=13)`"),
        Case("api-flush-none", ParameterError, f"{number} NoneType", ftz(None),
             "`equations.flush_to_zero(None)`"),
        Case("api-flush-text", ParameterError, f"{number} str", ftz("x"),
             "`equations.flush_to_zero('x')`"),
        Case("api-flush-ragged", ParameterError, f"{number} list", ftz([[1.0], [1.0, 2.0]]),
             "`equations.flush_to_zero([[1.0], [1.0, 2.0]])`, a ragged list"),
        Case("api-flush-empty", ParameterError, f"{number} list", ftz([]),
             "`equations.flush_to_zero([])`"),
        Case("api-flush-3d", ParameterError, f"{number} an array of shape (2, 2, 2)",
             ftz(np.zeros((2, 2, 2))), "`equations.flush_to_zero(np.zeros((2, 2, 2)))`"),
        Case("api-flush-bool", ParameterError, f"{number} bool", ftz(True),
             "`equations.flush_to_zero(True)`"),
    ]  # fmt: skip

PARAMETERS = [
    *interval_cases("alpha", "(0.0, 1.0]", [0.0, -0.5, 1.5]),
    *interval_cases("gamma", "[0.0, 1.0)", [-0.5, 1.0]),
    *interval_cases("beta", "(0.0, 1.0)", [0.0, 1.0]),
    *interval_cases("temperature", "(0.0, inf)", [0.0, -1.0]),
    *interval_cases("epsilon", "[0.0, 1.0]", [-0.1, 1.5]),
    Case(
        "param-draw-u-one",
        ParameterError,
        "u must lie in [0.0, 1.0), got 1.0",
        lambda: softmax_draw([0.0, 0.0], 0.1, 1.0),
        "`softmax_draw([0.0, 0.0], 0.1, 1.0)`: a uniform u outside [0, 1)",
    ),
    Case(
        "param-draw-temperature-zero",
        ParameterError,
        "temperature must lie in (0.0, inf), got 0.0",
        lambda: softmax_draw([0.0, 0.0], 0.0, 0.5),
        "`softmax_draw([0.0, 0.0], 0.0, 0.5)` (the draws check their arguments, N-7)",
    ),
    Case(
        "param-draw-epsilon-above-one",
        ParameterError,
        "epsilon must lie in [0.0, 1.0], got 1.5",
        lambda: epsilon_greedy_draw([0.0, 0.0], 1.5, 0.5),
        "`epsilon_greedy_draw([0.0, 0.0], 1.5, 0.5)`",
    ),
    Case(
        "param-alpha-str",
        ParameterError,
        "alpha must be a finite real number in (0.0, 1.0], got '0.1' of type str",
        config(alpha="0.1"),
    ),
    Case(
        "param-alpha-none",
        ParameterError,
        "alpha must be a finite real number in (0.0, 1.0], got None of type NoneType",
        config(alpha=None),
    ),
    Case(
        "param-alpha-bool",
        ParameterError,
        "alpha must be a finite real number in (0.0, 1.0], got True of type bool",
        config(alpha=True),
    ),
    Case(
        "param-alpha-huge-int",
        ParameterError,
        "alpha must be a finite real number in (0.0, 1.0], got an int too large for a float",
        config(alpha=10**400),
    ),
    Case(
        "param-delta-0",
        ParameterError,
        "delta[0] must lie in (0.0, 1.0], got 0.0",
        config(delta=(0.0,)),
    ),
    Case(
        "param-delta-above-1",
        ParameterError,
        "delta[0] must lie in (0.0, 1.0], got 1.5",
        config(delta=(1.5,)),
    ),
    Case(
        "param-delta-nan",
        ParameterError,
        "delta[0] must be a finite real number in (0.0, 1.0], got nan",
        config(delta=(NAN,)),
    ),
    Case(
        "param-delta-str",
        ParameterError,
        "delta[0] must be a finite real number in (0.0, 1.0], got 'x' of type str",
        config(delta=("x",)),
    ),
    Case(
        "param-delta-length",
        ParameterError,
        "delta must have one value per subgoal: 1 value(s) for 1 subgoal(s), got 2: [0.01, 0.01]",
        config(delta=(0.01, 0.01)),
    ),
    Case(
        "param-delta-length-empty-graph",
        ParameterError,
        "delta must have one value per subgoal: 0 value(s) for 0 subgoal(s), got 1: [0.01]",
        lambda: LearnConfig(delta=(0.01,)).checked(SubgoalGraph.parse("none")),
    ),
    Case(
        "param-delta-not-a-sequence",
        ParameterError,
        "delta must be a sequence of 1 number(s) in (0.0, 1.0], one per subgoal, got 0.01",
        lambda: validate.deltas(0.01, 1),
    ),
    Case(
        "param-episodes-0",
        ParameterError,
        "episodes must be an integer >= 1, got 0",
        config(episodes=0),
    ),
    Case(
        "param-episodes-float",
        ParameterError,
        "episodes must be an integer >= 1, got 2.5",
        config(episodes=2.5),
    ),
    Case(
        "param-episodes-bool",
        ParameterError,
        "episodes must be an integer >= 1, got True",
        config(episodes=True),
    ),
    Case(
        "param-max-episodes-below",
        ParameterError,
        "max_episodes (5) must be >= episodes (10)",
        config(episodes=10, max_episodes=5),
    ),
    Case(
        "param-max-steps-0",
        ParameterError,
        "max_steps must be an integer >= 1, got 0",
        config(max_steps=0),
    ),
    Case(
        "param-seed-negative",
        ParameterError,
        "seed must be an integer >= 0, got -1",
        config(seed=-1),
    ),
    Case(
        "param-seed-float",
        ParameterError,
        "seed must be an integer >= 0, got 1.5",
        config(seed=1.5),
    ),
    Case(
        "param-control",
        ParameterError,
        "control must be one of ('on', 'off', 'c-only', 'd-only'), got 'maybe'",
        config(control="maybe"),
    ),
    Case(
        "param-selector",
        ParameterError,
        "selector must be one of ('softmax', 'epsilon-greedy'), got 'greedy'",
        config(selector="greedy"),
    ),
    Case(
        "param-engine",
        ParameterError,
        "engine must be one of ('reference', 'fast', 'auto'), got 'turbo'",
        lambda: engine.resolve("turbo"),
    ),
    Case(
        "param-reduce-c-beta",
        ParameterError,
        "beta must lie in (0.0, 1.0), got 1.0",
        lambda: eq.reduce_c(1.0, 1.0),
    ),
    Case(
        "param-reduce-c-negative",
        ParameterError,
        "c_i must lie in [0.0, inf), got -1.0",
        lambda: eq.reduce_c(-1.0, 0.5),
    ),
    Case(
        "param-reduce-c-inf",
        ParameterError,
        "c_i must be a finite real number in [0.0, inf), got inf",
        lambda: eq.reduce_c(INF, 0.5),
    ),
    Case(
        "param-d-circ-c-nan",
        ParameterError,
        "c_i must be a finite real number in [0.0, inf), got nan",
        lambda: eq.d_circ(np.array([1.0, 0.0]), np.array([0.0, 1.0]), NAN),
    ),
    Case(
        "param-update-d-nan",
        ParameterError,
        "d_i must be a finite real number in [0.0, inf), got nan",
        lambda: eq.update_d(NAN, 0.5, 0.1),
    ),
    Case(
        "param-update-d-circ-negative",
        ParameterError,
        "d_circ_i must be >= 0 (+inf allowed), got -1.0",
        lambda: eq.update_d(1.0, -1.0, 0.1),
    ),
    Case(
        "param-update-d-circ-nan",
        ParameterError,
        "d_circ_i must be >= 0 (+inf allowed), got nan",
        lambda: eq.update_d(1.0, NAN, 0.1),
    ),
    Case(
        "param-update-d-delta",
        ParameterError,
        "delta_i must lie in (0.0, 1.0], got 0.0",
        lambda: eq.update_d(1.0, 0.5, 0.0),
    ),
    Case(
        "param-q-sa-nan",
        ParameterError,
        "q_sa must be a finite real number, got nan",
        lambda: eq.q_learning_update(NAN, 0.0, None, 0.1, 0.9),
    ),
    Case(
        "param-reward-inf",
        ParameterError,
        "reward must be a finite real number, got inf",
        lambda: eq.q_learning_update(0.0, INF, None, 0.1, 0.9),
    ),
    Case(
        "param-update-alpha",
        ParameterError,
        "alpha must lie in (0.0, 1.0], got 0.0",
        lambda: eq.q_learning_update(0.0, 1.0, None, 0.0, 0.9),
    ),
    Case(
        "param-control-step-delta",
        ParameterError,
        "delta must have one value per subgoal: 1 value(s) for 1 subgoal(s), got 2: [0.1, 0.2]",
        lambda: control_step([0.0, 1.0], [[1.0, 0.0]], [1.0], [1.0], ONE, 0.5, [0.1, 0.2]),
    ),
    Case(
        "param-control-step-beta",
        ParameterError,
        "beta must be a finite real number in (0.0, 1.0), got nan",
        lambda: control_step([0.0, 1.0], [[1.0, 0.0]], [1.0], [1.0], ONE, NAN, [0.1]),
    ),
    Case(
        "param-control-step-not-a-graph",
        GraphError,
        "graph must be a SubgoalGraph, got 'key1 -> F' of type str (build one with "
        "SubgoalGraph.parse)",
        lambda: control_step(
            [0.0, 1.0], [[1.0, 0.0]], [1.0], [1.0], "key1 -> F", 0.5, [0.1]  # type: ignore[arg-type]
        ),
        input='`control_step(..., graph="key1 -> F", ...)`',
    ),
    Case(
        "param-episodes-huge",
        ParameterError,
        "episodes must be at most 2**62 - 1 = 4611686018427387903 (the engines' 64-bit "
        "counters), got 100000000000000000000",
        config(episodes=10**20),
        input="`episodes=10**20`",
    ),
    Case(
        "param-max-episodes-huge",
        ParameterError,
        "max_episodes must be at most 2**62 - 1 = 4611686018427387903 (the engines' 64-bit "
        "counters), got 4611686018427387904",
        config(max_episodes=2**62),
        input="`max_episodes=2**62`",
    ),
    Case(
        "param-max-steps-huge",
        ParameterError,
        "max_steps must be at most 2**62 - 1 = 4611686018427387903 (the engines' 64-bit "
        "counters), got 4611686018427387904",
        config(max_steps=2**62),
        input="`max_steps=2**62`",
    ),
    Case(
        "param-seed-2-64",
        ParameterError,
        "seed must be below 2**64 = 18446744073709551616 (one 64-bit word), got "
        "18446744073709551616",
        config(seed=2**64),
        input="`seed=2**64` (unchecked, it would wrap to seed 0)",
    ),
    Case(
        "param-control-array",
        ParameterError,
        "control must be one of ('on', 'off', 'c-only', 'd-only'), got array(['on', 'off'], "
        "dtype='<U3')",
        config(control=np.array(["on", "off"])),
        input='`control=np.array(["on", "off"])`',
    ),
    Case(
        "param-selector-list",
        ParameterError,
        "selector must be one of ('softmax', 'epsilon-greedy'), got ['softmax']",
        config(selector=["softmax"]),
        input='`selector=["softmax"]`',
    ),
    *api_cases(),
]

# The arrays of one state's rows: q (A,), q_sub (n, A), c and d (n,), all fine.
Q = [0.0, 1.0]
Q_SUB = [[1.0, 0.0]]
C = [1.0]
D = [1.0]
FINITE = "must hold finite values only (no NaN or inf), got"
REAL = "must be an array of real numbers of shape"


def vector_functions() -> dict[str, Callable[[object], object]]:
    """Every equation function of one action vector, called with that vector."""
    return {
        "q_learning_update": lambda v: eq.q_learning_update(0.0, 0.0, v, 0.1, 0.9),
        "downstream_greedy_action": lambda v: eq.downstream_greedy_action(v),
        "subgoal_greedy_action": lambda v: eq.subgoal_greedy_action(v),
    }


def pair_functions() -> dict[str, Callable[[object, object], object]]:
    """Every equation function of the pair (Q_i(s, .), Q~_i(s, .))."""
    return {
        "preconditions_hold": lambda a, b: eq.preconditions_hold(a, b),
        "conflict_actions": lambda a, b: eq.conflict_actions(a, b),
        "is_redundant": lambda a, b: eq.is_redundant(a, b),
        "is_harmful": lambda a, b: eq.is_harmful(a, b),
        "d_circ": lambda a, b: eq.d_circ(a, b, 1.0),
    }


def row_functions() -> dict[str, Callable[[object, object, object, object], object]]:
    """Every function of one state's rows (q, q_sub, c, d)."""
    return {
        "composite_q": lambda q, qs, c, d: eq.composite_q(q, qs, c, d),
        "q_tilde": lambda q, qs, c, d: eq.q_tilde(q, qs, c, d, ()),
        "control_step": lambda q, qs, c, d: control_step(q, qs, c, d, ONE, 0.5, [0.1]),
    }


def array_cases() -> list[Case]:
    """Wrong shapes, NaN and inf for every equation function."""
    cases = []
    for fn, f in vector_functions().items():
        arg = "q_next" if fn == "q_learning_update" else fn.split("_")[0]
        arg = {"downstream": "q_tilde_i", "subgoal": "q_i"}.get(arg, arg)
        cases += [
            Case(
                f"array-{fn}-shape",
                ArrayError,
                f"{arg} must have shape (A,) (1-d), got shape (1, 2)",
                lambda f=f: f([[0.0, 1.0]]),
                f"`{fn}`: a 2-d row",
            ),
            Case(
                f"array-{fn}-empty",
                ArrayError,
                f"{arg} must hold at least one action (A >= 1), got shape (0,)",
                lambda f=f: f([]),
                f"`{fn}`: no action (`[]`)",
            ),
            Case(
                f"array-{fn}-nan",
                ArrayError,
                f"{arg} {FINITE} {arg}[1] = nan",
                lambda f=f: f([0.0, NAN]),
                f"`{fn}`: a NaN",
            ),
            Case(
                f"array-{fn}-inf",
                ArrayError,
                f"{arg} {FINITE} {arg}[0] = inf",
                lambda f=f: f([INF, 0.0]),
                f"`{fn}`: an infinity",
            ),
        ]
    for fn, g in pair_functions().items():
        cases += [
            Case(
                f"array-{fn}-shape",
                ArrayError,
                "q_i must have shape (A,) (1-d), got shape (2, 1)",
                lambda g=g: g([[1.0], [0.0]], [0.0, 1.0]),
                f"`{fn}`: a 2-d row",
            ),
            Case(
                f"array-{fn}-lengths",
                ArrayError,
                "q_i has 2 actions but q_tilde_i has 3; "
                "both must have the same number of actions A (the last axis)",
                lambda g=g: g([1.0, 0.0], [0.0, 1.0, 0.0]),
                f"`{fn}`: `q_i` and `q_tilde_i` of different lengths",
            ),
            Case(
                f"array-{fn}-nan",
                ArrayError,
                f"q_tilde_i {FINITE} q_tilde_i[0] = nan",
                lambda g=g: g([1.0, 0.0], [NAN, 1.0]),
                f"`{fn}`: a NaN",
            ),
            Case(
                f"array-{fn}-inf",
                ArrayError,
                f"q_i {FINITE} q_i[1] = -inf",
                lambda g=g: g([1.0, -INF], [0.0, 1.0]),
                f"`{fn}`: an infinity",
            ),
        ]
    for fn, h in row_functions().items():
        qn, qsn = ("q_s", "q_sub_s") if fn == "control_step" else ("q", "q_sub")
        cases += [
            Case(
                f"array-{fn}-q-shape",
                ArrayError,
                f"{qn} must have shape (A,) (1-d), got shape (1, 2)",
                lambda h=h: h([Q], Q_SUB, C, D),
                f"`{fn}`: `{qn}` 2-d",
            ),
            Case(
                f"array-{fn}-q-sub-shape",
                ArrayError,
                f"{qsn} must have shape (n, A) (2-d), got shape (2,)",
                lambda h=h: h(Q, Q_SUB[0], C, D),
                f"`{fn}`: `{qsn}` 1-d",
            ),
            Case(
                f"array-{fn}-actions",
                ArrayError,
                f"{qsn} has 3 actions but {qn} has 2; "
                "both must have the same number of actions A (the last axis)",
                lambda h=h: h(Q, [[1.0, 0.0, 0.0]], C, D),
                f"`{fn}`: `{qsn}` with 3 actions, `{qn}` with 2",
            ),
            Case(
                f"array-{fn}-c-shape",
                ArrayError,
                "c must have shape (1,), one coefficient per subgoal, got shape (2,)",
                lambda h=h: h(Q, Q_SUB, [1.0, 1.0], D),
                f"`{fn}`: `c` of 2 values for 1 subgoal",
            ),
            Case(
                f"array-{fn}-q-nan",
                ArrayError,
                f"{qn} {FINITE} {qn}[0] = nan",
                lambda h=h: h([NAN, 1.0], Q_SUB, C, D),
                f"`{fn}`: NaN in `{qn}`",
            ),
            Case(
                f"array-{fn}-q-sub-inf",
                ArrayError,
                f"{qsn} {FINITE} {qsn}[0, 1] = inf",
                lambda h=h: h(Q, [[1.0, INF]], C, D),
                f"`{fn}`: inf in `{qsn}`",
            ),
            Case(
                f"array-{fn}-d-nan",
                ParameterError,
                "d must hold finite coefficients >= 0, got d[0] = nan",
                lambda h=h: h(Q, Q_SUB, C, [NAN]),
                f"`{fn}`: NaN in `d`",
            ),
            Case(
                f"array-{fn}-c-negative",
                ParameterError,
                "c must hold finite coefficients >= 0, got c[0] = -0.5",
                lambda h=h: h(Q, Q_SUB, [-0.5], D),
                f"`{fn}`: `c = [-0.5]`",
            ),
        ]
    cases += [
        Case(
            "array-q-tilde-downstream",
            ArrayError,
            "downstream must hold distinct indices in 0..0, got [3]",
            lambda: eq.q_tilde(Q, Q_SUB, C, D, [3]),
        ),
        Case(
            "array-q-tilde-downstream-float",
            ArrayError,
            "downstream must hold distinct indices in 0..0, got [0.5]",
            lambda: eq.q_tilde(Q, Q_SUB, C, D, [0.5]),
            input="`q_tilde(q, q_sub, c, d, [0.5])`",
        ),
        Case(
            "array-q-tilde-downstream-bool",
            ArrayError,
            "downstream must hold distinct indices in 0..0, got [True]",
            lambda: eq.q_tilde(Q, Q_SUB, C, D, [True]),
            input="`q_tilde(q, q_sub, c, d, [True])`",
        ),
        Case(
            "array-q-tilde-downstream-none",
            ArrayError,
            "downstream must hold distinct indices in 0..0, got None",
            lambda: eq.q_tilde(Q, Q_SUB, C, D, None),  # type: ignore[arg-type]
            input="`q_tilde(q, q_sub, c, d, None)`",
        ),
        Case(
            "array-control-step-graph",
            ArrayError,
            "q_sub_s has 2 rows but the graph 1 subgoals",
            lambda: control_step(
                Q, [[1.0, 0.0], [0.0, 1.0]], [1.0, 1.0], [1.0, 1.0], ONE, 0.5, [0.1]
            ),
        ),
        Case(
            "array-strings",
            ArrayError,
            f"q {REAL} (A,), got ['0', '1'] (dtype <U1)",
            lambda: eq.composite_q(["0", "1"], Q_SUB, C, D),
        ),
        Case(
            "array-complex",
            ArrayError,
            f"q {REAL} (A,), got [1j, 0.0] (dtype complex128)",
            lambda: eq.composite_q([1j, 0.0], Q_SUB, C, D),
        ),
        Case(
            "array-bool",
            ArrayError,
            f"q {REAL} (A,), got [True, False] (dtype bool)",
            lambda: eq.composite_q([True, False], Q_SUB, C, D),
        ),
        Case(
            "array-ragged",
            ArrayError,
            f"q_sub {REAL} (n, A), got [[1.0, 0.0], [1.0]]: setting an array element with a "
            "sequence",
            lambda: eq.composite_q(Q, [[1.0, 0.0], [1.0]], [1.0, 1.0], [1.0, 1.0]),
        ),
        Case(
            "array-none",
            ArrayError,
            f"q {REAL} (A,), got [None, 1.0] (holds None of type NoneType)",
            lambda: eq.composite_q([None, 1.0], Q_SUB, C, D),
        ),
    ]
    return cases


ARRAYS = array_cases()
CATALOGUE = MAPS + GRAPHS + PARAMETERS + ARRAYS

INPUTS: dict[str, str] = {
    "map-empty": "empty file",
    "map-no-rows": "only a comment, a blank line and a `!door` line",
    "map-ragged-short": "a row shorter than the first",
    "map-ragged-long": "a row longer than the first (CRLF line ends)",
    "map-no-start": "no `S`",
    "map-two-starts": "two `S`",
    "map-no-goal": "no `G`",
    "map-two-goals": "two `G`",
    "map-unknown-character": "unknown character",
    "map-lowercase-door": "a lowercase letter",
    "map-tab": "a tab inside a grid row (a line of only spaces and tabs is blank, not an error)",
    "map-form-feed": "a form feed in a row (only `\\n`, `\\r\\n`, `\\r` end lines)",
    "map-bom": "a UTF-8 byte-order mark",
    "map-key-twice": "key 1 on two cells",
    "map-door-no-key": "door `B` (key 2) with only key 1 on the map",
    "map-door-keys-absent": "`!door A 5 6` with only key 1 on the map",
    "map-directive-unknown": "`!wall A 1`",
    "map-directive-short": "`!door A` (no key)",
    "map-directive-start": "`!door S 1`",
    "map-directive-goal": "`!door  G 1`",
    "map-directive-letter": "`!door AB 1`",
    "map-directive-key-0": "`!door A 1 0`",
    "map-directive-key-10": "`!door A 10`",
    "map-directive-key-unicode": "`!door A` with an Arabic-Indic digit one",
    "map-directive-twice": "two `!door A` lines",
    "map-directive-unused": "`!door B 1`, no door `B` on the map",
    "map-not-utf8": "byte 0xff in a row",
    "map-latin1": "a Latin-1 `é` in a comment",
    "map-no-such-file": '`load_map("nosuch.txt")`',
    "map-unknown-world": '`load_map("gw9")`',
    "map-directory": '`load_map("maps")`, a folder',
    "map-no-name": '`load_map("")`',
    "map-unprintable-name": '`load_map("a\\nb")` (unprintable names are quoted)',
    "map-name-too-long": '`load_map("a" * 256)`, longer than the file system allows',
    "map-goal-unreachable": "`#S#G#`: a wall between S and G (`load_world`, `build_dynamics`)",
    "map-key-behind-its-door": "`#SA1G#`: key 1 lies behind door A, which needs it",
    "map-too-many-states": "9 keys on 13x1 cells, `max_states=1000`",
    "map-too-many-states-default": "9 keys on 100x100 cells, default budget 2^22 states",
    "map-max-states-not-int": '`max_states="x"` passed to `load_world`',
    "graph-cycle": '`parse("key1 -> key2 -> key1 -> F")`',
    "graph-self-loop": '`parse("key1 -> key1 -> F")`',
    "graph-unknown-subgoal": '`SubgoalGraph(["key1"], [("key1", "key9"), ("key1", "F")])`',
    "graph-unknown-index-name": '`parse("key1 -> F").index("key2")`',
    "graph-not-a-key": '`subgoal_keys(parse("door1 -> F"), load_world("gw2"))`',
    "graph-key-not-on-map": '`subgoal_keys(parse("key1 -> key3 -> F"), load_world("gw2"))`',
    "graph-invalid-name": '`parse("key 1 -> F")`',
    "graph-empty-name": '`parse("key1 -> -> F")`',
    "graph-alone": '`parse("key1")`',
    "graph-duplicate-name": '`SubgoalGraph(["key1", "key1"], [("key1", "F")])`',
    "graph-duplicate-edge": '`parse("key1 -> F; key1 -> F")`',
    "graph-goal-as-subgoal": '`SubgoalGraph(["F"], [])`',
    "graph-edge-out-of-goal": '`parse("key1 -> F -> key2")`',
    "graph-goal-unreachable": '`parse("key1 -> key2")`',
    "graph-not-text": "`parse(None)`",
    "graph-bad-index-edge": '`from_indices(["key1"], [[0, 1]])`',
    "graph-empty-downstream": '`parse("none").downstream(0)`',
    "graph-empty-required": '`validate.require_subgoals(parse("none").n, "the audit")`',
    "param-alpha-str": '`alpha="0.1"`',
    "param-alpha-none": "`alpha=None`",
    "param-alpha-bool": "`alpha=True`",
    "param-alpha-huge-int": "`alpha=10**400`",
    "param-delta-0": "`delta=(0.0,)`",
    "param-delta-above-1": "`delta=(1.5,)`",
    "param-delta-nan": "`delta=(nan,)`",
    "param-delta-str": '`delta=("x",)`',
    "param-delta-length": "`delta=(0.01, 0.01)` for one subgoal",
    "param-delta-length-empty-graph": '`LearnConfig(delta=(0.01,)).checked(parse("none"))`',
    "param-delta-not-a-sequence": "`validate.deltas(0.01, 1)`",
    "param-episodes-0": "`episodes=0`",
    "param-episodes-float": "`episodes=2.5`",
    "param-episodes-bool": "`episodes=True`",
    "param-max-episodes-below": "`episodes=10, max_episodes=5`",
    "param-max-steps-0": "`max_steps=0`",
    "param-seed-negative": "`seed=-1`",
    "param-seed-float": "`seed=1.5`",
    "param-control": '`control="maybe"`',
    "param-selector": '`selector="greedy"`',
    "param-engine": '`engine.resolve("turbo")` (also `engine.run(..., engine="turbo")`)',
    "param-reduce-c-beta": "`reduce_c(1.0, 1.0)`",
    "param-reduce-c-negative": "`reduce_c(-1.0, 0.5)`",
    "param-reduce-c-inf": "`reduce_c(inf, 0.5)`",
    "param-d-circ-c-nan": "`d_circ(q_i, q_tilde_i, nan)`",
    "param-update-d-nan": "`update_d(nan, 0.5, 0.1)`",
    "param-update-d-circ-negative": "`update_d(1.0, -1.0, 0.1)`",
    "param-update-d-circ-nan": "`update_d(1.0, nan, 0.1)`",
    "param-update-d-delta": "`update_d(1.0, 0.5, 0.0)`",
    "param-q-sa-nan": "`q_learning_update(nan, 0.0, None, 0.1, 0.9)`",
    "param-reward-inf": "`q_learning_update(0.0, inf, None, 0.1, 0.9)`",
    "param-update-alpha": "`q_learning_update(0.0, 1.0, None, 0.0, 0.9)`",
    "param-control-step-delta": "`control_step(..., delta=[0.1, 0.2])`, one subgoal",
    "param-control-step-beta": "`control_step(..., beta=nan, ...)`",
    "array-q-tilde-downstream": "`q_tilde(q, q_sub, c, d, [3])`, one subgoal",
    "array-control-step-graph": "`control_step` with 2 rows of `q_sub_s` and a graph of 1 subgoal",
    "array-strings": '`composite_q(["0", "1"], ...)`',
    "array-complex": "`composite_q([1j, 0.0], ...)`",
    "array-bool": "`composite_q([True, False], ...)`",
    "array-ragged": "`q_sub=[[1.0, 0.0], [1.0]]`",
    "array-none": "`composite_q([None, 1.0], ...)`",
}
"""The "bad input" cell of docs/errors.md for the entries written out by hand, by id (the
generated entries of ``interval_cases`` and ``array_cases`` carry their own)."""


# ---------------------------------------------------------------- the command line


@dataclass(frozen=True)
class CliCase:
    """One command line: exit code 2 and ``last`` as the last line on stderr."""

    id: str
    argv: tuple[str, ...]
    last: str
    usage: bool = False
    """True for argparse usage errors (a usage line precedes the error line)."""
    note: str = ""
    """Said after the command in docs/errors.md, e.g. ``(a ragged map)``."""


LEARN = ("learn", "--episodes", "1")
KEY1 = ("--subgoals", "key1 -> F")
ERR = "subgoal-rl: error: "
LEARN_CASES = [
    CliCase(
        "cli-learn-unknown-world",
        (*LEARN, "--world", "nosuch"),
        f"{ERR}nosuch: no such map file, and not a built-in world {BUILT_IN}",
    ),
    CliCase(
        "cli-learn-bad-map",
        (*LEARN, "--world", "bad.txt"),
        f"{ERR}bad.txt:2:5: ragged row of 4 cells, but the first row (line 1) has 5; "
        "every row must have 5 cells",
        note="(a ragged map)",
    ),
    CliCase(
        "cli-learn-graph-cycle",
        (*LEARN, "--subgoals", "key1 -> key2 -> key1 -> F"),
        f"{ERR}the subgoal graph has a cycle: key1 -> key2 -> key1",
    ),
    CliCase(
        "cli-learn-graph-syntax",
        (*LEARN, "--subgoals", "key1 => F"),
        f"{ERR}invalid subgoal name 'key1 => F': use letters, digits and _",
    ),
    CliCase(
        "cli-learn-key-not-on-map",
        (*LEARN, "--subgoals", "key3 -> F"),
        f"{ERR}subgoal 'key3': there is no key 3 on map gw2 (keys: [1, 2])",
        note="(gw2 has keys 1 and 2)",
    ),
    CliCase(
        "cli-learn-delta-text",
        (*LEARN, *KEY1, "--delta", "abc"),
        f"{ERR}--delta must be comma-separated numbers, got 'abc'",
    ),
    CliCase(
        "cli-learn-delta-range",
        (*LEARN, *KEY1, "--delta", "0"),
        f"{ERR}delta[0] must lie in (0.0, 1.0], got 0.0",
    ),
    CliCase(
        "cli-learn-delta-nan",
        (*LEARN, *KEY1, "--delta", "nan"),
        f"{ERR}delta[0] must be a finite real number in (0.0, 1.0], got nan",
    ),
    CliCase(
        "cli-learn-delta-length",
        (*LEARN, *KEY1, "--delta", "0.01,0.02"),
        f"{ERR}delta must have one value per subgoal: 1 value(s) for 1 subgoal(s), "
        "got 2: [0.01, 0.02]",
        note="(one subgoal)",
    ),
    CliCase(
        "cli-learn-delta-no-subgoals",
        (*LEARN, "--delta", "0.01"),
        f"{ERR}delta must have one value per subgoal: 0 value(s) for 0 subgoal(s), got 1: [0.01]",
        note="(no subgoals)",
    ),
    CliCase(
        "cli-learn-seed-negative",
        (*LEARN, "--seed", "-1"),
        f"{ERR}seed must be an integer >= 0, got -1",
    ),
    CliCase(
        "cli-learn-episodes-0",
        ("learn", "--episodes", "0"),
        f"{ERR}episodes must be an integer >= 1, got 0",
    ),
    CliCase(
        "cli-learn-alpha",
        (*LEARN, "--alpha", "2"),
        f"{ERR}alpha must lie in (0.0, 1.0], got 2.0",
    ),
    CliCase(
        "cli-learn-temperature-inf",
        (*LEARN, "--temperature", "inf"),
        f"{ERR}temperature must be a finite real number in (0.0, inf), got inf",
    ),
    CliCase(
        "cli-learn-seed-text",
        (*LEARN, "--seed", "x"),
        "subgoal-rl learn: error: argument --seed: invalid int value: 'x'",
        usage=True,
    ),
    CliCase(
        "cli-learn-control-choice",
        (*LEARN, "--control", "bad"),
        "subgoal-rl learn: error: argument --control: invalid choice: 'bad' "
        "(choose from 'on', 'off', 'c-only', 'd-only')",
        usage=True,
    ),
    CliCase(
        "cli-learn-episodes-huge",
        ("learn", "--episodes", "99999999999999999999"),
        f"{ERR}episodes must be at most 2**62 - 1 = 4611686018427387903 (the engines' 64-bit "
        "counters), got 99999999999999999999",
    ),
    CliCase(
        "cli-learn-seed-2-64",
        (*LEARN, "--seed", "18446744073709551616"),
        f"{ERR}seed must be below 2**64 = 18446744073709551616 (one 64-bit word), got "
        "18446744073709551616",
    ),
    CliCase(
        "cli-learn-delta-underflow",
        (*LEARN, *KEY1, "--delta", "1e-400"),
        f"{ERR}--delta: 1e-400 underflows to 0.0 in binary64 (the smallest positive double is "
        "about 4.9e-324)",
    ),
    CliCase(
        "cli-learn-delta-overflow",
        (*LEARN, *KEY1, "--delta", "1e400"),
        f"{ERR}--delta: 1e400 overflows binary64 (to an infinity)",
    ),
    CliCase(
        "cli-learn-delta-arabic-digits",
        (*LEARN, *KEY1, "--delta", "\u0660.\u0660\u0661"),
        f"{ERR}--delta must be comma-separated numbers in ASCII digits, got "
        "'\u0660.\u0660\u0661'",
        note="(Arabic-Indic digits, which maps refuse too)",
    ),
    CliCase(
        "cli-unknown-option",
        (*LEARN, "--bogus"),
        "subgoal-rl: error: unrecognized arguments: --bogus",
        usage=True,
    ),
]
QUICK = ("--horizon", "1", "--jobs", "1", "--no-plots")
"""Bounds a reproduce run, should a check below ever let one start."""
REPRODUCE_CASES = [
    CliCase(
        "cli-reproduce-unknown-table",
        ("reproduce", "table9", *QUICK),
        "subgoal-rl reproduce: error: argument target: invalid choice: 'table9' (choose from "
        "'table1', 'table2', 'table3', 'table4', 'table5', 'tables', 'ablation', 'all')",
        usage=True,
    ),
    CliCase(
        "cli-reproduce-seeds-0",
        ("reproduce", "table2", "--seeds", "0", *QUICK),
        f"{ERR}--seeds must be >= 1, got 0",
    ),
    CliCase(
        "cli-reproduce-seeds-negative",
        ("reproduce", "table2", "--seeds", "-3", *QUICK),
        f"{ERR}--seeds must be >= 1, got -3",
    ),
    CliCase(
        "cli-reproduce-seeds-text",
        ("reproduce", "table2", "--seeds", "many", *QUICK),
        "subgoal-rl reproduce: error: argument --seeds: invalid int value: 'many'",
        usage=True,
    ),
    CliCase(
        "cli-reproduce-out-under-a-file",
        ("reproduce", "table2", "--out", "bad.txt/results", *QUICK),
        f"{ERR}--out bad.txt/results: bad.txt is a file, not a folder; --out names a folder "
        "(made if missing)",
        note="(`bad.txt` is a file)",
    ),
    CliCase(
        "cli-reproduce-out-is-a-file",
        ("reproduce", "table2", "--out", "bad.txt", *QUICK),
        f"{ERR}--out bad.txt: a file, not a folder; --out names a folder (made if missing)",
        note="(`bad.txt` is a file)",
    ),
]
REPRODUCE_CASES += [
    CliCase(
        "cli-reproduce-seeds-huge",
        ("reproduce", "table2", "--seeds", "99999999999999999999", *QUICK),
        f"{ERR}--seeds must be <= 1000000, got 99999999999999999999",
    ),
    CliCase(
        "cli-reproduce-horizon-huge",
        ("reproduce", "table2", "--seeds", "1", "--jobs", "1", "--no-plots",
         "--horizon", "99999999999999999999"),
        f"{ERR}--horizon must be <= 4611686018427387903, got 99999999999999999999",
    ),
    CliCase(
        "cli-reproduce-max-episodes-huge",
        ("reproduce", "table2", "--max-episodes", "99999999999999999999", *QUICK),
        f"{ERR}--max-episodes must be <= 4611686018427387903, got 99999999999999999999",
    ),
    CliCase(
        "cli-reproduce-out-empty",
        ("reproduce", "table2", "--out", "", *QUICK),
        f"{ERR}--out must name a folder, got ''",
        note="(an empty name would be the current folder)",
    ),
    CliCase(
        "cli-reproduce-out-dev-null",
        ("reproduce", "table2", "--out", "/dev/null", *QUICK),
        f"{ERR}--out /dev/null: a file, not a folder; --out names a folder (made if missing)",
    ),
]  # fmt: skip
SWEEP = ("sweep", "--episodes", "1", "--seeds", "1", "--jobs", "1")
"""Bounds a sweep, should a check below ever let one start."""
SWEEP_CASES = [
    CliCase(
        "cli-sweep-seeds-huge",
        ("sweep", "--episodes", "1", "--jobs", "1", "--seeds", "100000000000"),
        f"{ERR}--seeds must be <= 1000000, got 100000000000",
        note="(refused before the seed list is built)",
    ),
    CliCase(
        "cli-sweep-seeds-past-2-64",
        (*SWEEP, "--first-seed", "18446744073709551616"),
        f"{ERR}seeds 18446744073709551616..18446744073709551616 go past 2**64 - 1, "
        "the largest seed",
    ),
    CliCase(
        "cli-sweep-episodes-huge",
        ("sweep", "--seeds", "1", "--jobs", "1", "--episodes", "99999999999999999999"),
        f"{ERR}--episodes must be <= 4611686018427387903, got 99999999999999999999",
    ),
    CliCase(
        "cli-sweep-jobs-0",
        ("sweep", "--episodes", "1", "--seeds", "1", "--jobs", "0"),
        f"{ERR}--jobs must be >= 1, got 0",
    ),
    CliCase(
        "cli-sweep-out-is-a-file",
        (*SWEEP, "--out", "bad.txt"),
        f"{ERR}--out bad.txt: a file, not a folder; --out names a folder (made if missing)",
        note="(`bad.txt` is a file; checked before any trial runs)",
    ),
    CliCase(
        "cli-sweep-out-dev-null",
        (*SWEEP, "--out", "/dev/null"),
        f"{ERR}--out /dev/null: a file, not a folder; --out names a folder (made if missing)",
    ),
    CliCase(
        "cli-sweep-out-in-proc",
        (*SWEEP, "--out", "/proc/x"),
        f"{ERR}--out /proc/x: cannot write there (No such file or directory)",
    ),
    CliCase(
        "cli-sweep-out-empty",
        (*SWEEP, "--out", ""),
        f"{ERR}--out must name a folder, got ''",
    ),
    CliCase(
        "cli-sweep-beta-twice",
        ("sweep", "--episodes", "1", "--seeds", "1", "--beta", "0.5", "0.5"),
        f"{ERR}--beta 0.5 is given twice; give each value of an axis once",
        note="(each of those cells would run twice; `0.5 0.50` is the same value)",
    ),
    CliCase(
        "cli-sweep-delta-twice",
        ("sweep", "--episodes", "1", "--seeds", "1", "--delta", "default", "default"),
        f"{ERR}--delta default is given twice; give each value of an axis once",
    ),
    CliCase(
        "cli-sweep-jobs-huge",
        ("sweep", "--episodes", "1", "--seeds", "1", "--jobs", "99999"),
        f"{ERR}--jobs must be <= 256, got 99999",
    ),
    CliCase(
        "cli-sweep-dask-workers-huge",
        ("sweep", "--episodes", "1", "--seeds", "1", "--dask-workers", "99999999999"),
        f"{ERR}--dask-workers must be <= 256, got 99999999999",
        note="(refused before a cluster starts: unchecked, a MemoryError at 5.5 GB)",
    ),
    CliCase(
        "cli-sweep-out-dangling-link",
        (*SWEEP, "--out", "link"),
        f"{ERR}--out link: a symbolic link to a folder that does not exist (nosuch); make "
        "that folder or choose another --out",
        note="(`link` is a symbolic link to `nosuch`, which does not exist)",
    ),
    CliCase(
        "cli-sweep-out-newline",
        (*SWEEP, "--out", "bad.txt/\nx"),
        f"{ERR}--out 'bad.txt/\\nx': bad.txt is a file, not a folder; --out names a folder "
        "(made if missing)",
        note="(a newline in the name: quoted, so the message stays on one line)",
    ),
    CliCase(
        "cli-sweep-delta-underflow",
        (*SWEEP, "--delta", "1e-400"),
        f"{ERR}--delta: 1e-400 underflows to 0.0 in binary64 (the smallest positive double is "
        "about 4.9e-324)",
    ),
]
AUDIT = ("audit", "--world", "gw2", "--subgoals", "key1 -> F", "--episodes", "1", "--jobs", "1")
"""Bounds an audit, should a check below ever let one start."""
AUDIT_CASES = [
    CliCase(
        "cli-audit-seeds-huge",
        (*AUDIT, "--seeds", "99999999999999999999"),
        f"{ERR}--seeds must be <= 1000000, got 99999999999999999999",
    ),
    CliCase(
        "cli-audit-jobs-huge",
        (*AUDIT, "--seeds", "1", "--jobs", "99999"),
        f"{ERR}--jobs must be <= 256, got 99999",
        note="(the message names the option, not the API's `workers`)",
    ),
    CliCase(
        "cli-audit-out-empty",
        (*AUDIT, "--seeds", "1", "--out", ""),
        f"{ERR}--out must name a folder, got ''",
    ),
    CliCase(
        "cli-audit-gym-not-bench",
        (*AUDIT, "--seeds", "1", "--gym"),
        f"{ERR}--gym adds the Gymnasium problems to the mode bench only",
        note="(the mode run audits one graph; `--problem` audits one of a Gymnasium problem)",
    ),
]
BENCH_CASES = [
    CliCase(
        "cli-bench-max-keys-huge",
        ("bench", "--max-keys", "99999", "--scaling", "--quick"),
        f"{ERR}--max-keys must be <= 12, got 99999",
        note="(refused before the scaling study, which would run on and on)",
    ),
    CliCase(
        "cli-bench-repeats-huge",
        ("bench", "--repeats", "99999999999999999999", "--quick"),
        f"{ERR}--repeats must be <= 100, got 99999999999999999999",
    ),
    CliCase(
        "cli-bench-reproduce-0",
        ("bench", "--reproduce", "0", "--quick"),
        f"{ERR}--reproduce seed counts must be 1..1000000, got 0",
    ),
    CliCase(
        "cli-bench-json-no-folder",
        ("bench", "--quick", "--json", "nosuch/figures.json"),
        f"{ERR}--json nosuch/figures.json: no such folder",
        note="(checked before the benchmark runs, not after it in a traceback)",
    ),
]
VECTORS_CASES = [
    CliCase(
        "cli-vectors-out-is-a-file",
        ("vectors", "generate", "--out", "bad.txt"),
        f"{ERR}--out bad.txt: a file, not a folder; --out names a folder (made if missing)",
        note="(one line, not a FileExistsError traceback)",
    ),
]
CLI_CASES = LEARN_CASES + REPRODUCE_CASES + SWEEP_CASES + AUDIT_CASES + BENCH_CASES + VECTORS_CASES

SECTIONS = {"maps": MAPS, "graphs": GRAPHS, "parameters": PARAMETERS, "arrays": ARRAYS}
"""The generated tables of docs/errors.md, one per part of the catalogue (and ``cli``)."""
