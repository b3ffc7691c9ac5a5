"""The percentile bootstrap over seeds, shared by both studies.

One resampling (:func:`resample`: the seeds drawn with replacement by
``numpy.random.default_rng(seed).integers``) and one interval (:func:`percentile_interval`)
serve the reproduction's interval of a mean (:func:`mean_interval`, in
:func:`subgoal_rl.experiments.stats.describe`) and the audit's intervals of a median and of
the fractions of agreeing seeds (:mod:`subgoal_rl.audit.rule`, at :func:`tails` of its level).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TypeVar

import numpy as np
import numpy.typing as npt

from subgoal_rl.errors import ParameterError

ScalarT = TypeVar("ScalarT", bound=np.generic)

BOOTSTRAP_RESAMPLES = 2000
"""The default number of bootstrap resamples of the seeds."""

PERCENTILES_95 = (2.5, 97.5)
"""The percentiles of a 95% interval, as the reproduction's statistics take them."""


def tails(level: float) -> tuple[float, float]:
    """The percentiles (100 (1 - level)/2, 100 - 100 (1 - level)/2) of a level interval.

    In binary64, not exactly (2.5, 97.5) for level 0.95 (2.500000000000002): the audit's
    intervals were recorded with these.
    """
    tail = (1.0 - level) / 2.0 * 100.0
    return tail, 100.0 - tail


def resample(
    values: npt.NDArray[ScalarT], *, seed: int = 0, resamples: int = BOOTSTRAP_RESAMPLES
) -> npt.NDArray[ScalarT]:
    """``resamples`` resamples with replacement of ``values``, one a row.

    Row k is ``values[idx_k]`` with ``idx = default_rng(seed).integers(0, n, (resamples, n))``
    (the same draws as ``default_rng(seed).choice(values, (resamples, n))``).

    Args:
        values: a 1-D array of n >= 1 values (any dtype: floats, or the codes of findings).
        seed: the seed of the numpy Generator.
        resamples: the number of resamples, >= 1.

    Returns:
        An array of shape (resamples, n) of the values' dtype.

    Raises:
        ParameterError: not a 1-D array of at least one value, or resamples < 1.
    """
    if values.ndim != 1 or values.size == 0:
        raise ParameterError(f"a bootstrap needs a 1-D array of values, got shape {values.shape}")
    if resamples < 1:
        raise ParameterError(f"resamples must be >= 1, got {resamples}")
    rng = np.random.default_rng(seed)
    return values[rng.integers(0, values.size, size=(resamples, values.size))]


def percentile_interval(
    statistics: npt.ArrayLike, percentiles: tuple[float, float] = PERCENTILES_95
) -> tuple[float, float]:
    """The percentile interval of bootstrap ``statistics``.

    Args:
        statistics: the statistic of each resample.
        percentiles: the (low, high) percentiles, in [0, 100].

    Returns:
        (low, high): ``numpy.percentile`` of the statistics at the two percentiles.
    """
    low, high = np.percentile(np.asarray(statistics, dtype=np.float64), list(percentiles))
    return float(low), float(high)


def mean_interval(values: Sequence[float], *, seed: int = 0) -> tuple[float, float]:
    """The 95% percentile bootstrap interval of the mean of ``values`` (2000 resamples).

    Raises:
        ParameterError: no values.
    """
    xs = np.asarray(values, dtype=np.float64)
    return percentile_interval(resample(xs, seed=seed).mean(axis=1))
