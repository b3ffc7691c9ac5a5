"""The options that several subcommands share, defined once, and their checks.

The checks run after parsing and raise :class:`~subgoal_rl.errors.ParameterError`, so that a
bad value is one line on stderr and exit code 2 from :func:`subgoal_rl.cli.main` (an argparse
``type=`` check would exit from inside the parser instead).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any, TypeAlias

from subgoal_rl import validate
from subgoal_rl.api import EnvOptions
from subgoal_rl.config import CONTROLS, EXTENSIONS, LearnConfig
from subgoal_rl.engine import ENGINES
from subgoal_rl.errors import ParameterError
from subgoal_rl.trials import pools
from subgoal_rl.trials.figures import plots_available

SubParsers: TypeAlias = "argparse._SubParsersAction[argparse.ArgumentParser]"
"""The subparsers of ``subgoal-rl``, which every command's ``register`` adds its parser to."""

Group: TypeAlias = argparse._ActionsContainer
"""Where an option is added: a parser, or a group of options that exclude each other."""


MAX_SEEDS = validate.MAX_SEEDS
"""The most seeds a command runs (``--seeds``): their list is built before the first trial."""

MAX_WORKERS = pools.MAX_WORKERS
"""The most worker processes of ``--jobs`` and ``--dask-workers``."""


def parse_floats(name: str, text: str) -> tuple[float, ...]:
    """Parse a comma-separated list of floats such as ``0.005,0.01``.

    Only ASCII is read (Python's ``float`` would also take other scripts' digits, which the
    map files refuse), and a number that rounds to 0.0 or to an infinity in binary64 is
    refused rather than read as that.

    Args:
        name: the option, for the error message.
        text: the option's value.

    Returns:
        The numbers, in order.

    Raises:
        ParameterError: an item that is not an ASCII number, or one that underflows or
            overflows binary64.
    """
    values = []
    for part in text.split(","):
        if not part.isascii():
            raise ParameterError(
                f"{name} must be comma-separated numbers in ASCII digits, got {text!r}"
            )
        try:
            value = float(part)
        except ValueError:
            raise ParameterError(f"{name} must be comma-separated numbers, got {text!r}") from None
        digits = part.strip().lower().lstrip("+-")
        if value == 0.0 and any(ch in "123456789" for ch in digits.split("e")[0]):
            raise ParameterError(
                f"{name}: {part.strip()} underflows to 0.0 in binary64 (the smallest positive "
                "double is about 4.9e-324)"
            )
        if math.isinf(value) and digits not in ("inf", "infinity"):
            raise ParameterError(f"{name}: {part.strip()} overflows binary64 (to an infinity)")
        values.append(value)
    return tuple(values)


def check_at_least(
    args: argparse.Namespace, minimum: int, *names: str, at_most: int | None = None
) -> None:
    """Check that each named option, when given, is at least ``minimum`` (and at most ``at_most``).

    Args:
        args: the parsed arguments.
        minimum: the smallest valid value.
        names: the options' destinations (``max_episodes`` for ``--max-episodes``).
        at_most: the largest valid value, if bounded.

    Raises:
        ParameterError: ``--NAME must be >= MINIMUM, got VALUE`` for the first one below, or
            ``--NAME must be <= AT_MOST, got VALUE`` for the first one above.
    """
    for name in names:
        value = getattr(args, name)
        option = f"--{name.replace('_', '-')}"
        if value is not None and value < minimum:
            raise ParameterError(f"{option} must be >= {minimum}, got {value}")
        if value is not None and at_most is not None and value > at_most:
            raise ParameterError(f"{option} must be <= {at_most}, got {value}")


def check_counts(args: argparse.Namespace, *names: str) -> None:
    """Check episode counts (``--episodes``, ``--horizon``, ``--max-episodes``): 1..2**62 - 1.

    Raises:
        ParameterError: one below 1 or above :data:`subgoal_rl.validate.MAX_COUNT`.
    """
    check_at_least(args, 1, *names, at_most=validate.MAX_COUNT)


def check_seeds(count: int, first: int = 0) -> range:
    """The seeds ``first .. first + count - 1`` of ``--seeds`` (and ``--first-seed``), checked.

    Args:
        count: how many seeds.
        first: the first seed.

    Returns:
        The seeds, as a range (nothing is built yet).

    Raises:
        ParameterError: ``count`` outside 1..:data:`MAX_SEEDS`, or a seed outside 0..2**64 - 1.
    """
    if count < 1:
        raise ParameterError(f"--seeds must be >= 1, got {count}")
    if count > MAX_SEEDS:
        raise ParameterError(f"--seeds must be <= {MAX_SEEDS}, got {count}")
    if first < 0:
        raise ParameterError(f"--first-seed must be >= 0, got {first}")
    if first + count > validate.SEED_LIMIT:
        raise ParameterError(
            f"seeds {first}..{first + count - 1} go past 2**64 - 1, the largest seed"
        )
    return range(first, first + count)


def seed_range(text: str, first: int = 0) -> range:
    """The seeds of ``--seeds``: a count ``N`` (seeds ``first .. first + N - 1``) or an
    inclusive range ``A..B`` (then ``first`` must be 0, its default).

    Args:
        text: the option's value.
        first: ``--first-seed``.

    Returns:
        The seeds, checked as :func:`check_seeds` does.

    Raises:
        ParameterError: neither form, an empty range, or both a range and ``--first-seed``.
    """
    low, sep, high = text.partition("..")
    parts = (low, high) if sep else (low,)
    if not all(p.isascii() and p.isdigit() for p in parts):
        raise ParameterError(f"--seeds must be a count N or a range A..B, got {text!r}")
    if not sep:
        return check_seeds(int(low), first)
    if first:
        raise ParameterError("--first-seed cannot be combined with a range A..B of --seeds")
    a, b = int(low), int(high)
    if b < a:
        raise ParameterError(f"--seeds {text}: the range A..B needs A <= B")
    return check_seeds(b - a + 1, a)


def add_seed_range(parser: argparse.ArgumentParser, default: int | None, what: str) -> None:
    """Add ``--seeds N|A..B`` and ``--first-seed K`` (read them with :func:`seed_range`)."""
    shown = f"default {default}" if default is not None else "default: the split's"
    parser.add_argument(
        "--seeds",
        default=None if default is None else str(default),
        help=f"{what}: a count N (seeds K..K+N-1, K of --first-seed) or a range A..B ({shown})",
    )
    parser.add_argument(
        "--first-seed", type=int, default=0, help="the first seed of a count N (default 0)"
    )


def add_world(parser: Group) -> None:
    """Add ``--world``: a built-in world name or a map file (default ``gw2``)."""
    parser.add_argument(
        "--world", default="gw2", help="built-in world name or map file (default gw2)"
    )


def add_env(where: Group, parser: argparse.ArgumentParser) -> None:
    """Add ``--env ID`` (to ``where``, e.g. a group exclusive with ``--world``), and
    ``--detectors`` and ``--state-key`` (read them with :func:`env_options_of`)."""
    where.add_argument(
        "--env",
        help="a registered Gymnasium environment id instead of a world, e.g. FrozenLake-v1 or "
        "module:MyEnv-v0 (needs the gym extra; docs/ecosystem.md)",
    )
    parser.add_argument(
        "--detectors",
        help="with --env: the detectors, module:object or file.py:object naming a mapping of "
        "subgoal names to detectors (subgoal_rl.gym.detectors); a file is run once, so it may "
        "register its environment too",
    )
    parser.add_argument(
        "--state-key",
        help="with --env: the state key (obs, env) -> x, module:object or file.py:object "
        "(needed when the observation space is not Discrete)",
    )


def env_options_of(args: argparse.Namespace) -> EnvOptions:
    """The detectors and state key of ``--detectors`` and ``--state-key`` (loaded now, the
    detectors first: their module may register the environment).

    Raises:
        ParameterError: either given without ``--env``, or one that cannot be loaded.
    """
    if args.env is None:
        given = [o for o, v in (("--detectors", args.detectors), ("--state-key", args.state_key))
                 if v is not None]  # fmt: skip
        if given:
            raise ParameterError(f"{' and '.join(given)} need --env (a Gymnasium environment)")
        return EnvOptions()
    from subgoal_rl.gym.learn_env import load_detectors, load_state_key  # imports gymnasium

    detectors = None if args.detectors is None else load_detectors(args.detectors)
    state_key = None if args.state_key is None else load_state_key(args.state_key)
    return EnvOptions(detectors=detectors, state_key=state_key)


def add_engine(parser: argparse.ArgumentParser) -> None:
    """Add ``--engine`` (:data:`subgoal_rl.engine.ENGINES`, default ``auto``)."""
    parser.add_argument(
        "--engine",
        choices=ENGINES,
        default="auto",
        help="reference (readable), fast (numba) or auto (fast when numba imports); the "
        "results are identical; with --env: the adapter, the tabulated path or auto (the "
        "tabulated path unless the config needs the adapter) (default %(default)s)",
    )


def add_learning(parser: argparse.ArgumentParser) -> None:
    """Add ``--control``, ``--alpha`` and ``--gamma`` (defaults: :class:`LearnConfig`'s)."""
    defaults = LearnConfig()
    parser.add_argument(
        "--control",
        choices=CONTROLS,
        default=defaults.control,
        help="which coefficients the control updates: both, none (off, the ablation), "
        "c only or d only (default %(default)s)",
    )
    parser.add_argument(
        "--alpha", type=float, default=defaults.alpha, help="learning rate (default %(default)s)"
    )
    parser.add_argument(
        "--gamma", type=float, default=defaults.gamma, help="discount factor (default %(default)s)"
    )


def add_extension(parser: argparse.ArgumentParser) -> None:
    """Add ``--extension NAME`` (:data:`subgoal_rl.config.EXTENSIONS`) and ``--slip P`` (E-2).

    Both are off by default: the paper's method.
    """
    parser.add_argument(
        "--extension",
        action="append",
        default=[],
        choices=tuple(EXTENSIONS),
        help="a learner extension beyond the paper (spec/extensions.md): E-1 judges the "
        "subgoals against the goal table Q_F, for rewards of any sign and scale; "
        "E-1-informed and E-1-moved are its rejected candidates (default: none, the paper)",
    )

    parser.add_argument(
        "--slip",
        type=float,
        default=0.0,
        help="extension E-2: the probability that a move goes to a perpendicular direction "
        "instead (spec/extensions.md; default 0, the paper's deterministic moves)",
    )


def extensions_of(args: argparse.Namespace) -> dict[str, Any]:
    """The ``--extension`` and ``--slip`` values as the fields of a :class:`LearnConfig`."""
    return {"extensions": tuple(args.extension), "slip": args.slip}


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
            "plots skipped: matplotlib is not installed "
            "(in the checkout: pip install -e '.[plot]')",
            file=sys.stderr,
        )
        return False
    return True
