"""Check a built docs site: every relative link resolves, and no raw Sphinx role is shown.

``python -m tools.site_check build/site`` prints each dead link (the page, the link) and each
raw role (``:func:`` ...) found in the pages' text, and exits 1 if there is any, else 0.
A relative ``href`` or ``src`` resolves when it names a built file, or a folder with an
``index.html``; its ``#fragment``, on a page of the site, must be an ``id`` of that page.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Iterator, Sequence
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

RAW_ROLES: tuple[str, ...] = (":func:", ":mod:", ":class:", ":data:", ":meth:", ":attr:", ":exc:")
"""The Sphinx roles that must not reach a page's text."""


class _Page(HTMLParser):
    """The links, the ids and the visible text of one HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.ids: set[str] = set()
        self.text: list[str] = []
        self._skip = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag in ("script", "style"):
            self._skip += 1
        for name, value in attrs:
            if value is None:
                continue
            if name == "id":
                self.ids.add(value)
            elif (name == "href" and tag in ("a", "link")) or (name == "src" and tag != "script"):
                self.links.append(value)

    def handle_endtag(self, tag: str) -> None:
        if tag in ("script", "style") and self._skip:
            self._skip -= 1

    def handle_data(self, data: str) -> None:
        if not self._skip:
            self.text.append(data)


def _parse(path: Path) -> _Page:
    """The links, ids and text of the HTML page at ``path``."""
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def _target(page: Path, link: str) -> tuple[Path, str] | None:
    """The file a relative link of ``page`` names and its fragment (None: not relative)."""
    parts = urlsplit(link)
    if parts.scheme or parts.netloc or link.startswith(("/", "data:")):
        return None
    if not parts.path:
        return page, parts.fragment
    target = (page.parent / unquote(parts.path)).resolve()
    if target.is_dir():
        target = target / "index.html"
    return target, parts.fragment


def dead_links(site: Path) -> Iterator[tuple[str, str]]:
    """Every relative link of the site's pages that names no built file or no anchor.

    Args:
        site: the built site's folder.

    Returns:
        An iterator of (page, link), the page relative to ``site``.
    """
    root = site.resolve()
    parsed: dict[Path, _Page] = {}

    def parse(path: Path) -> _Page:
        if path not in parsed:
            parsed[path] = _parse(path)
        return parsed[path]

    for page in sorted(root.rglob("*.html")):
        for link in parse(page).links:
            found = _target(page, link)
            if found is None:
                continue
            target, fragment = found
            missing = not target.is_file() or not target.is_relative_to(root)
            if not missing and fragment and target.suffix == ".html":
                missing = unquote(fragment) not in parse(target).ids
            if missing:
                yield str(page.relative_to(root)), link


def raw_roles(site: Path) -> Iterator[tuple[str, str]]:
    """Every raw Sphinx role (``:func:`` ...) in the visible text of the site's pages.

    Args:
        site: the built site's folder.

    Returns:
        An iterator of (page, the text around the role).
    """
    pattern = re.compile("|".join(re.escape(role) for role in RAW_ROLES))
    root = site.resolve()
    for page in sorted(root.rglob("*.html")):
        text = " ".join(_parse(page).text)
        for match in pattern.finditer(text):
            yield str(page.relative_to(root)), text[max(0, match.start() - 40) : match.end() + 40]


def main(argv: Sequence[str] | None = None) -> int:
    """Check the site given as the one argument; print every problem.

    Returns:
        0 when the site has neither a dead link nor a raw role, else 1.
    """
    args = sys.argv[1:] if argv is None else list(argv)
    if len(args) != 1:
        print("usage: python -m tools.site_check SITE_DIR", file=sys.stderr)
        return 2
    site = Path(args[0])
    problems = [f"dead link: {p}: {link}" for p, link in dead_links(site)]
    problems += [f"raw role: {p}: {text!r}" for p, text in raw_roles(site)]
    print("\n".join(problems) or f"{site}: no dead link, no raw role")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
