"""The package's functions are short: none over 80 lines but the numba kernels.

A long function holds several steps that want names of their own; the kernels are the
exception, because numba compiles one function's loop and a call per step costs speed
(``docs/performance.md``). The limit counts a function's lines from its ``def`` to its last
line, docstring included.
"""

from __future__ import annotations

import ast
from pathlib import Path

from ..conftest import REPO

LIMIT = 80
"""The most lines a function of ``subgoal_rl/`` may have."""

KERNELS = frozenset({("fast.py", "_run_episodes")})
"""The numba kernels the limit does not bind, as (file under ``subgoal_rl/``, function)."""


def long_functions(root: Path, limit: int) -> list[tuple[str, str, int]]:
    """(file, function, lines) for every function of the ``.py`` files below ``root`` longer
    than ``limit`` lines, nested functions and methods included."""
    found = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                assert node.end_lineno is not None
                lines = node.end_lineno - node.lineno + 1
                if lines > limit:
                    found.append((path.relative_to(root).as_posix(), node.name, lines))
    return found


def test_no_function_is_over_80_lines_but_the_kernels() -> None:
    """Every function of subgoal_rl/ has at most 80 lines, except the listed kernels."""
    long = long_functions(REPO / "subgoal_rl", LIMIT)
    assert [f for f in long if (f[0], f[1]) not in KERNELS] == []


def test_the_kernels_exempted_exist(tmp_path: Path) -> None:
    """Each exempted kernel is a function of its file, and the scan finds a long function."""
    for file, name in KERNELS:
        tree = ast.parse((REPO / "subgoal_rl" / file).read_text(encoding="utf-8"))
        assert any(isinstance(n, ast.FunctionDef) and n.name == name for n in ast.walk(tree))
    body = "\n".join(f"    x{k} = {k}" for k in range(LIMIT))
    (tmp_path / "m.py").write_text(f"def long():\n{body}\n", encoding="utf-8")
    assert long_functions(tmp_path, LIMIT) == [("m.py", "long", LIMIT + 1)]
