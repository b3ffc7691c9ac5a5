"""Cache records checked against themselves (issue 29, item 2).

The SHA-256 beside a cached summary catches an accidental edit, not a deliberate one: whoever
edits a field can recompute it. So the reader also checks the invariants between a record's
fields (``store.check_invariants``). Here each forged record (one field edited, the hash
recomputed) is refused with its reason and recomputed, and every genuine record, over worlds,
control modes, extensions and stop rules, passes.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.config import LearnConfig
from subgoal_rl.experiments import store
from subgoal_rl.experiments.backends import Job, run_job, run_jobs

from .conftest import budget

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
        max_steps=draw(st.sampled_from([20, 60, 200])),
        control=draw(st.sampled_from(["on", "off", "c-only", "d-only"])),
        selector=draw(st.sampled_from(["softmax", "epsilon-greedy"])),
        beta=draw(st.sampled_from([0.99, 0.5])),
        extensions=draw(st.sampled_from([(), ("E-1",)])),
        slip=draw(st.sampled_from([0.0, 0.0, 0.2])),
    )
    return Job(world, draw(st.sampled_from(WORLDS[world])), config, "reference")


@budget(0.1)
@given(job=jobs())
def test_every_genuine_record_passes_its_invariants(job: Job) -> None:
    """The invariants hold of every trial: no honest record is ever refused."""
    summary = run_job(job)
    store.check_invariants(summary, job)
    assert store.ResultCache.decode(forged(summary.to_json(), job), job) == summary
