"""Run the register of claims: ``python -m proofs_tests.smt [--claim P-n] [--timeout S]``.

Prints one line per claim (id, register status, what the check found, seconds, method) and a
summary; exits 1 if any check disagrees with the register (a timeout disagrees too). ``--ci``
runs only the claims marked for CI; ``--record`` stores the outcomes in ``results.json``, from
which ``docs/proofs.md`` is generated (``python -m proofs_tests.smt.report --write``).
"""

from __future__ import annotations

import argparse
import sys

from proofs_tests.smt import claims, results, solve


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
    failures = 0
    for claim in runnable:
        outcome = results.run(claim, args.timeout, args.solver)
        agrees = outcome.status == claim.expected
        failures += not agrees
        mark = "ok" if agrees else "DIFFERS"
        print(f"{claim.id:<6} {claim.label:<22} {outcome.status:<8} {outcome.seconds:9.2f} s  "
              f"{results.solver_of(claim, args.solver):<9} {mark}"
              + (f"  {outcome.witness}" if outcome.witness and not agrees else ""), flush=True)
        if args.record:
            results.store({claim.id: results.entry(claim, outcome, args.solver)})
    checked = len(selected) - len(runnable)
    print(f"{len(runnable) - failures} agree with the register, {failures} differ; "
          f"{checked} claims are sampled only (checked)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
