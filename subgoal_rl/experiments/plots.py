"""PNG plots of a table: learning curves, c and d histories, the world with the learnt paths.

matplotlib is the optional extra ``plot``; without it :func:`plots_available` is False and the
command says so instead of plotting.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from subgoal_rl.experiments.reproduce import RowResult, TableResult
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.trials.figures import pyplot, save_png
from subgoal_rl.worlds import load_world
from subgoal_rl.worlds.dynamics import Dynamics

ROLE_COLOURS: dict[str, str] = {
    "correct": "tab:blue",
    "wrong": "tab:red",
    "near": "tab:green",
    "far": "tab:purple",
    "key 1": "tab:blue",
    "key 2": "tab:orange",
}
"""The colour of a subgoal by its role in the table, the same in every panel and figure."""

FAILED_LENGTH = 200.0
"""Where a failed greedy rollout is drawn on the path-length axis (``max_steps``)."""


@dataclass(frozen=True)
class Curve:
    """The data one row contributes to a table's learning-curve figure.

    Attributes:
        label: the row's label.
        episodes: the x values, 1 .. the last episode any seed ran (its last event).
        median_length: the median greedy path length over seeds after each episode (a failed
            rollout counts as :data:`FAILED_LENGTH`; a seed that stopped on an optimal path
            stays on it).
        found: the fraction of seeds that have found an optimal path by each episode (the
            table's "finding an optimal path" count, divided by the seeds).
    """

    label: str
    episodes: np.ndarray[Any, Any]
    median_length: np.ndarray[Any, Any]
    found: np.ndarray[Any, Any]


def last_episode(result: TableResult) -> int:
    """The last episode any seed of any row ran: every figure's x axis ends there."""
    return max((s.episodes for r in result.rows for s in r.summaries), default=1)


def _log_x(result: TableResult) -> bool:
    """Whether the x axis is logarithmic: the runs go past three times the horizon."""
    return last_episode(result) > 3 * result.table.horizon


def curve_data(result: TableResult) -> list[Curve]:
    """The learning curves of every row, up to the last event of every seed.

    Args:
        result: the table as run.

    Returns:
        One :class:`Curve` per row, each with x values 1 .. :func:`last_episode`.
    """
    shown = last_episode(result)
    curves = []
    for row in result.rows:
        lengths = np.full((len(row.summaries), shown), np.nan)
        for k, s in enumerate(row.summaries):
            values = [np.nan if v is None else v for v in s.greedy_lengths()]
            lengths[k, : len(values)] = values
            if values and len(values) < shown:  # the run stopped: its last path stays
                lengths[k, len(values) :] = values[-1]
        median = np.median(np.where(np.isnan(lengths), FAILED_LENGTH, lengths), axis=0)
        episodes = np.arange(1, shown + 1)
        firsts = np.array([np.inf if x is None else x for x in row.first_optimals()])
        found = (firsts[:, None] <= episodes[None, :]).mean(axis=0)
        curves.append(Curve(row.row.label, episodes, median, found))
    return curves


def plot_curves(result: TableResult, path: Path) -> None:
    """Median greedy path length per episode and the fraction of seeds that found the optimum.

    The x axis runs to the last episode of every seed (logarithmic when that is past three
    times the horizon), so the figure's last values are the table's counts.
    """
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for curve in curve_data(result):
        ax1.plot(curve.episodes, curve.median_length, label=curve.label, lw=1.2)
        ax2.plot(curve.episodes, curve.found, label=curve.label, lw=1.2)
    horizon = result.table.horizon
    for ax in (ax1, ax2):
        ax.axvline(horizon, color="grey", ls=":", lw=1.0)
    ax2.text(horizon, 0.5, f"horizon {horizon} ", color="grey", fontsize=8, ha="right")
    ax1.set_ylabel(f"median greedy path length\n(failed rollout = {FAILED_LENGTH:g})")
    ax1.set_yscale("log")
    ax2.set_ylabel("fraction of seeds that\nhave found an optimal path")
    ax2.set_ylim(-0.03, 1.03)
    scale = "log scale" if _log_x(result) else "linear scale"
    ax2.set_xlabel(f"episode ({scale}, to the last episode run: {last_episode(result)})")
    if _log_x(result):
        ax2.set_xscale("log")
    ax1.legend(fontsize=8)
    n = len(result.rows[0].seeds) if result.rows else 0
    ax1.set_title(f"{result.table.title}: learning curves ({n} seeds)")
    save_png(fig, path)


def _history_rows(result: TableResult) -> list[RowResult]:
    return [r for r in result.rows if r.row.roles]


def role_colour(role: str, index: int) -> str:
    """The colour of a subgoal playing ``role`` (:data:`ROLE_COLOURS`, else the index's)."""
    return ROLE_COLOURS.get(role, f"C{index}")


def plot_coefficients(result: TableResult, path: Path) -> None:
    """The median c_i and d_i histories over seeds, one panel per row with subgoals.

    A subgoal's colour is its role (correct, wrong, ...), the same in every panel; the dotted
    line and the dots mark the horizon, where the table reads d_i.
    """
    rows = _history_rows(result)
    if not rows:
        return
    plt = pyplot()
    shown = last_episode(result)
    horizon = result.table.horizon
    fig, axes = plt.subplots(
        len(rows), 1, figsize=(8, 2.4 * len(rows)), sharex=True, squeeze=False, layout="constrained"
    )
    episodes = np.arange(1, shown + 1)
    for ax, row in zip(axes[:, 0], rows, strict=True):
        names = SubgoalGraph.parse(row.row.subgoals).subgoals
        role_of = {name: role for role, name in row.row.roles}
        for kind, style in (("c", "--"), ("d", "-")):
            hist = np.array([_padded(s.history(kind), shown) for s in row.summaries])
            median = np.median(hist, axis=0)
            for i, name in enumerate(names):
                role = role_of.get(name, name)
                colour = role_colour(role, i)
                values = np.maximum(median[:, i], 1e-300)
                ax.plot(episodes, values, style, color=colour, label=f"{kind} {name} ({role})")
                if kind == "d":
                    ax.plot([horizon], [values[horizon - 1]], "o", color=colour, ms=4)
        ax.axvline(horizon, color="grey", ls=":", lw=1.0)
        ax.set_yscale("log")
        ax.set_ylim(1e-12, 2.0)
        ax.set_ylabel("c_i, d_i")
        ax.set_title(row.row.label, fontsize=9)
        ax.legend(fontsize=7, ncol=2)
    if _log_x(result):
        axes[-1, 0].set_xscale("log")
    axes[-1, 0].set_xlabel(
        f"episode (median over seeds; c dashed, d solid; 0 drawn at the bottom; "
        f"dots: d read after episode {horizon})"
    )
    fig.suptitle(f"{result.table.title}: coefficients c_i and d_i", fontsize=10)
    save_png(fig, path)


def _padded(history: np.ndarray[Any, Any], shown: int) -> np.ndarray[Any, Any]:
    if history.shape[0] >= shown:
        return history[:shown]
    pad = np.repeat(history[-1:], shown - history.shape[0], axis=0)
    return np.concatenate([history, pad])


def _draw_world(
    ax: Any, dynamics: Dynamics, path: tuple[int, ...], reached: bool, title: str
) -> None:
    grid = dynamics.grid
    colours = np.ones((grid.height, grid.width, 3))
    for y, line in enumerate(grid.rows):
        for x, ch in enumerate(line):
            if ch == "#":
                colours[y, x] = (0.2, 0.2, 0.2)
            elif (x, y) in grid.doors:
                colours[y, x] = (0.6, 0.4, 0.2)
    ax.imshow(colours, interpolation="nearest")
    for (x, y), label, colour in (
        (grid.start, "S", "green"),
        (grid.goal, "G", "red"),
        *[(cell, str(k), "darkorange") for k, cell in grid.keys.items()],
    ):
        ax.text(x, y, label, ha="center", va="center", color=colour, fontsize=9, weight="bold")
    if path:
        xy = [dynamics.decode(s)[:2] for s in path]
        xs, ys = zip(*xy, strict=True)
        end = ([grid.goal[0]], [grid.goal[1]]) if reached else ([], [])
        ax.plot([*xs, *end[0]], [*ys, *end[1]], "-", color="royalblue", lw=1.5)
    ax.set_title(title, fontsize=8)
    ax.set_xticks([])
    ax.set_yticks([])


def plot_world(result: TableResult, path: Path) -> None:
    """The world with its keys and doors, and each row's final greedy path (seed 0)."""
    plt = pyplot()
    dynamics = load_world(result.table.world)
    rows = result.rows
    cols = min(3, len(rows))
    nrows = -(-len(rows) // cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(3.4 * cols, 2.6 * nrows), squeeze=False)
    for ax in axes.flat[len(rows) :]:
        ax.axis("off")
    for ax, row in zip(axes.flat, rows, strict=False):
        s = row.summaries[0]
        last = s.greedy_lengths()[-1]
        outcome = "fails" if last is None else f"length {last}"
        _draw_world(
            ax,
            dynamics,
            s.path,
            last is not None,
            f"{row.row.label}\n(seed {row.seeds[0]}, greedy path {outcome})",
        )
    fig.legend(handles=_world_legend(), loc="lower center", ncol=6, fontsize=8, frameon=False)
    fig.suptitle(f"{result.table.title}: final greedy paths", fontsize=10)
    fig.subplots_adjust(bottom=0.12)
    save_png(fig, path)


def _world_legend() -> list[Any]:
    """The legend of the world drawings: wall, door, key K, start, goal and the path."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    def letter(text: str, colour: str, label: str) -> Any:
        return Line2D([], [], ls="", marker=f"${text}$", color=colour, ms=8, label=label)

    return [
        Patch(color=(0.2, 0.2, 0.2), label="wall"),
        Patch(color=(0.6, 0.4, 0.2), label="door (opened by its key)"),
        letter("1", "darkorange", "key 1, 2, ..."),
        letter("S", "green", "start"),
        letter("G", "red", "goal"),
        Line2D([], [], color="royalblue", lw=1.5, label="greedy path (seed 0)"),
    ]


FIGURES = ("curves", "coefficients", "paths")
"""The plots of a table, in the order of the report: ``<table>_<figure>.png``."""


def figure_paths(name: str, folder: Path) -> list[Path]:
    """The paths of a table's plots in ``folder`` (written or not), in report order."""
    return [folder / f"{name}_{figure}.png" for figure in FIGURES]


def plot_table(result: TableResult, folder: Path) -> list[Path]:
    """Write every plot of a table into ``folder``; return their paths."""
    paths = figure_paths(result.table.name, folder)
    plot_curves(result, paths[0])
    plot_coefficients(result, paths[1])
    plot_world(result, paths[2])
    return [p for p in paths if p.exists()]
