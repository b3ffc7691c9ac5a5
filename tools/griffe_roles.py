"""A Griffe extension (``mkdocs.yml``): the docstrings' Sphinx roles as links of the API reference.

The docstrings are Google style with Sphinx's inline roles (``:func:`learn```,
``:class:`~subgoal_rl.graph.SubgoalGraph```), which read well in ``help()`` but which
mkdocstrings' Google parser shows as raw text. This extension rewrites each role, before the
docstring is rendered, into an optional cross-reference of mkdocs-autorefs: a link to the
object's entry when the reference documents it, its name in code otherwise. A name is
resolved as Python would from the object the docstring belongs to (``learn`` in
``subgoal_rl.api`` is ``subgoal_rl.api.learn``); ``~`` shows the last part only.
"""

from __future__ import annotations

import html
import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:func|meth|class|mod|data|attr|exc|obj):`(?P<target>[^`]+)`")
"""A Sphinx cross-reference role and its target."""


def resolved(obj: griffe.Object, target: str) -> str:
    """The full path of ``target`` as seen from ``obj`` (unchanged if it does not resolve).

    Args:
        obj: the object whose docstring holds the role.
        target: the role's target without ``~``, e.g. ``learn`` or ``audit.core.audit``.

    Returns:
        The dotted path the target names.
    """
    first, dot, rest = target.lstrip(".").partition(".")
    try:
        head = obj.resolve(first)
    except Exception:  # griffe raises several kinds when a name does not resolve
        return target
    return head + dot + rest


def autoref(obj: griffe.Object, role: re.Match[str]) -> str:
    """The HTML of one role: an optional cross-reference to what it names.

    Args:
        obj: the object whose docstring holds the role.
        role: the role's match of :data:`ROLE`.

    Returns:
        ``<autoref identifier=PATH optional><code>TITLE</code></autoref>``.
    """
    target = role["target"]
    title = target.lstrip("~.")
    if target.startswith("~"):
        title = title.rsplit(".", 1)[-1]
    path = resolved(obj, target.lstrip("~"))
    return (
        f'<autoref identifier="{html.escape(path)}" optional>'
        f"<code>{html.escape(title)}</code></autoref>"
    )


class SphinxRoles(griffe.Extension):
    """Rewrite the Sphinx roles of every docstring into optional autorefs (module docstring)."""

    def on_object(self, *, obj: griffe.Object, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        """Griffe hook: rewrite the roles of ``obj``'s docstring, once the tree is complete."""
        rewrite(obj)

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader, **kwargs: Any) -> None:
        """Griffe hook: rewrite the roles of the top-level package's docstring too."""
        rewrite(pkg)


def rewrite(obj: griffe.Object) -> None:
    """Replace each role of ``obj``'s docstring by its :func:`autoref` (none left after)."""
    if obj.docstring is not None and ROLE.search(obj.docstring.value):
        obj.docstring.value = ROLE.sub(lambda m: autoref(obj, m), obj.docstring.value)
