"""Results survive being killed: a rerun after kill -9 recomputes nothing that finished and
writes results identical to an uninterrupted run (issue: reliability, items 5-6)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

ARGS = [
    "reproduce",
    "table2",
    "--seeds",
    "2",
    "--horizon",
    "120",
    "--max-episodes",
    "120",
    "--jobs",
    "1",
    "--engine",
    "reference",
    "--no-plots",
]


def _run(out: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "subgoal_rl", *ARGS, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    )


def _results(out: Path) -> tuple[Any, str, str]:
    data = json.loads((out / "table2.json").read_text())
    provenance = data.pop("provenance")
    assert {
        "package_version",
        "spec_version",
        "engines",
        "seeds",
        "world_sha256",
        "command",
        "time_utc",
        "git_commit",
    } <= provenance.keys()
    csv_rows = "".join(
        line
        for line in (out / "table2.csv").read_text().splitlines(True)
        if not line.startswith("#")
    )
    return data, csv_rows, (out / "summary.txt").read_text()


@pytest.mark.slow
def test_kill_and_resume_gives_identical_results(tmp_path: Path) -> None:
    killed, clean = tmp_path / "killed", tmp_path / "clean"
    proc = subprocess.Popen(
        [sys.executable, "-m", "subgoal_rl", *ARGS, "--out", str(killed)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    cache = killed / "cache"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if len(list(cache.glob("*.json"))) >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be killed"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = {p.name: p.stat().st_mtime_ns for p in cache.glob("*.json")}
    assert 3 <= len(finished) < 12
    assert not (killed / "table2.json").exists()
    assert not list(killed.rglob("*.tmp"))

    resumed = _run(killed)
    assert "12/12 trials done" in resumed.stderr
    for name, mtime in finished.items():
        assert (cache / name).stat().st_mtime_ns == mtime, "a finished trial was recomputed"
    _run(clean)
    assert _results(killed) == _results(clean)
