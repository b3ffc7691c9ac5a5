"""One API over the learning engines: ``run(dynamics, graph, config, engine=...)``.

``reference`` is :func:`subgoal_rl.learner.run_trial`, the readable composition of the spec's
functions; ``fast`` is :func:`subgoal_rl.fast.run_trial`, the same loop compiled by numba (the
optional extra ``fast``); ``auto`` is ``fast`` when numba imports, else ``reference`` with a
one-line notice on stderr, once per process. Every engine returns identical results
(float64 bits) for identical inputs (``proofs_tests/engines/test_fast.py``).

``run`` takes the world and the subgoals as :func:`subgoal_rl.learn` does: names, paths and
graph text (:func:`as_dynamics`, :func:`as_graph`), or the objects. numba's cache of the
compiled engine is chosen here (:func:`choose_numba_cache`), outside the installed package.
"""

from __future__ import annotations

import atexit
import functools
import importlib
import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

from subgoal_rl.config import LearnConfig, TrialConfig, checked_extensions
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import PRESETS, SubgoalGraph
from subgoal_rl.learner import TrialResult, run_trial
from subgoal_rl.worlds.dynamics import Dynamics, load_world

EngineName = Literal["reference", "fast", "auto"]
ENGINES: tuple[str, ...] = ("reference", "fast", "auto")
FAST_EXTENSIONS: tuple[str, ...] = ("E-1",)
"""The extensions the compiled engine runs (the others: the reference engine only)."""

Runner = Callable[..., TrialResult]

World = str | Path | Dynamics
"""A world: a built-in name, a map file, or its tabulated dynamics."""

Subgoals = str | SubgoalGraph
"""Subgoals: graph text, a preset name of the paper, or a parsed graph."""


def as_graph(subgoals: Subgoals) -> SubgoalGraph:
    """A graph from text, a preset name of the paper, or a graph (returned as it is).

    Args:
        subgoals: graph text (``"key1 -> F"``), a preset (``"correct-wrong"``) or a graph.

    Returns:
        The graph.

    Raises:
        GraphError: invalid graph text.
        ParameterError: neither text nor a graph (a list of names, say).
    """
    if isinstance(subgoals, SubgoalGraph):
        return subgoals
    if not isinstance(subgoals, str):
        raise ParameterError(
            'subgoals must be graph text such as "key1 -> key2 -> F", a preset of the paper '
            f"({', '.join(PRESETS)}) or a SubgoalGraph, got {type(subgoals).__name__}"
        )
    return SubgoalGraph.parse(PRESETS.get(subgoals, subgoals))


def as_dynamics(world: World) -> Dynamics:
    """The dynamics of a built-in name, a map path, or dynamics (returned as they are).

    Args:
        world: a built-in name (``"gw2"``), a map file, or a Dynamics.

    Returns:
        The dynamics.

    Raises:
        MapError: an unknown world or an invalid map file.
        ParameterError: neither a name, a path nor a Dynamics.
    """
    if isinstance(world, Dynamics):
        return world
    if not isinstance(world, str | Path):
        raise ParameterError(
            'world must be a built-in name such as "gw2", a map file or a Dynamics, '
            f"got {type(world).__name__}"
        )
    return load_world(str(world))


NUMBA_CACHE_FOLDER = ("subgoal_rl", "numba")
"""numba's cache of the compiled engine, under the per-user cache folder (XDG)."""


def numba_cache_folder(environ: Mapping[str, str]) -> Path:
    """The per-user folder for numba's cache: ``$XDG_CACHE_HOME/subgoal_rl/numba``.

    As the XDG base directory specification says, ``XDG_CACHE_HOME`` counts only when it is
    an absolute path; otherwise the folder is under ``$HOME/.cache``.

    Args:
        environ: the environment (``os.environ``).

    Returns:
        The folder (not created).
    """
    xdg = environ.get("XDG_CACHE_HOME", "")
    if os.path.isabs(xdg):
        base = Path(xdg)
    else:
        home = environ.get("HOME", "")
        base = (Path(home) if home else Path.home()) / ".cache"
    return base.joinpath(*NUMBA_CACHE_FOLDER)


def _writable(folder: Path) -> bool:
    """Whether ``folder`` exists or can be made, and a file can be created in it.

    The same test as numba's cache locators (``ensure_cache_path``).
    """
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tempfile.TemporaryFile(dir=folder).close()
    except OSError:
        return False
    return True


def choose_numba_cache(numba_config: Any) -> str:
    """Set where numba caches the compiled engine, before :mod:`subgoal_rl.fast` compiles.

    numba picks a cache folder when a function is decorated: ``numba.config.CACHE_DIR`` (from
    ``NUMBA_CACHE_DIR``) when it is set and writable, else the ``__pycache__`` beside the
    source file, which for an installed package is inside ``site-packages``, where pip's
    uninstall leaves the files and the leftover folder shadows a later editable install. So
    the cache goes to the user's ``NUMBA_CACHE_DIR`` when it is writable, else (with a notice
    when it was set) to :func:`numba_cache_folder`, else (neither writable: another user's
    installation, a read-only home) to a new temporary folder, removed at exit, with a
    one-line notice (the engine is then compiled once per process). numba's config reloader
    leaves a value set in ``numba.config`` alone as long as no ``NUMBA_*`` variable changes.

    Args:
        numba_config: the module ``numba.config``.

    Returns:
        The folder chosen.
    """
    user: str = numba_config.CACHE_DIR
    if user and _writable(Path(user)):
        return user
    folder = numba_cache_folder(os.environ)
    if user:
        print(
            f"subgoal-rl: numba cannot write its cache in NUMBA_CACHE_DIR ({user}); "
            "using the user's cache folder instead",
            file=sys.stderr,
        )
    if not _writable(folder):
        folder = Path(tempfile.mkdtemp(prefix="subgoal-rl-numba-"))
        atexit.register(shutil.rmtree, folder, True)
        print(
            "subgoal-rl: numba cannot write its cache in the user's cache folder; "
            "caching the compiled engine in a temporary folder for this run",
            file=sys.stderr,
        )
    numba_config.CACHE_DIR = str(folder)
    return str(folder)


@functools.cache
def _fast_runner() -> Runner | None:
    """:func:`subgoal_rl.fast.run_trial`, or None when numba does not import.

    The cache folder is chosen on import (:func:`choose_numba_cache`).
    """
    try:
        module = importlib.import_module("subgoal_rl.fast")
    except ImportError:
        return None
    runner: Runner = module.run_trial
    return runner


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
    reference_only = [e for e in checked_extensions(extensions) if e not in FAST_EXTENSIONS]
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
    dynamics: World,
    graph: Subgoals,
    config: LearnConfig | TrialConfig,
    *,
    engine: str = "auto",
    progress: Callable[[int], None] | None = None,
) -> TrialResult:
    """Run one learning trial on the chosen engine (see :func:`subgoal_rl.learner.run_trial`).

    Args:
        dynamics: the world: its tables, a built-in name or a map file (:func:`as_dynamics`).
        graph: the subgoal graph, graph text or a preset of the paper (:func:`as_graph`).
        config: the parameters.
        engine: ``reference``, ``fast`` or ``auto`` (see :func:`resolve`).
        progress: called with the 1-based episode number after each episode.

    Returns:
        The trial's results (identical whatever the engine).

    Raises:
        ParameterError: an unknown or unavailable engine, invalid parameters, or a world or
            graph of another type.
        GraphError: invalid graph text, or a subgoal that is not a key on the map.
        MapError: an unknown world or an invalid map file.
    """
    world, subgoals = as_dynamics(dynamics), as_graph(graph)
    extensions = config.extensions if isinstance(config, LearnConfig | TrialConfig) else ()
    runner = _fast_runner() if resolve(engine, extensions) == "fast" else run_trial
    assert runner is not None
    return runner(world, subgoals, config, progress=progress)
