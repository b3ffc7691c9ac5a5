"""The experiment machinery: run-length histories, statistics, the runner, cache and claims.

Checks: the protocol of ``spec/protocol.md`` (d_i read at the horizon, seeds 0..N-1), results
identical serial and parallel, and the claims report deciding on the numbers it is given.
"""

from __future__ import annotations

import csv
import itertools
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.config import LearnConfig
from subgoal_rl.experiments import claims, report
from subgoal_rl.experiments.reproduce import RowResult, TableResult, run_tables, selected_tables
from subgoal_rl.experiments.stats import describe
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.paper import TABLE2, TABLES, ablation_tables
from subgoal_rl.trials.jobs import Job, Summary, decode_runs, encode_runs, run_job
from subgoal_rl.trials.pools import run_jobs
from subgoal_rl.trials.store import ResultCache, atomic_write_text, job_key

from ..conftest import budget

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
    poisoned = Summary.from_json(first[0].to_json() | {"steps": first[0].steps + 1})
    cache.put(jobs[0], poisoned)
    assert run_jobs(jobs, workers=1, cache=cache)[0].steps == first[0].steps + 1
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


@pytest.mark.slow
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

    args = ["learn", "--episodes", "20", "--max-episodes", "20", "--engine", "reference", "--json"]
    args.append("--subgoals")
    assert main([*args, "correct-wrong"]) == 0
    preset = json.loads(capsys.readouterr().out)
    assert main([*args, "key1 -> key2 -> F"]) == 0
    assert json.loads(capsys.readouterr().out) == preset
    assert len(preset["d"][0]) == 2


def _run_summary(episodes: int, first_optimal: int | None, n: int) -> Summary:
    """A summary of a run of ``episodes`` episodes, on the optimal path from ``first_optimal``."""
    stop = episodes if first_optimal is None else first_optimal - 1
    lengths: list[int | None] = [None] * stop + [16] * (episodes - stop)
    d = tuple(encode_runs([0.5] * episodes) for _ in range(n))
    runs = encode_runs(lengths)
    return Summary(first_optimal, first_optimal, 16, 100, episodes, runs, d, d, (0,))


seed_runs = st.integers(1, 400).flatmap(
    lambda episodes: st.tuples(st.just(episodes), st.one_of(st.none(), st.integers(1, episodes)))
)


@budget(0.5)
@given(st.lists(st.lists(seed_runs, min_size=3, max_size=3), min_size=6, max_size=6))
def test_curve_data_reaches_the_last_event_of_every_seed(
    runs: list[list[tuple[int, int | None]]],
) -> None:
    """Figures never contradict tables: the curves run to the last episode of every seed, and
    the plotted fraction that found the optimal path ends at the table's count."""
    from subgoal_rl.experiments import plots

    table = selected_tables("table2", horizon=10)[0]
    rows = []
    for paper_row, row_runs in zip(table.rows, runs, strict=True):
        n = SubgoalGraph.parse(paper_row.subgoals).n
        summaries = tuple(_run_summary(e, f, n) for e, f in row_runs)
        rows.append(RowResult(paper_row, (0, 1, 2), summaries, 10))
    result = TableResult(table, tuple(rows))
    last = max(e for row_runs in runs for e, _ in row_runs)
    for curve, row in zip(plots.curve_data(result), result.rows, strict=True):
        assert curve.episodes[0] == 1 and curve.episodes[-1] == last
        stat = row.stat("optimal")
        assert curve.found[-1] == stat.reached / stat.n
        for first in row.first_optimals():
            if first is not None:  # the step up is drawn at the seed's first optimal episode
                assert curve.found[first - 1] > (curve.found[first - 2] if first > 1 else 0.0)
        assert curve.median_length.shape == curve.episodes.shape


def _table2_result() -> TableResult:
    table = selected_tables("table2", horizon=10)[0]
    rows = []
    for k, paper_row in enumerate(table.rows):
        n = SubgoalGraph.parse(paper_row.subgoals).n
        summaries = (_run_summary(20 + k, 15, n), _run_summary(12, None, n))
        rows.append(RowResult(paper_row, (0, 1), summaries, 10))
    return TableResult(table, tuple(rows))


def test_csvs_load_with_plain_pandas_read_csv(tmp_path: Path) -> None:
    """results/<table>.csv and <table>_long.csv load with a plain read_csv (no comment lines),
    and the long file has one line per row x seed x measure with the wide file's values."""
    pd = pytest.importorskip("pandas")
    result = _table2_result()
    (tmp_path / "t.csv").write_text(report.table_csv(result), encoding="utf-8")
    (tmp_path / "t_long.csv").write_text(report.table_long_csv(result), encoding="utf-8")
    wide = pd.read_csv(tmp_path / "t.csv")
    long = pd.read_csv(tmp_path / "t_long.csv")
    assert list(wide.columns) == list(report.CSV_COLUMNS) and len(wide) == 12
    assert list(long.columns) == list(report.LONG_COLUMNS)
    d_lines = sum(2 * len(r.row.roles) for r in result.rows)
    assert len(long) == 12 * len(report.LONG_MEASURES) + d_lines
    merged = long[long.measure == "first_optimal"].merge(wide, on=["row", "seed"])
    assert (merged.value.isna() == merged.first_optimal.isna()).all()
    assert (merged.value.dropna() == merged.first_optimal.dropna()).all()
    d_wrong = long[(long.measure == "d") & (long.role == "wrong")].merge(wide, on=["row", "seed"])
    assert len(d_wrong) > 0 and (d_wrong.value == d_wrong.d_b).all()


def test_table_frame_is_the_long_csv_read_back(tmp_path: Path) -> None:
    """report.table_frame: the tidy long table as a DataFrame, equal to the long CSV read back
    (issue 28: results that export as researchers expect)."""
    pd = pytest.importorskip("pandas")
    result = _table2_result()
    frame = report.table_frame(result)
    (tmp_path / "t_long.csv").write_text(report.table_long_csv(result), encoding="utf-8")
    read = pd.read_csv(tmp_path / "t_long.csv", keep_default_na=False, na_values=[""])
    assert list(frame.columns) == list(report.LONG_COLUMNS) and len(frame) == len(read)
    values = pd.to_numeric(frame["value"])
    assert values.isna().tolist() == read["value"].isna().tolist()
    assert (values.dropna() == read["value"].dropna()).all()
    for column in ("table", "row", "measure", "role", "subgoal"):
        assert frame[column].fillna("").tolist() == read[column].fillna("").tolist()


def test_report_links_only_the_figures_written() -> None:
    """report.md links a PNG only when it was written, and says so when none were."""
    result = _table2_result()
    texts = [report.render_table(result), "claims"]
    none = report.markdown([result], texts)
    assert ".png" not in none and "no figures written" in none
    some = report.markdown([result], texts, {"table2": ["table2_curves.png"]})
    assert "(table2_curves.png)" in some and "coefficients.png" not in some


def test_smoke_runs_say_so_and_c6_gives_numbers() -> None:
    """Fewer than 20 seeds: the claims say it is a smoke run and name --seeds 20; a failed C6
    gives both medians."""
    fake = _fake_table2(1e-6, 1e-2)  # d_wrong > d_correct: C6 fails
    found = claims.check_claims({"table2": fake})
    text = claims.render_claims(found, 3)
    assert "smoke run" in text and "--seeds 20" in text
    assert "smoke run" not in claims.render_claims(found, 20)
    (c6,) = [c for c in found if c.id == "C6"]
    assert not c6.holds and "1.0e-02 >= 1.0e-06 (not smaller)" in c6.ours
    assert "d read after episode 1000" in report.render_table(fake)


@pytest.mark.slow
def test_learn_runs_the_protocol_of_reproduce(capsys: pytest.CaptureFixture[str]) -> None:
    """`learn` defaults to the world's horizon and then goes on to the optimal path, as a table
    row does (`reproduce`'s jobs); every option's help names its default."""
    from subgoal_rl.cli import main
    from subgoal_rl.experiments.reproduce import row_jobs

    table = TABLE2
    row = next(r for r in table.rows if r.subgoals == "key1 -> key2 -> F")
    (job,) = row_jobs(table, row, [3], "reference", max_episodes=400)
    expected = run_job(job)
    args = ["learn", "--world", "gw2", "--subgoals", row.subgoals, "--seed", "3"]
    assert main([*args, "--max-episodes", "400", "--engine", "reference", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["first_optimal"] == expected.first_optimal
    assert len(out["greedy_lengths"]) == expected.episodes >= 1000
    with pytest.raises(SystemExit):
        main(["learn", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    for option in ("--seed", "--episodes", "--max-episodes", "--alpha", "--gamma", "--beta"):
        assert option in help_text
    assert help_text.count("(default") >= 10


def test_reproduce_help_explains_the_target_and_every_default(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """`reproduce --help`: the positional target has a help, and every option with a default
    names it (the seeds' default is a smoke run)."""
    import argparse

    from subgoal_rl.cli import build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    reproduce = sub.choices["reproduce"]
    for action in reproduce._actions:
        if action.default in (None, False, argparse.SUPPRESS):
            continue
        assert action.help and "default" in action.help, action.dest
    (target,) = [a for a in reproduce._actions if a.dest == "target"]
    assert target.help and "(both; default all)" in target.help
    with pytest.raises(SystemExit):
        build_parser().parse_args(["reproduce", "--help"])
    assert "(default 3, a smoke run" in " ".join(capsys.readouterr().out.split())


@pytest.mark.slow
def test_learn_out_writes_a_run_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`learn --out DIR`: episodes.csv (one row per episode, exact floats, pandas-readable),
    run.json (config, results, provenance) and summary.txt (the printed summary); an --out
    that is a file is one line and exit 2."""
    pandas = pytest.importorskip("pandas")
    from subgoal_rl.cli import main

    argv = ["learn", "--world", "gw2", "--subgoals", "key1 -> key2 -> F", "--seed", "3"]
    argv += ["--episodes", "30", "--max-episodes", "200", "--engine", "reference"]
    assert main([*argv, "--json"]) == 0
    expected = json.loads(capsys.readouterr().out)
    assert main([*argv, "--out", str(tmp_path / "run")]) == 0
    captured = capsys.readouterr()
    run = tmp_path / "run"
    assert (run / "summary.txt").read_text(encoding="utf-8") == captured.out
    frame = pandas.read_csv(run / "episodes.csv")
    assert list(frame.columns) == [
        "episode", "greedy_length", "arrived", "optimal", "c:key1", "c:key2", "d:key1", "d:key2",
    ]  # fmt: skip
    assert frame["episode"].tolist() == list(range(1, len(expected["greedy_lengths"]) + 1))
    assert frame["d:key2"].tolist() == [d[1] for d in expected["d"]]
    assert frame["c:key1"].tolist() == [c[0] for c in expected["c"]]
    lengths = [None if v != v else int(v) for v in frame["greedy_length"]]  # NaN: failed
    assert lengths == expected["greedy_lengths"]
    assert frame["arrived"].tolist() == [v is not None for v in lengths]
    record = json.loads((run / "run.json").read_text(encoding="utf-8"))
    assert record["config"]["episodes"] == 30 and record["config"]["seed"] == 3
    assert record["results"]["first_optimal"] == expected["first_optimal"]
    assert record["results"]["horizon"]["episode"] == 30
    assert record["results"]["horizon"]["d"]["key2"] == expected["d"][29][1]
    provenance = record["provenance"]
    assert provenance["parameters"][0]["episodes"] == 30 and provenance["seeds"] == [3]
    assert {"command", "package_version", "git_commit", "world_sha256"} <= set(provenance)
    (tmp_path / "file").write_text("x", encoding="utf-8")
    assert main([*argv, "--out", str(tmp_path / "file")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "a file, not a folder" in err[0]


def _csv_number(cell: str) -> float:
    """A cell of episodes.csv as a number: True/False as 1/0."""
    booleans = {"True": 1.0, "False": 0.0}
    return booleans[cell] if cell in booleans else float(cell)


@pytest.mark.slow
def test_learn_out_writes_tensorboard_scalars(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """`learn --out DIR` with tensorboard installed: DIR/tensorboard holds one point per episode
    of each episodes.csv column (as float32), read back by tensorboard's own reader; without
    tensorboard, no such folder and the last line does not name it."""
    pytest.importorskip("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from subgoal_rl.cli import main
    from subgoal_rl.commands import tensorboard

    argv = ["learn", "--world", "gw2", "--subgoals", "key1 -> key2 -> F", "--seed", "3"]
    argv += ["--episodes", "30", "--max-episodes", "200", "--engine", "reference"]
    assert main([*argv, "--out", str(tmp_path / "run")]) == 0
    assert capsys.readouterr().err.rstrip().endswith("summary.txt, tensorboard/)")
    with (tmp_path / "run" / "episodes.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    board = EventAccumulator(str(tmp_path / "run" / "tensorboard"))
    board.Reload()
    tags = ["greedy_length", "arrived", "optimal", "c/key1", "c/key2", "d/key1", "d/key2"]
    assert sorted(board.Tags()["scalars"]) == sorted(tags)
    for tag in tags:
        column = tag.replace("/", ":")
        expected = [
            (int(r["episode"]), float(np.float32(_csv_number(r[column]))))
            for r in rows
            if r[column] != ""
        ]
        assert [(e.step, e.value) for e in board.Scalars(tag)] == expected, tag
    monkeypatch.setattr(tensorboard, "installed", lambda: False)
    assert main([*argv, "--out", str(tmp_path / "bare")]) == 0
    assert capsys.readouterr().err.rstrip().endswith("(episodes.csv, run.json, summary.txt)")
    assert not (tmp_path / "bare" / "tensorboard").exists()


def test_reproduce_without_plots_names_no_png(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`reproduce --no-plots`: no PNG, the last line does not list PNGs, report.md links none,
    and the CSVs and the long CSV are written (a smoke run says so)."""
    from subgoal_rl.cli import main

    args = ["reproduce", "table2", "--seeds", "1", "--horizon", "5", "--max-episodes", "5"]
    assert main([*args, "--engine", "reference", "--no-plots", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "PNG" not in captured.err.splitlines()[-1] and "long CSV" in captured.err
    assert "smoke run" in captured.out
    assert not list(tmp_path.glob("*.png"))
    assert ".png" not in (tmp_path / "report.md").read_text(encoding="utf-8")
    assert (tmp_path / "table2.csv").read_text(encoding="utf-8").startswith("table,row,")
    assert (tmp_path / "table2_long.csv").exists()


def test_reproduce_with_slip_runs_every_trial_slipped(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`reproduce table2 --slip 0.1` (extension E-2) finishes, and every row's trials are the
    slipped ones: the results equal those of slipped jobs, which differ from the paper's."""
    from subgoal_rl.cli import main
    from subgoal_rl.experiments.reproduce import row_jobs

    args = ["reproduce", "table2", "--seeds", "2", "--horizon", "20", "--max-episodes", "20"]
    assert main([*args, "--slip", "0.1", "--jobs", "1", "--no-plots", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    written = json.loads((tmp_path / "table2.json").read_text(encoding="utf-8"))
    assert {p["slip"] for p in written["provenance"]["parameters"]} == {0.1}
    (table,) = selected_tables("table2", horizon=20)
    (result,) = run_tables([table], [0, 1], max_episodes=20, workers=1, slip=0.1)
    for row_result in result.rows:
        slipped = row_jobs(table, row_result.row, [0, 1], "auto", 20, slip=0.1)
        assert row_result.summaries == tuple(run_job(job) for job in slipped)
    plain = run_tables([table], [0, 1], max_episodes=20, workers=1)[0]
    assert [r.summaries for r in plain.rows] != [r.summaries for r in result.rows]
    assert [[s["first_arrival"] for s in r["seeds"]] for r in written["rows"]] == [
        r.first_arrivals() for r in result.rows
    ]


def test_reproduce_one_table_keeps_the_other_tables_of_the_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`reproduce table3` after `reproduce table2` in the same --out: the summary, report.md
    and claims.json cover both tables and say that their seed counts differ; an unreadable
    table file is left out with a warning."""
    from subgoal_rl.cli import main

    quick = ["--horizon", "20", "--max-episodes", "20", "--jobs", "1", "--no-plots"]
    out = ["--out", str(tmp_path)]
    assert main(["reproduce", "table2", "--seeds", "2", *quick, *out]) == 0
    alone = json.loads((tmp_path / "claims.json").read_text(encoding="utf-8"))
    assert "different numbers of seeds" not in (tmp_path / "report.md").read_text("utf-8")
    assert {t for c in alone for t in c["seeds"]} == {"table2"}
    capsys.readouterr()
    assert main(["reproduce", "table3", "--seeds", "1", *quick, *out]) == 0
    err = capsys.readouterr().err
    assert "the summary also covers table2 of earlier runs" in err
    summary = (tmp_path / "summary.txt").read_text(encoding="utf-8")
    assert "Table 2:" in summary and "Table 3:" in summary
    earlier = "Read back from earlier runs in this folder (not run by this command): table2 ("
    assert summary.startswith(earlier)
    assert earlier in (tmp_path / "report.md").read_text("utf-8")
    assert "the tables ran different numbers of seeds: table2 2, table3 1" in summary
    assert "seeds:      table2 2, table3 1" in summary
    assert "table2 2, table3 1 runs a row" in (tmp_path / "report.md").read_text("utf-8")
    both = json.loads((tmp_path / "claims.json").read_text(encoding="utf-8"))
    assert {c["id"] for c in alone} < {c["id"] for c in both}
    assert {"table2": 2, "table3": 1} in [c["seeds"] for c in both]
    (tmp_path / "table2.json").write_text("{not json", encoding="utf-8")
    assert main(["reproduce", "table3", "--seeds", "1", *quick, *out]) == 0
    err = capsys.readouterr().err
    assert "table2.json cannot be read back (JSONDecodeError" in err
    assert "Table 2:" not in (tmp_path / "summary.txt").read_text(encoding="utf-8")


def test_a_table_file_reads_back_as_it_was_run(tmp_path: Path) -> None:
    """table_from_json inverts the table's JSON file: the same statistics and claims."""
    from subgoal_rl.experiments.reproduce import table_from_json

    (result,) = run_tables(selected_tables("table2", horizon=20), [0, 1], max_episodes=20)
    back = table_from_json(json.loads(json.dumps(report.table_json(result, {}))))
    assert back == result
    assert claims.check_claims({"table2": back}) == claims.check_claims({"table2": result})


def test_a_zero_d_leaves_its_ratio_out_and_the_tables_count_it() -> None:
    """A seed with d_wrong = 0 has no ratio: the mean leaves it out, the text and JSON say so."""
    fake = _fake_table2(0.5, 1e-3)
    row = next(r for r in fake.rows if r.row.subgoals == "key1 -> F; key2 -> F")
    zero = _fake_summary(50, (0.5, 0.0))
    rows = tuple(
        RowResult(r.row, r.seeds, (zero, *r.summaries[1:]), r.horizon) if r is row else r
        for r in fake.rows
    )
    result = TableResult(TABLE2, rows)
    changed = rows[-1]
    assert changed.zero_d("wrong") == 1
    stat = result.ratio_stat(changed)
    assert (stat.reached, stat.n, stat.mean) == (2, 3, 500.0)
    last = report.render_table(result).splitlines()[-1]
    assert last.startswith("correct & wrong in parallel") and last.endswith(" 2/3")
    data = report.table_json(result, {})
    assert data["rows"][-1]["ours"]["ratio"]["left_out"] == 1


def test_d_at_the_end_of_learning_is_read_after_the_last_episode() -> None:
    """I-19: d_end is d after the last episode run; the report adds it where it differs."""
    runs = (((1.0, 1), (0.5, 2)), ((1.0, 3),))
    late = Summary(2, 3, 16, 100, 3, ((16, 3),), runs, runs, (0,))
    rows = tuple(
        RowResult(r.row, (0,), (late,), 1)
        if r.row.subgoals == "key1 -> key2 -> F"
        else RowResult(r.row, (0,), (r.summaries[0],), 1)
        for r in _fake_table2(0.5, 1e-3).rows
    )
    result = TableResult(TABLE2, rows)
    row = next(r for r in rows if r.row.subgoals == "key1 -> key2 -> F")
    assert row.d_of("correct") == [1.0] and row.d_end_of("correct") == [0.5]
    text = report.render_table(result)
    assert "d after the last episode run (I-19)" in text
    assert report.table_json(result, {})["rows"][3]["ours"]["seeds_whose_d_end_differs"] == 1


def test_a_study_is_kept_with_its_command_and_reads_back(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """store.write_study: the records file of an example script (docs/extensions.md)."""
    from subgoal_rl.trials import store

    monkeypatch.setattr(sys, "argv", ["examples/x.py", "--seeds", "2"])
    rows = [{"seed": 0, "d": [0.5, 1e-300]}, {"seed": 1, "d": []}]
    for name in ("rows.json.gz", "rows.json"):
        store.write_study(tmp_path / name, "examples/x.py", 1.26, rows)
        assert store.read_records(tmp_path / name) == {
            "command": "python examples/x.py --seeds 2", "seconds": 1.3, "rows": rows,
        }  # fmt: skip
    first = (tmp_path / "rows.json.gz").read_bytes()
    store.write_study(tmp_path / "rows.json.gz", "examples/x.py", 1.26, rows)
    assert (tmp_path / "rows.json.gz").read_bytes() == first  # reproducible gzip (mtime 0)
    store.write_study(None, "examples/x.py", 1.0, rows)  # keeps nothing
