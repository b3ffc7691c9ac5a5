"""The conformance harness's transport: the program under test, started once and spoken to
over its stdin and stdout, one JSON line each way.

The harness is bounded against the program it tests. It never blocks on the program: one
thread moves the requests, the answers and the program's stderr through non-blocking pipes,
so a program that never reads, never writes or writes forever cannot hang it, and it holds at
most one answer line (:data:`MAX_LINE` bytes) and the tail of stderr (:data:`STDERR_TAIL`).
A response line that is too long (refused before it is parsed), not UTF-8, not JSON, too deep
or too large once decoded (runs multiplied out) fails its case only; a program that exits is
noticed even when a child of it holds its stdout; the timeout covers each case whole, from
sending the request to judging the answer. When the program is stopped or closed, its whole
process tree is ended (:class:`ProcessTree`): its process group and session, its descendants,
any process that carries its run's token in its environment (:data:`TREE_VARIABLE`), and any
process seen in its tree before, which finds the children that started a new session and lost
their parent.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import selectors
import shlex
import signal
import subprocess
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from subgoal_rl.errors import SubgoalRLError

SHOW = 240
"""The most characters of a value, a response line or the program's stderr quoted in a message."""

Transport = Callable[[str], str]
"""Send one request line, return the response line (raises ProgramError if none comes)."""


class ProgramError(SubgoalRLError):
    """The program under test exited, timed out or could not be started."""


MAX_LINE = 2 * 1024 * 1024
"""The longest response line read (bytes): 11 times the longest answer of the vectors written
as plain lists (191 KB). A longer line fails its case before it is parsed, and the rest of it
is skipped as it comes. Judging a line of this size took at most 2.0 s and 104 MB here (one
of ``[0],`` repeated; the decoder's deadline bounds the time in any case)."""

STDERR_TAIL = 4096
"""The bytes of the program's stderr kept (the last ones), for the message of a failure."""

GRACE = 1.0
"""Seconds to wait for a last line once the program has exited (its output may be in flight)."""

EXIT_WAIT = 10.0
"""The longest :meth:`Subprocess.close` waits (if less than the timeout) for the program to exit
once its stdin is closed, before it ends the program's tree."""

TREE_VARIABLE = "SUBGOAL_RL_CONFORMANCE_RUN"
"""The environment variable set to a fresh token in the program's environment, inherited by
everything it starts: how :class:`ProcessTree` finds a descendant that left its session."""

TRACK_EVERY = 0.5
"""Seconds between two looks at the program's tree while the harness waits for an answer."""

_POLL = 0.05
_CHUNK = 1 << 16
_KILL_ROUNDS = 100


class Unreadable(str):
    """A response line that could not be read as text: not UTF-8, or longer than MAX_LINE.

    The string is the reason; :func:`judge` fails the case with it.
    """


@dataclass(frozen=True)
class _Stat:
    """What /proc/PID/stat says of a process."""

    state: str
    parent: int
    group: int
    session: int
    start: int  # clock ticks after boot: with the pid, it names one process for ever


def _stat(pid: int) -> _Stat | None:
    """The /proc/PID/stat of a process (Linux), or None if it is gone or unreadable."""
    try:
        text = Path(f"/proc/{pid}/stat").read_bytes()
    except OSError:
        return None
    fields = text[text.rfind(b")") + 2 :].split()  # the name before it may hold anything
    try:
        return _Stat(fields[0].decode("ascii"), *(int(fields[k]) for k in (1, 2, 3, 19)))
    except (IndexError, ValueError, UnicodeDecodeError):
        return None


def _carries(pid: int, marker: bytes) -> bool:
    """Whether a process's initial environment holds ``marker`` (``\\0NAME=VALUE\\0``)."""
    try:
        return marker in b"\0" + Path(f"/proc/{pid}/environ").read_bytes()
    except OSError:
        return False


def tree_members(
    root: int, token: str, *, root_alive: bool, known: Mapping[int, int] | None = None
) -> dict[int, int]:
    """The live processes of a program's tree, found in /proc (none where there is no /proc).

    A member is the program itself (while it is not reaped: after that its pid may name
    another process), a process in its process group or session, a process whose environment
    holds ``TREE_VARIABLE=token``, a process of ``known`` with the same start time (one seen
    in the tree before), and every descendant of a member. Zombies are left out: they run
    nothing. The calling process is never a member.

    Args:
        root: the program's pid (the leader of its own session).
        token: the token of :data:`TREE_VARIABLE` given to the program.
        root_alive: whether ``root`` is not yet reaped.
        known: members found before, pid to start time.

    Returns:
        The members, pid to start time.
    """
    try:
        pids = [int(name) for name in os.listdir("/proc") if name.isdigit()]
    except OSError:
        return {}
    stats = {pid: stat for pid in pids if (stat := _stat(pid)) and stat.state not in "ZX"}
    stats.pop(os.getpid(), None)
    marker = f"\0{TREE_VARIABLE}={token}\0".encode()
    known = known or {}
    members = {
        pid
        for pid, stat in stats.items()
        if (pid == root and root_alive)
        or root in (stat.group, stat.session)
        or known.get(pid) == stat.start
        or _carries(pid, marker)
    }
    children: dict[int, list[int]] = {}
    for pid, stat in stats.items():
        children.setdefault(stat.parent, []).append(pid)
    stack = list(members)
    while stack:
        for child in children.get(stack.pop(), []):
            if child not in members:
                members.add(child)
                stack.append(child)
    return {pid: stats[pid].start for pid in members}


class ProcessTree:
    """A program and everything it starts, to be ended together (:func:`tree_members`).

    The program gets a fresh token in its environment and its own session. :meth:`track`
    remembers the members seen, so that a descendant that started a new session and cleared
    its environment is still found after its parent has exited, if it was seen before.
    Without /proc only the program and its process group are ended.
    """

    def __init__(self, proc: subprocess.Popen[bytes], token: str) -> None:
        """Watch ``proc``, started with ``TREE_VARIABLE=token`` and ``start_new_session``."""
        self.proc = proc
        self.token = token
        self.known: dict[int, int] = {}

    def members(self) -> dict[int, int]:
        """The live members now, pid to start time."""
        alive = self.proc.returncode is None
        return tree_members(self.proc.pid, self.token, root_alive=alive, known=self.known)

    def track(self) -> None:
        """Remember the members alive now."""
        self.known = self.members()

    def end(self) -> None:
        """Kill every member, round after round, until none is left.

        A process forked meanwhile is found by the next round: it inherits the token and has
        a member as its parent.
        """
        if self.proc.returncode is None:  # not reaped: its pid and group id are still its own
            with contextlib.suppress(OSError):
                os.killpg(self.proc.pid, signal.SIGKILL)
            with contextlib.suppress(OSError):
                self.proc.kill()
        for _ in range(_KILL_ROUNDS):
            members = self.members()
            if not members:
                return
            for pid in members:
                with contextlib.suppress(OSError):
                    os.kill(pid, signal.SIGKILL)
            time.sleep(_POLL / 10)


class Subprocess:
    """A program started once, spoken to over its stdin and stdout (a :data:`Transport`).

    One thread, non-blocking pipes: while it waits for an answer, the harness writes what is
    left of the requests, reads stdout and keeps the tail of stderr, so no behaviour of the
    program can block it. Bounded: one response line is at most :data:`MAX_LINE` bytes; bytes
    that are not UTF-8 fail their case; a program that exits is noticed within :data:`GRACE`
    seconds even if a child of it still holds its stdout; every wait ends at the timeout, and
    then the program's tree is ended (:class:`ProcessTree`), as :meth:`close` does too.
    """

    def __init__(self, command: str, timeout: float, cwd: Path | None = None) -> None:
        """Start ``command`` (split like a shell would, not run by one).

        Raises:
            ProgramError: the command is empty, cannot be split, or cannot be started.
        """
        self.command = command
        self.timeout = timeout
        try:
            argv = shlex.split(command)
        except ValueError as exc:
            raise ProgramError(f"cannot split the program command {command!r}: {exc}") from None
        if not argv:
            raise ProgramError("the program command is empty; give --program CMD")
        self._token = secrets.token_hex(16)
        try:
            self._proc = subprocess.Popen(
                argv,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                bufsize=0,
                cwd=cwd,
                env={**os.environ, TREE_VARIABLE: self._token},
                start_new_session=True,
            )
        except (OSError, ValueError) as exc:
            raise ProgramError(f"cannot start {command!r}: {exc}") from None
        self._tree = ProcessTree(self._proc, self._token)
        self._tracked = time.monotonic()
        assert self._proc.stdin and self._proc.stdout and self._proc.stderr
        self._in, self._out, self._err = (
            self._proc.stdin.fileno(),
            self._proc.stdout.fileno(),
            self._proc.stderr.fileno(),
        )
        for fd in (self._in, self._out, self._err):
            os.set_blocking(fd, False)
        self._selector = selectors.DefaultSelector()
        self._selector.register(self._out, selectors.EVENT_READ)
        self._selector.register(self._err, selectors.EVENT_READ)
        self._pending = bytearray()  # request bytes not yet written
        self._stdin_open = True
        self._writing = False  # stdin registered with the selector
        self._line = bytearray()  # stdout bytes read and not yet returned
        self._scanned = 0  # the bytes of _line known to hold no newline
        self._skipping = False  # inside a line longer than MAX_LINE
        self._eof = False
        self._stderr = bytearray()
        self._closed = False

    def __call__(self, line: str) -> str:
        """Send one request line and wait for the response line.

        Returns:
            The response line, or an :class:`Unreadable` reason.

        Raises:
            ProgramError: the program exited, closed its stdout or did not answer within the
                timeout (then it is stopped).
        """
        if self._stdin_open:
            self._pending += line.encode("utf-8") + b"\n"
        deadline = time.monotonic() + self.timeout
        exited_at: float | None = None
        while (answer := self._take_line()) is None:
            now = time.monotonic()
            if self._eof:
                raise self._gone()
            if exited_at is None and self._proc.poll() is not None:
                exited_at = now
            if exited_at is not None and now - exited_at > GRACE:
                raise self._gone()
            if now - self._tracked > TRACK_EVERY:
                self._tree.track()
                self._tracked = now
            if now > deadline:
                self._tree.end()
                raise ProgramError(
                    f"no answer within {self.timeout} s; the program was stopped"
                    + self._stderr_note()
                )
            self._pump(min(_POLL, deadline - now))
        return answer

    def _take_line(self) -> str | None:
        """The next whole line read (or why it cannot be read), or None if none is complete."""
        end = self._line.find(b"\n", self._scanned)
        too_long = Unreadable(f"a response line longer than {MAX_LINE} bytes (not parsed)")
        if end < 0:
            self._scanned = len(self._line)
            if self._scanned <= MAX_LINE:
                return None
            self._skipping = True  # the rest of the line is dropped as it comes
            end = self._scanned
        raw = bytes(self._line[:end]) if end <= MAX_LINE else b""
        del self._line[: end + 1]
        self._scanned = 0
        if end > MAX_LINE:
            return too_long
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            return Unreadable(f"the response line is not UTF-8 ({exc.reason} at byte {exc.start})")

    def _pump(self, wait: float) -> None:
        """For at most ``wait`` seconds, move what the pipes take: requests in, output out."""
        want = bool(self._pending) and self._stdin_open
        if want != self._writing:
            if want:
                self._selector.register(self._in, selectors.EVENT_WRITE)
            else:
                self._selector.unregister(self._in)
            self._writing = want
        if not self._selector.get_map():
            time.sleep(max(wait, 0.0))
            return
        for key, _ in self._selector.select(max(wait, 0.0)):
            if key.fd == self._in:
                self._send()
            elif key.fd == self._err:
                self._read_stderr()
            else:
                self._read_stdout()

    def _send(self) -> None:
        """Write what the pipe takes of the pending requests (all of it, in time)."""
        try:
            written = os.write(self._in, self._pending[:_CHUNK])
        except BlockingIOError:
            return
        except OSError:  # the program closed its stdin (EPIPE)
            self._close_stdin()
            return
        del self._pending[:written]

    def _read(self, fd: int) -> bytes | None:
        """What one read of ``fd`` gives (b"" at its end, when it is unregistered), or None."""
        try:
            data = os.read(fd, _CHUNK)
        except BlockingIOError:
            return None
        except OSError:
            data = b""
        if not data and fd in self._selector.get_map():
            self._selector.unregister(fd)
        return data

    def _read_stdout(self) -> None:
        """Read what stdout has into the line buffer (dropping the rest of a line too long)."""
        data = self._read(self._out)
        if data is None:
            return
        if not data:
            self._eof = True
            return
        if self._skipping:
            end = data.find(b"\n")
            if end < 0:
                return
            self._skipping = False
            data = data[end + 1 :]
        self._line += data

    def _read_stderr(self) -> None:
        """Read what stderr has, keeping only its last :data:`STDERR_TAIL` bytes."""
        data = self._read(self._err)
        if data:
            self._stderr += data
            del self._stderr[:-STDERR_TAIL]

    def _stderr_note(self) -> str:
        """``; its stderr ended with '...'`` (the last line the program wrote there), or ''."""
        for _ in range(4):  # what the program wrote last, within a bound
            if self._err not in self._selector.get_map():
                break
            self._read_stderr()
        lines = bytes(self._stderr).decode("utf-8", "replace").strip().splitlines()
        return f"; its stderr ended with {lines[-1][-SHOW:]!r}" if lines else ""

    def _gone(self) -> ProgramError:
        """End the tree of a program that will not answer again, and say why."""
        try:
            code: int | None = self._proc.wait(timeout=GRACE)
        except subprocess.TimeoutExpired:
            code = None
        self._tree.end()
        reason = (
            "the program closed its stdout and was stopped"
            if code is None
            else f"the program exited (code {code})"
        )
        return ProgramError(reason + self._stderr_note())

    def _close_stdin(self) -> None:
        """Close the program's stdin (once), dropping the requests not yet written."""
        if self._stdin_open:
            self._stdin_open = False
            self._pending.clear()
            if self._writing:
                self._selector.unregister(self._in)
                self._writing = False
            assert self._proc.stdin is not None
            with contextlib.suppress(OSError):
                self._proc.stdin.close()

    def close(self) -> int:
        """Close the program's stdin, wait for it to exit, end its whole tree.

        Output after the last answer is read and dropped while waiting, so a program that
        writes forever cannot keep itself alive.

        Returns:
            The program's exit code (negative: the signal that ended it; it is killed if it has
            not exited within the timeout or :data:`EXIT_WAIT`, whichever is less).
        """
        if self._closed:
            return self._proc.wait()
        self._closed = True
        self._tree.track()
        self._close_stdin()
        end = time.monotonic() + min(self.timeout, EXIT_WAIT)
        while self._proc.poll() is None and time.monotonic() < end:
            self._pump(_POLL)
            self._line.clear()
            self._scanned = 0
        self._tree.end()
        code = self._proc.wait()
        self._selector.close()
        for pipe in (self._proc.stdout, self._proc.stderr):
            if pipe is not None:
                pipe.close()
        return code
