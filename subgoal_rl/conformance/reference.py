"""The reference as a conformance program: ``python -m subgoal_rl.conformance.reference``.

It reads one JSON request a line from stdin, ``{"id": ..., "function": ..., "input": {...}}``,
and writes one JSON response a line to stdout, ``{"id": ..., "output": ...}`` or
``{"id": ..., "error": "Kind: message"}``, until stdin ends (``spec/vectors/README.md``).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Mapping, Sequence
from typing import Any, TextIO

from subgoal_rl.conformance import codec
from subgoal_rl.conformance.handlers import HANDLERS
from subgoal_rl.errors import SubgoalRLError


class ProtocolError(SubgoalRLError):
    """A request that is not ``{"id", "function", "input"}`` with a known function."""


def answer(function: str, encoded_input: Any) -> dict[str, Any]:
    """The ``output`` or ``error`` member of the response to one request.

    Args:
        function: the function name.
        encoded_input: the request's ``input`` as parsed JSON (tagged values not decoded).

    Returns:
        ``{"output": <encoded>}``, or ``{"error": "Kind: message"}`` for a documented input
        error (Kind is the exception class name: ParameterError, ArrayError, ...), a
        CodecError of the input included.

    Raises:
        ProtocolError: an unknown function or an input that is not an object.
    """
    handler = HANDLERS.get(function)
    if handler is None:
        raise ProtocolError(f"unknown function {function!r}")
    if not isinstance(encoded_input, dict):
        raise ProtocolError(f"input must be a JSON object, got {encoded_input!r}")
    try:
        return {"output": codec.encode(handler(codec.decode(encoded_input)))}
    except SubgoalRLError as exc:  # a CodecError of the input included (u64 of 2^64)
        return {"error": f"{type(exc).__name__}: {exc}"}


def respond(line: str) -> dict[str, Any]:
    """The response object to one request line (protocol errors become an error response).

    Args:
        line: one JSON request.

    Returns:
        The response, with the request's id (null if it has none).
    """
    try:
        request = json.loads(line)
    except json.JSONDecodeError as exc:
        return {"id": None, "error": f"ProtocolError: not JSON: {exc}"}
    rid = request.get("id") if isinstance(request, Mapping) else None
    try:
        if not isinstance(request, Mapping) or not isinstance(request.get("function"), str):
            raise ProtocolError("a request is {'id': ..., 'function': NAME, 'input': {...}}")
        return {"id": rid, **answer(request["function"], request.get("input"))}
    except SubgoalRLError as exc:
        return {"id": rid, "error": f"{type(exc).__name__}: {exc}"}
    except Exception as exc:  # a bug: report it on its case and keep serving the others
        return {"id": rid, "error": f"InternalError: {type(exc).__name__}: {exc}"}


def serve(stdin: TextIO, stdout: TextIO) -> int:
    """Answer requests line by line until ``stdin`` ends.

    Args:
        stdin: the request stream.
        stdout: the response stream (flushed after every line).

    Returns:
        0.
    """
    for line in stdin:
        if not line.strip():
            continue
        stdout.write(json.dumps(respond(line), separators=(",", ":")) + "\n")
        stdout.flush()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Serve stdin/stdout (no arguments are taken)."""
    if argv:
        print("usage: python -m subgoal_rl.conformance.reference", file=sys.stderr)
        return 2
    return serve(sys.stdin, sys.stdout)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
