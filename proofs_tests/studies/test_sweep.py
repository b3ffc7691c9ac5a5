"""Parameter sweeps, locally and on Dask distributed (issue 6, item 5).

Checks: a sweep is the product of its axes times its seeds, each (cell, seed) one job with
the cell's parameters; it is validated before anything runs; its rows are identical whether
run serially, in local worker processes, or as tasks on a ``distributed.LocalCluster`` with two
workers (through a client and through the scheduler's address, as ``--scheduler`` does); the
command line writes and prints the same rows.
"""

from __future__ import annotations

import csv
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl.cli import main
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.experiments.sweep import Cell, Sweep, aggregate, run_sweep, write_results
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import run_trial
from subgoal_rl.trials.jobs import Summary
from subgoal_rl.trials.pools import run_on_dask
from subgoal_rl.worlds import load_world

distributed = pytest.importorskip("distributed")

SWEEP = Sweep(
    world="gw2",
    subgoals="key1 -> key2 -> F",
    betas=(0.9, 0.99),
    deltas=(None, (0.02, 0.05)),
    temperatures=(0.1,),
    seeds=(0, 1),
    base=LearnConfig(episodes=25),
)


@pytest.fixture(scope="module")
def serial_rows() -> list[Any]:
    return run_sweep(SWEEP, jobs=1)


@given(
    betas=st.lists(st.sampled_from([0.5, 0.9, 0.99]), min_size=1, max_size=3, unique=True),
    temps=st.lists(st.sampled_from([0.05, 0.1, 1.0]), min_size=1, max_size=2, unique=True),
    deltas=st.lists(st.sampled_from([None, (0.01,), (0.5,)]), min_size=1, max_size=3, unique=True),
    seeds=st.lists(st.integers(0, 1000), min_size=1, max_size=4, unique=True),
)
def test_tasks_are_the_grid_times_the_seeds(
    betas: list[float],
    temps: list[float],
    deltas: list[tuple[float, ...] | None],
    seeds: list[int],
) -> None:
    sweep = Sweep("gw2", "key1 -> F", tuple(betas), tuple(deltas), tuple(temps), tuple(seeds))
    tasks = sweep.checked().tasks()
    assert len(tasks) == len(betas) * len(deltas) * len(temps) * len(seeds)
    assert len({(cell, seed) for cell, seed, _ in tasks}) == len(tasks)
    for cell, seed, job in tasks:
        cfg = job.config
        assert (cfg.beta, cfg.delta, cfg.temperature, cfg.seed) == (
            cell.beta,
            cell.delta,
            cell.temperature,
            seed,
        )
        assert (job.world, job.subgoals) == ("gw2", "key1 -> F")
        assert replace(cfg, beta=0.99, delta=None, temperature=0.1, seed=0) == LearnConfig()
    assert [c for c, _, _ in tasks[:: len(seeds)]] == sweep.cells()


def test_a_row_is_the_trial_of_its_cell_and_seed(serial_rows: list[Any]) -> None:
    row = serial_rows[3]
    assert (row.cell, row.seed) == (Cell(0.9, (0.02, 0.05), 0.1), 1)
    result = run_trial(
        load_world("gw2"),
        SubgoalGraph.parse("key1 -> key2 -> F"),
        LearnConfig(episodes=25, beta=0.9, delta=(0.02, 0.05), seed=1),
    )
    assert row.summary.greedy_lengths() == result.greedy_lengths
    assert row.summary.history("d").tolist() == result.d.tolist()
    stats = aggregate(serial_rows, SWEEP.cells())
    assert [s.seeds for s in stats] == [2, 2, 2, 2]
    assert stats[1].mean_final_d == tuple(
        (a + b) / 2
        for a, b in zip(serial_rows[2].summary.at("d", 25), row.summary.at("d", 25), strict=True)
    )


def test_local_worker_processes_give_the_serial_rows(serial_rows: list[Any]) -> None:
    assert run_sweep(SWEEP, jobs=2) == serial_rows


def test_dask_cluster_gives_the_local_rows(cluster: Any, serial_rows: list[Any]) -> None:
    with distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        seen: list[int] = []
        rows = run_sweep(SWEEP, client=client, progress=lambda done, _: seen.append(done))
    assert rows == serial_rows
    assert seen == [1, 2, 3, 4, 5, 6, 7, 8]
    by_address = run_sweep(SWEEP, scheduler=cluster.scheduler_address)
    assert by_address == serial_rows
    assert all(isinstance(r.summary, Summary) for r in by_address)


def test_command_line_on_the_cluster_writes_the_local_rows(
    cluster: Any, serial_rows: list[Any], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["sweep", "--world", "gw2", "--subgoals", "key1 -> key2 -> F", "--beta", "0.9", "0.99"]
    args += ["--delta", "default", "0.02,0.05", "--seeds", "2", "--episodes", "25"]
    code = main([*args, "--scheduler", cluster.scheduler_address, "--out", str(tmp_path), "--json"])
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    names = ("key1", "key2")
    assert printed["rows"] == json.loads(json.dumps([r.flat(names) for r in serial_rows]))
    stored = json.loads((tmp_path / "sweep.json").read_text())
    assert [Summary.from_json(r["summary"]) for r in stored["rows"]] == [
        r.summary for r in serial_rows
    ]
    with (tmp_path / "sweep.csv").open() as fh:
        assert len(list(csv.DictReader(fh))) == 8
    with (tmp_path / "cells.csv").open() as fh:
        cells = list(csv.DictReader(fh))
    assert [c["seeds"] for c in cells] == ["2"] * 4
    write_results(SWEEP, serial_rows, tmp_path / "again")
    assert (tmp_path / "again" / "sweep.csv").read_text() == (tmp_path / "sweep.csv").read_text()


def test_command_line_prints_a_table_locally(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["sweep", "--temperature", "0.1", "0.2", "--seeds", "1", "--episodes", "5"])
    assert code == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("world gw2, subgoals key1 -> F")
    assert len(out) == 4 and "T=0.2" in out[3]


@pytest.mark.parametrize(
    ("change", "error", "match"),
    [
        ({"betas": ()}, ParameterError, "betas"),
        ({"seeds": (1, 1)}, ParameterError, "distinct"),
        ({"betas": (1.5,)}, ParameterError, "beta"),
        ({"deltas": ((0.1, 0.2, 0.3),)}, ParameterError, "delta"),
        ({"subgoals": "key1 -> key1"}, GraphError, "self-loop"),
    ],
)
def test_invalid_sweeps_fail_before_running(
    change: dict[str, Any], error: type[Exception], match: str
) -> None:
    with pytest.raises(error, match=match):
        run_sweep(replace(SWEEP, **change), jobs=1)


def test_dask_needs_exactly_one_place(cluster: Any) -> None:
    with pytest.raises(ParameterError, match="exactly one"):
        run_on_dask([], scheduler=cluster.scheduler_address, workers=2)
    with pytest.raises(ParameterError, match="exactly one"):
        run_on_dask([])
    with pytest.raises(ParameterError, match="workers"):
        run_on_dask([], workers=0)
    assert main(["sweep", "--dask-workers", "0", "--seeds", "1", "--episodes", "1"]) == 2


@pytest.mark.slow
def test_reproduce_on_the_cluster_writes_the_local_results(
    cluster: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """reproduce --scheduler: each (row, seed) a Dask task, results identical to a local run."""
    args = ["reproduce", "table2", "--seeds", "2", "--horizon", "30", "--max-episodes", "30"]
    args += ["--engine", "reference", "--no-plots"]
    assert main([*args, "--jobs", "1", "--out", str(tmp_path / "local")]) == 0
    local = capsys.readouterr().out
    on_dask = ["--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "d")]
    assert main([*args, *on_dask]) == 0
    assert capsys.readouterr().out == local
    tables = [json.loads((tmp_path / p / "table2.json").read_text()) for p in ("local", "d")]
    for table in tables:
        table.pop("provenance")
    assert tables[0] == tables[1]
