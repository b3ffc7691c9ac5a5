"""The register of claims agrees with the spec, the docs and the solvers.

- every claim of ``proofs_tests/smt/claims.py`` is cited once in its spec file as
  ``**P-n** (status)`` with its status, and every P-id the spec mentions exists;
- ``docs/proofs.md`` is generated from the register and ``results.json`` and is fresh;
- every claim that has a check has a recorded run whose outcome is the register's;
- the tests a claim names exist;
- the checks marked for CI are rerun here, each with its own solver: a proof that stops
  holding (a change of the code or of the encoding) fails the suite.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

pytest.importorskip("z3")
pytest.importorskip("bitwuzla")

from proofs_tests.smt import claims, report, results

REPO = Path(__file__).resolve().parent.parent
SPEC = REPO / "spec"
TESTS = Path(__file__).resolve().parent
CI_TIMEOUT = 300.0

_CITATION = re.compile(r"\*\*(P-\d+)\*\* \(([^)]+)\)")
_MENTION = re.compile(r"\bP-(\d+)\b")


def _spec_texts() -> dict[str, str]:
    return {p.name: p.read_text(encoding="utf-8") for p in sorted(SPEC.glob("*.md"))}


def test_every_claim_is_cited_once_in_its_spec_file_with_its_status() -> None:
    """Register <-> spec: one ``**P-n** (status)`` per claim, in the claim's file."""
    found: dict[str, list[tuple[str, str]]] = {}
    for name, text in _spec_texts().items():
        for pid, status in _CITATION.findall(text):
            found.setdefault(pid, []).append((name, status))
    for claim in claims.CLAIMS:
        assert found.get(claim.id) == [(claim.spec, claim.label)], (claim.id, found.get(claim.id))
    assert set(found) <= set(claims.BY_ID), set(found) - set(claims.BY_ID)


def test_every_mentioned_claim_exists() -> None:
    """A P-id cited anywhere in spec/ or docs/ is in the register."""
    texts = list(_spec_texts().values())
    texts += [p.read_text(encoding="utf-8") for p in (REPO / "docs").glob("*.md")]
    ids = {f"P-{n}" for text in texts for n in _MENTION.findall(text)}
    assert ids <= set(claims.BY_ID), sorted(ids - set(claims.BY_ID))


def test_register_ids_are_consecutive_and_statuses_valid() -> None:
    """P-1 .. P-N in order; a status from the four; bounds exactly on 'proven for k'."""
    assert [c.id for c in claims.CLAIMS] == [f"P-{k}" for k in range(1, len(claims.CLAIMS) + 1)]
    for c in claims.CLAIMS:
        assert c.status in claims.STATUSES, c.id
        assert bool(c.bound) == (c.status == "proven for k"), c.id
        assert (c.check is None) == (c.status == "checked"), c.id
        if c.status in ("checked", "refuted"):
            assert c.tests, f"{c.id} names no test"


def test_docs_proofs_md_is_fresh() -> None:
    """docs/proofs.md's register is what ``python -m proofs_tests.smt.report --write`` makes."""
    current = report.DOC.read_text(encoding="utf-8")
    assert report.render(current) == current, "run python -m proofs_tests.smt.report --write"


def test_every_decided_claim_has_a_recorded_run_that_agrees() -> None:
    """results.json holds a run of every claim with a check, with the register's outcome."""
    recorded = results.load()
    for claim in claims.CLAIMS:
        if claim.check is None:
            continue
        assert claim.id in recorded, f"{claim.id}: python -m proofs_tests.smt --claim " \
                                     f"{claim.id} --record"
        assert recorded[claim.id]["outcome"] == claim.expected, claim.id


def _test_exists(ref: str) -> bool:
    file, _, name = ref.partition("::")
    path = TESTS / file
    return path.exists() and re.search(rf"^(def|class) {name}\b|^{name} = ",
                                       path.read_text(encoding="utf-8"), re.M) is not None


def test_named_tests_exist() -> None:
    """Every test a claim names (its regression test, or its samples) exists."""
    missing = [(c.id, t) for c in claims.CLAIMS for t in c.tests if not _test_exists(t)]
    assert not missing


CI_CLAIMS = [c for c in claims.CLAIMS if c.ci and c.check is not None]


@pytest.mark.parametrize("claim", CI_CLAIMS, ids=[c.id for c in CI_CLAIMS])
def test_ci_claims_hold(claim: claims.Claim) -> None:
    """Each claim marked for CI is decided again, and agrees with the register."""
    outcome = results.run(claim, CI_TIMEOUT)
    assert outcome.status == claim.expected, (outcome.status, outcome.witness, outcome.reason)
