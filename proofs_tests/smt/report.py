"""``docs/proofs.md``'s register table, generated from the register and the last recorded run.

    python -m proofs_tests.smt.report --write
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from proofs_tests.smt import claims, results

DOC = Path(__file__).resolve().parents[2] / "docs" / "proofs.md"
BEGIN = "<!-- BEGIN GENERATED REGISTER: python -m proofs_tests.smt.report --write -->"
END = "<!-- END GENERATED REGISTER -->"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _evidence(claim: claims.Claim, run: dict[str, Any] | None) -> str:
    if claim.check is None:
        return "samples: " + ", ".join(f"`{t}`" for t in claim.tests)
    if run is None:
        return "not run yet"
    parts = [f"{run['solver']} {run['solver_version']}, {run['seconds']} s ({run['date']})"]
    if run.get("pieces"):
        times = run["pieces"]
        slowest = max(times, key=times.get)
        parts.append(f"{len(times)} pieces (each in results.json), the slowest {slowest} in "
                     f"{times[slowest]} s")
    if run["outcome"] != claim.expected:
        parts.append(f"**last run: {run['outcome']}**")
    if run["witness"]:
        shown = ", ".join(f"{k} = `{v}`" for k, v in run["witness"].items())
        parts.append(("witness: " if claim.expected == "proven" else "counterexample: ") + shown)
    if claim.tests:
        parts.append("test: " + ", ".join(f"`{t}`" for t in claim.tests))
    parts += _planted(claim, run)
    return "; ".join(parts)


def _planted(claim: claims.Claim, run: dict[str, Any]) -> list[str]:
    """The planted wrong encodings of a proven claim and what their last run found."""
    if claim.status == "by construction" or claim.expected != "proven":
        return []
    if not claim.mutants:
        return [f"**no planted wrong encoding**: {claim.unplanted}"]
    recorded = run.get("mutants", {})
    shown = []
    for name in claim.mutants:
        m = recorded.get(name)
        shown.append(f"`{name}` " + (f"{m['outcome']} in {m['seconds']} s" if m else "not run"))
    return ["planted: " + ", ".join(shown)]


def table() -> str:
    """The register as a markdown table (one row per claim)."""
    recorded = results.load()
    rows = [
        "| id | spec | claim | status | domain | method | evidence |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims.CLAIMS:
        rows.append(
            f"| {c.id} | [{c.spec}](../spec/{c.spec}) | {_cell(c.text)} | {c.label} | "
            f"{_cell(c.domain)} | {c.method}{' (CI)' if c.ci and c.check else ''} | "
            f"{_cell(_evidence(c, recorded.get(c.id)))} |"
        )
    return "\n".join(rows)


def counts() -> str:
    """One line: how many claims have each status, and how many proofs can fail."""
    n = {s: sum(c.status == s for c in claims.CLAIMS) for s in claims.STATUSES}
    proofs = [c for c in claims.CLAIMS if c.status in ("proven", "proven for k")]
    planted = sum(bool(c.mutants) for c in proofs)
    return (f"{len(claims.CLAIMS)} claims: {n['proven']} proven, {n['proven for k']} proven for "
            f"a bound, {n['by construction']} by construction (tautologies of their encoding), "
            f"{n['refuted']} refuted, {n['checked']} checked (samples only). Of the "
            f"{len(proofs)} proofs, {planted} refute a planted wrong encoding with the same "
            f"query; {len(proofs) - planted} have none (marked below).")


def render(current: str) -> str:
    """``current`` with the generated block replaced."""
    head, _, rest = current.partition(BEGIN)
    _, _, tail = rest.partition(END)
    return f"{head}{BEGIN}\n{counts()}\n\n{table()}\n{END}{tail}"


def main(argv: list[str]) -> int:
    """``--write`` regenerates the block; otherwise exit 1 if it is stale."""
    current = DOC.read_text(encoding="utf-8")
    fresh = render(current)
    if "--write" in argv:
        DOC.write_text(fresh, encoding="utf-8")
        return 0
    return 0 if fresh == current else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
