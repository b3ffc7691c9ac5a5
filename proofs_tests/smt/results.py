"""Running one claim, and the record of the last run of each (``results.json``)."""

from __future__ import annotations

import datetime
import json
import platform
from pathlib import Path
from typing import Any

from proofs_tests.smt import solve
from proofs_tests.smt.claims import Claim
from proofs_tests.smt.solve import Outcome

RESULTS = Path(__file__).with_name("results.json")


def solver_of(claim: Claim, override: str | None) -> str:
    """The solver that decides the claim's binary64 queries."""
    if claim.method == "enumeration":
        return "python"
    if claim.method in solve.FP_LOGICS:
        return override or claim.solver
    return "z3"


def run(claim: Claim, timeout: float, override: str | None = None) -> Outcome:
    """Decide one claim with its own solver (or ``override``)."""
    assert claim.check is not None
    solve.solver_choice = solver_of(claim, override) if claim.method in solve.FP_LOGICS else None
    try:
        return claim.check(timeout)
    finally:
        solve.solver_choice = None


def entry(claim: Claim, outcome: Outcome, override: str | None = None) -> dict[str, Any]:
    """The record of one run: outcome, time, solver and version, date, witness."""
    solver = solver_of(claim, override)
    versions = solve.versions()
    return {
        "outcome": outcome.status,
        "seconds": round(outcome.seconds, 2),
        "solver": solver,
        "solver_version": versions.get(solver, platform.python_version()),
        "date": datetime.date.today().isoformat(),
        "witness": outcome.witness,
        **({"pieces": outcome.pieces} if outcome.pieces else {}),
    }


def load() -> dict[str, dict[str, Any]]:
    """The recorded runs, by claim id."""
    if not RESULTS.exists():
        return {}
    data: dict[str, dict[str, Any]] = json.loads(RESULTS.read_text(encoding="utf-8"))
    return data


def store(new: dict[str, dict[str, Any]]) -> None:
    """Merge ``new`` into ``results.json`` (ids in register order; a claim's recorded mutant
    runs are kept when its own run is stored again)."""
    old = load()
    merged = {**old, **{k: {**v, **_mutants_of(old.get(k, {}))} for k, v in new.items()}}
    ordered = dict(sorted(merged.items(), key=lambda kv: int(kv[0].split("-")[1])))
    RESULTS.write_text(json.dumps(ordered, indent=1) + "\n", encoding="utf-8")


def _mutants_of(run: dict[str, Any]) -> dict[str, Any]:
    return {"mutants": run["mutants"]} if "mutants" in run else {}


def store_mutants(claim_id: str, runs: dict[str, dict[str, Any]]) -> None:
    """Record the planted wrong encodings' runs of one claim (``{name: {outcome, seconds}}``)."""
    data = load()
    data.setdefault(claim_id, {})["mutants"] = runs
    ordered = dict(sorted(data.items(), key=lambda kv: int(kv[0].split("-")[1])))
    RESULTS.write_text(json.dumps(ordered, indent=1) + "\n", encoding="utf-8")
