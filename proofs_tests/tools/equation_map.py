"""The equation map of ``docs/equations.md``: each equation, its spec section, its functions
and the property tests that check it.

The spec's ``### Eq. (N)`` sections name the functions (``Function: `...```); a property test
is a test function of the suite whose docstring starts with the equations it checks, "Eq. (N)"
or "Eqs. (N)(M)". ``docs/test_docs_sync.py`` checks the map is fresh and complete.
"""

from __future__ import annotations

import ast
import importlib
import re
from dataclasses import dataclass
from pathlib import Path

from . import COMMAND, replace_block, suite_files

REPO = Path(__file__).resolve().parents[2]
SPEC = REPO / "spec"
DOC = REPO / "docs" / "equations.md"
EQUATIONS: tuple[str, ...] = (
    *(str(n) for n in range(3, 17)),
    "E-1.1",
    "E-1.2",
    "E-1.3",
    "E-1.4",
    "E-2.1",
    "E-2.2",
    "E-2.3",
    "E-3.1",
)
"""The paper's Eqs. (3)-(16), then the equations of the extensions (``spec/extensions.md``)."""
_ID = r"(?:E-\d+\.)?\d+"
BEGIN = f"<!-- BEGIN GENERATED MAP: {COMMAND} -->"
END = "<!-- END GENERATED MAP -->"

_HEADING = re.compile(rf"^### Eq\. \(({_ID})\)\s*$")
_FUNCTION = re.compile(r"^Function: (.+)$")
_NAME = re.compile(r"`([A-Za-z_][\w.]*)`")
_CITATION = re.compile(rf"Eqs?\.\s*((?:\({_ID}\)\s*)+)")
_TAG = re.compile(rf"^Eqs?\.\s*((?:\({_ID}\))+)")


@dataclass(frozen=True)
class Section:
    """One ``### Eq. (N)`` section of the spec: its file and the functions it names."""

    number: str
    file: str
    functions: tuple[str, ...]


def spec_sections() -> list[Section]:
    """Every equation section of the top-level spec files, in file and line order."""
    sections = []
    for path in sorted(SPEC.glob("*.md")):
        lines = path.read_text(encoding="utf-8").splitlines()
        for k, line in enumerate(lines):
            heading = _HEADING.match(line)
            if heading is None:
                continue
            rest = [x for x in lines[k + 1 :] if x.strip()]
            function = _FUNCTION.match(rest[0]) if rest else None
            names = tuple(_NAME.findall(function.group(1))) if function else ()
            sections.append(Section(heading.group(1), path.name, names))
    return sections


def cited(text: str) -> set[str]:
    """The equation ids a docstring cites as "Eq. (N)", "Eqs. (N)(M)" or "Eq. (E-1.2)"."""
    return {n for m in _CITATION.finditer(text) for n in re.findall(rf"\(({_ID})\)", m[1])}


def resolve(dotted: str) -> object:
    """The object a dotted name such as ``subgoal_rl.equations.d_circ`` names."""
    module, _, attribute = dotted.rpartition(".")
    return getattr(importlib.import_module(module), attribute)


@dataclass(frozen=True)
class PropertyTest:
    """A test function whose docstring starts with the equations it checks."""

    file: str
    name: str
    line: int
    equations: tuple[str, ...]

    @property
    def ref(self) -> str:
        """``file::name``, as pytest names it."""
        return f"{self.file}::{self.name}"


def property_tests() -> list[PropertyTest]:
    """Every tagged test function of the suite, by file name, then line."""
    found = []
    for path in suite_files():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:
            if not isinstance(node, ast.FunctionDef) or not node.name.startswith("test_"):
                continue
            tag = _TAG.match(ast.get_docstring(node) or "")
            if tag:
                numbers = tuple(re.findall(rf"\(({_ID})\)", tag[1]))
                found.append(PropertyTest(path.name, node.name, node.lineno, numbers))
    return found


def render_map() -> str:
    """The equation -> function -> property test table of ``docs/equations.md``."""
    sections = {s.number: s for s in spec_sections()}
    tests = property_tests()
    rows = [
        "| Eq. | spec | function(s) | property tests |",
        "|---|---|---|---|",
    ]
    for n in EQUATIONS:
        section = sections.get(n)
        spec = f"[{section.file}](../spec/{section.file})" if section else "(missing)"
        functions = "<br>".join(f"`{f}`" for f in section.functions) if section else ""
        refs = "<br>".join(f"`{t.ref}`" for t in tests if n in t.equations)
        rows.append(f"| ({n}) | {spec} | {functions} | {refs} |")
    return "\n".join([BEGIN, *rows, END])


def documented_map() -> str:
    """The generated block as it stands in ``docs/equations.md``.

    Raises:
        ValueError: the page lacks the block's markers.
    """
    text = DOC.read_text(encoding="utf-8")
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise ValueError(f"docs/equations.md lacks the {BEGIN!r} ... {END!r} block")
    return text[start : end + len(END)]


def render(text: str) -> str:
    """``text`` (docs/equations.md) with its generated map replaced by :func:`render_map`'s."""
    return replace_block(text, BEGIN, END, render_map())
