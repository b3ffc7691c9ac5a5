"""PNG plots of an audit: the d_i history of each subgoal per seed, and the episode counts.

matplotlib (the optional extra ``plot``) is imported lazily with the Agg backend; files are
written atomically.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from subgoal_rl.audit.report import AuditReport, SubgoalAudit
from subgoal_rl.audit.rule import censored
from subgoal_rl.equations import SMALLEST_NORMAL
from subgoal_rl.trials.figures import pyplot, save_png


def _slug(text: str) -> str:
    """A file-name-safe form of a name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "subgoal"


def plot_d_history(report: AuditReport, sub: SubgoalAudit, path: Path) -> None:
    """The d_i history of one subgoal, one line per seed, with the rule's thresholds.

    Args:
        report: the audit.
        sub: one of its subgoals.
        path: the PNG file to write.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    history = np.maximum(sub.history(), SMALLEST_NORMAL)
    episodes = np.arange(1, history.shape[1] + 1)
    for seed, row in zip(report.seeds, history, strict=True):
        ax.plot(episodes, row, linewidth=0.9, label=f"seed {seed}")
    t = report.thresholds
    ax.axhline(t.decayed, color="k", linestyle="--", linewidth=0.8, label=f"decayed {t.decayed:g}")
    ax.axhline(t.soft, color="grey", linestyle=":", linewidth=0.8, label=f"soft {t.soft:g}")
    ax.set_yscale("log")
    ax.set_xlabel("episode")
    ax.set_ylabel(f"d of {sub.name}")
    a = sub.agreement
    ax.set_title(
        f"{report.world}: {report.subgoals} | {sub.name}: {sub.finding} ({a.agree}/{a.seeds} seeds)"
    )
    ax.legend(fontsize=7, ncol=2, loc="lower left")
    save_png(fig, path)


def plot_episodes(report: AuditReport, path: Path) -> None:
    """Episodes to the optimal path per seed: full graph, each leave-one-out graph, none.

    A path not found within the horizon is drawn at horizon + 1.
    """
    plt = pyplot()
    h = report.horizon
    columns = [("all subgoals", report.optimal_with)]
    columns += [(f"without {s.name}", s.optimal_without) for s in report.subgoal_audits]
    columns.append(("no subgoal", report.optimal_none))
    fig, ax = plt.subplots(figsize=(1.6 * len(columns) + 2, 4.5))
    for k, (_, values) in enumerate(columns):
        ys = [censored(v, h) for v in values]
        ax.scatter([k] * len(ys), ys, s=14, alpha=0.7)
        ax.plot([k - 0.25, k + 0.25], [float(np.median(ys))] * 2, color="k", linewidth=1.5)
    ax.set_xticks(range(len(columns)), [name for name, _ in columns])
    ax.set_ylabel("episodes to the optimal path")
    ax.set_title(f"{report.world}: {report.subgoals} ({len(report.seeds)} seeds; bar: median)")
    save_png(fig, path)


def write_plots(report: AuditReport, folder: Path, prefix: str = "") -> list[Path]:
    """Write every plot of an audit into ``folder``; return the files written.

    Files: ``{prefix}d_{name}.png`` per subgoal and ``{prefix}episodes.png``.
    """
    paths = []
    for sub in report.subgoal_audits:
        path = folder / f"{prefix}d_{_slug(sub.name)}.png"
        plot_d_history(report, sub, path)
        paths.append(path)
    path = folder / f"{prefix}episodes.png"
    plot_episodes(report, path)
    paths.append(path)
    return paths
