"""The ``subgoal-rl`` command line.

Each subcommand lives in its own module, listed in ``COMMANDS``; the module defines
``register(subparsers)``, which adds its parser and sets ``func`` to a function of the parsed
arguments returning the exit code; the options that several commands share, and their checks,
are in :mod:`subgoal_rl.commands.options`. Documented input errors (:class:`SubgoalRLError`)
become one line on stderr and exit code 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence

from subgoal_rl._version import __version__
from subgoal_rl.errors import SubgoalRLError
from subgoal_rl.trials import progress

COMMANDS: tuple[str, ...] = (
    "subgoal_rl.commands.learn",
    "subgoal_rl.commands.reproduce",
    "subgoal_rl.commands.sweep",
    "subgoal_rl.commands.vectors",
    "subgoal_rl.commands.conformance",
    "subgoal_rl.commands.audit",
    "subgoal_rl.commands.bench",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand registered."""
    parser = _Parser(
        prog="subgoal-rl",
        description="Controlled use of subgoals in reinforcement learning (Murata 2008): "
        "the reference implementation, its experiments and its porting kit.",
    )
    parser.add_argument("--version", action="version", version=f"subgoal-rl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for module in COMMANDS:
        importlib.import_module(module).register(sub)
    return parser


def _terminate(signum: int, frame: object) -> None:
    """SIGTERM handler: stop as Ctrl-C does (cached work kept, workers stopped, exit 130)."""
    raise KeyboardInterrupt


_OUTPUT_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EBADF})
"""The errors of an output that cannot be written, reported in one line (others propagate)."""


def _quiet_broken_pipe() -> int:
    """Exit quietly when the reader of stdout went away (``subgoal-rl learn ... | head -1``).

    Points stdout at the null device so that the interpreter's final flush cannot fail again.

    Returns:
        The exit code 141 (128 + SIGPIPE), as a shell reports a program ended by SIGPIPE.
    """
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return 141


def _output_failed(exc: OSError) -> int:
    """One line for an output that cannot be written (a full disk, stdout on ``/dev/full``).

    Returns:
        The exit code 1; stdout is pointed at the null device so that the interpreter's final
        flush cannot fail again.
    """
    where = f" {exc.filename}" if exc.filename else " to standard output"
    print(f"subgoal-rl: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
    _quiet_broken_pipe()
    return 1


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit code (0 success, 1 failure, 2 input error).

    SIGTERM is handled as Ctrl-C (one line, exit code 130); a closed stdout pipe ends the
    command quietly (exit code 141).
    """
    if sys.stdout is None:  # started with stdout closed (``>&-``)
        print("subgoal-rl: error: standard output is closed", file=sys.stderr)
        return 2
    try:  # the commands' imports (numpy, networkx ...) take a moment: Ctrl-C may come then
        parser = build_parser()
    except KeyboardInterrupt:
        print("subgoal-rl: interrupted", file=sys.stderr)
        return 130
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return 2
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        code: int = args.func(args)
        sys.stdout.flush()
    except SubgoalRLError as exc:
        print(f"subgoal-rl: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        progress.end_line()
        print("subgoal-rl: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except OSError as exc:
        if exc.errno not in _OUTPUT_ERRNOS:
            raise
        return _output_failed(exc)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return code


if __name__ == "__main__":
    sys.exit(main())
