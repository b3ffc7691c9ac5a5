"""``subgoal-rl vectors``: generate the language-neutral test vectors, or check them."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from subgoal_rl.commands.options import SubParsers
from subgoal_rl.conformance import generate
from subgoal_rl.errors import ParameterError
from subgoal_rl.trials import store


def vectors_dir() -> Path:
    """The default vector directory: the package's ``subgoal_rl/conformance/vectors``.

    The vectors ship inside the package (a checkout and an installed wheel alike), so the
    default does not depend on the current directory.
    """
    return generate.default_dir()


def register(sub: SubParsers) -> None:
    """Add the ``vectors`` subcommand (``generate`` and ``check``)."""
    p = sub.add_parser(
        "vectors", help="generate or check the test vectors (subgoal_rl/conformance/vectors)"
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    gen = actions.add_parser("generate", help="write the vectors from the reference")
    gen.add_argument(
        "--out", type=Path, default=None, help="directory (default: the package's vectors)"
    )
    gen.set_defaults(func=run_generate)
    chk = actions.add_parser("check", help="exit 1 if the vectors on disk are stale or missing")
    chk.add_argument(
        "--dir", type=Path, default=None, help="directory (default: the package's vectors)"
    )
    chk.set_defaults(func=run_check)


def run_generate(args: argparse.Namespace) -> int:
    """Write every vector file and print what was written.

    Raises:
        ParameterError: ``--out`` is not a folder that can be written, or a write fails
            (a full disk): one line.
    """
    out = args.out or vectors_dir()
    if args.out is not None:
        store.ensure_writable(out)
    files = generate.build()
    changed = set(generate.stale(out, files))
    try:
        written = generate.write(out, files)
    except OSError as exc:
        raise ParameterError(
            f"--out {store.shown_path(out)}: cannot write the vectors ({exc.strerror})"
        ) from None
    for path in written:
        state = "updated" if path.name in changed else "unchanged"
        print(f"{store.shown_path(path)} ({state})")
    return 0


def run_check(args: argparse.Namespace) -> int:
    """Regenerate in memory and compare with the files on disk (missing files are not stale)."""
    directory = args.dir or vectors_dir()
    files = generate.build()
    missing = generate.missing(directory, files)
    if missing:
        where = "no such directory" if not directory.is_dir() else f"{len(missing)} file(s) absent"
        print(
            f"{directory}: no vectors to check ({where}: {', '.join(missing)}); "
            "give the directory with --dir, or write them with `subgoal-rl vectors generate`",
            file=sys.stderr,
        )
        return 1
    stale = generate.stale(directory, files)
    for name in stale:
        print(f"stale: {directory / name}", file=sys.stderr)
    if stale:
        print("run `subgoal-rl vectors generate` and commit the result", file=sys.stderr)
        return 1
    print(f"{directory}: up to date")
    return 0
