"""The spec, the code, the property tests and ``docs/equations.md`` agree with each other.

Fails when an equation (3)-(16), or an equation (E-n.m) of an extension, has no section in
``spec/`` or names no function, or a
function that does not exist; when a function's docstring does not cite its equation
("Eq. (N)"); when an equation has no property test (a test whose docstring starts with
"Eq. (N)" or "Eqs. (N)(M)"); when a public function or class of ``subgoal_rl`` has no
docstring; when the map in ``docs/equations.md`` or the scores of ``docs/mutation.md`` are
stale; when an interpretation id (I-n), numeric rule (N-n) or open question (OQ-n) is cited
but not defined.

Regenerate the map after adding or renaming a property test (:mod:`proofs_tests.tools`)::

    python -m proofs_tests.tools --write
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

from ..conftest import REPO
from ..tools import COMMAND, mutation_scores
from ..tools.equation_map import (
    EQUATIONS,
    SPEC,
    cited,
    documented_map,
    property_tests,
    render_map,
    resolve,
    spec_sections,
)

PACKAGE = REPO / "subgoal_rl"
_INTERPRETATION = re.compile(r"\bI-(\d+)\b")
_RULE = re.compile(r"\(N-(\d+)|rule N-(\d+)|N-(\d+)\)")
"""A cited numeric rule: "(N-3)", "rule N-4", "N-8)" (not the "N-1" of "0, ..., N-1")."""
_QUESTION = re.compile(r"\bOQ-(\d+)\b")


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
        f"docs/equations.md is stale: run `{COMMAND}`"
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


def test_docs_mutation_scores_are_the_recorded_ones() -> None:
    """docs/mutation.md's table of scores is what the runner's results.json says, per module."""
    text = mutation_scores.DOC.read_text(encoding="utf-8")
    assert mutation_scores.render(text) == text, f"docs/mutation.md is stale: run `{COMMAND}`"
