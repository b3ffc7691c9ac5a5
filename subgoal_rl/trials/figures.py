"""Figures for both studies: matplotlib on the Agg backend, imported on first use, and PNG files
written atomically.

matplotlib is the optional extra ``plot``; without it :func:`plots_available` is False and a
command says so instead of plotting.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from subgoal_rl.trials.store import atomic_write_bytes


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
