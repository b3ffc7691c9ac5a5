"""PNG plots of a table: learning curves, c and d histories, the world with the learnt paths.

matplotlib is the optional extra ``plot``; without it :func:`plots_available` is False and the
command says so instead of plotting.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

import numpy as np

from subgoal_rl.experiments.reproduce import RowResult, TableResult
from subgoal_rl.experiments.store import atomic_write_bytes
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.worlds import load_world
from subgoal_rl.worlds.dynamics import Dynamics


def plots_available() -> bool:
    """Whether matplotlib can be imported."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def pyplot() -> Any:
    """matplotlib.pyplot on the Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_png(fig: Any, path: Path) -> None:
    """Write a figure as PNG atomically and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    pyplot().close(fig)
    atomic_write_bytes(path, buf.getvalue())


def _episodes_shown(result: TableResult) -> int:
    longest = max((s.episodes for r in result.rows for s in r.summaries), default=1)
    return min(longest, 3 * result.table.horizon)


def plot_curves(result: TableResult, path: Path) -> None:
    """Median greedy path length per episode and the fraction of seeds on an optimal path."""
    plt = pyplot()
    shown = _episodes_shown(result)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for row in result.rows:
        lengths = np.full((len(row.summaries), shown), np.nan)
        for k, s in enumerate(row.summaries):
            values = [np.nan if v is None else v for v in s.greedy_lengths()[:shown]]
            lengths[k, : len(values)] = values
            if len(values) < shown:  # the run stopped on an optimal path: it stays there
                lengths[k, len(values) :] = values[-1]
        failed = np.isnan(lengths)
        median = np.median(np.where(failed, 200.0, lengths), axis=0)
        ax1.plot(np.arange(1, shown + 1), median, label=row.row.label, lw=1.2)
        optimal = (lengths == row.summaries[0].optimal_length).mean(axis=0)
        ax2.plot(np.arange(1, shown + 1), optimal, label=row.row.label, lw=1.2)
    ax1.set_ylabel("median greedy path length\n(failed rollout = 200)")
    ax1.set_yscale("log")
    ax2.set_ylabel("fraction of seeds on an optimal path")
    ax2.set_xlabel("episode")
    ax1.legend(fontsize=8)
    ax1.set_title(f"{result.table.title}: learning curves")
    save_png(fig, path)


def _history_rows(result: TableResult) -> list[RowResult]:
    return [r for r in result.rows if r.row.roles]


def plot_coefficients(result: TableResult, path: Path) -> None:
    """The median c_i and d_i histories over seeds, one panel per row with subgoals."""
    rows = _history_rows(result)
    if not rows:
        return
    plt = pyplot()
    shown = _episodes_shown(result)
    fig, axes = plt.subplots(len(rows), 1, figsize=(8, 2.3 * len(rows)), sharex=True, squeeze=False)
    episodes = np.arange(1, shown + 1)
    for ax, row in zip(axes[:, 0], rows, strict=True):
        names = SubgoalGraph.parse(row.row.subgoals).subgoals
        for kind, style in (("c", "--"), ("d", "-")):
            hist = np.array([_padded(s.history(kind), shown) for s in row.summaries])
            median = np.median(hist, axis=0)
            for i, name in enumerate(names):
                values = np.maximum(median[:, i], 1e-300)
                ax.plot(episodes, values, style, color=f"C{i}", label=f"{kind} {name}", lw=1.1)
        ax.set_yscale("log")
        ax.set_ylim(1e-12, 2.0)
        ax.set_title(row.row.label, fontsize=9)
        ax.legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("episode (median over seeds; 0 drawn at the bottom)")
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
    fig.suptitle(f"{result.table.world}: final greedy paths", fontsize=10)
    save_png(fig, path)


def plot_table(result: TableResult, folder: Path) -> list[Path]:
    """Write every plot of a table into ``folder``; return their paths."""
    name = result.table.name
    paths = [
        folder / f"{name}_curves.png",
        folder / f"{name}_coefficients.png",
        folder / f"{name}_paths.png",
    ]
    plot_curves(result, paths[0])
    plot_coefficients(result, paths[1])
    plot_world(result, paths[2])
    return [p for p in paths if p.exists()]
