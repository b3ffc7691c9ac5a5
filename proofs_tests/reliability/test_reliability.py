"""No result lost or silently wrong (issue 15): atomic sweeps, a cache that checks what it
reads, sweeps that resume, workers that die with their parent, one line for every bad input.

The process tests start ``subgoal-rl`` in a session of its own and only ever signal that
session or the PIDs of its own children; they wait for events (a file, a child process, an
exit) under generous deadlines, and assert nothing about time.
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import types
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import cli, engine
from subgoal_rl.commands import learn
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.experiments.sweep import Sweep, run_sweep, write_results
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.trials import jobs, pools, store
from subgoal_rl.trials.jobs import Job
from subgoal_rl.trials.pools import run_jobs
from subgoal_rl.trials.progress import ProgressLine

from ..conftest import REPO

JOBS = [Job("gw2", "key1 -> F", LearnConfig(episodes=3, seed=seed), "reference") for seed in (0, 1)]
"""Two quick trials that differ only in their seed."""

SMALL = Sweep(world="gw2", subgoals="key1 -> F", seeds=(0, 1), base=LearnConfig(episodes=3))
SWEEP_ARGS = ("sweep", "--episodes", "3", "--seeds", "4", "--jobs", "1", "--engine", "reference")
FILES = ("sweep.json", "sweep.csv", "cells.csv")
SEEDS_WITH_DIFFERENT_RESULTS = (0, 1)


def run_cli(*argv: str) -> tuple[int, str, str]:
    """``subgoal-rl ARGV`` in this process: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main(list(argv))
    return code, out.getvalue(), err.getvalue()


def contents(folder: Path) -> dict[str, bytes]:
    """The result files of a sweep in ``folder``."""
    return {name: (folder / name).read_bytes() for name in FILES}


# ------------------------------------------------------------- 1. atomic sweep files


def test_sweep_files_survive_a_failed_write(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A full disk while writing the third file leaves all three old files as they were."""
    rows = run_sweep(SMALL, jobs=1)
    write_results(SMALL, rows, tmp_path)
    before = contents(tmp_path)
    real = store._write_temporary
    calls: list[Path] = []

    def full_on_third(path: Path, data: bytes) -> str:
        calls.append(path)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(path, data)

    monkeypatch.setattr(store, "_write_temporary", full_on_third)
    other = Sweep(world="gw2", subgoals="key1 -> F", seeds=(5,), base=LearnConfig(episodes=3))
    with pytest.raises(ParameterError, match=r"No space left on device.*files already there"):
        write_results(other, run_sweep(other, jobs=1), tmp_path)
    assert contents(tmp_path) == before
    assert not list(tmp_path.glob(".*.tmp"))


@pytest.fixture
def tiny_disk(tmp_path: Path) -> Iterator[Path]:
    """A 64 KiB tmpfs mounted for this test (skipped where mounting is not allowed)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {done.stderr.strip() or done.returncode}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=False)


def fill(folder: Path) -> None:
    """Fill the file system of ``folder`` up to the last byte (unbuffered writes)."""
    for name, size in (("filler", 1024), ("filler2", 1)):
        with contextlib.suppress(OSError), (folder / name).open("wb", buffering=0) as f:
            while True:
                f.write(b"\0" * size)


def test_full_disk_keeps_the_old_sweep(tiny_disk: Path) -> None:
    """On a real full disk a second sweep fails in one line and keeps the first one's files."""
    out = tiny_disk / "out"
    code, _, err = run_cli(*SWEEP_ARGS, "--out", str(out), "--json")
    assert code == 0, err
    before = contents(out)
    fill(tiny_disk)
    code, _, err = run_cli(*SWEEP_ARGS, "--first-seed", "7", "--out", str(out), "--json")
    assert code == 2
    assert "Traceback" not in err
    assert err.splitlines()[-1].startswith("subgoal-rl: error: ")
    assert "No space left on device" in err.splitlines()[-1]
    assert contents(out) == before
    json.loads(before["sweep.json"])


def test_full_disk_during_reproduce_is_one_line(tiny_disk: Path) -> None:
    """reproduce on a full disk: exit 2 and one line, no traceback."""
    out = tiny_disk / "results"
    out.mkdir()
    fill(tiny_disk)
    done = subprocess.run(
        [sys.executable, "-m", "subgoal_rl", "reproduce", "table2", "--seeds", "1",
         "--horizon", "2", "--max-episodes", "2", "--jobs", "1", "--no-plots",
         "--out", str(out)],
        capture_output=True, text=True, check=False, timeout=600,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert done.stderr.splitlines()[-1].startswith("subgoal-rl: error: ")


# ------------------------------------------------------------- 2. a cache that checks


def cached(tmp_path: Path) -> tuple[store.ResultCache, list[Any]]:
    """A cache holding the two JOBS, and their summaries."""
    cache = store.ResultCache(tmp_path / "cache")
    return cache, run_jobs(JOBS, workers=1, cache=cache)


def test_a_cache_file_copied_over_another_is_recomputed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Seed 1's file copied over seed 0's: damage, said in one line, and seed 0 recomputed."""
    cache, summaries = cached(tmp_path)
    assert summaries[0] != summaries[1]
    cache._path(JOBS[0]).write_bytes(cache._path(JOBS[1]).read_bytes())
    capsys.readouterr()
    again = run_jobs(JOBS, workers=1, cache=cache)
    assert again == summaries
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"subgoal-rl: cache file {cache._path(JOBS[0])} is damaged (it holds the result of "
        "another job); recomputing that trial"
    ]
    assert cache.get(JOBS[0]) == summaries[0]


def test_an_edited_number_is_recomputed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """One number of a cached summary edited: the hash no longer matches, the trial reruns."""
    cache, summaries = cached(tmp_path)
    path = cache._path(JOBS[0])
    data = json.loads(path.read_text())
    data["summary"]["steps"] += 1
    path.write_text(json.dumps(data))
    capsys.readouterr()
    assert run_jobs(JOBS, workers=1, cache=cache) == summaries
    assert "does not match its hash" in capsys.readouterr().err


def test_wrong_types_with_a_matching_hash_are_damage(tmp_path: Path) -> None:
    """The right layout and a hash that matches, but values of the wrong types: ValueError."""
    cache, _ = cached(tmp_path)
    data = json.loads(cache._path(JOBS[0]).read_text())
    wrong = [
        ("steps", "12"),
        ("episodes", 2),
        ("c", [[[1.0, 3]], [[1.0, 3]]]),
        ("lengths", [[True, 3]]),
        ("path", [0.5]),
        ("first_arrival", 0),
    ]
    for field, value in wrong:
        summary = dict(data["summary"], **{field: value})
        record = dict(data, summary=summary, sha256=store.summary_sha256(summary))
        with pytest.raises(ValueError):
            store.ResultCache.decode(json.dumps(record).encode(), JOBS[0])


JSON = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-3, 300)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner),
    max_leaves=12,
)


@pytest.fixture(scope="module")
def cache_record(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """A valid cache file's content, for the fuzzers."""
    cache, _ = cached(tmp_path_factory.mktemp("record"))
    record: dict[str, Any] = json.loads(cache._path(JOBS[0]).read_text())
    return record


def _replace(data: Any, path: list[int], value: Any) -> Any:
    """``data`` with the node reached by ``path`` (indices into keys or items) replaced."""
    if not path or not isinstance(data, dict | list) or not data:
        return value
    keys = list(data) if isinstance(data, dict) else list(range(len(data)))
    key = keys[path[0] % len(keys)]
    copy: Any = dict(data) if isinstance(data, dict) else list(data)
    copy[key] = _replace(data[key], path[1:], value)
    return copy


@given(path=st.lists(st.integers(0, 20), max_size=6), value=JSON, rehash=st.booleans())
def test_the_cache_reader_accepts_only_its_own_records(
    cache_record: dict[str, Any], path: list[int], value: Any, rehash: bool
) -> None:
    """Any part of a record replaced by any JSON value (hash fixed or not): the reader returns
    the summary it holds, intact, or raises ValueError; never another exception."""
    record = _replace(cache_record, path, value)
    if rehash and isinstance(record, dict) and isinstance(record.get("summary"), dict):
        record = dict(record, sha256=store.summary_sha256(record["summary"]))
    try:
        summary = store.ResultCache.decode(json.dumps(record).encode(), JOBS[0])
    except ValueError:
        return
    assert summary.to_json() == json.loads(json.dumps(record["summary"]))


@given(raw=st.binary(max_size=200))
def test_the_cache_reader_refuses_any_bytes(raw: bytes) -> None:
    """Bytes that are not a record (random, truncated, not UTF-8): ValueError only."""
    with pytest.raises(ValueError):
        store.ResultCache.decode(raw, JOBS[0])


def test_non_finite_numbers_are_refused(cache_record: dict[str, Any]) -> None:
    """NaN or Infinity (which Python's json reads) in a record: refused."""
    raw = json.dumps(cache_record).replace('"steps": 600', '"steps": NaN').encode()
    assert b"NaN" in raw
    with pytest.raises(ValueError):
        store.ResultCache.decode(raw, JOBS[0])


def test_a_truncated_record_is_refused(cache_record: dict[str, Any]) -> None:
    """Every proper prefix of a record's bytes is refused (a write cut short)."""
    raw = json.dumps(cache_record).encode()
    for end in range(0, len(raw), max(1, len(raw) // 50)):
        with pytest.raises(ValueError):
            store.ResultCache.decode(raw[:end], JOBS[0])


# ------------------------------------------------------------- 3. sweeps resume


def test_an_interrupted_sweep_resumes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Ctrl-C after 2 of 4 trials keeps those two; the rerun computes only the other two and
    writes exactly the files of an uninterrupted sweep."""
    real = jobs.run_job
    calls: list[Job] = []

    def interrupted_at_third(job: Job) -> Any:
        calls.append(job)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(job)

    monkeypatch.setattr(jobs, "run_job", interrupted_at_third)
    code, _, err = run_cli(*SWEEP_ARGS, "--out", str(tmp_path / "a"))
    assert code == 130
    assert err.splitlines()[-1] == "subgoal-rl: interrupted"
    assert len(list((tmp_path / "a" / "cache").glob("*.json"))) == 2
    calls.clear()
    monkeypatch.setattr(jobs, "run_job", lambda job: (calls.append(job), real(job))[1])
    assert run_cli(*SWEEP_ARGS, "--out", str(tmp_path / "a"))[0] == 0
    assert [job.config.seed for job in calls] == [2, 3]
    monkeypatch.setattr(jobs, "run_job", real)
    assert run_cli(*SWEEP_ARGS, "--out", str(tmp_path / "b"))[0] == 0
    a, b = contents(tmp_path / "a"), contents(tmp_path / "b")
    assert a["sweep.csv"] == b["sweep.csv"] and a["cells.csv"] == b["cells.csv"]
    assert json.loads(a["sweep.json"])["rows"] == json.loads(b["sweep.json"])["rows"]


def test_out_is_checked_before_any_trial(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """--out a file: exit 2 at once, before any trial (whose results would be lost)."""

    def no_trial(job: Job) -> Any:
        raise AssertionError("a trial ran")

    monkeypatch.setattr(jobs, "run_job", no_trial)
    (tmp_path / "f").write_text("x")
    code, _, err = run_cli(*SWEEP_ARGS, "--out", str(tmp_path / "f"))
    assert code == 2
    assert err.splitlines() == [f"subgoal-rl: error: --out {tmp_path / 'f'}: a file, not a "
                                "folder; --out names a folder (made if missing)"]  # fmt: skip


def test_sweep_progress_in_a_log_is_plain_lines(tmp_path: Path) -> None:
    """stderr not a terminal: progress as whole lines, never a carriage return."""
    code, _, err = run_cli(*SWEEP_ARGS)
    assert code == 0
    assert "\r" not in err
    assert "sweep: 4/4 trials done" in err


# ------------------------------------------------------------- 4, 7. processes


def children(pid: int) -> set[int]:
    """The PIDs whose parent is ``pid`` (from /proc)."""
    found = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        with contextlib.suppress(OSError, IndexError, ValueError):
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            if int(fields[1]) == pid:
                found.add(int(entry.name))
    return found


def alive(pid: int) -> bool:
    """Whether process ``pid`` exists and is not a zombie."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def wait_for(condition: Any, seconds: float, what: str) -> None:
    """Wait until ``condition()`` holds; fail naming ``what`` after ``seconds``."""
    deadline = time.monotonic() + seconds
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"gave up waiting: {what}")
        time.sleep(0.05)


LONG_REPRODUCE = [
    sys.executable, "-m", "subgoal_rl", "reproduce", "table2", "--seeds", "4",
    "--horizon", "2000000", "--max-episodes", "2000000", "--jobs", "2",
    "--engine", "reference", "--no-plots",
]  # fmt: skip
"""A reproduce run with two workers busy for far longer than any test waits."""


def _interruptible() -> None:
    """In the child before exec: SIGINT as a terminal gives it (default), whatever this test
    process inherited. A shell starts a background job (``.ci/run &``) with SIGINT ignored,
    every child inherits that, and a Python started so never sees Ctrl-C: the Ctrl-C test
    then waited its 120 s in such a run."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@contextlib.contextmanager
def reproduce_with_workers(tmp_path: Path) -> Iterator[tuple[subprocess.Popen[str], set[int]]]:
    """A long reproduce in a session of its own, once its two workers run; on leaving, only
    the processes it started are killed, if any is left."""
    proc = subprocess.Popen(
        [*LONG_REPRODUCE, "--out", str(tmp_path / "out")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        cwd=tmp_path, preexec_fn=_interruptible,
    )  # fmt: skip
    workers: set[int] = set()
    try:
        wait_for(lambda: len(children(proc.pid)) >= 2, 300, "two worker processes")
        workers = children(proc.pid)
        yield proc, workers
    finally:
        for pid in [proc.pid, *workers]:
            with contextlib.suppress(ProcessLookupError):
                if alive(pid):
                    os.kill(pid, signal.SIGKILL)
        proc.communicate(timeout=60)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_die_when_the_parent_is_killed(tmp_path: Path) -> None:
    """kill -9 of reproduce: none of its workers outlives it (an orphan would block for ever)."""
    with reproduce_with_workers(tmp_path) as (proc, workers):
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
        wait_for(lambda: not any(alive(pid) for pid in workers), 30, "workers to exit")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("how", ["SIGTERM to the parent", "Ctrl-C to the session"])
def test_termination_is_one_line_and_stops_the_workers(tmp_path: Path, how: str) -> None:
    """SIGTERM or Ctrl-C: exit 130, "interrupted" as the last line, no traceback (no "Bad file
    descriptor" from the pool), and no worker left."""
    with reproduce_with_workers(tmp_path) as (proc, workers):
        if how.startswith("SIGTERM"):
            os.kill(proc.pid, signal.SIGTERM)
        else:
            os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 130, err
        assert "Traceback" not in err and "Bad file descriptor" not in err
        assert err.splitlines()[-1] == "subgoal-rl: interrupted"
        wait_for(lambda: not any(alive(pid) for pid in workers), 30, "workers to exit")


def test_a_worker_exits_when_its_parent_is_gone(monkeypatch: pytest.MonkeyPatch) -> None:
    """The portable watchdog: a worker whose parent is no longer its parent ends itself."""
    exits: list[int] = []

    def fake_exit(code: int) -> None:
        exits.append(code)
        raise SystemExit(code)

    monkeypatch.setattr(pools.os, "_exit", fake_exit)
    monkeypatch.setattr(pools.signal, "signal", lambda *args: None)
    with pytest.raises(SystemExit):
        pools._die_with(os.getppid() + 1_000_000)
    assert exits == [1]


# ------------------------------------------------------------- 5. command line, files


def test_result_files_take_the_umask(tmp_path: Path) -> None:
    """Under umask 022 a result file is 0644 like any other file, not mkstemp's 0600."""
    old = os.umask(0o022)
    try:
        store.write_json(tmp_path / "a.json", {"x": 1})
        store.atomic_write_many({tmp_path / "b.txt": b"b"})
    finally:
        os.umask(old)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "b.txt").stat().st_mode & 0o777 == 0o644


def test_a_closed_stdout_pipe_ends_quietly(tmp_path: Path) -> None:
    """``learn ... | head -1``: the reader leaves; no BrokenPipeError traceback."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "subgoal_rl", "learn", "--episodes", "3", "--max-episodes", "3",
         "--subgoals", "key1 -> F", "--engine", "reference"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path,
    )  # fmt: skip
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    with proc.stderr:
        err = proc.stderr.read().decode()
    proc.wait(timeout=300)
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert proc.returncode == 141


def test_interrupted_starts_its_own_line(monkeypatch: pytest.MonkeyPatch) -> None:
    """Ctrl-C while a progress line is open on a terminal: "interrupted" on a line of its own."""

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    def interrupted(args: object) -> int:
        ProgressLine("learn")(1, 4)
        raise KeyboardInterrupt

    monkeypatch.setattr(learn, "run", interrupted)
    err = Terminal()
    monkeypatch.setattr(sys, "stderr", err)
    assert cli.main(["learn"]) == 130
    assert err.getvalue().endswith("trials done, 0 s\nsubgoal-rl: interrupted\n")


def test_unreachable_scheduler_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    """A --scheduler nobody answers at, or a malformed one: one line, exit 2 (a stand-in
    ``distributed`` whose Client fails as the real one does)."""

    def client(address: str, timeout: str) -> Any:
        if "://" not in address:
            raise ValueError(f"Could not parse address {address!r}")
        raise OSError(f"Timed out trying to connect to {address} after {timeout}")

    fake = types.ModuleType("distributed")
    fake.Client = client  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "distributed", fake)
    for address, reason in (
        ("tcp://127.0.0.1:9", "Timed out trying to connect to tcp://127.0.0.1:9 after 10s"),
        ("nonsense", "Could not parse address 'nonsense'"),
    ):
        code, out, err = run_cli("sweep", "--episodes", "3", "--seeds", "2", "--scheduler", address)
        assert (code, out) == (2, "")
        assert err.splitlines()[-1] == (
            f"subgoal-rl: error: --scheduler {address!r}: cannot connect to a Dask scheduler "
            f"there ({reason})"
        )


NOBODY = 65534
"""The user the cache test runs as: it can write neither the package nor $HOME."""


def _readable_by_nobody(*argv: str) -> bool:
    """Whether ``argv`` runs as the user NOBODY (the interpreter and numba are readable)."""
    probe = ["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups", *argv]
    done = subprocess.run(probe, capture_output=True, check=False, timeout=600, cwd="/")
    return done.returncode == 0


@pytest.mark.skipif(os.geteuid() != 0 or not Path("/usr/bin/setpriv").exists(),
                    reason="needs root and setpriv to run as another user")  # fmt: skip
@pytest.mark.slow
def test_numba_without_a_writable_cache_falls_back() -> None:
    """A user who can write neither the package's __pycache__ nor $HOME: the compiled engine
    still runs (cache in a temporary folder), with a one-line notice.

    The package is copied to a world-readable folder owned by root, so the test does not
    depend on the permissions of the folders above the checkout.
    """
    if not _readable_by_nobody(sys.executable, "-c", "import numba"):
        pytest.skip(f"user {NOBODY} cannot run this interpreter or import numba from it")
    folder = Path(tempfile.mkdtemp(prefix="subgoal-rl-nobody-"))
    try:
        folder.chmod(0o755)
        shutil.copytree(REPO / "subgoal_rl", folder / "subgoal_rl",
                        ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
        env = {k: v for k, v in os.environ.items() if k not in ("XDG_CACHE_HOME", "PYTHONPATH")}
        learn = ["learn", "--episodes", "2", "--max-episodes", "2", "--subgoals", "key1 -> F",
                 "--engine", "fast"]  # fmt: skip
        script = (
            "import sys, subgoal_rl.cli as cli; print(cli.__file__); "
            f"sys.exit(cli.main({learn!r}))"
        )
        done = subprocess.run(
            ["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups",
             sys.executable, "-c", script],
            capture_output=True, text=True, check=False, timeout=600, cwd=folder,
            env={**env, "PYTHONPATH": str(folder), "HOME": "/nonexistent",
                 "NUMBA_CACHE_DIR": ""},
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        assert "Traceback" not in done.stderr
        # the copy ran, not an installation of the package elsewhere
        assert done.stdout.splitlines()[0] == str(folder / "subgoal_rl" / "cli.py")
        assert "numba cannot write its cache" in done.stderr
        assert not list((folder / "subgoal_rl").rglob("*.nb[ic]"))
    finally:
        shutil.rmtree(folder)


# ------------------------------------------------------------- 9. typed errors in the API


def test_numpy_integers_are_indices() -> None:
    """numpy integers in index edges are indices (they were reported out of range)."""
    edges = [[np.int64(0), np.int64(1)]]
    assert SubgoalGraph.from_indices(["key1", "key2"], edges) == SubgoalGraph.parse(
        "key1 -> key2 -> F"
    )
    assert SubgoalGraph.parse("key1 -> F").downstream(np.int64(0)) == frozenset()


@pytest.mark.parametrize(
    "call",
    [
        lambda: SubgoalGraph.from_edges([("key1", "F"), 3]),
        lambda: SubgoalGraph.from_edges(5),
        lambda: SubgoalGraph("key1", [("key1", "F")]),
        lambda: SubgoalGraph(["key1"], [("key1", {"F"})]),
        lambda: SubgoalGraph.from_indices(["key1"], None),
        lambda: SubgoalGraph.from_indices(["key1", "key2"], [[True, 1]]),
        lambda: SubgoalGraph.parse("key1 -> F").index(None),
        lambda: SubgoalGraph.parse("key1 -> F").index({}),
        lambda: SubgoalGraph.parse("key1 -> F").downstream(0.0),
    ],
)
def test_wrong_types_in_the_graph_api_are_graph_errors(call: Any) -> None:
    """Wrong types: GraphError (they were bare TypeError, IndexError or AttributeError)."""
    with pytest.raises(GraphError):
        call()


def test_engine_run_refuses_wrong_config_types() -> None:
    """LearnConfig(control=<array>) reaches the engine as a ParameterError, not a ValueError of
    numpy's truth value."""
    with pytest.raises(ParameterError, match=r"^control must be one of"):
        engine.run(
            jobs.load_world("gw2"),
            SubgoalGraph.parse("key1 -> F"),
            LearnConfig(episodes=1, control=np.array(["on"])),  # type: ignore[arg-type]
            engine="reference",
        )


@pytest.mark.parametrize(
    ("done", "total", "elapsed", "shown"),
    [
        (0, 10, 5.0, ""),
        (3, 10, 0.5, ""),
        (3, 12, 2.0, ", 1.5 trials/s, about 6 s left"),
        (12, 12, 4.0, ", 3 trials/s"),
        (7320, 7320, 184.0, ", 39.8 trials/s"),
        (732, 7320, 27.0, ", 27.1 trials/s, about 243 s left"),
        (5000, 9000, 2.0, ", 2500 trials/s, about 2 s left"),
    ],
)
def test_progress_shows_the_rate_and_the_time_left(
    done: int, total: int, elapsed: float, shown: str
) -> None:
    """The progress line's rate and time left (issue 28: "a rate and an ETA")."""
    from subgoal_rl.trials.progress import pace

    assert pace(done, total, elapsed) == shown


def test_a_progress_line_in_a_log_ends_with_its_rate(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from subgoal_rl.trials import progress

    clock = iter([100.0, 104.0])
    monkeypatch.setattr(progress.time, "monotonic", lambda: next(clock))
    progress.ProgressLine("audit")(2, 8)
    assert capsys.readouterr().err == "audit: 2/8 trials done, 4 s, 0.5 trials/s, about 12 s left\n"


def test_a_shorter_progress_line_on_a_terminal_blanks_the_longer_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from subgoal_rl.trials import progress

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    err = Terminal()
    monkeypatch.setattr(sys, "stderr", err)
    clock = iter([0.0, 20.0, 21.0])
    monkeypatch.setattr(progress.time, "monotonic", lambda: next(clock))
    line = progress.ProgressLine("x")
    line(1, 1000)  # "x: 1/1000 trials done, 20 s, 0.05 trials/s, about 19980 s left"
    line(999, 1000)  # shorter: "..., about 0 s left", padded to the first line's width
    first, second = err.getvalue().split("\r")[1:]
    assert len(second) == len(first) and second.rstrip().endswith("about 0 s left")
