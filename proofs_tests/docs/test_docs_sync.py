"""The spec, the code, the property tests and ``docs/equations.md`` agree with each other.

Fails when an equation (3)-(16), or an equation (E-n.m) of an extension, has no section in
``spec/`` or names no function, or a
function that does not exist; when a function's docstring does not cite its equation
("Eq. (N)"); when an equation has no property test (a test whose docstring starts with
"Eq. (N)" or "Eqs. (N)(M)"); when a public function or class of ``subgoal_rl`` has no
docstring; when the map in ``docs/equations.md`` is stale; when an interpretation id (I-n),
numeric rule (N-n) or open question (OQ-n) is cited but not defined.

Regenerate the map after adding or renaming a property test::

    python -m proofs_tests.docs.test_docs_sync --write
"""

from __future__ import annotations

import ast
import importlib
import re
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SPEC = REPO / "spec"
DOC = REPO / "docs" / "equations.md"
TESTS = REPO / "proofs_tests"
PACKAGE = REPO / "subgoal_rl"
EQUATIONS: tuple[str, ...] = (
    *(str(n) for n in range(3, 17)),
    "E-1.1",
    "E-1.2",
    "E-1.3",
    "E-1.4",
    "E-2.1",
    "E-2.2",
    "E-3.1",
)
"""The paper's Eqs. (3)-(16), then the equations of the extensions (``spec/extensions.md``)."""
_ID = r"(?:E-\d+\.)?\d+"
BEGIN = "<!-- BEGIN GENERATED MAP: python -m proofs_tests.docs.test_docs_sync --write -->"
END = "<!-- END GENERATED MAP -->"

_HEADING = re.compile(rf"^### Eq\. \(({_ID})\)\s*$")
_FUNCTION = re.compile(r"^Function: (.+)$")
_NAME = re.compile(r"`([A-Za-z_][\w.]*)`")
_CITATION = re.compile(rf"Eqs?\.\s*((?:\({_ID}\)\s*)+)")
_TAG = re.compile(rf"^Eqs?\.\s*((?:\({_ID}\))+)")
_INTERPRETATION = re.compile(r"\bI-(\d+)\b")
_RULE = re.compile(r"\(N-(\d+)|rule N-(\d+)|N-(\d+)\)")
"""A cited numeric rule: "(N-3)", "rule N-4", "N-8)" (not the "N-1" of "0, ..., N-1")."""
_QUESTION = re.compile(r"\bOQ-(\d+)\b")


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
    """Every tagged test function of ``proofs_tests/*/test_*.py``."""
    found = []
    for path in sorted(TESTS.rglob("test_*.py"), key=lambda path: path.name):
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
    """The generated block as it stands in ``docs/equations.md``."""
    text = DOC.read_text(encoding="utf-8")
    start, end = text.find(BEGIN), text.find(END)
    assert start >= 0 and end > start, f"docs/equations.md lacks the {BEGIN!r} ... {END!r} block"
    return text[start : end + len(END)]


def test_every_equation_has_one_spec_section_naming_functions() -> None:
    """Each of Eqs. (3)-(16) has exactly one ``### Eq. (N)`` section with a Function line."""
    sections = spec_sections()
    numbers = [s.number for s in sections]
    assert sorted(numbers, key=EQUATIONS.index) == list(EQUATIONS), (
        f"equation sections in spec/: {numbers}"
    )
    for s in sections:
        assert s.functions, f"Eq. ({s.number}) in spec/{s.file} has no 'Function: `...`' line"


def test_spec_functions_exist_and_cite_their_equation() -> None:
    """Every function a section names exists, is callable and its docstring cites Eq. (N)."""
    for s in spec_sections():
        for name in s.functions:
            try:
                obj = resolve(name)
            except (ImportError, AttributeError):
                raise AssertionError(f"Eq. ({s.number}) in spec/{s.file}: no {name}") from None
            assert callable(obj), f"{name} is not a function"
            doc = getattr(obj, "__doc__", None) or ""
            assert s.number in cited(doc), (
                f"the docstring of {name} does not cite Eq. ({s.number}) (spec/{s.file})"
            )


def test_every_equation_has_a_property_test() -> None:
    """Each of Eqs. (3)-(16) is checked by at least one tagged test; tags name real equations."""
    tests = property_tests()
    for t in tests:
        unknown = set(t.equations) - set(EQUATIONS)
        assert not unknown, f"{t.ref} is tagged with unknown equation(s) {sorted(unknown)}"
    missing = [n for n in EQUATIONS if not any(n in t.equations for t in tests)]
    assert not missing, f"no property test for Eq(s). {missing}"


def test_docs_equation_map_is_current() -> None:
    """docs/equations.md lists the equations, functions and tests as spec/ and the tests say."""
    assert documented_map() == render_map(), (
        "docs/equations.md is stale: run `python -m proofs_tests.docs.test_docs_sync --write`"
    )


def _public_undocumented(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    missing = []
    where = path.relative_to(REPO).as_posix()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            if node.name.startswith("_"):
                continue
            if ast.get_docstring(node) is None:
                missing.append(f"{where}:{node.lineno} {node.name}")
            if isinstance(node, ast.ClassDef):
                for item in node.body:
                    if (
                        isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef)
                        and not item.name.startswith("_")
                        and ast.get_docstring(item) is None
                    ):
                        missing.append(f"{where}:{item.lineno} {node.name}.{item.name}")
    return missing


def test_every_public_function_has_a_docstring() -> None:
    """Every public function, class and method of every subgoal_rl module has a docstring."""
    missing = [m for path in sorted(PACKAGE.rglob("*.py")) for m in _public_undocumented(path)]
    assert not missing, "public names without a docstring:\n" + "\n".join(missing)


def _spec_texts() -> dict[str, str]:
    return {
        p.relative_to(REPO).as_posix(): p.read_text(encoding="utf-8")
        for p in sorted(SPEC.rglob("*"))
        if p.is_file() and p.suffix in (".md", ".json")
    }


def test_every_cited_interpretation_is_defined() -> None:
    """Every I-n cited anywhere in spec/ is a row of interpretations.md; I-1 .. I-16 all are."""
    table = (SPEC / "interpretations.md").read_text(encoding="utf-8")
    defined = {int(m[1]) for m in re.finditer(r"^\| I-(\d+) \|", table, re.MULTILINE)}
    assert set(range(1, 17)) <= defined, f"interpretations.md defines {sorted(defined)}"
    for name, text in _spec_texts().items():
        unknown = {int(n) for n in _INTERPRETATION.findall(text)} - defined
        assert not unknown, f"{name} cites undefined interpretation(s) {sorted(unknown)}"


def test_every_cited_rule_and_open_question_is_defined() -> None:
    """Every N-n (numerics.md) and OQ-n (interpretations.md) cited in spec/ or the code exists."""
    rules = {int(n) for n in re.findall(r"\*\*N-(\d+) ", (SPEC / "numerics.md").read_text())}
    questions = {
        int(n) for n in re.findall(r"^- OQ-(\d+)", (SPEC / "interpretations.md").read_text(), re.M)
    }
    texts = dict(_spec_texts())
    for path in sorted(PACKAGE.rglob("*.py")):
        texts[path.relative_to(REPO).as_posix()] = path.read_text(encoding="utf-8")
    for name, text in texts.items():
        cites = {int(n) for groups in _RULE.findall(text) for n in groups if n}
        assert cites <= rules, f"{name} cites undefined numeric rule(s) {sorted(cites - rules)}"
        assert {int(n) for n in _QUESTION.findall(text)} <= questions, (
            f"{name} cites an undefined OQ-n"
        )


def test_the_spec_version_line_is_present() -> None:
    """Every spec file carries the version line of spec/README.md, subgoal_rl.SPEC_VERSION."""
    from subgoal_rl import SPEC_VERSION

    for path in sorted(SPEC.glob("*.md")):
        versions = re.findall(r"^spec (\d+\.\d+\.\d+)$", path.read_text(), re.MULTILINE)
        assert versions == [SPEC_VERSION], f"spec/{path.name}: version lines {versions}"


def _write() -> None:
    text = DOC.read_text(encoding="utf-8")
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < start:
        raise SystemExit(f"{DOC}: no generated block to replace")
    DOC.write_text(text[:start] + render_map() + text[end + len(END) :], encoding="utf-8")


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        _write()
    else:
        print(render_map())
