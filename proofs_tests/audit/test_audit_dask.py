"""The audit on Dask distributed (issue 25, item 4).

Checks: the audit of a grid world and of a map file, ``audit validate`` and the benchmark's
trials give the same reports (their JSON without the provenance) whether the trials run in
this process or as tasks of a ``distributed.LocalCluster`` with two workers (through a client,
through the scheduler's address as ``--scheduler`` does, and on a cluster of its own as
``--dask-workers`` does); the trials do go through the Dask backend; and the options are
checked with one-line errors.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import pytest

from subgoal_rl.audit import audit, bench, plan_audit
from subgoal_rl.audit.paper_validation import TABLE2, validate
from subgoal_rl.cli import main
from subgoal_rl.errors import ParameterError
from subgoal_rl.trials.jobs import Job, Summary
from subgoal_rl.trials.pools import Backend, dask_backend

distributed = pytest.importorskip("distributed")

GRAPH = "key1 -> key2 -> F"
EPISODES = 40
"""A small audit: gw2, 2 seeds, a horizon of 40 episodes."""

MAP = """\
##########
#S.......#
#........#
#.1....A.#
#......#G#
##########
"""
"""A map file: key 1 opens the door to the goal."""


def _counting(backend: Backend, seen: list[Job]) -> Backend:
    """``backend``, keeping every job it is given in ``seen``."""

    def run(jobs: Sequence[Job]) -> Iterator[tuple[int, Summary]]:
        seen.extend(jobs)
        yield from backend(jobs)

    return run


def _without_provenance(data: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in data.items() if k != "provenance"}


@pytest.mark.slow
def test_an_audit_on_the_cluster_is_the_local_one(cluster: Any) -> None:
    local = audit("gw2", GRAPH, seeds=2, episodes=EPISODES, engine="reference", workers=1)
    with distributed.Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        seen: list[Job] = []
        by_client = audit(
            "gw2",
            GRAPH,
            seeds=2,
            episodes=EPISODES,
            engine="reference",
            backend=_counting(dask_backend(client=client), seen),
        )
    by_address = audit(
        "gw2",
        GRAPH,
        seeds=2,
        episodes=EPISODES,
        engine="reference",
        backend=dask_backend(scheduler=cluster.scheduler_address),
    )
    # 2 seeds x (the full graph, 2 leave-one-out graphs, their until-optimal runs): every
    # distinct trial went through the Dask backend.
    assert len(seen) >= 6 and {job.world for job in seen} == {"gw2"}
    expected = _without_provenance(local.to_json())
    assert _without_provenance(by_client.to_json()) == expected
    assert _without_provenance(by_address.to_json()) == expected


@pytest.mark.slow
def test_the_audit_command_on_the_cluster_writes_the_local_report(
    cluster: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--scheduler (a grid world) and --dask-workers (a map file): the local report."""
    world = tmp_path / "one-key.txt"
    world.write_text(MAP, encoding="utf-8")
    runs = [
        ("gw2", GRAPH, ["--scheduler", cluster.scheduler_address]),
        (str(world), "key1 -> F", ["--dask-workers", "2"]),
    ]
    for name, graph, on_dask in runs:
        args = ["audit", "--world", name, "--subgoals", graph, "--seeds", "2"]
        args += ["--episodes", str(EPISODES), "--engine", "reference", "--no-plots"]
        local_out, dask_out = tmp_path / "local", tmp_path / "dask"
        assert main([*args, "--jobs", "1", "--out", str(local_out)]) == 0
        local = capsys.readouterr().out
        assert main([*args, *on_dask, "--out", str(dask_out)]) == 0
        assert capsys.readouterr().out == local
        reports = [json.loads((p / "audit.json").read_text()) for p in (local_out, dask_out)]
        assert _without_provenance(reports[0]) == _without_provenance(reports[1])
        assert reports[0]["seeds"] == [0, 1]


@pytest.mark.slow
def test_validate_on_the_cluster_is_the_local_validation(cluster: Any) -> None:
    local = validate(1, horizon=20, tables=(TABLE2,), engine="reference", workers=1)
    seen: list[Job] = []
    backend = _counting(dask_backend(scheduler=cluster.scheduler_address), seen)
    on_dask = validate(1, horizon=20, tables=(TABLE2,), engine="reference", backend=backend)
    assert seen
    assert _without_provenance(on_dask.to_json()) == _without_provenance(local.to_json())
    for table, audits in local.audits.items():
        for a, b in zip(audits, on_dask.audits[table], strict=True):
            assert _without_provenance(a.to_json()) == _without_provenance(b.to_json())


def test_the_benchmark_trials_on_the_cluster_are_the_local_ones(cluster: Any) -> None:
    plans = [plan_audit("gw2", g, 2, 20) for g in ("key1 -> F", "key2 -> key1 -> F")]
    local = bench._run_plans(plans, "reference", 1, None, None)
    seen: list[Job] = []
    backend = _counting(dask_backend(scheduler=cluster.scheduler_address), seen)
    on_dask = bench._run_plans(plans, "reference", None, None, None, backend)
    assert seen
    for plan, a, b in zip(plans, local, on_dask, strict=True):
        for request in plan.requests():
            x, y = a(request), b(request)
            assert (x.first_arrival, x.first_optimal) == (y.first_arrival, y.first_optimal)
            assert x.history("d").tolist() == y.history("d").tolist()


def test_a_backend_and_a_trials_function_are_not_both_given(cluster: Any) -> None:
    backend = dask_backend(scheduler=cluster.scheduler_address)
    with pytest.raises(ParameterError, match="not both"):
        audit("gw2", "key1 -> F", seeds=1, episodes=5, trials=lambda r: [], backend=backend)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--dask-workers", "0"], "--dask-workers must be >= 1, got 0"),
        (["--dask-workers", "-3"], "--dask-workers must be >= 1, got -3"),
        (["--jobs", "1", "--dask-workers", "2"], "not allowed with argument"),
        (["--scheduler", "tcp://127.0.0.1:1", "--dask-workers", "2"], "not allowed with"),
    ],
)
def test_the_dask_options_are_checked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    base = ["audit", "--world", "gw2", "--subgoals", "key1 -> F", "--seeds", "1"]
    base += ["--episodes", "5", "--no-plots", "--out", str(tmp_path)]
    try:
        code = main([*base, *args])
    except SystemExit as stop:  # argparse's own errors (options that exclude each other)
        code = stop.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


def test_dask_needs_a_grid_world(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["audit", "--problem", "taxi", "--subgoals", "pickup -> F", "--dask-workers", "2"]
    assert main([*args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "run the trials of a grid world (--world)" in err
    assert len(err.strip().splitlines()) == 1
