"""The experiment machinery: run-length histories, statistics, the runner, cache and claims.

Checks: the protocol of ``spec/protocol.md`` (d_i read at the horizon, seeds 0..N-1), results
identical serial and parallel, and the claims report deciding on the numbers it is given.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.config import LearnConfig
from subgoal_rl.experiments import claims, report
from subgoal_rl.experiments.backends import (
    Job,
    Summary,
    decode_runs,
    encode_runs,
    run_job,
    run_jobs,
)
from subgoal_rl.experiments.paper import TABLE2, TABLES, ablation_tables
from subgoal_rl.experiments.reproduce import RowResult, TableResult, run_tables, selected_tables
from subgoal_rl.experiments.stats import describe
from subgoal_rl.experiments.store import ResultCache, atomic_write_text, job_key
from subgoal_rl.graph import SubgoalGraph

from .conftest import budget

values = st.lists(st.one_of(st.none(), st.integers(0, 3), st.sampled_from([0.0, 1.5, 2.0**-1074])))


@given(values)
def test_run_length_encoding_round_trips(xs: list[object]) -> None:
    runs = encode_runs(xs)
    assert decode_runs(runs) == xs
    assert all(a[0] != b[0] for a, b in itertools.pairwise(runs))


@given(st.lists(st.one_of(st.none(), st.floats(0, 1e6)), min_size=1, max_size=30))
def test_describe_leaves_out_missing_and_brackets_the_mean(xs: list[float | None]) -> None:
    stat = describe(xs)
    present = [x for x in xs if x is not None]
    assert stat.n == len(xs) and stat.reached == len(present)
    if present:
        assert stat.mean == pytest.approx(float(np.mean(present)))
        assert stat.low is not None and stat.high is not None
        assert min(present) <= stat.low + 1e-9 and stat.high <= max(present) + 1e-9
    else:
        assert stat.mean is None and stat.low is None


def _small_jobs(n: int = 3) -> list[Job]:
    return [
        Job("gw2", "key1 -> key2 -> F", LearnConfig(episodes=40, seed=s, delta=(0.005, 0.01)))
        for s in range(n)
    ]


def test_parallel_results_equal_serial_results() -> None:
    jobs = _small_jobs()
    assert run_jobs(jobs, workers=2) == run_jobs(jobs, workers=1)


def test_summary_json_round_trip_is_exact() -> None:
    summary = run_job(_small_jobs(1)[0])
    again = Summary.from_json(json.loads(json.dumps(summary.to_json())))
    assert again == summary
    assert again.history("d").tobytes() == summary.history("d").tobytes()
    assert summary.at("d", summary.episodes) == tuple(summary.history("d")[-1])


def test_cache_is_used_and_keys_separate_seeds(tmp_path: Path) -> None:
    jobs = _small_jobs(2)
    assert job_key(jobs[0]) != job_key(jobs[1])
    cache = ResultCache(tmp_path)
    first = run_jobs(jobs, workers=1, cache=cache)
    assert len(list(tmp_path.glob("*.json"))) == 2
    poisoned = Summary.from_json(first[0].to_json() | {"steps": -1})
    cache.put(jobs[0], poisoned)
    assert run_jobs(jobs, workers=1, cache=cache)[0].steps == -1
    assert run_jobs(jobs, workers=1, cache=ResultCache(tmp_path, read=False))[0] == first[0]


def test_damaged_cache_file_is_recomputed(tmp_path: Path) -> None:
    job = _small_jobs(1)[0]
    cache = ResultCache(tmp_path)
    atomic_write_text(tmp_path / f"{job_key(job)}.json", '{"summary": {"trunc')
    assert cache.get(job) is None
    assert run_jobs([job], workers=1, cache=cache)[0] == run_job(job)


def test_tables_cover_the_paper() -> None:
    assert sorted(TABLES) == ["table1", "table2", "table3", "table4", "table5"]
    assert all(len(t.rows) == 6 for n, t in TABLES.items() if n != "table1")
    assert [t.control for t in ablation_tables()] == ["off", "c-only", "d-only", "on"]
    assert {t.horizon for t in selected_tables("table2", horizon=7)} == {7}


def test_run_tables_reads_d_at_the_horizon() -> None:
    table = selected_tables("table2", horizon=30)[0]
    (result,) = run_tables([table], [0, 1], engine="reference", max_episodes=30, workers=1)
    row = next(r for r in result.rows if r.row.subgoals == "key1 -> key2 -> F")
    direct = run_job(
        Job("gw2", "key1 -> key2 -> F", LearnConfig(episodes=30, seed=1, delta=(0.005, 0.01)))
    )
    assert row.summaries[1] == direct
    assert row.d_of("wrong")[1] == direct.history("d")[29, 1]
    text = report.render_table(result)
    assert "Table 2" in text and "99.4" in text


def _fake_summary(first_optimal: int | None, d: tuple[float, ...]) -> Summary:
    runs = tuple(((v, 1),) for v in d)
    return Summary(first_optimal, first_optimal, 16, 100, 1, ((16, 1),), runs, runs, (0,))


def _fake_table2(d_correct: float, d_wrong: float) -> TableResult:
    rows = []
    for paper_row in TABLE2.rows:
        names = SubgoalGraph.parse(paper_row.subgoals).subgoals
        d = tuple(d_correct if name == "key1" else d_wrong for name in names)
        summaries = tuple(_fake_summary(50, d) for _ in range(3))
        rows.append(RowResult(paper_row, (0, 1, 2), summaries, 1))
    return TableResult(TABLE2, tuple(rows))


@budget(0.1)
@given(st.floats(1e-3, 1.0), st.floats(1e-12, 1e-3))
def test_claim_c5_decides_on_the_ratio(d_correct: float, d_wrong: float) -> None:
    """Claim C5 (Table 2): holds iff every mean ratio d_correct / d_wrong exceeds 1e5."""
    (c5,) = [
        c for c in claims.check_claims({"table2": _fake_table2(d_correct, d_wrong)}) if c.id == "C5"
    ]
    assert c5.holds == (d_correct / d_wrong > 1e5)


def test_learn_accepts_the_paper_presets(capsys: pytest.CaptureFixture[str]) -> None:
    """`learn --subgoals correct-wrong` is Fig. 7 (c), the same trial as its graph text."""
    from subgoal_rl.cli import main

    args = ["learn", "--episodes", "20", "--engine", "reference", "--json", "--subgoals"]
    assert main([*args, "correct-wrong"]) == 0
    preset = json.loads(capsys.readouterr().out)
    assert main([*args, "key1 -> key2 -> F"]) == 0
    assert json.loads(capsys.readouterr().out) == preset
    assert len(preset["d"][0]) == 2
