"""The conformance harness, the reference program, the JavaScript port and broken variants.

Checks: the reference conformance program and the Node port pass every vector of every suite;
four deliberately wrong readings of the spec (highest-index argmax ties, the preconditions (9)
skipped, d° = (1/c_i) m instead of m / c_i, the update order upstream first) each fail every
case built to catch them, for the rule and not by crashing; the harness compares exactly
(float bits, types), reports each failure with its spec section and equations, ends with
``N passed, N failed`` and exits 1 on a failure; a program that dies or hangs fails its cases.
"""

from __future__ import annotations

import io
import json
import math
import shlex
import shutil
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given
from hypothesis import strategies as st

from subgoal_rl import cli, loop
from subgoal_rl import equations as eq
from subgoal_rl.conformance import codec, functions, harness, reference
from subgoal_rl.conformance.cases import VARIANTS
from subgoal_rl.graph import SubgoalGraph

from .conftest import REPO

VECTORS = REPO / "spec" / "vectors"
PYTHON = shlex.quote(sys.executable)
REFERENCE = f"{PYTHON} -m subgoal_rl.conformance.reference"
NODE = shutil.which("node")


@pytest.fixture(scope="module")
def records() -> list[dict[str, Any]]:
    """Every committed case."""
    return harness.load(VECTORS)


def in_process(line: str) -> str:
    """The reference program without a subprocess (it sees monkeypatches)."""
    return json.dumps(reference.respond(line))


def failures(outcomes: list[harness.Outcome]) -> dict[str, str]:
    return {o.name: o.problem for o in outcomes if o.problem is not None}


# --- the reference and the port pass everything ------------------------------------------------


def test_reference_program_passes_every_case(records: list[dict[str, Any]]) -> None:
    program = harness.Subprocess(REFERENCE, timeout=600.0, cwd=REPO)
    try:
        outcomes = harness.run(records, program)
    finally:
        assert program.close() == 0
    assert failures(outcomes) == {}
    assert {o.record["manifest"]["suite"] for o in outcomes} == set(harness.SUITES)


@pytest.mark.skipif(NODE is None, reason="node is not installed")
def test_javascript_port_passes_every_case(records: list[dict[str, Any]]) -> None:
    program = harness.Subprocess(f"{NODE} ports/js/main.js", timeout=600.0, cwd=REPO)
    try:
        outcomes = harness.run(records, program)
    finally:
        assert program.close() == 0
    assert failures(outcomes) == {}


# --- broken variants fail the cases built to catch them ---------------------------------------


class _HighestIndexNumpy:
    """numpy, except that argmax resolves ties to the highest index."""

    def __getattr__(self, name: str) -> Any:
        return getattr(np, name)

    @staticmethod
    def argmax(values: npt.ArrayLike) -> int:
        a = np.asarray(values)
        return int(a.size - 1 - np.argmax(a[::-1]))


def _highest_index_ties(mp: pytest.MonkeyPatch) -> None:
    mp.setattr(eq, "np", _HighestIndexNumpy())
    mp.setattr(loop, "np", _HighestIndexNumpy())


def _preconditions_skipped(mp: pytest.MonkeyPatch) -> None:
    # (9) itself stays right; the judgements and the control no longer consult it.
    honest = eq.preconditions_hold
    mp.setitem(
        functions.HANDLERS,
        "preconditions_hold",
        lambda inp: honest(inp["q_i"], inp["q_tilde_i"]),
    )
    mp.setattr(eq, "preconditions_hold", lambda q_i, q_tilde_i, *, check=True: True)


def _reciprocal_d_circ(mp: pytest.MonkeyPatch) -> None:
    honest = eq.d_circ

    def d_circ(q_i: Any, q_tilde_i: Any, c_i: float, *, check: bool = True) -> float:
        honest(q_i, q_tilde_i, c_i, check=check)  # the same input checks
        m = honest(np.asarray(q_i, float), np.asarray(q_tilde_i, float), 1.0)  # m / 1.0 == m
        return math.inf if c_i == 0.0 or math.isinf(m) else (1.0 / c_i) * m

    mp.setattr(eq, "d_circ", d_circ)


def _upstream_first(mp: pytest.MonkeyPatch) -> None:
    honest_order = SubgoalGraph.update_order
    honest_delta = functions.default_delta

    def delta(graph: SubgoalGraph) -> tuple[float, ...]:
        with pytest.MonkeyPatch.context() as inner:
            inner.setattr(SubgoalGraph, "update_order", honest_order)
            return honest_delta(graph)

    mp.setattr(SubgoalGraph, "update_order", lambda self: tuple(reversed(honest_order(self))))
    mp.setattr(functions, "default_delta", delta)


BREAK: dict[str, Callable[[pytest.MonkeyPatch], None]] = {
    "highest-index-ties": _highest_index_ties,
    "preconditions-skipped": _preconditions_skipped,
    "reciprocal-d-circ": _reciprocal_d_circ,
    "upstream-first": _upstream_first,
}


def test_every_variant_is_implemented() -> None:
    assert set(BREAK) == set(VARIANTS)


@pytest.fixture(params=VARIANTS)
def broken(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    """The reference in this process, broken in one way."""
    BREAK[request.param](monkeypatch)
    yield request.param


def test_broken_variant_fails_the_cases_meant_to_catch_it(
    broken: str, records: list[dict[str, Any]]
) -> None:
    meant = [r for r in records if broken in r["manifest"]["catches"]]
    assert meant
    failed = failures(harness.run(meant, in_process))
    assert set(failed) == {r["manifest"]["case"] for r in meant}
    assert not [p for p in failed.values() if "InternalError" in p], failed


def test_broken_variant_still_passes_what_it_does_not_touch(
    broken: str, records: list[dict[str, Any]]
) -> None:
    untouched = [r for r in records if r["manifest"]["function"] in ("splitmix64", "dynamics")]
    assert failures(harness.run(untouched, in_process)) == {}


# --- the comparison -----------------------------------------------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=False)


@given(st.floats(min_value=eq.SMALLEST_NORMAL, max_value=1e300), st.sampled_from([1.0, -1.0]))
def test_a_float_differs_from_its_neighbour(magnitude: float, sign: float) -> None:
    x = sign * magnitude
    other = math.nextafter(x, 0.0)
    assert harness.difference(x, x) is None
    assert harness.difference(x, other) is not None
    assert harness.difference(x, other, rel_tol=1e-9) is None


@given(st.lists(st.lists(finite, min_size=1, max_size=4), min_size=1, max_size=4), st.data())
def test_one_bit_anywhere_is_found(rows: list[list[float]], data: st.DataObject) -> None:
    i = data.draw(st.integers(0, len(rows) - 1))
    j = data.draw(st.integers(0, len(rows[i]) - 1))
    changed = [list(r) for r in rows]
    changed[i][j] = math.nextafter(changed[i][j], -math.inf)
    found = harness.difference({"q": rows}, {"q": changed})
    assert found is not None and found.startswith(f"at output.q[{i}][{j}]:")


def test_types_are_strict() -> None:
    assert harness.difference(1.0, 1) is not None  # a bare JSON number is not a float
    assert harness.difference(1, True) is not None
    assert harness.difference(0, 0.0) is not None
    assert harness.difference(0.0, -0.0) is not None
    assert harness.difference(math.nan, math.nan) is None
    assert harness.difference(math.inf, math.inf, rel_tol=0.5) is None
    assert harness.difference(math.inf, 1e308, rel_tol=0.5) is not None
    assert harness.difference([1], [1, 2]) is not None
    assert harness.difference({"a": 1}, {"b": 1}) is not None
    assert harness.difference(None, 0) is not None


def _record(expected: dict[str, Any]) -> dict[str, Any]:
    manifest = {
        "case": "d_circ.x", "suite": "equations", "function": "d_circ", "equations": ["(15)"],
        "interpretations": ["I-4"], "spec": ["spec/coefficients.md"], "catches": [],
        "description": "an example", "spec_version": "0.1.0",
    }  # fmt: skip
    return {"manifest": manifest, "input": {}, **expected}


@pytest.mark.parametrize(
    ("expected", "response", "passes"),
    [
        ({"output": {"float": "0.5"}}, {"id": "d_circ.x", "output": {"float": "0.5"}}, True),
        ({"output": {"float": "0.5"}}, {"id": "d_circ.x", "output": 0.5}, False),
        ({"output": {"float": "0.5"}}, {"id": "other", "output": {"float": "0.5"}}, False),
        ({"error": "ArrayError"}, {"id": "d_circ.x", "error": "ArrayError: q_i is empty"}, True),
        ({"error": "ArrayError"}, {"id": "d_circ.x", "error": "ParameterError: no"}, False),
        ({"error": "ArrayError"}, {"id": "d_circ.x", "output": {"float": "0.5"}}, False),
        ({"output": {"float": "0.5"}}, {"id": "d_circ.x", "error": "ArrayError"}, False),
        ({"output": {"float": "0.5"}}, {"id": "d_circ.x"}, False),
        ({"output": [1, 1]}, {"id": "d_circ.x", "output": {"runs": [[1, 2]]}}, True),
    ],
)
def test_judge(expected: dict[str, Any], response: dict[str, Any], passes: bool) -> None:
    outcome = harness.judge(_record(expected), json.dumps(response))
    assert (outcome.problem is None) == passes


def test_judge_refuses_lines_that_are_not_json() -> None:
    outcome = harness.judge(_record({"output": 1}), "not json")
    assert outcome.problem is not None and "not JSON" in outcome.problem


def test_report_names_the_spec_and_counts() -> None:
    good = harness.Outcome(_record({"output": 1}), None, 1)
    bad = harness.Outcome(_record({"output": 1}), "at output: expected 1, got 2", 2)
    out = io.StringIO()
    assert harness.report([good, bad, bad], out) == 2
    text = out.getvalue()
    assert "FAIL d_circ.x" in text and "spec/coefficients.md; equations (15); I-4" in text
    assert text.splitlines()[-1] == "1 passed, 2 failed"


# --- programs that misbehave, and the command line ---------------------------------------------


def _program(code: str) -> str:
    return f"{PYTHON} -c {shlex.quote(code)}"


def test_a_program_that_exits_fails_every_case(records: list[dict[str, Any]]) -> None:
    program = harness.Subprocess(_program("pass"), timeout=60.0)
    outcomes = harness.run(records[:3], program)
    program.close()
    assert len(failures(outcomes)) == 3
    assert all("exited" in (o.problem or "") for o in outcomes)


def test_a_program_that_hangs_is_stopped(records: list[dict[str, Any]]) -> None:
    program = harness.Subprocess(_program("import time; time.sleep(3600)"), timeout=0.5)
    outcomes = harness.run(records[:2], program)
    program.close()
    assert "no answer" in (outcomes[0].problem or "")
    assert (outcomes[1].problem or "").startswith("not run")


def test_a_program_that_cannot_start() -> None:
    with pytest.raises(harness.ProgramError):
        harness.Subprocess("/nonexistent/program", timeout=1.0)


def test_the_reference_answers_protocol_errors() -> None:
    assert reference.respond("{").get("error", "").startswith("ProtocolError")
    bad_function = reference.respond(json.dumps({"id": 1, "function": "nope", "input": {}}))
    assert bad_function["id"] == 1 and bad_function["error"].startswith("ProtocolError")
    not_object = reference.respond(json.dumps({"id": 2, "function": "d_circ", "input": [1]}))
    assert not_object["error"].startswith("ProtocolError")
    missing = reference.respond(json.dumps({"id": 3, "function": "d_circ", "input": {}}))
    assert missing["error"].startswith("InternalError: KeyError")


def test_reference_serves_until_the_input_ends() -> None:
    requests = "\n".join(
        json.dumps({"id": k, "function": "flush_to_zero", "input": {"x": codec.encode(x)}})
        for k, x in enumerate([1.0, 1e-310])
    )
    out = io.StringIO()
    assert reference.serve(io.StringIO(requests + "\n\n"), out) == 0
    answers = [json.loads(line) for line in out.getvalue().splitlines()]
    assert answers == [{"id": 0, "output": {"float": "1.0"}}, {"id": 1, "output": {"float": "0.0"}}]


def test_cli_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    ok = ["conformance", "--program", REFERENCE, "--suite", "rng", "--case", "softmax_draw.*"]
    assert cli.main(ok) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "12 passed, 0 failed"
    wrong = _program(
        "import json, sys\n"
        "for line in sys.stdin:\n"
        "    print(json.dumps({'id': json.loads(line)['id'], 'output': 0}), flush=True)\n"
    )
    assert cli.main(["conformance", "--program", wrong, "--case", "softmax_draw.flat*"]) == 1
    out = capsys.readouterr().out
    assert "FAIL softmax_draw.flat_boundary" in out and "spec/randomness.md" in out
    assert out.splitlines()[-1] == "2 passed, 2 failed"
    assert cli.main(["conformance", "--program", REFERENCE, "--case", "no.such.case"]) == 2
    assert cli.main(["conformance", "--program", REFERENCE, "--rel-tol", "-1"]) == 2


def test_vectors_dir_is_the_source_tree() -> None:
    from subgoal_rl.commands.vectors import vectors_dir

    assert vectors_dir().resolve() == VECTORS.resolve()
    assert isinstance(vectors_dir(), Path)
