"""The options that several subcommands share, defined once, and their checks.

The checks run after parsing and raise :class:`~subgoal_rl.errors.ParameterError`, so that a
bad value is one line on stderr and exit code 2 from :func:`subgoal_rl.cli.main` (an argparse
``type=`` check would exit from inside the parser instead).
"""

from __future__ import annotations

import argparse
import sys
from typing import TypeAlias

from subgoal_rl.config import CONTROLS, LearnConfig
from subgoal_rl.engine import ENGINES
from subgoal_rl.errors import ParameterError
from subgoal_rl.experiments.plots import plots_available

SubParsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"
"""The subparsers of ``subgoal-rl``, which every command's ``register`` adds its parser to."""

Group: TypeAlias = argparse._ActionsContainer
"""Where an option is added: a parser, or a group of options that exclude each other."""


def parse_floats(name: str, text: str) -> tuple[float, ...]:
    """Parse a comma-separated list of floats such as ``0.005,0.01``.

    Args:
        name: the option, for the error message.
        text: the option's value.

    Returns:
        The numbers, in order.

    Raises:
        ParameterError: an item that is not a number.
    """
    try:
        return tuple(float(part) for part in text.split(","))
    except ValueError:
        raise ParameterError(f"{name} must be comma-separated numbers, got {text!r}") from None


def check_at_least(args: argparse.Namespace, minimum: int, *names: str) -> None:
    """Check that each named option, when given, is at least ``minimum``.

    Args:
        args: the parsed arguments.
        minimum: the smallest valid value.
        names: the options' destinations (``max_episodes`` for ``--max-episodes``).

    Raises:
        ParameterError: ``--NAME must be >= MINIMUM, got VALUE`` for the first one below.
    """
    for name in names:
        value = getattr(args, name)
        if value is not None and value < minimum:
            raise ParameterError(f"--{name.replace('_', '-')} must be >= {minimum}, got {value}")


def add_world(parser: argparse.ArgumentParser) -> None:
    """Add ``--world``: a built-in world name or a map file (default ``gw2``)."""
    parser.add_argument(
        "--world", default="gw2", help="built-in world name or map file (default gw2)"
    )


def add_engine(parser: argparse.ArgumentParser) -> None:
    """Add ``--engine`` (:data:`subgoal_rl.engine.ENGINES`, default ``auto``)."""
    parser.add_argument("--engine", choices=ENGINES, default="auto")


def add_learning(parser: argparse.ArgumentParser) -> None:
    """Add ``--control``, ``--alpha`` and ``--gamma`` (defaults: :class:`LearnConfig`'s)."""
    defaults = LearnConfig()
    parser.add_argument("--control", choices=CONTROLS, default=defaults.control)
    parser.add_argument("--alpha", type=float, default=defaults.alpha)
    parser.add_argument("--gamma", type=float, default=defaults.gamma)


def add_jobs(where: Group) -> None:
    """Add ``--jobs``: local worker processes (default: all cores)."""
    where.add_argument("--jobs", type=int, help="local worker processes (default: all cores)")


def add_dask(where: Group) -> None:
    """Add ``--scheduler`` and ``--dask-workers``: run the trials as Dask tasks (extra ``dask``).

    ``--dask-workers`` says "Dask" in its name so that it is not read as ``--jobs``, the local
    worker processes.
    """
    where.add_argument("--scheduler", help="run the trials on a Dask scheduler (tcp://HOST:PORT)")
    where.add_argument(
        "--dask-workers", type=int, help="run the trials on a local Dask cluster of N workers"
    )


def add_results(parser: argparse.ArgumentParser) -> None:
    """Add ``--fresh`` (ignore the cached trials) and ``--no-plots``."""
    parser.add_argument("--fresh", action="store_true", help="ignore and overwrite cached trials")
    parser.add_argument("--no-plots", action="store_true", help="do not write PNG plots")


def plots_wanted(args: argparse.Namespace) -> bool:
    """Whether to write plots: not ``--no-plots`` and matplotlib installed (else say why)."""
    if args.no_plots:
        print("plots skipped (--no-plots)", file=sys.stderr)
        return False
    if not plots_available():
        print(
            "plots skipped: matplotlib is not installed (pip install 'subgoal_rl[plot]')",
            file=sys.stderr,
        )
        return False
    return True
