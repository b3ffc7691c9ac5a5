"""Run the register of claims: ``python -m proofs_tests.smt [--claim P-n] [--timeout S]``.

Prints one line per claim (id, register status, what the check found, seconds, method, and
``ok``, ``DIFFERS`` when the solver decided against the register or ``TIMEOUT`` when it did not
decide in time) and a summary; exits 1 unless every line is ``ok``. ``--ci`` runs only the
claims marked for CI; ``--mutants`` runs each claim's planted wrong encodings, each of which
must be refuted; ``--record`` stores the outcomes in ``results.json``, from which
``docs/proofs.md`` is generated (``python -m proofs_tests.smt.report --write``).
"""

from __future__ import annotations

import argparse
import sys

from proofs_tests.smt import claims, mutants, results, solve


def verdict(outcome: solve.Outcome, expected: str) -> str:
    """``ok`` when the outcome is the expected one; ``TIMEOUT`` when the solver ran out of time
    (or gave up) before deciding; ``DIFFERS`` when it decided the other way."""
    if outcome.status == expected:
        return "ok"
    return "TIMEOUT" if outcome.status == "unknown" else "DIFFERS"


def _run_claim(claim: claims.Claim, args: argparse.Namespace) -> str:
    outcome = results.run(claim, args.timeout, args.solver)
    mark = verdict(outcome, claim.expected)
    print(f"{claim.id:<6} {claim.label:<22} {outcome.status:<8} {outcome.seconds:9.2f} s  "
          f"{results.solver_of(claim, args.solver):<9} {mark}"
          + (f"  {outcome.witness or outcome.reason}" if mark != "ok" else ""), flush=True)
    if args.record:
        results.store({claim.id: results.entry(claim, outcome, args.solver)})
    return mark


def _run_mutants(claim: claims.Claim, args: argparse.Namespace) -> list[str]:
    marks, recorded = [], {}
    for name in claim.mutants:
        with mutants.planted(name):
            outcome = results.run(claim, args.timeout, args.solver)
        mark = verdict(outcome, "refuted")
        marks.append(mark)
        recorded[name] = {"outcome": outcome.status, "seconds": round(outcome.seconds, 2)}
        print(f"{claim.id:<6} planted {name:<30} {outcome.status:<8} {outcome.seconds:9.2f} s"
              f"  {mark}", flush=True)
    if args.record and recorded:
        results.store_mutants(claim.id, recorded)
    return marks


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit code."""
    parser = argparse.ArgumentParser(prog="python -m proofs_tests.smt", description=__doc__)
    parser.add_argument("--claim", action="append", default=[], metavar="P-n",
                        help="run only this claim (repeatable; default: every claim)")
    parser.add_argument("--timeout", type=float, default=600.0,
                        help="seconds per solver query (default 600)")
    parser.add_argument("--ci", action="store_true", help="only the claims marked for CI")
    parser.add_argument("--solver", choices=solve.SOLVERS,
                        help="decide every binary64 query with this solver instead of the "
                             "claim's own")
    parser.add_argument("--mutants", action="store_true",
                        help="run each claim's planted wrong encodings instead: each must be "
                             "refuted")
    parser.add_argument("--record", action="store_true",
                        help="store the outcomes in proofs_tests/smt/results.json")
    args = parser.parse_args(argv)
    unknown = [c for c in args.claim if c not in claims.BY_ID]
    if unknown:
        parser.error(f"no such claim {unknown[0]}; the register has P-1 .. P-{len(claims.CLAIMS)}")
    selected = [claims.BY_ID[c] for c in args.claim] if args.claim else list(claims.CLAIMS)
    if args.ci:
        selected = [c for c in selected if c.ci]
    runnable = [c for c in selected if c.check is not None]
    marks: list[str] = []
    for claim in runnable:
        if args.mutants:
            marks += _run_mutants(claim, args)
        else:
            marks.append(_run_claim(claim, args))
    print(f"{marks.count('ok')} agree with the register, {marks.count('DIFFERS')} differ, "
          f"{marks.count('TIMEOUT')} not decided in {args.timeout:g} s; "
          f"{len(selected) - len(runnable)} claims are sampled only (checked)")
    return 0 if all(m == "ok" for m in marks) else 1


if __name__ == "__main__":
    sys.exit(main())
