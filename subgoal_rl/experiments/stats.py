"""Summary statistics over seeds: mean, median and a percentile bootstrap interval of the mean."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from subgoal_rl.trials.bootstrap import mean_interval

BOOTSTRAP_SEED = 0


@dataclass(frozen=True)
class Stat:
    """Statistics of one quantity over seeds; None values (never reached) are left out.

    Attributes:
        n: the number of seeds.
        reached: how many had a value (e.g. reached the goal within the episode bound); the
            other ``n - reached`` (:attr:`left_out`) are not in the statistics, and the tables
            and JSON files show the count.
        mean, median: over the values that exist (None if none exist).
        low, high: the 95% percentile bootstrap interval of the mean (None if none exist).
    """

    n: int
    reached: int
    mean: float | None
    median: float | None
    low: float | None
    high: float | None

    @property
    def left_out(self) -> int:
        """How many seeds had no value and are left out of mean, median and interval."""
        return self.n - self.reached


def describe(values: Sequence[float | None]) -> Stat:
    """Mean, median and 95% bootstrap interval of the mean of the existing values.

    Args:
        values: one value per seed, None where the quantity does not exist.

    Returns:
        The statistics (a seeded bootstrap with 2000 resamples, so the interval is
        deterministic).
    """
    xs = np.array([v for v in values if v is not None], dtype=np.float64)
    if xs.size == 0:
        return Stat(len(values), 0, None, None, None, None)
    low, high = mean_interval(xs.tolist(), seed=BOOTSTRAP_SEED)
    return Stat(len(values), int(xs.size), float(xs.mean()), float(np.median(xs)), low, high)
