"""TensorBoard scalars of a run folder (``learn --out``), written when tensorboard is installed.

The scalars are the columns of ``episodes.csv`` (:meth:`subgoal_rl.api.Trial.episode_columns`),
one point per episode (step = the 1-based episode): ``greedy_length`` (no point where the
greedy rollout failed), ``arrived`` and ``optimal`` (0 or 1), ``c/NAME`` and ``d/NAME`` of each
subgoal (TensorBoard groups tags by the part before ``/``). They go to ``tensorboard/`` in the
run folder, in one event file written by tensorboard's own writer (no TensorFlow needed):
``tensorboard --logdir DIR`` shows them. TensorBoard keeps a scalar as a 32-bit float:
``episodes.csv`` has the exact values.
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Iterator
from pathlib import Path

from subgoal_rl.api import Trial

FOLDER = "tensorboard"
"""The sub-folder of the run folder that holds the event file."""


def installed() -> bool:
    """True when the ``tensorboard`` package can be imported."""
    return importlib.util.find_spec("tensorboard") is not None


def scalars(trial: Trial) -> Iterator[tuple[str, int, float]]:
    """The trial's scalars as (tag, episode, value), tag by tag, episodes ascending.

    Args:
        trial: the trial.

    Returns:
        An iterator of (tag, 1-based episode, value) for each column of
        :meth:`~subgoal_rl.api.Trial.episode_columns` but ``episode``; ``c:NAME`` becomes the
        tag ``c/NAME``; booleans are 0.0 or 1.0; a failed rollout's length gives no point.
    """
    columns = trial.episode_columns()
    episodes = columns.pop("episode")
    for column, values in columns.items():
        tag = column.replace(":", "/", 1)
        for episode, value in zip(episodes, values, strict=True):
            if value is not None:
                yield tag, episode, float(value)


def write_scalars(trial: Trial, folder: Path) -> Path | None:
    """Write the trial's scalars to ``folder/tensorboard/``, if tensorboard is installed.

    Args:
        trial: the trial.
        folder: the run folder.

    Returns:
        The folder of the event file, or None when tensorboard is not installed (nothing
        written).

    Raises:
        OSError: the event file cannot be written.
    """
    if not installed():
        return None
    from tensorboard.compat.proto.event_pb2 import Event
    from tensorboard.compat.proto.summary_pb2 import Summary
    from tensorboard.summary.writer.event_file_writer import EventFileWriter

    logdir = folder / FOLDER
    logdir.mkdir(parents=True, exist_ok=True)
    writer = EventFileWriter(str(logdir))
    try:
        now = time.time()
        for tag, episode, value in scalars(trial):
            summary = Summary(value=[Summary.Value(tag=tag, simple_value=value)])
            writer.add_event(Event(wall_time=now, step=episode, summary=summary))
    finally:
        writer.close()
    return logdir
