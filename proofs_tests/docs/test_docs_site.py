"""The docs site (mkdocs.yml): every docs page is in its nav, every module of the package is
in the API reference, and the built site has no dead link and no raw Sphinx role.

The link check and the role check are ``tools.site_check`` (CI runs it on the site it builds);
``tools.site_hooks`` puts the repository files the docs link to in the site, and
``tools.griffe_roles`` renders the docstrings' roles as links.
"""

from __future__ import annotations

import importlib.util
import os
import re
from pathlib import Path
from typing import Any

import pytest

from ..conftest import REPO as ROOT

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


PRIVATE_MODULES = frozenset({"subgoal_rl.__main__"})
"""Modules the reference leaves out: ``python -m subgoal_rl`` only calls the command line."""


def _package_modules() -> set[str]:
    """Every module and package of ``subgoal_rl``, by dotted name."""
    names = set()
    for path in (ROOT / "subgoal_rl").rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        names.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def _directives() -> dict[str, bool]:
    """Each ``::: module`` of the API pages, and whether it renders its submodules too."""
    found: dict[str, bool] = {}
    for page in sorted((DOCS / "api").glob("*.md")):
        text = page.read_text(encoding="utf-8")
        for match in re.finditer(r"^::: ([\w.]+)\n((?:[ \t]+.*\n)*)", text, re.MULTILINE):
            found[match.group(1)] = "show_submodules: true" in match.group(2)
    return found


def test_every_public_module_is_in_the_api_reference() -> None:
    """Each module of the package is on an API page: named by a ``:::`` directive, or a
    submodule of a package rendered with ``show_submodules`` (the built site's ids agree,
    ``test_the_built_site_has_no_dead_link_and_no_raw_role``)."""
    directives = _directives()
    assert "subgoal_rl.gym.adapter" in directives and "subgoal_rl.gym.envs" in directives

    def covered(module: str) -> bool:
        parts = module.split(".")
        prefixes = (".".join(parts[:i]) for i in range(1, len(parts)))
        return module in directives or any(directives.get(p, False) for p in prefixes)

    missing = sorted(m for m in _package_modules() - PRIVATE_MODULES if not covered(m))
    assert not missing, f"modules in no API page: {missing}"


def test_the_site_check_finds_dead_links_missing_anchors_and_raw_roles(tmp_path: Path) -> None:
    """tools.site_check on a small site: a dead file, a dead anchor and a raw role are found;
    a folder link with an index.html, an anchor that exists and external links are not."""
    from tools import site_check

    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "index.html").write_text('<h1 id="top">A</h1>', encoding="utf-8")
    (tmp_path / "index.html").write_text(
        '<a href="a/">ok</a> <a href="a/#top">ok</a> <a href="https://x.org/n">ext</a>'
        ' <a href="#here" id="here">self</a> <img src="missing.png">'
        ' <a href="a/#nowhere">bad anchor</a> <p>see :func:<code>learn</code></p>'
        " <script>var s = ':class:';</script>",
        encoding="utf-8",
    )
    assert list(site_check.dead_links(tmp_path)) == [
        ("index.html", "missing.png"), ("index.html", "a/#nowhere"),
    ]  # fmt: skip
    roles = list(site_check.raw_roles(tmp_path))
    assert len(roles) == 1 and ":func:" in roles[0][1]
    assert site_check.main([str(tmp_path)]) == 1
    (tmp_path / "index.html").write_text('<a href="a/#top">ok</a>', encoding="utf-8")
    assert site_check.main([str(tmp_path)]) == 0


def test_links_outside_docs_point_at_the_sites_copy_of_the_repository() -> None:
    """tools.site_hooks: the spec pages and the JS port's README that the docs link to are
    in the site under repository/, the links of docs pages and of those copies lead there,
    and a link inside docs/ is left as it is."""
    pytest.importorskip("mkdocs")
    from tools import site_hooks

    linked = {p.relative_to(ROOT).as_posix() for p in site_hooks.linked_files(ROOT, DOCS)}
    assert {"spec/coefficients.md", "spec/vectors/README.md", "ports/js/README.md"} <= linked
    assert not any(p.startswith("docs/") for p in linked)

    def rewrite(source: str, text: str) -> str:
        return site_hooks.rewrite_links(ROOT, DOCS, ROOT / source, text)

    assert rewrite("docs/proofs.md", "[s](../spec/order.md#x) [m](method.md)") == (
        "[s](repository/spec/order.md#x) [m](method.md)"
    )
    assert rewrite("docs/api/index.md", '<img src="../../spec/order.md">') == (
        '<img src="../repository/spec/order.md">'
    )
    assert rewrite("spec/order.md", "[p](../docs/proofs.md) [n](notation.md)") == (
        "[p](../../proofs.md) [n](notation.md)"
    )


def test_the_docstrings_roles_become_optional_autorefs() -> None:
    """tools.griffe_roles: every Sphinx role of the package's docstrings is rewritten; a name
    resolves from the docstring's object, and ``~`` shows the last part only."""
    griffe = pytest.importorskip("griffe")
    from tools import griffe_roles

    extensions = griffe.load_extensions(griffe_roles.SphinxRoles())
    package = griffe.load("subgoal_rl", extensions=extensions, search_paths=[str(ROOT)])
    api = package["api"].docstring.value
    assert '<autoref identifier="subgoal_rl.api.learn" optional><code>learn</code>' in api
    short = '<autoref identifier="subgoal_rl.graph.SubgoalGraph" optional><code>SubgoalGraph<'
    assert short in api

    def docstrings(obj: Any) -> list[str]:
        if obj.is_alias:  # an import: its docstring is its target's, checked there
            return []
        own = [obj.docstring.value] if obj.docstring else []
        return own + [d for member in obj.members.values() for d in docstrings(member)]

    raw = [d for d in docstrings(package) if griffe_roles.ROLE.search(d)]
    assert not raw, raw[:1]


@pytest.mark.slow
def test_the_built_site_has_no_dead_link_and_no_raw_role(tmp_path: Path) -> None:
    """``mkdocs build --strict`` (as .ci/run runs it), then tools.site_check: no dead link or
    anchor, no raw role, and every module of the package has its entry (an id) in the site."""
    pytest.importorskip("mkdocstrings")
    import subprocess
    import sys

    from tools import site_check

    site = tmp_path / "site"
    subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "-d", str(site)],
        cwd=ROOT, check=True, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )  # fmt: skip
    assert list(site_check.dead_links(site)) == []
    assert list(site_check.raw_roles(site)) == []
    html = " ".join(p.read_text(encoding="utf-8") for p in (site / "api").rglob("*.html"))
    missing = sorted(m for m in _package_modules() - PRIVATE_MODULES if f'id="{m}"' not in html)
    assert not missing
