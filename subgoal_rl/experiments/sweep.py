"""Parameter sweeps: a grid of (beta, delta, temperature) cells times seeds, locally or on Dask.

Each (cell, seed) is one :class:`subgoal_rl.trials.jobs.Job`, run either in local
worker processes or as one task of a Dask distributed cluster (the two backends of
:mod:`subgoal_rl.trials.jobs`). A trial is a pure function of its job, so the
summaries are identical wherever they ran.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import statistics
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from subgoal_rl import records
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.trials import store
from subgoal_rl.trials.jobs import Job, Summary
from subgoal_rl.trials.pools import Cache, dask_backend, run_jobs
from subgoal_rl.worlds import load_world

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class Cell:
    """One point of the parameter grid (delta None: the default of interpretation I-9)."""

    beta: float
    delta: tuple[float, ...] | None
    temperature: float

    def label(self) -> str:
        """A short text naming the cell, e.g. ``beta=0.99 delta=default T=0.1``."""
        delta = "default" if self.delta is None else ",".join(repr(v) for v in self.delta)
        return f"beta={self.beta!r} delta={delta} T={self.temperature!r}"


def _axis_value(value: object) -> str:
    """A value of a sweep axis as the command line writes it (a delta as ``0.1,0.2``)."""
    if isinstance(value, tuple):
        return ",".join(repr(v) for v in value)
    return repr(value)


@dataclass(frozen=True)
class Sweep:
    """A sweep: a world, a subgoal graph, the grid of each parameter, the seeds.

    Attributes:
        world: a built-in world name or a map file path.
        subgoals: the subgoal graph text.
        betas, deltas, temperatures: the values of each grid axis (the grid is their product,
            beta slowest, temperature fastest).
        seeds: the seeds of every cell.
        base: every other parameter (episodes, max_episodes, alpha, gamma, control, ...).
        engine: the learning engine of every job.
    """

    world: str
    subgoals: str
    betas: tuple[float, ...] = (0.99,)
    deltas: tuple[tuple[float, ...] | None, ...] = (None,)
    temperatures: tuple[float, ...] = (0.1,)
    seeds: tuple[int, ...] = (0,)
    base: LearnConfig = field(default_factory=LearnConfig)
    engine: str = "auto"

    def __post_init__(self) -> None:
        """Refuse a value given twice on an axis: its cells would run twice and count twice in
        the table (as ``sweep --beta 0.5 0.5`` would). Seeds given twice are refused by
        :meth:`tasks`.

        Raises:
            ParameterError: ``--beta 0.5 is given twice; give each value of an axis once``.
        """
        axes = (
            ("--beta", self.betas),
            ("--delta", self.deltas),
            ("--temperature", self.temperatures),
        )
        for option, values in axes:
            seen: list[object] = []
            for value in values:
                if value in seen:
                    shown = "default" if value is None else _axis_value(value)
                    raise ParameterError(
                        f"{option} {shown} is given twice; give each value of an axis once"
                    )
                seen.append(value)

    def cells(self) -> list[Cell]:
        """The grid cells in order (beta slowest, then delta, then temperature)."""
        return [
            Cell(b, d, t)
            for b, d, t in itertools.product(self.betas, self.deltas, self.temperatures)
        ]

    def config(self, cell: Cell, seed: int) -> LearnConfig:
        """The parameters of one (cell, seed)."""
        return replace(
            self.base, beta=cell.beta, delta=cell.delta, temperature=cell.temperature, seed=seed
        )

    def tasks(self) -> list[tuple[Cell, int, Job]]:
        """Every (cell, seed) with its job, cell-major and seed-minor."""
        return [
            (cell, seed, Job(self.world, self.subgoals, self.config(cell, seed), self.engine))
            for cell in self.cells()
            for seed in self.seeds
        ]

    def checked(self) -> Sweep:
        """Validate the sweep up front (before any task runs) and return it.

        Raises:
            ParameterError: an empty axis, a repeated seed, or parameters outside their domain.
            GraphError: an invalid subgoal graph.
            MapError: an unknown world.
        """
        for name in ("betas", "deltas", "temperatures", "seeds"):
            if not getattr(self, name):
                raise ParameterError(f"the sweep needs at least one value of {name}")
        if len(set(self.seeds)) != len(self.seeds):
            raise ParameterError(f"seeds must be distinct, got {list(self.seeds)}")
        load_world(self.world)
        graph = SubgoalGraph.parse(self.subgoals)
        for cell in self.cells():
            for seed in self.seeds:
                self.config(cell, seed).checked(graph)
        return self

    def describe(self) -> dict[str, Any]:
        """A JSON-able description of the sweep."""
        return {
            "world": self.world,
            "subgoals": self.subgoals,
            "betas": list(self.betas),
            "deltas": [None if d is None else list(d) for d in self.deltas],
            "temperatures": list(self.temperatures),
            "seeds": list(self.seeds),
            "base": records.to_json(self.base),
            "engine": self.engine,
        }


@dataclass(frozen=True)
class SweepRow:
    """The result of one (cell, seed)."""

    cell: Cell
    seed: int
    summary: Summary

    def flat(self, subgoals: Sequence[str]) -> dict[str, Any]:
        """One CSV row: the cell, the seed, the measurements and the final c_i and d_i."""
        s = self.summary
        row: dict[str, Any] = {
            "beta": self.cell.beta,
            "delta": "default" if self.cell.delta is None else " ".join(map(repr, self.cell.delta)),
            "temperature": self.cell.temperature,
            "seed": self.seed,
            "first_arrival": s.first_arrival,
            "first_optimal": s.first_optimal,
            "episodes": s.episodes,
            "steps": s.steps,
        }
        for kind in ("c", "d"):
            for name, value in zip(subgoals, s.at(kind, s.episodes), strict=True):
                row[f"{kind}_{name}"] = value
        return row


@dataclass(frozen=True)
class CellStats:
    """The aggregate of one cell over its seeds (means and medians over seeds that got there)."""

    cell: Cell
    seeds: int
    arrived: int
    optimal: int
    mean_arrival: float | None
    median_arrival: float | None
    mean_optimal: float | None
    median_optimal: float | None
    mean_final_d: tuple[float, ...]


def _mean_median(values: list[int]) -> tuple[float | None, float | None]:
    if not values:
        return None, None
    return statistics.fmean(values), float(statistics.median(values))


def aggregate(rows: Sequence[SweepRow], cells: Sequence[Cell]) -> list[CellStats]:
    """The statistics of each cell, in the order of ``cells``."""
    out = []
    for cell in cells:
        mine = [r.summary for r in rows if r.cell == cell]
        arrivals = [s.first_arrival for s in mine if s.first_arrival is not None]
        optima = [s.first_optimal for s in mine if s.first_optimal is not None]
        finals = [s.at("d", s.episodes) for s in mine]
        mean_d = tuple(statistics.fmean(col) for col in zip(*finals, strict=True))
        out.append(
            CellStats(
                cell, len(mine), len(arrivals), len(optima),
                *_mean_median(arrivals), *_mean_median(optima), mean_d,
            )
        )  # fmt: skip
    return out


def run_sweep(
    sweep: Sweep,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    client: Any = None,
    progress: Progress | None = None,
    cache: Cache | None = None,
) -> list[SweepRow]:
    """Run a sweep locally (``jobs`` worker processes) or on Dask.

    Args:
        sweep: the sweep (validated here before any task runs).
        jobs: local worker processes (default: every core); ignored on Dask.
        scheduler: a Dask scheduler address.
        workers: the workers of a local Dask cluster (see
            :func:`subgoal_rl.trials.pools.dask_backend`).
        client: an existing ``distributed.Client``.
        progress: called with (finished, total) after each task.
        cache: finished trials are looked up here first and kept here as each one finishes
            (see :class:`subgoal_rl.trials.store.ResultCache`), so that an interrupted
            sweep resumes where it stopped.

    Returns:
        One row per (cell, seed), cell-major and seed-minor; identical wherever they ran.
    """
    tasks = sweep.checked().tasks()
    job_list = [job for _, _, job in tasks]
    backend = None
    if scheduler is not None or workers is not None or client is not None:
        backend = dask_backend(scheduler=scheduler, workers=workers, client=client)
    summaries = run_jobs(job_list, workers=jobs, progress=progress, cache=cache, backend=backend)
    return [
        SweepRow(cell, seed, summary)
        for (cell, seed, _), summary in zip(tasks, summaries, strict=True)
    ]


def write_results(sweep: Sweep, rows: Sequence[SweepRow], out: Path) -> list[Path]:
    """Write ``sweep.json`` (the sweep and every summary), ``sweep.csv`` and ``cells.csv``.

    The three files are one result set (:func:`subgoal_rl.trials.store.publish`): written
    in full beside their targets, renamed, then listed in ``sweep.manifest.json``, holding
    the folder's lock (:func:`subgoal_rl.trials.store.output_lock`). A failure, such as
    a full disk, keeps the files already there; :func:`subgoal_rl.trials.store.read_published`
    reads them back checked.

    Returns:
        The paths written, the manifest last.

    Raises:
        ParameterError: the files cannot be written (the old ones are kept), or another run
            holds the folder.
    """
    names = SubgoalGraph.parse(sweep.subgoals).subgoals
    data = {
        "sweep": sweep.describe(),
        "rows": [
            {"cell": asdict(r.cell), "seed": r.seed, "summary": r.summary.to_json()} for r in rows
        ],
    }
    paths = [out / "sweep.json", out / "sweep.csv", out / "cells.csv"]
    stats = aggregate(rows, sweep.cells())
    texts = [
        json.dumps(data, indent=1) + "\n",
        _csv_text([r.flat(names) for r in rows]),
        _csv_text([_stats_row(s, names) for s in stats]),
    ]
    files = {path: text.encode("utf-8") for path, text in zip(paths, texts, strict=True)}
    with store.output_lock(out):
        try:
            return store.publish(out, "sweep", files)
        except OSError as exc:
            raise store.cannot_write(out, exc) from None


def _stats_row(s: CellStats, names: Sequence[str]) -> dict[str, Any]:
    row: dict[str, Any] = {"cell": s.cell.label(), "seeds": s.seeds, "arrived": s.arrived}
    row.update(
        optimal=s.optimal,
        mean_arrival=s.mean_arrival,
        median_arrival=s.median_arrival,
        mean_optimal=s.mean_optimal,
        median_optimal=s.median_optimal,
    )
    row.update({f"mean_final_d_{n}": v for n, v in zip(names, s.mean_final_d, strict=True)})
    return row


def _csv_text(rows: list[dict[str, Any]]) -> str:
    """The rows as CSV text with a header (empty for no rows)."""
    if not rows:
        return ""
    buffer = io.StringIO(newline="")
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def format_table(sweep: Sweep, rows: Sequence[SweepRow]) -> str:
    """The per-cell table of a sweep as text (one line per cell)."""
    names = SubgoalGraph.parse(sweep.subgoals).subgoals
    head = f"{'cell':<44} {'arrived':>8} {'optimal':>8} {'mean arr':>9} {'mean opt':>9}"
    lines = [head + "".join(f" {'d_' + n:>10}" for n in names)]
    for s in aggregate(rows, sweep.cells()):
        line = (
            f"{s.cell.label():<44} {f'{s.arrived}/{s.seeds}':>8} {f'{s.optimal}/{s.seeds}':>8} "
            f"{_num(s.mean_arrival):>9} {_num(s.mean_optimal):>9}"
        )
        lines.append(line + "".join(f" {v:>10.3e}" for v in s.mean_final_d))
    return "\n".join(lines)


def _num(x: float | None) -> str:
    return "-" if x is None else f"{x:.1f}"
