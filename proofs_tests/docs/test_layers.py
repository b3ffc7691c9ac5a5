"""The package's layers: no module of ``subgoal_rl`` imports from a layer above its own.

The layers, from the bottom (README, "Layout"):

0. core: the versions (``_version``), the equations and everything they stand on
   (``errors``, ``validate``, ``equations``, ``graph``, ``rng``, ``extensions``, ``control``,
   ``config``, ``loop``, ``records``, ``worlds/``, ``paper``: the paper's tables as data);
1. engines: ``learner`` (the reference engine), ``fast`` (numba), ``engine`` (the choice);
2. integrations: ``gym/`` (Gymnasium), ``conformance/`` (the porting kit);
3. trials: ``trials/`` (jobs, pools, the store of finished trials, progress, figures);
4. studies: ``experiments/``, ``audit/``, ``benchmark/``, which import ``trials/`` and not
   each other (an independence contract of import-linter, ``pyproject.toml``);
5. interface: ``commands/``, ``cli``, ``__main__``, ``api`` (``subgoal_rl.learn`` / ``audit``).

The package's ``__init__`` re-exports the versions (importable from every layer) and imports
each other public name (``learn``, ``audit_subgoals``, the result types ...) from its home
module on first use, so that it imports no layer above the core.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ..conftest import REPO

PACKAGE = REPO / "subgoal_rl"

LAYERS: dict[str, int] = {
    **dict.fromkeys(
        (
            "_version",
            "errors",
            "validate",
            "equations",
            "graph",
            "rng",
            "extensions",
            "control",
            "config",
            "loop",
            "records",
            "worlds",
            "paper",
        ),
        0,
    ),
    **dict.fromkeys(("learner", "fast", "engine"), 1),
    **dict.fromkeys(("gym", "conformance"), 2),
    "trials": 3,
    **dict.fromkeys(("experiments", "audit", "benchmark"), 4),
    **dict.fromkeys(("commands", "cli", "__main__", "api"), 5),
}
METADATA = frozenset({"SPEC_VERSION", "__version__"})
"""Names of the package ``__init__`` that every layer may import."""


def _part(module: str) -> str:
    """The top-level part of ``subgoal_rl.<part>...`` (a sub-package or a module)."""
    return module.split(".")[1]


def _modules() -> list[tuple[str, Path]]:
    """Every module of the package but its ``__init__``, with its top-level part."""
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel == Path("__init__.py"):
            continue
        out.append((rel.parts[0].removesuffix(".py"), path))
    return out


def imported_parts(path: Path) -> set[str]:
    """The top-level parts of ``subgoal_rl`` that a module imports (metadata names excluded)."""
    parts = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module == "subgoal_rl":
                parts |= {a.name for a in node.names if a.name not in METADATA}
            elif node.module.startswith("subgoal_rl."):
                parts.add(_part(node.module))
        elif isinstance(node, ast.Import):
            parts |= {_part(a.name) for a in node.names if a.name.startswith("subgoal_rl.")}
    return parts


def test_every_part_of_the_package_has_a_layer() -> None:
    """Layers: each module and sub-package of ``subgoal_rl`` is in exactly one layer."""
    assert {part for part, _ in _modules()} == set(LAYERS)


@pytest.mark.parametrize(
    ("part", "path"), _modules(), ids=[str(p.relative_to(PACKAGE)) for _, p in _modules()]
)
def test_no_module_imports_from_a_layer_above_its_own(part: str, path: Path) -> None:
    """Layers: a module imports only from its own layer or the layers below it."""
    above = {p for p in imported_parts(path) if LAYERS[p] > LAYERS[part]}
    assert not above, f"{path.name} (layer {LAYERS[part]}) imports {sorted(above)}"


def test_the_checker_sees_an_upward_import(tmp_path: Path) -> None:
    """Layers: the import scan finds every form of import (so the test above can fail)."""
    module = tmp_path / "m.py"
    module.write_text(
        "import subgoal_rl.cli\n"
        "from subgoal_rl import commands, SPEC_VERSION\n"
        "from subgoal_rl.audit.core import audit\n"
        "def f():\n    from subgoal_rl.gym import adapter\n",
        encoding="utf-8",
    )
    assert imported_parts(module) == {"cli", "commands", "audit", "gym"}


@pytest.mark.parametrize(
    ("module", "line"),
    [
        ("audit/bench.py", "import subgoal_rl.experiments.claims\n"),
        ("trials/store.py", "from subgoal_rl.audit import rule\n"),
    ],
    ids=["a study imports another", "trials import a study"],
)
def test_import_linter_breaks_on_a_planted_import(tmp_path: Path, module: str, line: str) -> None:
    """Layers: CI's ``lint-imports`` (the contract in ``pyproject.toml``) fails on a copy of the
    package with one planted import that ties two studies, or a lower layer to a higher one."""
    shutil.copytree(PACKAGE, tmp_path / "subgoal_rl")
    shutil.copy(PACKAGE.parent / "pyproject.toml", tmp_path)
    planted = tmp_path / "subgoal_rl" / module
    planted.write_text(planted.read_text(encoding="utf-8") + line, encoding="utf-8")
    lint = [str(Path(sys.executable).parent / "lint-imports"), "--no-cache"]

    def run(root: Path) -> subprocess.CompletedProcess[str]:
        env = {**os.environ, "PYTHONPATH": str(root)}
        return subprocess.run(lint, cwd=root, env=env, capture_output=True, text=True, check=False)

    clean = run(PACKAGE.parent)
    assert clean.returncode == 0, clean.stdout
    broken = run(tmp_path)
    assert broken.returncode == 1, broken.stdout
    assert "BROKEN" in broken.stdout
