"""The one bootstrap of both studies (``subgoal_rl.trials.bootstrap``).

Its resampling is numpy's ``Generator.choice`` with replacement, so the reproduction's
intervals, drawn that way before, are unchanged; its intervals are numpy's percentiles.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from subgoal_rl.errors import ParameterError
from subgoal_rl.experiments.stats import describe
from subgoal_rl.trials import bootstrap

values = hnp.arrays(
    np.float64,
    st.integers(1, 40),
    elements=st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False),
)


@given(values, st.integers(0, 2**32), st.integers(1, 300))
def test_resample_is_generator_choice_with_replacement(
    xs: np.ndarray, seed: int, resamples: int
) -> None:
    drawn = bootstrap.resample(xs, seed=seed, resamples=resamples)
    chosen = np.random.default_rng(seed).choice(xs, size=(resamples, xs.size), replace=True)
    assert drawn.shape == (resamples, xs.size)
    assert drawn.tobytes() == chosen.tobytes()


@given(values)
def test_describe_interval_is_the_mean_bootstrap(xs: np.ndarray) -> None:
    means = np.random.default_rng(0).choice(xs, size=(2000, xs.size)).mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    stat = describe([*xs.tolist(), None])
    assert (stat.low, stat.high) == (float(low), float(high))
    assert stat.low is not None and stat.high is not None and stat.low <= stat.high
    assert stat.n == xs.size + 1 and stat.reached == xs.size


def test_tails_of_095_are_not_exactly_2_5() -> None:
    low, high = bootstrap.tails(0.95)
    assert low == 2.500000000000002 and high == 97.5
    assert bootstrap.PERCENTILES_95 == (2.5, 97.5)


@pytest.mark.parametrize(
    ("xs", "resamples"), [(np.array([]), 10), (np.zeros((2, 2)), 10), (np.ones(3), 0)]
)
def test_resample_refuses_empty_shaped_or_no_resamples(xs: np.ndarray, resamples: int) -> None:
    with pytest.raises(ParameterError):
        bootstrap.resample(xs, resamples=resamples)
