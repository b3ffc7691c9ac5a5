"""One API over the learning engines: ``run(dynamics, graph, config, engine=...)``.

``reference`` is :func:`subgoal_rl.learner.run_trial`, the readable composition of the spec's
functions; ``fast`` is :func:`subgoal_rl.fast.run_trial`, the same loop compiled by numba (the
optional extra ``fast``); ``auto`` is ``fast`` when numba imports, else ``reference`` with a
one-line notice on stderr, once per process. Every engine returns identical results
(float64 bits) for identical inputs (``proofs_tests/test_fast.py``).
"""

from __future__ import annotations

import atexit
import functools
import importlib
import shutil
import sys
import tempfile
from collections.abc import Callable, Sequence
from typing import Any, Literal

from subgoal_rl.config import LearnConfig, TrialConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.learner import TrialResult, run_trial
from subgoal_rl.worlds.dynamics import Dynamics

EngineName = Literal["reference", "fast", "auto"]
ENGINES: tuple[str, ...] = ("reference", "fast", "auto")
FAST_EXTENSIONS: tuple[str, ...] = ("E-1",)
"""The extensions the compiled engine runs (the others: the reference engine only)."""

Runner = Callable[..., TrialResult]


@functools.cache
def _fast_runner() -> Runner | None:
    """:func:`subgoal_rl.fast.run_trial`, or None when numba does not import.

    numba caches the compiled kernel beside the package (``__pycache__``) or under ``$HOME``;
    when neither can be written (another user's installation, a read-only home) it refuses to
    compile at all. Then the cache goes to a new temporary folder instead, with a one-line
    notice (compiled once per process, so each run pays the compile time).
    """
    try:
        module = importlib.import_module("subgoal_rl.fast")
    except ImportError:
        return None
    except RuntimeError as exc:
        if "cannot cache" not in str(exc):
            raise
        module = _import_with_temporary_cache()
    runner: Runner = module.run_trial
    return runner


def _import_with_temporary_cache() -> Any:
    """Import :mod:`subgoal_rl.fast` with numba's cache in a new temporary folder (a notice).

    The folder is removed when the process exits.

    Returns:
        The module.
    """
    numba = importlib.import_module("numba")
    folder = tempfile.mkdtemp(prefix="subgoal-rl-numba-")
    atexit.register(shutil.rmtree, folder, True)
    numba.config.CACHE_DIR = folder
    print(
        "subgoal-rl: numba cannot write its cache beside the package or under $HOME; "
        "caching the compiled engine in a temporary folder for this run",
        file=sys.stderr,
    )
    sys.modules.pop("subgoal_rl.fast", None)
    return importlib.import_module("subgoal_rl.fast")


def fast_available() -> bool:
    """Whether the compiled engine can run here (numba imports)."""
    return _fast_runner() is not None


@functools.cache
def _notice_reference() -> None:
    """Print, once per process, that ``auto`` fell back to the reference engine."""
    print(
        "subgoal-rl: numba is not installed, using the reference engine "
        '(in the checkout, pip install -e ".[fast]" for the compiled one)',
        file=sys.stderr,
    )


def resolve(engine: str, extensions: Sequence[str] = ()) -> str:
    """The concrete engine for a name: ``auto`` is ``fast`` when numba imports, else ``reference``.

    Extension E-1 runs on both engines; its rejected candidates (``E-1-informed``,
    ``E-1-moved``, ``spec/extensions.md``) on the reference engine only, and with one of them
    ``auto`` is ``reference``.

    Args:
        engine: ``reference``, ``fast`` or ``auto``.
        extensions: the config's extensions.

    Returns:
        ``reference`` or ``fast``.

    Raises:
        ParameterError: an unknown engine name, ``fast`` without numba, or ``fast`` with an
            extension it does not run.
    """
    if engine not in ENGINES:
        raise ParameterError(f"engine must be one of {ENGINES}, got {engine!r}")
    reference_only = [e for e in extensions if e not in FAST_EXTENSIONS]
    if engine == "fast" and reference_only:
        raise ParameterError(
            f"the extension {', '.join(reference_only)} runs on the reference engine only: "
            "use --engine reference (or auto)"
        )
    if engine == "reference" or reference_only:
        return "reference"
    if fast_available():
        return "fast"
    if engine == "fast":
        raise ParameterError(
            'engine "fast" needs numba, which does not import here: '
            'in the checkout, pip install -e ".[fast]"; or use --engine reference'
        )
    _notice_reference()
    return "reference"


def run(
    dynamics: Dynamics,
    graph: SubgoalGraph,
    config: LearnConfig | TrialConfig,
    *,
    engine: str = "auto",
    progress: Callable[[int], None] | None = None,
) -> TrialResult:
    """Run one learning trial on the chosen engine (see :func:`subgoal_rl.learner.run_trial`).

    Args:
        dynamics: the world's tables.
        graph: the subgoal graph.
        config: the parameters.
        engine: ``reference``, ``fast`` or ``auto`` (see :func:`resolve`).
        progress: called with the 1-based episode number after each episode.

    Returns:
        The trial's results (identical whatever the engine).

    Raises:
        ParameterError: an unknown or unavailable engine, or invalid parameters.
        GraphError: a subgoal that is not a key on the map.
    """
    extensions = config.extensions if isinstance(config, LearnConfig | TrialConfig) else ()
    runner = _fast_runner() if resolve(engine, extensions) == "fast" else run_trial
    assert runner is not None
    return runner(dynamics, graph, config, progress=progress)
