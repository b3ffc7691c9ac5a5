"""The conformance harness: run the test vectors against any program speaking JSON lines.

The program is started once. For each selected case the harness writes one request line,
``{"id": CASE, "function": NAME, "input": {...}}``, reads one response line,
``{"id": CASE, "output": ...}`` or ``{"id": CASE, "error": "Kind[: message]"}``, and compares
it with the case: outputs exactly (float bits, so -0.0 != 0.0 and NaN == NaN) unless a
relative tolerance is given; errors by their kind. Each failure is printed with the spec
section and equations the case tests; the last line is ``N passed, N failed``.
"""

from __future__ import annotations

import contextlib
import fnmatch
import json
import math
import queue
import shlex
import struct
import subprocess
import threading
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from subgoal_rl.conformance import codec
from subgoal_rl.conformance.cases import SUITES
from subgoal_rl.errors import SubgoalRLError

Transport = Callable[[str], str]
"""Send one request line, return the response line (raises ProgramError if none comes)."""

_SHOW = 240


class ProgramError(SubgoalRLError):
    """The program under test exited, timed out or could not be started."""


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
        directory: the vector directory (``spec/vectors``).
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
        path = directory / f"{suite}.json"
        if not path.is_file():
            raise VectorError(f"{path}: no such vector file (run `subgoal-rl vectors generate`)")
        records.extend(json.loads(path.read_text(encoding="utf-8"))["cases"])
    if cases:
        records = [
            r
            for r in records
            if any(fnmatch.fnmatchcase(r["manifest"]["case"], pattern) for pattern in cases)
        ]
    if not records:
        raise VectorError(f"no case matches suites {list(suites)} and cases {list(cases)}")
    return records


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def _show(value: Any) -> str:
    text = json.dumps(codec.encode(value)) if _encodable(value) else repr(value)
    return text if len(text) <= _SHOW else text[:_SHOW] + f"... ({len(text)} chars)"


def _encodable(value: Any) -> bool:
    try:
        codec.encode(value)
    except SubgoalRLError:
        return False
    return True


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


def judge(record: dict[str, Any], response_line: str, rel_tol: float = 0.0) -> Outcome:
    """Compare one response line with its case.

    Args:
        record: the stored case.
        response_line: the line the program answered.
        rel_tol: the relative tolerance for floats.

    Returns:
        The outcome (problem None if the case passed).
    """
    name = record["manifest"]["case"]
    try:
        response = json.loads(response_line, parse_float=BareNumber)
    except json.JSONDecodeError as exc:
        return Outcome(record, f"the response is not JSON ({exc}): {response_line[:_SHOW]!r}")
    if not isinstance(response, dict) or response.get("id") != name:
        return Outcome(
            record, f"the response is not {{'id': {name!r}, ...}}: {response_line[:_SHOW]}"
        )
    if "error" in response:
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
        got = codec.decode(response["output"])
    except SubgoalRLError as exc:
        return Outcome(record, f"malformed output: {exc}", response["output"])
    if "error" in record:
        return Outcome(record, f"expected error {record['error']}, got an output", got)
    return Outcome(record, difference(codec.decode(record["output"]), got, rel_tol), got)


def run(
    records: Iterable[dict[str, Any]], transport: Transport, rel_tol: float = 0.0
) -> list[Outcome]:
    """Send every case to the program and judge the answers.

    Once the program has exited or timed out, the remaining cases fail without being sent.

    Args:
        records: the stored cases.
        transport: sends one request line and returns the response line.
        rel_tol: the relative tolerance for floats.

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
        try:
            line = transport(json.dumps(request, separators=(",", ":")))
        except ProgramError as exc:
            dead = str(exc)
            outcomes.append(Outcome(record, dead))
            continue
        outcomes.append(judge(record, line, rel_tol))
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


class Subprocess:
    """A program started once, spoken to over its stdin and stdout (a :data:`Transport`)."""

    def __init__(self, command: str, timeout: float, cwd: Path | None = None) -> None:
        """Start ``command`` (split like a shell would, not run by one).

        Raises:
            ProgramError: the command cannot be started.
        """
        self.command = command
        self.timeout = timeout
        try:
            self._proc = subprocess.Popen(
                shlex.split(command),
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
                encoding="utf-8",
                bufsize=1,
                cwd=cwd,
            )
        except (OSError, ValueError) as exc:
            raise ProgramError(f"cannot start {command!r}: {exc}") from None
        self._lines: queue.Queue[str | None] = queue.Queue()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self._proc.stdout is not None
        for line in self._proc.stdout:
            self._lines.put(line)
        self._lines.put(None)

    def __call__(self, line: str) -> str:
        """Send one request line and wait for the response line.

        Raises:
            ProgramError: the program exited or did not answer within the timeout.
        """
        assert self._proc.stdin is not None
        try:
            self._proc.stdin.write(line + "\n")
            self._proc.stdin.flush()
        except (BrokenPipeError, OSError):
            raise ProgramError(f"the program exited (code {self._proc.wait()})") from None
        try:
            answer = self._lines.get(timeout=self.timeout)
        except queue.Empty:
            self._proc.kill()
            raise ProgramError(
                f"no answer within {self.timeout} s; the program was stopped"
            ) from None
        if answer is None:
            raise ProgramError(f"the program exited (code {self._proc.wait()})")
        return answer

    def close(self) -> int:
        """Close the program's stdin, wait for it to exit and release its pipes.

        Returns:
            The program's exit code (it is killed if it does not exit within the timeout).
        """
        if self._proc.stdin is not None and not self._proc.stdin.closed:
            with contextlib.suppress(OSError):
                self._proc.stdin.close()
        try:
            code = self._proc.wait(timeout=self.timeout)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            code = self._proc.wait()
        self._reader.join(timeout=self.timeout)
        if self._proc.stdout is not None:
            self._proc.stdout.close()
        return code
