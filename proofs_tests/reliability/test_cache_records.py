"""Cache records checked against themselves (issue 29, item 2).

The SHA-256 beside a cached summary catches an accidental edit, not a deliberate one: whoever
edits a field can recompute it. So the reader also checks the invariants between a record's
fields (``store.check_invariants``). Here each forged record (one field edited, the hash
recomputed) is refused with its reason and recomputed, and every genuine record, over worlds,
control modes, extensions and stop rules, passes.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.trials import store
from subgoal_rl.trials.jobs import Job, run_job
from subgoal_rl.trials.pools import run_jobs

from ..conftest import budget

JOB = Job("gw2", "key1 -> key2 -> F", LearnConfig(episodes=1, max_episodes=150), "reference")
"""Table 2's world and graph, run until the greedy walk is optimal: it first reaches the goal
after episode 93 and is first optimal after episode 143, which ends the trial."""


@pytest.fixture(scope="module")
def genuine() -> dict[str, Any]:
    """The summary of JOB as the cache stores it (JSON)."""
    summary: dict[str, Any] = json.loads(json.dumps(run_job(JOB).to_json()))
    return summary


def forged(summary: dict[str, Any], job: Job = JOB) -> bytes:
    """A cache file for ``job`` holding ``summary``, with its hash recomputed."""
    record = {"job": job.describe(), "summary": summary, "sha256": store.summary_sha256(summary)}
    return json.dumps(record).encode("utf-8")


def test_the_attack_of_issue_29_is_caught_and_recomputed(
    tmp_path: Path, genuine: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    """first_arrival set to 5 in a cache file, the hash recomputed: refused on one line, and
    the trial recomputed to its true value."""
    assert (genuine["first_arrival"], genuine["first_optimal"], genuine["episodes"]) == (
        93,
        143,
        143,
    )
    cache = store.ResultCache(tmp_path)
    path = cache._path(JOB)
    path.write_bytes(forged({**genuine, "first_arrival": 5}))
    with pytest.raises(ValueError, match="first_arrival is 5"):
        store.ResultCache.decode(path.read_bytes(), JOB)
    [summary] = run_jobs([JOB], workers=1, cache=cache)
    assert summary.first_arrival == 93
    assert capsys.readouterr().err.splitlines() == [
        f"subgoal-rl: cache file {path} is damaged (first_arrival is 5, but the greedy lengths "
        "first reach the goal after episode 93); recomputing that trial"
    ]
    assert cache.get(JOB) == summary  # the recomputed record replaced the forged one


def _runs_with(runs: list[list[Any]], episode: int, value: Any) -> list[list[Any]]:
    """A run-length history with the 1-based ``episode``'s value replaced."""
    flat = [v for v, count in runs for _ in range(count)]
    flat[episode - 1] = value
    out: list[list[Any]] = []
    for v in flat:
        if out and out[-1][0] == v:
            out[-1][1] += 1
        else:
            out.append([v, 1])
    return out


def _longer(summary: dict[str, Any]) -> dict[str, Any]:
    """One more episode at the end, every history extended by its last value."""

    def grow(runs: list[list[Any]]) -> list[list[Any]]:
        return [*runs[:-1], [runs[-1][0], runs[-1][1] + 1]]

    return {
        **summary,
        "episodes": summary["episodes"] + 1,
        "lengths": grow(summary["lengths"]),
        "c": [grow(h) for h in summary["c"]],
        "d": [grow(h) for h in summary["d"]],
    }


EDITS: list[tuple[str, Callable[[dict[str, Any]], dict[str, Any]], str]] = [
    ("first_arrival", lambda s: {**s, "first_arrival": 5}, "first_arrival is 5"),
    ("first_arrival null", lambda s: {**s, "first_arrival": None}, "first_arrival is None"),
    ("first_optimal", lambda s: {**s, "first_optimal": 100}, "first_optimal is 100"),
    (
        "a length below the optimum",
        lambda s: {**s, "lengths": _runs_with(s["lengths"], 100, 3)},
        "the greedy length after episode 100 is 3, outside 16..200",
    ),
    (
        "a length moved earlier",
        lambda s: {**s, "lengths": _runs_with(s["lengths"], 10, 30)},
        "first_arrival is 93, but the greedy lengths first reach the goal after episode 10",
    ),
    ("one episode more", _longer, "144 episodes, but the stop rule ends this trial after 143"),
    ("steps", lambda s: {**s, "steps": 142}, "142 steps in 143 episodes"),
    ("optimal_length", lambda s: {**s, "optimal_length": 17}, "optimal_length is 17"),
    (
        "c above 1",
        lambda s: {**s, "c": [[[1.5, 143]], *s["c"][1:]]},
        "c[0] leaves [0, 1]",
    ),
    (
        "d rising",
        lambda s: {**s, "d": [_runs_with(s["d"][0], 143, 1.0), *s["d"][1:]]},
        "d[0] rises",
    ),
    (
        "no harmful verdict for a change of d",
        lambda s: {**s, "verdicts": [[r, 0] for r, _ in s["verdicts"]]},
        "changes more often than its verdicts allow",
    ),
    (
        "more verdicts than steps",
        lambda s: {**s, "verdicts": [[s["steps"], 1], *s["verdicts"][1:]]},
        "subgoal 0 has more verdicts than the",
    ),
    ("path start", lambda s: {**s, "path": [0, *s["path"][1:]]}, "begin at the start state 32"),
    ("path loop", lambda s: {**s, "path": [*s["path"], s["path"][0]]}, "holds a state twice"),
    ("path cut", lambda s: {**s, "path": s["path"][:-1]}, "but the last greedy length is"),
]


@pytest.mark.parametrize(
    ("edit", "reason"), [(e[1], e[2]) for e in EDITS], ids=[e[0] for e in EDITS]
)
def test_each_forged_field_is_refused(
    genuine: dict[str, Any], edit: Callable[[dict[str, Any]], dict[str, Any]], reason: str
) -> None:
    changed = edit(genuine)
    assert changed != genuine
    with pytest.raises(ValueError) as caught:
        store.ResultCache.decode(forged(changed), JOB)
    assert reason in str(caught.value), str(caught.value)


def test_the_genuine_record_passes(genuine: dict[str, Any]) -> None:
    assert store.ResultCache.decode(forged(genuine), JOB).to_json() == genuine


def test_a_mode_that_keeps_a_coefficient_keeps_it_at_1() -> None:
    """Under control "c-only" d stays 1; under "off" no verdict is counted."""
    job = Job("gw2", "key1 -> key2 -> F", LearnConfig(episodes=20, control="c-only"), "reference")
    summary = json.loads(json.dumps(run_job(job).to_json()))
    store.ResultCache.decode(forged(summary, job), job)
    d_moved = {**summary, "d": [[[0.5, 20]], *summary["d"][1:]]}
    with pytest.raises(ValueError, match="d\\[0\\] changes, but control 'c-only' keeps it 1"):
        store.ResultCache.decode(forged(d_moved, job), job)
    off = Job("gw2", "key1 -> F", LearnConfig(episodes=5, control="off"), "reference")
    summary = json.loads(json.dumps(run_job(off).to_json()))
    counted = {**summary, "verdicts": [[1, 0]]}
    with pytest.raises(ValueError, match="but control 'off' runs none"):
        store.ResultCache.decode(forged(counted, off), off)


WORLDS = {
    "gw1": ["key1 -> F", "key1 -> key2 -> F", ""],
    "gw2": ["key1 -> key2 -> F", "key2 -> F", "key1 -> F; key2 -> F"],
    "gw3": ["key2 -> key1 -> F"],
    "gw2@one-key": ["key1 -> F"],
}


@st.composite
def jobs(draw: st.DrawFn) -> Job:
    """A short job of any world, graph, control mode, selector, extension and stop rule."""
    world = draw(st.sampled_from(sorted(WORLDS)))
    episodes = draw(st.integers(1, 25))
    config = LearnConfig(
        episodes=episodes,
        max_episodes=episodes + draw(st.sampled_from([0, 0, 30])),
        seed=draw(st.integers(0, 2**32)),
        max_steps=draw(st.sampled_from([1, 5, 20, 60, 200])),
        control=draw(st.sampled_from(["on", "off", "c-only", "d-only"])),
        selector=draw(st.sampled_from(["softmax", "epsilon-greedy"])),
        beta=draw(st.sampled_from([0.99, 0.5])),
        extensions=draw(st.sampled_from([(), ("E-1",)])),
        slip=draw(st.sampled_from([0.0, 0.0, 0.2])),
    )
    return Job(world, draw(st.sampled_from(WORLDS[world])), config, "reference")


def test_a_walk_stopped_at_the_cap_passes() -> None:
    """max_steps below the optimal length: no walk arrives, and the final one, which leaves the
    start and stops at the cap, has max_steps + 1 states."""
    job = Job("gw2", "key1 -> F", LearnConfig(episodes=2, max_steps=1), "reference")
    summary = run_job(job)
    assert summary.first_arrival is None and len(summary.path) == 2
    store.check_invariants(summary, job)


@budget(0.1)
@given(job=jobs())
def test_every_genuine_record_passes_its_invariants(job: Job) -> None:
    """The invariants hold of every trial: no honest record is ever refused."""
    summary = run_job(job)
    store.check_invariants(summary, job)
    assert store.ResultCache.decode(forged(summary.to_json(), job), job) == summary


# ------------------------------------------------- every cache input bounded (items 5, 7, 12)

SMALL = Job("gw2", "key1 -> F", LearnConfig(episodes=3), "reference")


def _refused_quietly(
    cache: store.ResultCache, capsys: pytest.CaptureFixture[str], reason: str
) -> None:
    """Reading SMALL's record: None, and one line saying it is damaged for ``reason``."""
    path = cache._path(SMALL)
    start = time.monotonic()
    assert cache.get(SMALL) is None
    assert time.monotonic() - start < 10.0
    assert capsys.readouterr().err.splitlines() == [
        f"subgoal-rl: cache file {path} is damaged ({reason}); recomputing that trial"
    ]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_fifo_in_the_cache_is_refused_without_blocking(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cache = store.ResultCache(tmp_path)
    os.mkfifo(cache._path(SMALL))
    _refused_quietly(cache, capsys, "not a regular file (a FIFO, a device or a folder)")
    [summary] = run_jobs([SMALL], workers=1, cache=cache)  # recomputed, the FIFO replaced
    assert cache._path(SMALL).is_file() and cache.get(SMALL) == summary


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_a_link_to_dev_zero_is_refused_unread(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cache = store.ResultCache(tmp_path)
    cache._path(SMALL).symlink_to("/dev/zero")
    _refused_quietly(cache, capsys, "not a regular file (a FIFO, a device or a folder)")
    [summary] = run_jobs([SMALL], workers=1, cache=cache)
    assert not cache._path(SMALL).is_symlink() and cache.get(SMALL) == summary


def test_a_folder_in_place_of_a_record_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cache = store.ResultCache(tmp_path)
    cache._path(SMALL).mkdir()
    _refused_quietly(cache, capsys, "not a regular file (a FIFO, a device or a folder)")


def test_a_record_larger_than_its_job_can_fill_is_refused_unparsed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    limit = store.max_record_bytes(SMALL)
    assert limit < 2 << 20  # three episodes of one subgoal: about 1 MiB of room
    cache = store.ResultCache(tmp_path)
    with cache._path(SMALL).open("wb") as f:
        f.truncate(limit + 1)  # sparse: no disk used
    _refused_quietly(cache, capsys, f"{limit + 1} bytes, more than the {limit} allowed")


def test_the_record_bound_holds_for_long_trials(genuine: dict[str, Any]) -> None:
    """A record whose every history changes at every episode still fits its bound."""
    job = Job("gw2", "key1 -> key2 -> F", LearnConfig(episodes=2000, max_steps=60), "reference")
    episodes = 2000
    worst = {
        **genuine,
        "episodes": episodes,
        "lengths": [[60 - k % 2, 1] for k in range(episodes)],
        "c": [[[1.0 - k * 1.1e-17, 1] for k in range(episodes)]] * 2,
        "d": [[[0.123456789012345678 / (k + 1), 1] for k in range(episodes)]] * 2,
        "path": list(range(10_000, 10_060)),
    }
    record = {"job": job.describe(), "summary": worst, "sha256": "0" * 64}
    assert len(store.json_bytes(record)) < store.max_record_bytes(job)


def test_a_file_where_the_cache_folder_goes_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "cache").write_text("not a folder")
    with pytest.raises(ParameterError) as caught:
        store.ResultCache(tmp_path / "cache")
    assert str(caught.value) == (
        f"the cache folder {tmp_path / 'cache'} exists and is not a folder; move it away"
    )
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere")
    with pytest.raises(ParameterError, match="exists and is not a folder"):
        store.ResultCache(tmp_path / "dangling")


@pytest.mark.parametrize("command", ["sweep", "reproduce"])
def test_the_cli_says_so_in_one_line(tmp_path: Path, command: str) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "cache").write_text("not a folder")
    argv = (
        ["sweep", "--episodes", "1", "--seeds", "1", "--jobs", "1", "--out", str(out)]
        if command == "sweep"
        else ["reproduce", "table2", "--seeds", "1", "--horizon", "1", "--max-episodes", "1",
              "--jobs", "1", "--no-plots", "--out", str(out)]
    )  # fmt: skip
    done = subprocess.run(
        [sys.executable, "-m", "subgoal_rl", *argv],
        capture_output=True, text=True, check=False, timeout=300,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert done.stderr.splitlines() == [
        f"subgoal-rl: error: the cache folder {out / 'cache'} exists and is not a folder; "
        "move it away"
    ]


def test_a_killed_writer_s_temporary_is_removed_by_the_next_run(tmp_path: Path) -> None:
    """The partial file kill -9 leaves (its writer's pid in its name) goes at the next start;
    the temporary of a writer still running stays."""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    left = tmp_path / f".{store.job_key(SMALL)}.json.{int(dead.stdout)}.abcd1234.tmp"
    left.write_text('{"job": ')
    live = tmp_path / f".other.json.{os.getpid()}.abcd1234.tmp"
    live.write_text("being written")
    store.ResultCache(tmp_path)
    assert not left.exists() and live.exists()


def test_temporaries_carry_their_writer_s_pid(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[str] = []
    real = os.replace

    def spy(src: Any, dst: Any) -> None:
        seen.append(Path(src).name)
        real(src, dst)

    monkeypatch.setattr(os, "replace", spy)
    store.write_json(tmp_path / "x.json", {"a": 1})
    [name] = seen
    assert name.startswith(f".x.json.{os.getpid()}.") and name.endswith(".tmp")
    assert store._TEMPORARY.match(name)
