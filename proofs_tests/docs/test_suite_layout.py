"""The suite's layout (``proofs_tests/README.md``) and every reference into it holds.

Checks: test file names are unique across the folders (a bare ``test_x.py::name`` names one
test); every folder with tests is a row of the README's table and every row a folder with
tests; every path under ``proofs_tests/`` that the docs, the spec and the code name exists, and
every module of the suite they run with ``python -m`` can run; every test the mutation runner
selects exists (the runner drops a selected file that is missing, so a stale path would run
fewer tests).
"""

from __future__ import annotations

import importlib.util
import re
import sys
from collections import Counter
from pathlib import Path

from ..conftest import REPO
from ..tools import TESTS, suite_files

TEXTS = ("README.md", "pyproject.toml", ".ci/run", "docs", "spec", "subgoal_rl", "proofs_tests")
"""Where references to the suite are looked for (files, or folders searched for .md/.py)."""
_PATH = re.compile(r"proofs_tests/[\w./-]*[\w/]")
_MODULE = re.compile(r"python -m (proofs_tests(?:\.\w+)*)")


def _texts() -> dict[str, str]:
    files: list[Path] = []
    for name in TEXTS:
        path = REPO / name
        files += sorted(p for p in path.rglob("*") if p.suffix in (".md", ".py")) if (
            path.is_dir()
        ) else [path]
    return {p.relative_to(REPO).as_posix(): p.read_text(encoding="utf-8") for p in files}


def test_test_file_names_are_unique() -> None:
    """No two test files share a name, whatever their folders."""
    names = Counter(p.name for p in suite_files())
    assert [name for name, n in names.items() if n > 1] == []
    assert not list(TESTS.glob("test_*.py")), "a test file belongs in a folder of the table"


def test_the_readme_table_lists_the_folders_with_tests() -> None:
    """The table of proofs_tests/README.md has one row per folder that holds tests."""
    readme = (TESTS / "README.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `([\w-]+)/` \|", readme, re.MULTILINE)
    folders = {p.parent.relative_to(TESTS).as_posix() for p in suite_files()}
    assert sorted(rows) == sorted(folders)
    assert len(rows) == len(set(rows))


def _runnable(module: str) -> bool:
    spec = importlib.util.find_spec(module)
    return spec is not None and (
        spec.submodule_search_locations is None or importlib.util.find_spec(f"{module}.__main__")
        is not None
    )


def test_every_named_suite_path_and_module_exists() -> None:
    """Each path under ``proofs_tests/`` that is named exists; each module of the suite named
    after ``python -m`` is a module, or a package with a ``__main__``."""
    missing = []
    sys.path.insert(0, str(REPO))
    try:
        for name, text in _texts().items():
            missing += [(name, m) for m in _PATH.findall(text) if not (REPO / m).exists()]
            missing += [(name, m) for m in _MODULE.findall(text) if not _runnable(m)]
    finally:
        sys.path.remove(str(REPO))
    assert missing == []


def _mutation_selection() -> dict[str, list[str]]:
    spec = importlib.util.spec_from_file_location("mutation_run", TESTS / "mutation" / "run.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while the body runs
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules[spec.name]
    selection: dict[str, list[str]] = module.SELECTION
    return selection


def test_every_test_the_mutation_runner_selects_exists() -> None:
    """Each file of ``run.SELECTION`` exists, and each test it names (``file::name[...]``) is a
    function of that file."""
    missing = []
    for module, tests in _mutation_selection().items():
        for ref in tests:
            file, _, name = ref.partition("::")
            path = REPO / file
            if not path.is_file() or (name and not re.search(
                rf"^def {re.escape(name.split('[')[0])}\(", path.read_text("utf-8"), re.M
            )):
                missing.append((module, ref))
    assert missing == []
