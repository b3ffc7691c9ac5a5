"""The register of claims agrees with the spec, the docs and the solvers.

- every claim of ``proofs_tests/smt/claims.py`` is cited once in its spec file as
  ``**P-n** (status)`` with its status, and every P-id the spec mentions exists;
- ``docs/proofs.md`` is generated from the register and ``results.json`` and is fresh;
- every claim that has a check has a recorded run whose outcome is the register's;
- the tests a claim names exist;
- the checks marked for CI are rerun here, each with its own solver: a proof that stops
  holding (a change of the code or of the encoding) fails the suite; only claims whose last run
  took at most ``CI_FRACTION`` of the CI timeout are marked for CI, so that a loaded machine
  still decides them;
- every proof can fail: each ``proven`` / ``proven for k`` claim names planted wrong encodings
  (``proofs_tests/smt/mutants.py``) that its own query refutes, recorded in ``results.json``
  (rerun here for the CI claims), or says why it has none.
"""

from __future__ import annotations

import re

import pytest

pytest.importorskip("z3")
pytest.importorskip("bitwuzla")

from proofs_tests.smt import claims, mutants, report, results

from ..conftest import REPO
from ..tools import suite_files

SPEC = REPO / "spec"
CI_TIMEOUT = 300.0
CI_FRACTION = 1 / 50
"""A CI claim's last recorded run took at most this fraction of CI_TIMEOUT (6 s of 300 s)."""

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
    path = {p.name: p for p in suite_files()}.get(file)
    return path is not None and re.search(rf"^(def|class) {name}\b|^{name} = ",
                                       path.read_text(encoding="utf-8"), re.M) is not None


def test_named_tests_exist() -> None:
    """Every test a claim names (its regression test, or its samples) exists."""
    missing = [(c.id, t) for c in claims.CLAIMS for t in c.tests if not _test_exists(t)]
    assert not missing


CI_CLAIMS = [c for c in claims.CLAIMS if c.ci and c.check is not None]
PROOFS = [c for c in claims.CLAIMS if c.status in ("proven", "proven for k")]


def test_ci_claims_decide_in_a_small_fraction_of_the_timeout() -> None:
    """The CI set: solver claims whose last run took at most CI_FRACTION of CI_TIMEOUT (the
    enumerations have no timeout: they run in Python, to their end)."""
    recorded = results.load()
    solved = [c for c in CI_CLAIMS if results.solver_of(c, None) != "python"]
    slow = [(c.id, recorded[c.id]["seconds"]) for c in solved
            if recorded[c.id]["seconds"] > CI_FRACTION * CI_TIMEOUT]
    assert not slow, f"mark these ci=False: {slow}"


@pytest.mark.slow
@pytest.mark.parametrize("claim", CI_CLAIMS, ids=[c.id for c in CI_CLAIMS])
def test_ci_claims_hold(claim: claims.Claim) -> None:
    """Each claim marked for CI is decided again, and agrees with the register."""
    outcome = results.run(claim, CI_TIMEOUT)
    if outcome.status == "unknown":
        pytest.fail(f"{claim.id}: not decided in {CI_TIMEOUT:g} s ({outcome.reason})")
    assert outcome.status == claim.expected, (outcome.status, outcome.witness, outcome.reason)


def test_every_proof_names_a_planted_wrong_encoding_or_why_not() -> None:
    """Each proof has mutants (all known) or a reason; the others have neither."""
    for c in claims.CLAIMS:
        assert set(c.mutants) <= set(mutants.MUTANTS), c.id
        if c in PROOFS:
            assert bool(c.mutants) != bool(c.unplanted), c.id
        else:
            assert not c.mutants and not c.unplanted, c.id


def test_every_planted_wrong_encoding_was_refuted() -> None:
    """results.json records a run of each claim's mutants, each refuted by the claim's query."""
    recorded = results.load()
    for c in PROOFS:
        runs = recorded[c.id].get("mutants", {})
        for name in c.mutants:
            assert runs.get(name, {}).get("outcome") == "refuted", (c.id, name, runs.get(name))


CI_MUTANTS = [(c, name) for c in CI_CLAIMS for name in c.mutants]


@pytest.mark.slow
@pytest.mark.parametrize("claim, name", CI_MUTANTS, ids=[f"{c.id}-{m}" for c, m in CI_MUTANTS])
def test_ci_claims_refute_their_planted_wrong_encodings(claim: claims.Claim, name: str) -> None:
    """The query of each CI claim, rerun with a planted wrong encoding, finds it wrong."""
    with mutants.planted(name):
        outcome = results.run(claim, CI_TIMEOUT)
    assert outcome.status == "refuted", (outcome.status, outcome.reason)
