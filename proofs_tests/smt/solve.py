"""Run one claim through z3: a proof (the negation is unsat), a counterexample, or unknown."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import z3

from proofs_tests.smt import fp


@dataclass(frozen=True)
class Outcome:
    """What one check found.

    ``status`` is ``"proven"`` (z3 says the negation is unsat, or an enumeration covered
    every case), ``"refuted"`` (a counterexample, in ``witness`` as hex floats or values) or
    ``"unknown"`` (timeout or the solver gave up, ``reason`` says which). A claim decided in
    pieces (:func:`pieces`) has each piece's seconds in ``pieces``, in the order run.
    """

    status: str
    seconds: float
    witness: dict[str, str] = field(default_factory=dict)
    reason: str = ""
    pieces: dict[str, float] = field(default_factory=dict)


def hexf(x: float) -> str:
    """A float as Python's ``float.hex`` (exact, readable by ``float.fromhex``)."""
    return x.hex()


SOLVERS = ("z3", "bitwuzla")
FP_LOGICS = ("QF_FP", "QF_FPBV")
"""The logics that bitwuzla decides too (it has no reals or integers)."""
solver_choice: str | None = None
"""Set by the runner's ``--solver``: decide every binary64 claim with this solver."""


def prove(
    claim: z3.BoolRef,
    assumptions: Sequence[z3.BoolRef],
    shown: dict[str, z3.ExprRef],
    timeout: float,
    logic: str | None = "QF_FP",
    solver: str = "z3",
) -> Outcome:
    """Prove ``assumptions => claim`` for every assignment, or return a counterexample.

    Args:
        claim: the property.
        assumptions: the domain of the inputs.
        shown: the terms to report in a counterexample (binary64 terms as hex floats, other
            terms as z3 prints them).
        timeout: seconds for the solver.
        logic: the SMT-LIB logic to specialise z3 to (None: z3's default).
        solver: ``"z3"``, or ``"bitwuzla"`` for the binary64 claims that z3 does not decide
            in time (the same formula, handed over as SMT-LIB 2).
    """
    if logic in FP_LOGICS and solver_choice is not None:
        solver = solver_choice
    outcome = _decide(claim, assumptions, shown, timeout, logic, solver)
    if outcome.status != "proven" or not assumptions:
        return outcome
    # A proof over an empty domain proves nothing: the domain must have a member.
    inhabited = _decide(z3.BoolVal(False), assumptions, {}, timeout, logic, solver)
    if inhabited.status == "refuted":
        return Outcome("proven", outcome.seconds + inhabited.seconds)
    return Outcome("unknown", outcome.seconds + inhabited.seconds,
                   reason="the domain may be empty (vacuous proof)")


def _decide(
    claim: z3.BoolRef,
    assumptions: Sequence[z3.BoolRef],
    shown: dict[str, z3.ExprRef],
    timeout: float,
    logic: str | None,
    solver_name: str,
) -> Outcome:
    if solver_name == "bitwuzla":
        return _bitwuzla(claim, assumptions, shown, timeout)
    solver = z3.SolverFor(logic) if logic else z3.Solver()
    solver.set("timeout", max(1, int(timeout * 1000)))
    solver.add(*assumptions)
    solver.add(z3.Not(claim))
    start = time.perf_counter()
    result = solver.check()
    seconds = time.perf_counter() - start
    if result == z3.unsat:
        return Outcome("proven", seconds)
    if result == z3.sat:
        model = solver.model()
        return Outcome("refuted", seconds, {k: _show(v, model) for k, v in shown.items()})
    return Outcome("unknown", seconds, reason=str(solver.reason_unknown()))


def _bitwuzla(
    claim: z3.BoolRef,
    assumptions: Sequence[z3.BoolRef],
    shown: dict[str, z3.ExprRef],
    timeout: float,
) -> Outcome:
    import bitwuzla as bz

    formula = z3.Solver()
    formula.add(*assumptions)
    formula.add(z3.Not(claim))
    options = bz.Options()
    options.set(bz.Option.PRODUCE_MODELS, True)
    options.set(bz.Option.TIME_LIMIT_PER, max(1, int(timeout * 1000)))
    parser = bz.Parser(bz.TermManager(), options)
    start = time.perf_counter()
    parser.parse(formula.to_smt2().replace("(check-sat)", ""), True, False)
    solver = parser.bitwuzla()
    result = solver.check_sat()
    seconds = time.perf_counter() - start
    if result == bz.Result.UNSAT:
        return Outcome("proven", seconds)
    if result != bz.Result.SAT:
        return Outcome("unknown", seconds, reason="timeout")
    fixed = []
    for fun in parser.get_declared_funs():
        bits = "".join(solver.get_value(fun).value(2))
        value = z3.BitVecVal(int(bits, 2), len(bits))
        if fun.sort().is_fp():
            fixed.append(fp.var(fun.symbol()) == z3.fpBVToFP(value, fp.F64))
        else:
            fixed.append(z3.BitVec(fun.symbol(), len(bits)) == value)
    # z3 confirms the counterexample: the formula with bitwuzla's values must be satisfiable.
    confirm = z3.Solver()
    confirm.add(*assumptions, z3.Not(claim), *fixed)
    if confirm.check() != z3.sat:
        return Outcome("unknown", seconds, reason="z3 does not confirm bitwuzla's model")
    model = confirm.model()
    return Outcome("refuted", seconds, {k: _show(v, model) for k, v in shown.items()})


def _show(term: z3.ExprRef, model: z3.ModelRef) -> str:
    if isinstance(term, z3.FPRef):
        return hexf(fp.to_float(term, model))
    return str(model.eval(term, model_completion=True))


def versions() -> dict[str, str]:
    """The solvers' versions, as recorded with every proof."""
    out = {"z3": str(z3.get_version_string())}
    try:
        import bitwuzla as bz

        out["bitwuzla"] = str(bz.version())
    except ImportError:
        out["bitwuzla"] = "not installed"
    return out


def all_of(outcomes: Sequence[Outcome]) -> Outcome:
    """Combine the cases of one claim: proven iff every case is; else the first failure."""
    seconds = sum(o.seconds for o in outcomes)
    for o in outcomes:
        if o.status != "proven":
            return Outcome(o.status, seconds, o.witness, o.reason)
    return Outcome("proven", seconds)


def pieces(named: Sequence[tuple[str, Callable[[], Outcome]]]) -> Outcome:
    """A claim split into pieces that cover its domain: proven iff every piece is.

    The pieces run in order and the first one not proven stops the run (its witness or reason
    is the outcome's, with ``piece`` naming it).

    Args:
        named: (name, the query of the piece) pairs.

    Returns:
        The combined outcome, with every piece's seconds in ``pieces``.
    """
    times: dict[str, float] = {}
    for name, run in named:
        o = run()
        times[name] = round(o.seconds, 2)
        if o.status != "proven":
            return Outcome(o.status, sum(times.values()), {"piece": name, **o.witness},
                           o.reason, times)
    return Outcome("proven", sum(times.values()), pieces=times)


def enumerate_cases(
    cases: Sequence[object], check: Callable[[object], dict[str, str] | None]
) -> Outcome:
    """An exhaustive enumeration: proven iff ``check`` returns None on every case.

    ``check`` returns a witness (the failing case, described) or None.
    """
    start = time.perf_counter()
    for case in cases:
        witness = check(case)
        if witness is not None:
            return Outcome("refuted", time.perf_counter() - start, witness)
    return Outcome("proven", time.perf_counter() - start)

