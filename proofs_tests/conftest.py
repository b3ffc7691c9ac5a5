"""Shared test configuration: hypothesis profiles and paths to test data.

Profiles: ``dev`` (default; random, 100 examples) and ``ci`` (derandomized, 300 examples),
chosen by the environment variable ``HYPOTHESIS_PROFILE``. Neither has a deadline: the
machines are noisy, and speed is measured by ``benchmarks/``, not by tests. Expensive
properties run a fraction of the profile's examples through :func:`budget`, never a fixed
``max_examples``, so that ``ci`` runs more of them than ``dev``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("dev", max_examples=100, deadline=None)
settings.register_profile(
    "ci",
    max_examples=300,
    deadline=None,
    derandomize=True,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "dev"))

MIN_EXAMPLES = 5
"""The fewest examples a :func:`budget` runs, whatever the profile."""


def budget(fraction: float) -> settings:
    """Settings that run ``fraction`` of the active profile's examples (at least MIN_EXAMPLES).

    For properties whose examples are expensive (a learning trial, a tabulated world, a
    subprocess). A pinned ``max_examples`` runs as many examples under ``ci`` as under ``dev``;
    a fraction runs three times as many under ``ci`` (300 examples) as under ``dev`` (100), as
    every unpinned property does. Cheap properties take the profile's budget: no decorator.

    Args:
        fraction: in (0, 1]; 0.1 runs 30 examples under ``ci`` and 10 under ``dev``.

    Returns:
        A ``hypothesis.settings`` to use as a decorator; the other settings are the profile's.
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must lie in (0, 1], got {fraction!r}")
    active = settings().max_examples  # a fresh settings object inherits the loaded profile's
    return settings(max_examples=max(MIN_EXAMPLES, round(active * fraction)))


DATA = Path(__file__).parent / "data"
GOLDEN = DATA / "golden"
REPO = Path(__file__).parent.parent


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    """A two-worker Dask cluster in this process, on the loopback interface only (the tests of
    Dask in ``test_sweep.py`` and ``test_audit_dask.py``; skipped without distributed)."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    ) as local:
        yield local
