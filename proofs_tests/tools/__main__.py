"""Rewrite the docs' generated blocks, or check them: ``python -m proofs_tests.tools [--write]``.

Without ``--write``, exit 1 and name each page whose blocks are stale (the tests of the suite
check the same). The register of ``docs/proofs.md`` has its own generator,
``python -m proofs_tests.smt.report --write``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from . import COMMAND, equation_map, error_tables, mutation_scores, vector_docs


def generated() -> list[tuple[Path, Callable[[str], str]]]:
    """Every generated page with the function that renders its blocks, page text in and out.

    Returns:
        (page, render) pairs; a page with blocks of two generators is listed twice.
    """
    return [
        (equation_map.DOC, equation_map.render),
        (error_tables.DOC, error_tables.render),
        (vector_docs.PORTING, vector_docs.porting_text),
        (vector_docs.ERRORS, vector_docs.errors_text),
        (mutation_scores.DOC, mutation_scores.render),
    ]


def main(argv: list[str]) -> int:
    """Check or (``--write``) rewrite every generated block.

    Args:
        argv: ``[]`` or ``["--write"]``.

    Returns:
        0 when every block is fresh or was rewritten, 1 when one is stale, 2 on a bad argument.
    """
    if argv not in ([], ["--write"]):
        print("usage: python -m proofs_tests.tools [--write]", file=sys.stderr)
        return 2
    stale = []
    for page, render in generated():
        text = page.read_text(encoding="utf-8")
        fresh = render(text)
        if fresh == text:
            continue
        if argv:
            page.write_text(fresh, encoding="utf-8")
        else:
            stale.append(page.name)
    for name in dict.fromkeys(stale):
        print(f"docs/{name} is stale: run {COMMAND}", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
