"""The API reference site (mkdocs.yml): every docs page and every API page is in its nav, and
every module the API pages name exists (``mkdocs build --strict`` in CI renders them)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def _nav_pages() -> set[str]:
    text = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    nav = text[text.index("\nnav:") : text.index("\nplugins:")]
    return set(re.findall(r"([\w/.-]+\.md)\s*$", nav, flags=re.MULTILINE))


def test_every_docs_page_is_in_the_nav() -> None:
    """A page under docs/ that the nav leaves out would be built but not reachable."""
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")}
    assert pages == _nav_pages()


def test_every_module_of_the_api_pages_exists() -> None:
    """Each ``::: module`` directive names an importable module of the package."""
    names = [
        name
        for page in (DOCS / "api").glob("*.md")
        for name in re.findall(r"^::: ([\w.]+)", page.read_text(encoding="utf-8"), re.MULTILINE)
    ]
    assert "subgoal_rl.equations" in names and "subgoal_rl.api" in names
    for name in names:
        assert importlib.util.find_spec(name) is not None, name
