"""One writer per output folder, and result sets published together (issue 29, item 1).

``store.output_lock`` holds ``--out`` for a run (an OS lock a second run cannot take, dropped
by the kernel when its process ends); ``store.publish`` writes a result set's files and then
its manifest, and ``store.read_published`` reads a set back only whole. The attack of the
issue, two sweeps started together on one folder with different betas, is run repeatedly:
never mixed results, and the run that did not get the folder says who has it.
"""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from subgoal_rl import cli
from subgoal_rl.errors import ParameterError
from subgoal_rl.trials import store

from ..conftest import REPO

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}


def try_lock(out: Path, command: str = "second") -> subprocess.CompletedProcess[str]:
    """Another process trying to lock ``out``: it prints ``locked`` or the error."""
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "from subgoal_rl.errors import ParameterError\n"
        "from subgoal_rl.trials import store\n"
        "try:\n"
        f"    with store.output_lock(Path(sys.argv[1]), {command!r}):\n"
        "        print('locked')\n"
        "except ParameterError as exc:\n"
        "    print(exc)\n"
    )
    return subprocess.run(
        [sys.executable, "-c", code, str(out)],
        capture_output=True, text=True, env=ENV, check=True, timeout=120,
    )  # fmt: skip


def in_use(out: Path, pid: int, command: str) -> str:
    """The message of a run refused because run ``pid`` holds ``out``."""
    return (
        f"--out {out} is in use by another run (pid {pid}: {command!r}); wait for it to end or "
        "choose another --out"
    )


def test_a_second_run_is_refused_naming_the_first(tmp_path: Path) -> None:
    with store.output_lock(tmp_path, "subgoal-rl sweep --beta 0.9"):
        refused = try_lock(tmp_path).stdout.strip()
        assert refused == in_use(tmp_path, os.getpid(), "subgoal-rl sweep --beta 0.9")
    assert try_lock(tmp_path).stdout.strip() == "locked"  # released on the way out


def test_the_lock_nests_within_one_process(tmp_path: Path) -> None:
    with store.output_lock(tmp_path, "outer"):
        with store.output_lock(tmp_path / ".", "inner"):  # the same folder, spelt otherwise
            assert try_lock(tmp_path).stdout.strip().startswith(f"--out {tmp_path} is in use")
        assert try_lock(tmp_path).stdout.strip().startswith(f"--out {tmp_path} is in use")
    assert try_lock(tmp_path).stdout.strip() == "locked"


def test_the_lock_of_a_killed_run_is_taken_over(tmp_path: Path) -> None:
    """A run killed with SIGKILL while holding the folder: the next run takes it at once."""
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time\nfrom pathlib import Path\nfrom subgoal_rl.trials import store\n"
         "with store.output_lock(Path(sys.argv[1]), 'doomed'):\n"
         "    print('held', flush=True)\n    time.sleep(3600)\n", str(tmp_path)],
        stdout=subprocess.PIPE, text=True, env=ENV,
    )  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        assert try_lock(tmp_path).stdout.strip() == in_use(tmp_path, holder.pid, "doomed")
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
        if holder.stdout:
            holder.stdout.close()
    assert json.loads((tmp_path / store.LOCK_NAME).read_text())["pid"] == holder.pid  # stale
    with store.output_lock(tmp_path, "next"):
        assert json.loads((tmp_path / store.LOCK_NAME).read_text()) == {
            "pid": os.getpid(),
            "command": "next",
        }


def test_taking_the_folder_removes_a_killed_run_s_temporaries(tmp_path: Path) -> None:
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    left = tmp_path / f".sweep.json.{int(dead.stdout)}.x1y2z3w4.tmp"
    left.write_text("{")
    with store.output_lock(tmp_path, "next"):
        assert not left.exists()


def test_the_command_line_refuses_in_one_line(tmp_path: Path) -> None:
    """sweep on a folder another run holds: exit 2, one line, before any trial, files kept."""
    (tmp_path / "sweep.csv").write_text("kept")
    with store.output_lock(tmp_path, "subgoal-rl reproduce all"):
        done = subprocess.run(
            [sys.executable, "-m", "subgoal_rl", "sweep", "--episodes", "1", "--seeds", "1",
             "--jobs", "1", "--out", str(tmp_path)],
            capture_output=True, text=True, env=ENV, check=False, timeout=300,
        )  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"subgoal-rl: error: {in_use(tmp_path, os.getpid(), 'subgoal-rl reproduce all')}"
    ]
    assert (tmp_path / "sweep.csv").read_text() == "kept"
    assert not (tmp_path / "cache").exists()


def test_a_file_system_without_flock_runs_unlocked_with_a_notice(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def no_locks(fd: int, operation: int) -> None:
        raise OSError(37, "No locks available")

    monkeypatch.setattr(store.fcntl, "flock", no_locks)
    with store.output_lock(tmp_path, "unlocked"):
        pass
    assert capsys.readouterr().err.splitlines() == [
        f"subgoal-rl: --out {tmp_path} cannot be locked (No locks available); run one command "
        "at a time on it"
    ]


# ---------------------------------------------------------------- a set published together


def test_a_published_set_reads_back_whole(tmp_path: Path) -> None:
    files = {tmp_path / "a.json": b"{}\n", tmp_path / "sub" / "b.csv": b"x\n"}
    tmp_path.joinpath("sub").mkdir()
    written = store.publish(tmp_path, "demo", files)
    assert written[-1] == store.manifest_path(tmp_path, "demo")
    assert store.read_published(tmp_path, "demo") == {"a.json": b"{}\n", "sub/b.csv": b"x\n"}
    (tmp_path / "a.json").write_bytes(b"[]\n")  # another writer's file beside this set
    with pytest.raises(ValueError, match=r"does not match demo\.manifest\.json: it changed"):
        store.read_published(tmp_path, "demo")


def test_no_reader_sees_a_set_half_replaced(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Between the renames of a new set there is no manifest: a reader refuses the folder; a
    run killed there leaves it refused until a run completes."""
    old = {tmp_path / "a": b"old a", tmp_path / "b": b"old b"}
    store.publish(tmp_path, "demo", old)
    real = os.replace
    seen: list[Any] = []

    def replace_then_die(src: Any, dst: Any) -> None:
        real(src, dst)
        try:
            seen.append(store.read_published(tmp_path, "demo"))
        except ValueError as exc:
            seen.append(str(exc))
        if Path(dst).name == "a":
            raise KeyboardInterrupt  # killed between the two renames

    monkeypatch.setattr(os, "replace", replace_then_die)
    with pytest.raises(KeyboardInterrupt):
        store.publish(tmp_path, "demo", {tmp_path / "a": b"new a", tmp_path / "b": b"new b"})
    monkeypatch.setattr(os, "replace", real)
    assert seen == [f"no demo.manifest.json in {tmp_path}: the demo results are incomplete"]
    assert (tmp_path / "a").read_bytes() == b"new a" and (tmp_path / "b").read_bytes() == b"old b"
    with pytest.raises(ValueError, match="the demo results are incomplete"):
        store.read_published(tmp_path, "demo")
    assert not list(tmp_path.glob(".*.tmp"))


def test_a_failed_write_keeps_the_old_set_and_its_manifest(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    old = {tmp_path / "a": b"old a", tmp_path / "b": b"old b"}
    store.publish(tmp_path, "demo", old)
    real = store._write_temporary

    def full_disk(path: Path, data: bytes) -> str:
        if path.name == "b":
            raise OSError(28, "No space left on device")
        return real(path, data)

    monkeypatch.setattr(store, "_write_temporary", full_disk)
    with pytest.raises(OSError):
        store.publish(tmp_path, "demo", {tmp_path / "a": b"new a", tmp_path / "b": b"new b"})
    assert store.read_published(tmp_path, "demo") == {"a": b"old a", "b": b"old b"}


# ---------------------------------------------------------------- two sweeps on one folder

ROUNDS = 6


def sweep(out: Path, beta: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "subgoal_rl", "sweep", "--seeds", "2", "--episodes", "30",
         "--jobs", "1", "--engine", "reference", "--beta", beta, "--out", str(out)],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=ENV,
    )  # fmt: skip


def betas_of(files: dict[str, bytes]) -> set[tuple[str, str]]:
    """Which file holds which beta: never more than one beta in a set."""
    found = {
        ("sweep.json", repr(c["cell"]["beta"])) for c in json.loads(files["sweep.json"])["rows"]
    }
    for name in ("sweep.csv", "cells.csv"):
        for row in csv.DictReader(io.StringIO(files[name].decode())):
            beta = row["beta"] if "beta" in row else row["cell"].split()[0].split("=")[1]
            found.add((name, beta))
    return found


def race(out: Path, betas: tuple[str, str]) -> bool:
    """Two sweeps started together on ``out``; check the folder holds one run's set, and say
    whether one of them was refused (in one line naming the other)."""
    runs = {run.pid: run for run in (sweep(out, beta) for beta in betas)}
    errors = {}
    for pid, run in runs.items():
        _, err = run.communicate(timeout=600)
        errors[pid] = err.strip().splitlines()
    codes = sorted(run.returncode for run in runs.values())
    assert codes in ([0, 0], [0, 2]), (codes, errors)
    for pid, run in runs.items():
        if run.returncode == 2:
            [line] = errors[pid]
            [other] = set(runs) - {pid}
            assert line.startswith(f"subgoal-rl: error: --out {out} is in use by another run "
                                   f"(pid {other}: 'subgoal-rl sweep --seeds 2 ")  # fmt: skip
    holders = betas_of(store.read_published(out, "sweep"))
    assert len({beta for _, beta in holders}) == 1, holders
    assert {name for name, _ in holders} == {"sweep.json", "sweep.csv", "cells.csv"}
    return codes == [0, 2]


@pytest.mark.slow
def test_two_sweeps_on_one_folder_never_mix(tmp_path: Path) -> None:
    """The attack of the issue, ROUNDS times: sweeps with betas 0.9 and 0.5 started together
    on a fresh folder. Each time the folder holds one run's whole set; a run that overlaps
    the other is refused (if they happen not to overlap, both run, one after the other). They
    overlap at least once: without the lock, both would always run."""
    refused = [
        race(tmp_path / str(k), ("0.9", "0.5") if k % 2 else ("0.5", "0.9")) for k in range(ROUNDS)
    ]
    assert any(refused), "the two sweeps never overlapped"


def test_the_api_sweep_is_locked_too(tmp_path: Path) -> None:
    """write_results takes the folder's lock itself: a folder another run holds is refused."""
    from proofs_tests.studies.test_sweep import SWEEP
    from subgoal_rl.experiments.sweep import run_sweep, write_results

    rows = run_sweep(SWEEP, jobs=1)
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time\nfrom pathlib import Path\nfrom subgoal_rl.trials import store\n"
         "with store.output_lock(Path(sys.argv[1]), 'holder'):\n"
         "    print('held', flush=True)\n    time.sleep(3600)\n", str(tmp_path)],
        stdout=subprocess.PIPE, text=True, env=ENV,
    )  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline() == "held\n"
        with pytest.raises(ParameterError, match="is in use by another run"):
            write_results(SWEEP, rows, tmp_path)
    finally:
        holder.kill()
        holder.wait()
        if holder.stdout:
            holder.stdout.close()
    write_results(SWEEP, rows, tmp_path)
    assert set(store.read_published(tmp_path, "sweep")) == {"sweep.json", "sweep.csv", "cells.csv"}


def test_cli_main_holds_the_folder_for_the_whole_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """While the trials of a sweep run, its folder is held (checked from inside a trial)."""
    from subgoal_rl.trials import jobs

    real = jobs.run_job
    checks: list[str] = []

    def checking(job: Any) -> Any:
        checks.append(try_lock(tmp_path).stdout.strip())
        return real(job)

    monkeypatch.setattr(jobs, "run_job", checking)
    argv = ["sweep", "--episodes", "2", "--seeds", "1", "--jobs", "1", "--out", str(tmp_path)]
    assert cli.main(argv) == 0
    assert checks and all(c.startswith(f"--out {tmp_path} is in use") for c in checks)
    start = time.monotonic()
    assert try_lock(tmp_path).stdout.strip() == "locked"
    assert time.monotonic() - start < 60
