"""The generators of the docs' generated blocks, out of the test modules that check them.

Each module renders blocks of a docs page from the code and the suite: ``equation_map`` the
equation -> function -> test map of ``docs/equations.md``, ``error_tables`` the tables of
``docs/errors.md`` from the error catalogue, ``vector_docs`` the counts of ``docs/porting.md``
and the vectors' error table of ``docs/errors.md``, ``mutation_scores`` the table of scores of
``docs/mutation.md`` from the mutation runner's ``results.json``. A test of the suite fails
when a block is stale; :data:`COMMAND` rewrites them all (``__main__``).
"""

from __future__ import annotations

from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent
"""The suite's folder, ``proofs_tests/``."""
COMMAND = "python -m proofs_tests.tools --write"
"""The command that rewrites every generated block; each block's BEGIN marker names it."""


def replace_block(text: str, begin: str, end: str, block: str) -> str:
    """``text`` with the block from the marker ``begin`` to the next ``end`` replaced.

    Args:
        text: the page.
        begin: the BEGIN marker line, as it stands in the page.
        end: the END marker, the first one after ``begin`` closes the block.
        block: the new block, markers included.

    Returns:
        The page with the block replaced; the rest byte for byte as it was.

    Raises:
        ValueError: the page lacks the markers.
    """
    start = text.find(begin)
    stop = text.find(end, start)
    if start < 0 or stop < 0:
        raise ValueError(f"the page lacks the block {begin!r} ... {end!r}")
    return text[:start] + block + text[stop + len(end) :]


def suite_files() -> list[Path]:
    """Every test file of the suite (``proofs_tests/<folder>/test_*.py``), sorted by name.

    Returns:
        The paths. Their names are unique across the folders (``docs/test_suite_layout.py``),
        so a file name alone, as in ``test_equations.py::test_x``, names one test.
    """
    return sorted(TESTS.rglob("test_*.py"), key=lambda path: path.name)
