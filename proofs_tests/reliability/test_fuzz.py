"""Fuzzing of the input boundary: the map parser, the graph parser and the ``learn`` command line.

Any input either loads (and then satisfies the invariants of a map, a graph or a run) or raises
one of the documented errors of ``docs/errors.md``, with a one-line message; nothing else
escapes. Inputs are built two ways: arbitrary text or bytes, and near-valid inputs assembled
from the pieces of the grammar (so that the parser's later checks are reached too).
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import cli
from subgoal_rl.errors import GraphError, MapError, SubgoalRLError
from subgoal_rl.graph import GOAL, PRESETS, SubgoalGraph
from subgoal_rl.worlds import BUILTIN, build_dynamics, load_map, parse_map
from subgoal_rl.worlds.maps import GridMap

from ..conftest import budget
from ..strategies import map_file_bytes, near_valid_map_texts

EXPENSIVE = budget(0.2)
"""Budget of the properties that run the command line (a tenth of a second each)."""

# ---------------------------------------------------------------- maps (strategies.py builds them)


def check_map(grid: GridMap) -> None:
    """The invariants of a parsed map."""
    assert grid.height >= 1 and grid.width >= 1
    assert all(len(row) == grid.width for row in grid.rows)
    (sx, sy), (gx, gy) = grid.start, grid.goal
    assert grid.rows[sy][sx] == "S" and grid.rows[gy][gx] == "G"
    assert sum(row.count("S") for row in grid.rows) == 1
    for k, (x, y) in grid.keys.items():
        assert grid.rows[y][x] == str(k)
    for (x, y), openers in grid.doors.items():
        assert grid.rows[y][x].isupper() and grid.rows[y][x] not in "SG"
        assert openers & grid.keys.keys()


def check_error(exc: SubgoalRLError, name: str) -> None:
    """A documented error: one line, naming the file first."""
    text = str(exc)
    assert "\n" not in text and "\r" not in text
    assert text.startswith(name + ":")


@given(st.one_of(st.text(), near_valid_map_texts()))
def test_parse_map_loads_or_raises_map_error(text: str) -> None:
    """Any text parses to a valid map or raises MapError naming the file, on one line."""
    try:
        grid = parse_map(text, "fuzz.txt")
    except MapError as exc:
        check_error(exc, "fuzz.txt")
    else:
        check_map(grid)


@given(near_valid_map_texts())
def test_near_valid_maps_tabulate_or_raise_map_error(text: str) -> None:
    """A parsed map either tabulates its dynamics (goal reachable) or raises MapError."""
    try:
        dynamics = build_dynamics(parse_map(text, "fuzz.txt"))
    except MapError as exc:
        check_error(exc, "fuzz.txt")
    else:
        assert dynamics.optimal_length >= 1
        assert dynamics.n_states == (1 << len(dynamics.grid.keys)) * dynamics.grid.width * (
            dynamics.grid.height
        )


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder for the map files of the byte fuzzer (module-scoped: reused by every example)."""
    return tmp_path_factory.mktemp("fuzz")


@given(map_file_bytes())
def test_load_map_bytes_loads_or_raises_map_error(fuzz_dir: Path, data: bytes) -> None:
    """Any file content loads or raises MapError naming the file; non-UTF-8 is reported."""
    path = fuzz_dir / "fuzz.txt"
    path.write_bytes(data)
    try:
        grid = load_map(path)
    except MapError as exc:
        check_error(exc, str(path))
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            assert "not UTF-8 text" in str(exc)
    else:
        check_map(grid)
        assert grid.text == data.decode("utf-8")


@given(st.text())
def test_load_map_names_load_or_raise_map_error(name: str) -> None:
    """Any world name or path loads (a built-in world) or raises MapError on one line."""
    try:
        grid = load_map(name)
    except MapError as exc:
        assert "\n" not in str(exc) and "\r" not in str(exc)
    else:
        check_map(grid)


# ---------------------------------------------------------------- graphs

KEYS = ["key1", "key2", "key3", "key9"]
graph_tokens = st.sampled_from(
    [*KEYS, GOAL, "->", "->", "->", ";", "\n", " ", "none", "x y", "_a", ""]
)


@st.composite
def graph_chains(draw: st.DrawFn) -> str:
    """Chains ``k1 -> k2 -> F`` of key names, often valid, sometimes damaged."""
    chains = []
    for _ in range(draw(st.integers(1, 3))):
        nodes = draw(st.permutations(KEYS))[: draw(st.integers(1, 3))]
        if draw(st.integers(0, 5)) == 0:
            nodes.append(draw(st.sampled_from(KEYS)))
        if draw(st.integers(0, 5)):
            nodes.append(GOAL)
        if draw(st.integers(0, 5)) == 0:
            nodes.insert(draw(st.integers(0, len(nodes))), draw(graph_tokens))
        chains.append(" -> ".join(nodes))
    return draw(st.sampled_from(["; ", ";", "\n"])).join(chains)


graph_texts = st.one_of(
    st.text(),
    graph_chains(),
    st.lists(graph_tokens, max_size=12).map(" ".join),
)


@given(graph_texts)
def test_graph_parse_loads_or_raises_graph_error(text: str) -> None:
    """Any text parses to a valid subgoal DAG or raises GraphError, on one line."""
    try:
        graph = SubgoalGraph.parse(text)
    except GraphError as exc:
        assert "\n" not in str(exc)
    else:
        assert SubgoalGraph.parse(graph.to_text()) == graph
        assert sorted(graph.update_order()) == list(range(graph.n))
        g = graph.digraph
        for name in graph.subgoals:
            assert GOAL in g.nodes and name in g.nodes
        for i in range(graph.n):
            assert i not in graph.downstream(i)


def test_graph_text_round_trip_keeps_indices() -> None:
    """``parse(g.to_text()) == g``, subgoal indices included (a case the fuzzer found)."""
    graph = SubgoalGraph.parse("key1 -> key2; key3 -> key2 -> key4 -> F")
    assert SubgoalGraph.parse(graph.to_text()) == graph


# ---------------------------------------------------------------- the learn command line

numbers = st.one_of(
    st.sampled_from(["0", "1", "-1", "0.5", "0.01", "2", "1e-300", "1e300", "nan", "inf", "-inf"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(2**70), 2**70).map(str),
    st.text(max_size=6),
)
fractions = st.one_of(
    st.floats(0.0, 1.0).map(repr), st.sampled_from(["0.5", "0.01", "0.99"]), numbers
)
OPTIONS = {
    "--world": st.sampled_from([*BUILTIN, "nosuch", "", "bad.txt", "."]),
    "--subgoals": st.one_of(st.sampled_from([*PRESETS.values(), "none"]), graph_texts),
    "--delta": st.one_of(st.lists(fractions, min_size=1, max_size=3).map(",".join), numbers),
    "--seed": st.one_of(st.integers(-3, 2**64 + 3).map(str), st.integers(0, 9).map(str), numbers),
    "--control": st.sampled_from(["on", "off", "c-only", "d-only", "none"]),
    "--alpha": fractions,
    "--gamma": fractions,
    "--temperature": st.one_of(st.floats(1e-3, 1e3).map(repr), numbers),
    "--beta": fractions,
    "--engine": st.sampled_from(["reference", "auto", "fast", "turbo"]),
}
"""Each option of ``learn`` with its values: mostly plausible, sometimes not."""

option_pairs = st.sampled_from(sorted(OPTIONS)).flatmap(
    lambda name: OPTIONS[name].map(lambda value: [name, value])
)
stray_tokens = st.one_of(
    st.sampled_from(["--json", "--help", "--", "-x", "--wor", "--episodes", "learn"]),
    st.text(max_size=8),
).map(lambda token: [token])
argv_tokens = st.lists(
    st.one_of(option_pairs, option_pairs, option_pairs, stray_tokens), max_size=5
).map(lambda parts: [token for part in parts for token in part])

TINY_RUN = ("--episodes", "1", "--max-episodes", "1", "--engine", "reference")
"""Appended to every fuzzed command: one episode on the reference engine keeps it quick."""


def run_cli(argv: list[str]) -> tuple[int, bool, str, str]:
    """Run ``subgoal-rl`` in-process: (exit code, whether argparse exited, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(argv)
        except SystemExit as exc:
            assert exc.code in (0, 2), exc.code
            return int(exc.code), True, out.getvalue(), err.getvalue()
    return code, False, out.getvalue(), err.getvalue()


@EXPENSIVE
@given(argv_tokens)
def test_learn_argv_runs_or_exits_2(fuzz_dir: Path, tokens: list[str]) -> None:
    """Any ``learn`` command line runs (exit 0) or exits 2 with the documented error line.

    Usage errors of argparse (SystemExit 2, a usage line first) and ``--help`` (SystemExit 0)
    are allowed; a documented error is exactly one stderr line starting ``subgoal-rl: error:``.
    """
    (fuzz_dir / "bad.txt").write_text("#S.G#\n#..#\n", encoding="utf-8")
    with contextlib.chdir(fuzz_dir):
        code, by_argparse, out, err = run_cli(["learn", *tokens, *TINY_RUN])
    assert "Traceback" not in err
    lines = err.removesuffix("\n").split("\n")
    if by_argparse:
        if code == 2:
            assert lines[0].startswith("usage: subgoal-rl")
            # the argparse message quotes the argument as is, which may hold a line break
            assert any(ln.startswith("subgoal-rl") and ": error: " in ln for ln in lines[1:])
        else:
            assert out.startswith("usage: subgoal-rl")
    elif code == 0:
        if out.startswith("{"):
            result = json.loads(out)
            assert len(result["greedy_lengths"]) == 1 and result["optimal_length"] >= 1
        else:
            assert out.startswith("world ")
    else:
        assert code == 2
        assert len(lines) == 1, lines
        assert lines[0].startswith("subgoal-rl: error: ")
        assert "\r" not in lines[0]
