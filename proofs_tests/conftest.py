"""Shared test configuration: hypothesis profiles and paths to test data.

Profiles: ``dev`` (default; random, 100 examples) and ``ci`` (derandomized, 300 examples),
chosen by the environment variable ``HYPOTHESIS_PROFILE``. Neither has a deadline: the
machines are noisy, and speed is measured by ``benchmarks/``, not by tests.
"""

from __future__ import annotations

import os
from pathlib import Path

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

DATA = Path(__file__).parent / "data"
GOLDEN = DATA / "golden"
REPO = Path(__file__).parent.parent
