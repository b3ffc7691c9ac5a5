"""The error catalogue (``docs/errors.md``): every bad input gets its documented error.

Each entry feeds one bad input and checks the exact exception class and the exact message (or,
for the command line, the exit code 2 and the one line on stderr). The same entries, by id, are
the rows of ``docs/errors.md``; :func:`test_docs_match_the_catalogue` keeps the two equal.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import IO

import pytest

from subgoal_rl import cli
from subgoal_rl.commands import bench as bench_command
from subgoal_rl.commands import learn
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import (
    MapError,
    ParameterError,
    SubgoalRLError,
)
from subgoal_rl.worlds import build_dynamics, load_map, parse_map

from ..tools import COMMAND
from ..tools.error_tables import DOC, render
from .catalogue import BUILT_IN, CATALOGUE, CLI_CASES, ERR, INPUTS, ONE, Case, CliCase


@pytest.mark.parametrize("case", CATALOGUE, ids=[c.id for c in CATALOGUE])
def test_catalogue_entry(case: Case, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The bad input raises exactly the documented class with exactly the documented message."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SubgoalRLError) as info:
        case.call()
    assert type(info.value) is case.raises
    assert isinstance(info.value, ValueError)
    assert str(info.value) == case.message
    assert "\n" not in str(info.value)


def test_catalogue_ids_are_unique() -> None:
    """Each entry has its own id (the doc's rows are keyed by it)."""
    ids = [c.id for c in CATALOGUE]
    assert len(ids) == len(set(ids))


def test_learnconfig_scalar_delta() -> None:
    """A scalar delta should get the documented ParameterError, not a TypeError."""
    with pytest.raises(ParameterError, match="delta must be a sequence"):
        LearnConfig(delta=0.01).checked(ONE)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0, reason="root reads any file")
def test_unreadable_map(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A map file without read permission: MapError naming the file and the OS reason."""
    monkeypatch.chdir(tmp_path)
    Path("bad.txt").write_text("#S.G#\n", encoding="utf-8")
    Path("bad.txt").chmod(0)
    with pytest.raises(MapError) as info:
        load_map("bad.txt")
    assert str(info.value) == "bad.txt: cannot read the map file: Permission denied"


def test_key_without_door_is_allowed(tmp_path: Path) -> None:
    """A key that opens no door is a valid map (a wrong key, like key 2 of gw2)."""
    grid = parse_map("#S.1.2G#\n#..A...#\n", "ok.txt")
    assert sorted(grid.keys) == [1, 2]
    assert set(grid.doors.values()) == {frozenset({1})}
    dynamics = build_dynamics(grid)
    assert dynamics.optimal_length == 5


def test_door_line_opens_with_listed_keys() -> None:
    """A valid ``!door`` line replaces the default opener (no error: the counterpart entry)."""
    grid = parse_map("!door A 2\n#S1.A.G#\n#2.....#\n", "ok.txt")
    assert set(grid.doors.values()) == {frozenset({2})}



def run_cli(argv: tuple[str, ...]) -> tuple[int, str, str]:
    """Run ``subgoal-rl`` in-process: (exit code, stdout, stderr); SystemExit gives the code."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = cli.main(list(argv))
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("case", CLI_CASES, ids=[c.id for c in CLI_CASES])
def test_cli_entry(case: CliCase, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Exit code 2, no traceback, the documented error as the (only, or last) stderr line."""
    monkeypatch.chdir(tmp_path)
    Path("bad.txt").write_text("#S.G#\n#..#\n", encoding="utf-8")
    Path("link").symlink_to("nosuch")
    code, out, err = run_cli(case.argv)
    assert code == 2
    assert out == ""
    assert "Traceback" not in err
    lines = err.splitlines()
    assert lines[-1] == case.last
    if not case.usage:
        assert lines == [case.last]
    else:
        assert lines[0].startswith("usage: subgoal-rl")


# ---------------------------------------------------------------- docs/errors.md

ROW = re.compile(
    r"^\| `(?P<id>[a-z0-9_.\-]+)` \|.*\| (?P<kind>[A-Za-z0-9 +]+) \| `(?P<message>.*)` \|$"
)


def documented() -> dict[str, tuple[str, str]]:
    """The rows of docs/errors.md: id -> (class, or the exit code for the CLI, message)."""
    rows: dict[str, tuple[str, str]] = {}
    for line in DOC.read_text(encoding="utf-8").splitlines():
        match = ROW.match(line)
        if match:
            assert match["id"] not in rows, f"row {match['id']} twice in docs/errors.md"
            rows[match["id"]] = (match["kind"], match["message"].replace("\\|", "|"))
    return rows


def test_docs_match_the_catalogue() -> None:
    """docs/errors.md lists every entry, with the class and the exact message tested here."""
    rows = documented()
    expected = {c.id: (c.raises.__name__, c.message) for c in CATALOGUE}
    expected |= {c.id: ("2 + usage" if c.usage else "2", c.last) for c in CLI_CASES}
    assert set(rows) == set(expected)
    for key, value in expected.items():
        assert rows[key] == value, key


def test_docs_tables_are_generated_from_the_catalogue() -> None:
    """docs/errors.md's tables are what the catalogue renders: ids, inputs, classes, messages.

    Regenerate them with ``python -m proofs_tests.tools --write``.
    """
    text = DOC.read_text(encoding="utf-8")
    assert render(text) == text, (
        f"docs/errors.md is stale: run `{COMMAND}`"
    )


def test_every_entry_says_what_its_bad_input_is() -> None:
    """Each entry has one "bad input" text: its own (generated entries) or one in INPUTS."""
    for case in CATALOGUE:
        assert bool(case.input) != (case.id in INPUTS), case.id
    assert set(INPUTS) <= {c.id for c in CATALOGUE}, set(INPUTS) - {c.id for c in CATALOGUE}


def test_cli_process_prints_one_line(tmp_path: Path) -> None:
    """The installed entry point, as a process: exit 2, one stderr line, no traceback."""
    done = subprocess.run(
        [sys.executable, "-m", "subgoal_rl", "learn", "--world", "nosuch", "--episodes", "1"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr.splitlines() == [
        f"{ERR}nosuch: no such map file, and not a built-in world {BUILT_IN}"
    ]


def test_cli_interrupt_while_starting_exits_130(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Ctrl-C while the commands are imported (the first moments of a run): one line, 130."""

    def interrupted(name: str) -> object:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli.importlib, "import_module", interrupted)
    assert cli.main(["learn", "--world", "gw2"]) == 130
    assert capsys.readouterr().err.splitlines() == ["subgoal-rl: interrupted"]


def test_audit_refuses_a_cache_that_is_not_one() -> None:
    """audit_subgoals(cache=3) is a ParameterError before any trial, not an AttributeError from
    inside the runner."""
    import subgoal_rl

    message = r"^cache must have get\(job\) and put\(job, summary\)"
    with pytest.raises(ParameterError, match=message):
        subgoal_rl.audit_subgoals("gw2", "key1 -> F", seeds=1, episodes=2, cache=3)


def _learn_with_stdout(tmp_path: Path, stdout: IO[str] | None) -> subprocess.CompletedProcess[str]:
    """``learn`` as a process whose stdout is ``stdout`` (a file object, or None: closed)."""
    argv = [sys.executable, "-m", "subgoal_rl", "learn", "--world", "gw2", "--episodes", "2"]
    if stdout is None:  # fd 1 closed in the child, as a shell's ``>&-`` does
        argv = ["sh", "-c", 'exec "$@" >&-', "sh", *argv]
    return subprocess.run(
        argv,
        cwd=tmp_path,
        stdout=subprocess.DEVNULL if stdout is None else stdout,
        stderr=subprocess.PIPE,
        text=True,
        check=False,
    )


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
@pytest.mark.slow
def test_cli_stdout_full_is_one_line(tmp_path: Path) -> None:
    """stdout on ``/dev/full`` (every write fails with ENOSPC): exit 1, one line, no traceback."""
    with open("/dev/full", "w") as full:
        done = _learn_with_stdout(tmp_path, full)
    assert done.returncode == 1
    assert done.stderr.splitlines() == [
        f"{ERR}cannot write to standard output: No space left on device"
    ]


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full")
def test_cli_bench_json_full_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    """``bench --json /dev/full``: the JSON file, not standard output, named in one line."""
    monkeypatch.setattr(bench_command, "run_suite", lambda plan, emit: {"figures": []})
    code, out, err = run_cli(("bench", "--quick", "--json", "/dev/full"))
    assert (code, out) == (2, "")
    assert err.splitlines() == [
        f"{ERR}--json /dev/full: cannot write there (No space left on device)"
    ]


def test_cli_stdout_closed_is_one_line(tmp_path: Path) -> None:
    """stdout closed before the start (``>&-``): exit 2, one line, nothing run."""
    done = _learn_with_stdout(tmp_path, None)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [f"{ERR}standard output is closed"]


def test_cli_bug_keeps_its_traceback(monkeypatch: pytest.MonkeyPatch) -> None:
    """An exception that is not a documented error is a bug: main lets it propagate."""

    def broken(args: object) -> int:
        raise RuntimeError("a bug")

    monkeypatch.setattr(learn, "run", broken)
    with pytest.raises(RuntimeError, match="a bug"):
        cli.main(["learn", "--episodes", "1"])


def test_cli_interrupt_exits_130(monkeypatch: pytest.MonkeyPatch) -> None:
    """Ctrl-C during a command: one line on stderr and exit code 130."""

    def interrupted(args: object) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(learn, "run", interrupted)
    code, out, err = run_cli(("learn", "--episodes", "1"))
    assert (code, out, err) == (130, "", "subgoal-rl: interrupted\n")

