"""MkDocs hooks (``mkdocs.yml``, ``hooks:``): the repository files the docs link to, in the site.

The docs pages link to files of the checkout outside ``docs/`` (``../spec/coefficients.md``,
``../ports/js/README.md``), which read right on a repository host but are no page of the
site. These hooks add each such file, and the files those link to in turn, to the site under
``repository/`` (a Markdown file becomes a page, another file is copied), and rewrite each link
to point at it, so that the built site has no dead link (``tools.site_check``).
"""

from __future__ import annotations

import posixpath
import re
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

PREFIX = "repository/"
"""Where the site keeps the repository files that the docs link to."""

_LINK = re.compile(r"(\]\(|\b(?:href|src)=\")([^)\"\s#]+)")
"""A Markdown inline link's or an HTML attribute's target, up to a fragment or a title."""


def _site_path(repo: Path, docs: Path, real: Path) -> str | None:
    """The site path (relative to the docs folder) of a file of the repository, or None."""
    if real.is_relative_to(docs):
        return real.relative_to(docs).as_posix()
    if real.is_relative_to(repo):
        return PREFIX + real.relative_to(repo).as_posix()
    return None


def _outside(repo: Path, docs: Path, source: Path, target: str) -> Path | None:
    """The file outside ``docs`` that a relative link of ``source`` names, or None."""
    if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("/"):
        return None
    real = (source.parent / target).resolve()
    if real.is_dir() and (real / "README.md").is_file():
        real = real / "README.md"
    if real.is_relative_to(docs) or not real.is_relative_to(repo) or not real.is_file():
        return None
    if any(part.startswith(".") for part in real.relative_to(repo).parts):
        return None
    return real


def linked_files(repo: Path, docs: Path) -> list[Path]:
    """Every file outside ``docs`` that a docs page links to, or one of those, transitively.

    Args:
        repo: the checkout.
        docs: its docs folder.

    Returns:
        The files, sorted.
    """
    found: set[Path] = set()
    todo = sorted(docs.rglob("*.md"))
    while todo:
        source = todo.pop()
        for match in _LINK.finditer(source.read_text(encoding="utf-8")):
            real = _outside(repo, docs, source, match.group(2))
            if real is not None and real not in found:
                found.add(real)
                if real.suffix == ".md":
                    todo.append(real)
    return sorted(found)


def rewrite_links(repo: Path, docs: Path, source: Path, markdown: str) -> str:
    """``markdown`` of the page at ``source`` with each link outside ``docs`` pointed at its copy.

    Args:
        repo: the checkout.
        docs: its docs folder.
        source: the page's file in the checkout.
        markdown: the page's text.

    Returns:
        The text, each link to a repository file outside ``docs`` made relative to that
        file's place in the site; links inside ``docs`` point where they pointed.
    """
    here = _site_path(repo, docs, source)
    if here is None:
        return markdown

    def fixed(match: re.Match[str]) -> str:
        target = match.group(2)
        real = _outside(repo, docs, source, target)
        if real is None and source.is_relative_to(docs):
            return match.group(0)
        if real is None:
            real = (source.parent / target).resolve()
        there = _site_path(repo, docs, real)
        if there is None:
            return match.group(0)
        return match.group(1) + posixpath.relpath(there, posixpath.dirname(here) or ".")

    return _LINK.sub(fixed, markdown)


def _folders(config: Any) -> tuple[Path, Path]:
    """The checkout (the folder of mkdocs.yml) and its docs folder."""
    return Path(config.config_file_path).resolve().parent, Path(config.docs_dir).resolve()


def on_files(files: Files, config: Any) -> Files:
    """MkDocs hook: add the linked repository files to the site, under ``repository/``."""
    repo, docs = _folders(config)
    for real in linked_files(repo, docs):
        uri = _site_path(repo, docs, real)
        if uri is not None:
            files.append(File.generated(config, uri, abs_src_path=str(real)))
    return files


def on_page_markdown(markdown: str, page: Any, config: Any, files: Files) -> str:
    """MkDocs hook: point each link of a page outside ``docs`` at its copy in the site."""
    repo, docs = _folders(config)
    source = page.file.abs_src_path
    return markdown if source is None else rewrite_links(repo, docs, Path(source), markdown)
