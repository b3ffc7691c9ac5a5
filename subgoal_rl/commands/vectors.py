"""``subgoal-rl vectors``: generate the language-neutral test vectors, or check them."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from subgoal_rl.commands.options import SubParsers
from subgoal_rl.conformance import generate


def vectors_dir() -> Path:
    """The default vector directory: the source tree's ``spec/vectors``, else ./spec/vectors."""
    default = generate.default_dir()
    return default if default.parent.is_dir() else Path("spec") / "vectors"


def register(sub: SubParsers) -> None:
    """Add the ``vectors`` subcommand (``generate`` and ``check``)."""
    p = sub.add_parser("vectors", help="generate or check the test vectors (spec/vectors)")
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    gen = actions.add_parser("generate", help="write the vectors from the reference")
    gen.add_argument("--out", type=Path, default=None, help="directory (default spec/vectors)")
    gen.set_defaults(func=run_generate)
    chk = actions.add_parser("check", help="exit 1 if the vectors on disk are stale")
    chk.add_argument("--dir", type=Path, default=None, help="directory (default spec/vectors)")
    chk.set_defaults(func=run_check)


def run_generate(args: argparse.Namespace) -> int:
    """Write every vector file and print what was written."""
    out = args.out or vectors_dir()
    files = generate.build()
    changed = set(generate.stale(out, files))
    for path in generate.write(out, files):
        state = "updated" if path.name in changed else "unchanged"
        print(f"{path} ({state})")
    return 0


def run_check(args: argparse.Namespace) -> int:
    """Regenerate in memory and compare with the files on disk."""
    directory = args.dir or vectors_dir()
    stale = generate.stale(directory, generate.build())
    for name in stale:
        print(f"stale: {directory / name}", file=sys.stderr)
    if stale:
        print("run `subgoal-rl vectors generate` and commit the result", file=sys.stderr)
        return 1
    print(f"{directory}: up to date")
    return 0
