"""The conformance harness: run the test vectors against any program speaking JSON lines.

The program is started once. For each selected case the harness writes one request line,
``{"id": CASE, "function": NAME, "input": {...}}``, reads one response line,
``{"id": CASE, "output": ...}`` or ``{"id": CASE, "error": "Kind[: message]"}``, and compares
it with the case: outputs exactly (float bits, so -0.0 != 0.0 and NaN == NaN) unless a
relative tolerance is given; errors by their kind. Each failure is printed with the spec
section and equations the case tests; the last line is ``N passed, N failed``.

The program is spoken to through a :data:`~subgoal_rl.conformance.transport.Transport`;
:class:`~subgoal_rl.conformance.transport.Subprocess` is the one that starts it and bounds the
harness against it (:mod:`subgoal_rl.conformance.transport`). Malformed vector files
and commands are :class:`VectorError` / :class:`ProgramError` (one line, exit code 2 on the
command line).
"""

from __future__ import annotations

import fnmatch
import json
import math
import struct
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from subgoal_rl.conformance import codec
from subgoal_rl.conformance.cases import SUITES
from subgoal_rl.conformance.transport import SHOW, ProgramError, Transport, Unreadable
from subgoal_rl.errors import SubgoalRLError


class VectorError(SubgoalRLError):
    """A vector directory or selection that cannot be used (missing file, no such case)."""


@dataclass(frozen=True)
class Outcome:
    """The result of one case: ``problem`` is None when it passed."""

    record: dict[str, Any]
    problem: str | None
    got: Any = None

    @property
    def name(self) -> str:
        """The case name."""
        return str(self.record["manifest"]["case"])


def load(
    directory: Path, suites: Sequence[str] = (), cases: Sequence[str] = ()
) -> list[dict[str, Any]]:
    """The vector records of the selected suites and cases, in file order.

    Args:
        directory: the vector directory (default ``subgoal_rl/conformance/vectors``).
        suites: suite names to keep (all if empty).
        cases: case names or glob patterns (``d_circ.*``) to keep (all if empty).

    Returns:
        The records as stored (not decoded).

    Raises:
        VectorError: an unknown suite, a missing file, or a selection that matches nothing.
    """
    unknown = sorted(set(suites) - set(SUITES))
    if unknown:
        raise VectorError(f"unknown suite(s) {unknown}; the suites are {list(SUITES)}")
    records: list[dict[str, Any]] = []
    for suite in suites or SUITES:
        records.extend(_read_suite(directory / f"{suite}.json"))
    if cases:
        records = [
            r
            for r in records
            if any(fnmatch.fnmatchcase(r["manifest"]["case"], pattern) for pattern in cases)
        ]
    if not records:
        raise VectorError(f"no case matches suites {list(suites)} and cases {list(cases)}")
    return records


MAX_VECTOR_FILE = 64 * 1024 * 1024
"""The largest vector file the harness reads (64 MiB; the largest written today, the
extensions suite, is about 0.75 MB), checked before it is read."""


def _read_suite(path: Path) -> list[dict[str, Any]]:
    """The cases of one vector file, each checked to be a case (not decoded).

    Raises:
        VectorError: a missing or unreadable file, one over :data:`MAX_VECTOR_FILE` bytes,
            not JSON, no ``cases`` list, or a case
            without ``manifest.case``, ``manifest.function``, ``manifest.suite``, ``input``
            and one of ``output`` or ``error``.
    """
    if not path.is_file():
        raise VectorError(
            f"{path}: no such vector file (give the directory with --vectors, or write it "
            "with `subgoal-rl vectors generate`)"
        )
    try:
        size = path.stat().st_size
        if size > MAX_VECTOR_FILE:
            raise VectorError(
                f"{path}: not a vector file: {size} bytes, more than the {MAX_VECTOR_FILE} "
                "the harness reads (MAX_VECTOR_FILE)"
            )
        data = json.loads(path.read_text(encoding="utf-8"))
    except VectorError:
        raise
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise VectorError(f"{path}: not a vector file: {str(exc)[:SHOW]}") from None
    cases = data.get("cases") if isinstance(data, dict) else None
    if not isinstance(cases, list):
        raise VectorError(f"{path}: not a vector file: no 'cases' list")
    for k, record in enumerate(cases):
        problem = _record_problem(record)
        if problem:
            raise VectorError(f"{path}: case {k + 1} is malformed: {problem}")
    return cases


def _record_problem(record: object) -> str | None:
    """What is wrong with a stored case, or None."""
    if not isinstance(record, dict):
        return "not an object"
    manifest = record.get("manifest")
    if not isinstance(manifest, dict):
        return "no 'manifest' object"
    for key in ("case", "function", "suite", "description"):
        if not isinstance(manifest.get(key), str):
            return f"no string 'manifest.{key}'"
    for key in ("equations", "interpretations", "spec", "catches"):
        if not isinstance(manifest.get(key), list):
            return f"'manifest.{key}' is not a list"
    if "input" not in record:
        return f"{manifest['case']}: no 'input'"
    if ("output" in record) == ("error" in record):
        return f"{manifest['case']}: not exactly one of 'output' and 'error'"
    if "error" in record and not isinstance(record["error"], str):
        return f"{manifest['case']}: 'error' is not a string"
    return None


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def _show(value: Any) -> str:
    """At most about :data:`SHOW` characters of a value as encoded JSON, read lazily."""
    text = ""
    for piece in _pieces(value, 0):
        text += piece
        if len(text) > SHOW:
            return text[:SHOW] + "..."
    return text


def _pieces(value: Any, depth: int) -> Iterator[str]:
    """The encoded JSON text of a value, in pieces, so a large value is never walked whole."""
    if depth > codec.MAX_DEPTH:
        yield "..."
    elif isinstance(value, list | tuple):
        yield "["
        for k, item in enumerate(value):
            yield ", " if k else ""
            yield from _pieces(item, depth + 1)
        yield "]"
    elif isinstance(value, dict):
        yield "{"
        for k, (key, item) in enumerate(value.items()):
            yield (", " if k else "") + json.dumps(str(key)) + ": "
            yield from _pieces(item, depth + 1)
        yield "}"
    else:
        try:
            yield json.dumps(codec.encode(value))
        except SubgoalRLError:
            yield repr(value)


def _same_float(expected: float, got: float, rel_tol: float) -> bool:
    if math.isnan(expected) or math.isnan(got):
        return math.isnan(expected) and math.isnan(got)
    if _bits(expected) == _bits(got):
        return True
    return rel_tol > 0.0 and math.isclose(expected, got, rel_tol=rel_tol, abs_tol=0.0)


class BareNumber(str):
    """A JSON number with a fraction or exponent in a response: floats must be tagged."""


def _kind(value: Any) -> str:
    if isinstance(value, BareNumber):
        return "bare JSON number"
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, float):
        return "float"
    if isinstance(value, int):
        return "int"
    if isinstance(value, codec.U64):
        return "u64"
    if value is None:
        return "null"
    return type(value).__name__


def difference(expected: Any, got: Any, rel_tol: float = 0.0, path: str = "output") -> str | None:
    """The first difference between two decoded values, or None if they match.

    Types must agree (a float is ``{"float": ...}``, never a bare JSON number; bool is not
    int); floats compare by their bits unless ``rel_tol`` > 0; lists by length and items;
    objects by their keys and values.

    Args:
        expected: the decoded expected value.
        got: the decoded value the program answered.
        rel_tol: the relative tolerance for floats (0: exact).
        path: where these values sit in the output, for the message.

    Returns:
        ``"at PATH: ..."`` describing the first difference, or None.
    """
    if _kind(expected) != _kind(got):
        hint = ' (floats are {"float": TEXT})' if _kind(expected) == "float" else ""
        return f"at {path}: expected a {_kind(expected)}{hint}, got {_kind(got)} {_show(got)}"
    if isinstance(expected, float):
        if _same_float(expected, got, rel_tol):
            return None
        return f"at {path}: expected {expected!r}, got {got!r}"
    if isinstance(expected, list):
        if len(expected) != len(got):
            return f"at {path}: expected {len(expected)} items, got {len(got)}"
        for k, (e, g) in enumerate(zip(expected, got, strict=True)):
            found = difference(e, g, rel_tol, f"{path}[{k}]")
            if found:
                return found
        return None
    if isinstance(expected, dict):
        if set(expected) != set(got):
            return f"at {path}: expected keys {sorted(expected)}, got {sorted(got)}"
        for key in sorted(expected):
            found = difference(expected[key], got[key], rel_tol, f"{path}.{key}")
            if found:
                return found
        return None
    return None if expected == got else f"at {path}: expected {_show(expected)}, got {_show(got)}"


def error_kind(text: object) -> str:
    """The kind of an error response: the text before the first ':' (stripped)."""
    return str(text).split(":", 1)[0].strip()


LATE = "the timeout passed while the answer was judged"
"""The problem of a case whose answer came in time but could not be judged before the timeout."""


def judge(
    record: dict[str, Any], response_line: str, rel_tol: float = 0.0, deadline: float = math.inf
) -> Outcome:
    """Compare one response line with its case.

    Args:
        record: the stored case.
        response_line: the line the program answered.
        rel_tol: the relative tolerance for floats.
        deadline: the ``time.monotonic()`` instant by which the case must be judged.

    Returns:
        The outcome (problem None if the case passed; :data:`LATE` past the deadline).
    """
    name = record["manifest"]["case"]
    if isinstance(response_line, Unreadable):
        return Outcome(record, str(response_line))
    if time.monotonic() > deadline:
        return Outcome(record, LATE)
    try:
        response = json.loads(
            response_line, parse_float=BareNumber, parse_constant=codec.reject_constant
        )
    except (ValueError, RecursionError) as exc:  # JSONDecodeError, or an int of > 4300 digits
        reason = str(exc)[:SHOW] or type(exc).__name__
        return Outcome(record, f"the response is not JSON ({reason}): {response_line[:SHOW]!r}")
    if time.monotonic() > deadline:
        return Outcome(record, LATE)
    if not isinstance(response, dict) or response.get("id") != name:
        return Outcome(
            record, f"the response is not {{'id': {name!r}, ...}}: {response_line[:SHOW]!r}"
        )
    if "error" in response:
        if not isinstance(response["error"], str):
            return Outcome(record, f"the error must be a string, got {_show(response['error'])}")
        got_kind = error_kind(response["error"])
        if "error" in record and got_kind == record["error"]:
            return Outcome(record, None, response["error"])
        want = f"error {record['error']}" if "error" in record else "an output"
        return Outcome(
            record, f"expected {want}, got error {response['error']!r}", response["error"]
        )
    if "output" not in response:
        return Outcome(record, "the response has neither 'output' nor 'error'")
    try:
        got = codec.decode(response["output"], deadline)
    except codec.DeadlineError:
        return Outcome(record, LATE, response["output"])
    except SubgoalRLError as exc:
        return Outcome(record, f"malformed output: {exc}", response["output"])
    if "error" in record:
        return Outcome(record, f"expected error {record['error']}, got an output", got)
    return Outcome(record, difference(codec.decode(record["output"]), got, rel_tol), got)


def run(
    records: Iterable[dict[str, Any]],
    transport: Transport,
    rel_tol: float = 0.0,
    timeout: float = math.inf,
) -> list[Outcome]:
    """Send every case to the program and judge the answers.

    Once the program has exited or timed out, the remaining cases fail without being sent.

    Args:
        records: the stored cases.
        transport: sends one request line and returns the response line.
        rel_tol: the relative tolerance for floats.
        timeout: seconds each case may take, from sending its request to its judged answer (the
            transport bounds its own wait for the answer).

    Returns:
        One outcome per case, in order.
    """
    outcomes: list[Outcome] = []
    dead: str | None = None
    for record in records:
        if dead is not None:
            outcomes.append(Outcome(record, f"not run: {dead}"))
            continue
        manifest = record["manifest"]
        request = {
            "id": manifest["case"],
            "function": manifest["function"],
            "input": record["input"],
        }
        start = time.monotonic()
        try:
            line = transport(json.dumps(request, separators=(",", ":")))
        except ProgramError as exc:
            dead = str(exc)
            outcomes.append(Outcome(record, dead))
            continue
        outcomes.append(judge(record, line, rel_tol, start + timeout))
    return outcomes


def report(outcomes: Sequence[Outcome], out: TextIO, *, verbose: bool = False) -> int:
    """Print every failure (and with ``verbose`` every pass), then ``N passed, N failed``.

    Returns:
        The number of failed cases.
    """
    failed = 0
    for outcome in outcomes:
        manifest = outcome.record["manifest"]
        if outcome.problem is None:
            if verbose:
                print(f"pass {outcome.name}", file=out)
            continue
        failed += 1
        equations = ", ".join(manifest["equations"]) or "none"
        expected = (
            f"error {outcome.record['error']}"
            if "error" in outcome.record
            else _show(codec.decode(outcome.record["output"]))
        )
        print(f"FAIL {outcome.name}  [{manifest['suite']}]", file=out)
        print(f"  what:     {manifest['description']}", file=out)
        print(
            f"  spec:     {', '.join(manifest['spec'])}; equations {equations}; "
            f"{', '.join(manifest['interpretations']) or 'no interpretation'}",
            file=out,
        )
        print(f"  input:    {_show(codec.decode(outcome.record['input']))}", file=out)
        print(f"  expected: {expected}", file=out)
        print(f"  got:      {_show(outcome.got)}", file=out)
        print(f"  problem:  {outcome.problem}", file=out)
    print(f"{len(outcomes) - failed} passed, {failed} failed", file=out)
    return failed
