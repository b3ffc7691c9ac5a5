"""The conformance harness against hostile programs (issue 29, items 3, 4, 6, 7 and 12).

Each program here does one thing a port must not: it never reads (``yes``), writes without a
newline forever (``cat /dev/zero``), leaves a detached child (a new session, an emptied
environment), answers a nested-runs bomb or a 60 MB line, exits early, floods stderr. Each
test checks that the harness ends within a bound, fails the case with a one-line reason, and
leaves no process of the program behind. The whole file runs in well under a minute.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import shlex
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from subgoal_rl import cli
from subgoal_rl.conformance import codec, harness, transport

from ..conftest import REPO

PYTHON = shlex.quote(sys.executable)
TIMEOUT = 2.0
"""The per-case timeout of these tests: long enough for a Python start on a busy machine."""
BOUND = 20.0
"""The longest any test here may take from the program's start to the end of close()."""


def record(k: int = 0) -> dict[str, Any]:
    """A case expecting the output 1 (judge reads only the name and the expected value)."""
    manifest = {
        "case": f"hostile.{k}", "suite": "equations", "function": "d_circ", "equations": [],
        "interpretations": [], "spec": [], "catches": [], "description": "a hostile program",
    }  # fmt: skip
    return {"manifest": manifest, "input": {}, "output": 1}


def program(code: str) -> str:
    """The command running ``code`` in this Python."""
    return f"{PYTHON} -c {shlex.quote(code)}"


def answering(output: str) -> str:
    """A program answering every request with ``{"id": ID, "output": OUTPUT}`` (raw text)."""
    return program(
        "import json, sys\n"
        "for line in sys.stdin:\n"
        "    rid = json.dumps(json.loads(line)['id'])\n"
        f"    sys.stdout.write('{{\"id\": ' + rid + ', \"output\": ' + {output} + '}}\\n')\n"
        "    sys.stdout.flush()\n"
    )


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie runs nothing)."""
    try:
        text = Path(f"/proc/{pid}/stat").read_bytes()
    except OSError:
        return False
    return text[text.rfind(b")") + 2 :][:1] not in (b"Z", b"X")


def carriers(token: str) -> list[int]:
    """The live processes whose environment holds the program's token (read here, not by the
    harness's own tree search)."""
    marker = f"\0{transport.TREE_VARIABLE}={token}\0".encode()
    found = []
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            env = Path(f"/proc/{name}/environ").read_bytes()
        except OSError:
            continue
        if marker in b"\0" + env and alive(int(name)):
            found.append(int(name))
    return found


def session_members(sid: int) -> list[int]:
    """The live processes of session ``sid``."""
    found = []
    for name in os.listdir("/proc"):
        if name.isdigit() and alive(int(name)):
            with_stat = Path(f"/proc/{name}/stat").read_bytes()
            fields = with_stat[with_stat.rfind(b")") + 2 :].split()
            if int(fields[3]) == sid:
                found.append(int(name))
    return found


def run_hostile(
    command: str, records: list[dict[str, Any]], timeout: float = TIMEOUT
) -> tuple[list[harness.Outcome], float, transport.Subprocess]:
    """Run ``records`` against ``command`` and close it; the outcomes and the seconds taken."""
    start = time.monotonic()
    sub = transport.Subprocess(command, timeout)
    try:
        outcomes = harness.run(records, sub, timeout=timeout)
    finally:
        sub.close()
    return outcomes, time.monotonic() - start, sub


def assert_clean(sub: transport.Subprocess, *pids: int) -> None:
    """Nothing of the program runs any more: its token, its session, the pids given."""
    token = sub._token
    assert carriers(token) == []
    assert session_members(sub._proc.pid) == []
    assert [pid for pid in pids if alive(pid)] == []


def assert_one_line(outcomes: list[harness.Outcome]) -> None:
    """Every case failed, each with a reason of one line."""
    for outcome in outcomes:
        assert outcome.problem, outcome
        assert "\n" not in outcome.problem and "\r" not in outcome.problem, outcome.problem


pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


@pytest.mark.slow
def test_yes_never_reads_and_writes_forever() -> None:
    outcomes, took, sub = run_hostile("yes", [record(k) for k in range(3)])
    assert took < BOUND
    assert_one_line(outcomes)
    assert all("not JSON" in (o.problem or "") for o in outcomes), outcomes
    assert_clean(sub)


@pytest.mark.slow
def test_cat_dev_zero_writes_one_endless_line() -> None:
    outcomes, took, sub = run_hostile("cat /dev/zero", [record(k) for k in range(3)])
    assert took < BOUND
    assert_one_line(outcomes)
    problems = [o.problem or "" for o in outcomes]
    assert f"longer than {transport.MAX_LINE} bytes" in problems[0]
    assert problems[1].startswith(f"no answer within {TIMEOUT} s")
    assert problems[2].startswith("not run")
    assert_clean(sub)


@pytest.mark.slow
def test_a_program_that_neither_reads_nor_writes_is_stopped_in_time() -> None:
    big = {**record(), "input": {"x": "a" * 1_000_000}}  # more than a pipe holds
    outcomes, took, sub = run_hostile(program("import time; time.sleep(3600)"), [big, big])
    assert took < BOUND
    assert_one_line(outcomes)
    assert (outcomes[0].problem or "").startswith("no answer within")
    assert_clean(sub)


def detached(env: str, *, first: str = "", then: str = "") -> str:
    """A program that starts ``sleep 300`` in a new session with environment ``env`` (Python
    text), writes its pid to the file named by its first argument; ``first`` runs before."""
    return program(
        "import os, subprocess, sys, time\n"
        f"{first}\n"
        f"child = subprocess.Popen(['sleep', '300'], start_new_session=True, env={env})\n"
        "open(sys.argv[1] + '.part', 'w').write(str(child.pid))\n"
        "os.rename(sys.argv[1] + '.part', sys.argv[1])\n"
        f"{then}\n"
    )


def test_a_detached_orphan_is_found_by_its_token(tmp_path: Path) -> None:
    """The program reads the request, starts a child in a new session and exits at once: the
    child is an orphan in a session of its own that the harness never saw; the token it
    inherited finds it."""
    pid_file = tmp_path / "child.pid"
    command = f"{detached('None', first='sys.stdin.readline()')} {shlex.quote(str(pid_file))}"
    outcomes, took, sub = run_hostile(command, [record(0), record(1)])
    assert took < BOUND
    assert_one_line(outcomes)
    assert outcomes[0].problem == "the program exited (code 0)"
    assert_clean(sub, int(pid_file.read_text()))


def test_a_detached_orphan_without_the_token_is_found_by_tracking(tmp_path: Path) -> None:
    """The child also empties its environment; the harness saw it in the program's tree
    while the program ran (:data:`transport.TRACK_EVERY`), and ends it after the program has
    exited."""
    pid_file = tmp_path / "child.pid"
    env = "{'PATH': os.environ['PATH']}"
    command = f"{detached(env, then='sys.stdin.readline()')} {shlex.quote(str(pid_file))}"
    start = time.monotonic()
    sub = transport.Subprocess(command, TIMEOUT)
    while not pid_file.exists():
        assert time.monotonic() - start < BOUND
        time.sleep(0.05)
    time.sleep(transport.TRACK_EVERY)
    try:
        outcomes = harness.run([record(0), record(1)], sub, timeout=TIMEOUT)
    finally:
        sub.close()
    assert time.monotonic() - start < BOUND
    assert_one_line(outcomes)
    assert outcomes[0].problem == "the program exited (code 0)"
    assert_clean(sub, int(pid_file.read_text()))


@pytest.mark.slow
def test_a_detached_child_of_a_running_program_is_found_by_its_parent(tmp_path: Path) -> None:
    """A child in a new session without the token, its parent alive until close()."""
    pid_file = tmp_path / "child.pid"
    command = f"{detached('{}', then='time.sleep(3600)')} {shlex.quote(str(pid_file))}"
    outcomes, took, sub = run_hostile(command, [record()])
    assert took < BOUND
    assert_one_line(outcomes)
    assert_clean(sub, int(pid_file.read_text()))


def test_sixty_four_processes_of_one_program_are_all_ended() -> None:
    code = "import os, time\nfor _ in range(6):\n    os.fork()\ntime.sleep(3600)\n"
    outcomes, took, sub = run_hostile(program(code), [record()], timeout=1.0)
    assert took < BOUND
    assert_one_line(outcomes)
    assert_clean(sub)


BOMB = '{"runs":[[{"runs":[[{"runs":[[0,1000]]},1000]]},1000]]}'


def test_a_nested_runs_bomb_is_refused_quickly() -> None:
    """107 bytes that stand for 10^9 items: refused before expansion, not after."""
    outcomes, took, sub = run_hostile(answering(repr(BOMB)), [record(0), record(1)])
    assert took < BOUND
    assert_one_line(outcomes)
    for outcome in outcomes:
        assert (outcome.problem or "").startswith("malformed output: more than 4000000 list")
    assert_clean(sub)


def test_runs_multiply_in_the_budget() -> None:
    two_levels = json.loads('{"runs":[[{"runs":[[0,1000]]},1000]]}')
    decoded = codec.decode(two_levels)
    assert len(decoded) == 1000 and all(len(row) == 1000 for row in decoded)
    with pytest.raises(codec.CodecError, match="more than 4000000 list items"):
        codec.decode(json.loads(BOMB))
    side = math.isqrt(codec.MAX_ITEMS) + 1  # each row counts its items, and itself
    with pytest.raises(codec.CodecError, match="more than"):
        codec.decode({"runs": [[{"runs": [[0, side]]}, side]]})
    assert len(codec.decode({"runs": [[{"runs": [[0, 1999]]}, 1999]]})) == 1999


def test_a_60_mb_line_is_refused_unparsed_within_bounded_memory(tmp_path: Path) -> None:
    """The harness, in a fresh process, meets a 60 MB answer, then a normal one; its peak
    memory grows by a few MB (the line cap), not by the line or its parse."""
    code = (
        "import json, sys\n"
        "for k, line in enumerate(sys.stdin):\n"
        "    rid = json.dumps(json.loads(line)['id'])\n"
        "    if k == 0:\n"
        "        sys.stdout.write('{\"id\": ' + rid + ', \"output\": [' + '0,' * 30_000_000"
        " + '0]}\\n')\n"
        "    else:\n"
        "        sys.stdout.write('{\"id\": ' + rid + ', \"output\": 1}\\n')\n"
        "    sys.stdout.flush()\n"
    )
    script = tmp_path / "run.py"
    script.write_text(
        "import json, sys\n"
        "from subgoal_rl.conformance import harness, transport\n"
        "from proofs_tests.porting.test_harness_hostile import peak_kb, record\n"
        "before = peak_kb()\n"
        f"sub = transport.Subprocess({program(code)!r}, {TIMEOUT * 10})\n"
        "outcomes = harness.run([record(0), record(1)], sub)\n"
        "sub.close()\n"
        "print(json.dumps([peak_kb() - before, [o.problem for o in outcomes]]))\n",
        encoding="utf-8",
    )
    root = REPO
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]),
    }
    done = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, env=env, timeout=120
    )
    assert done.returncode == 0, done.stderr
    grown_kb, problems = json.loads(done.stdout)
    assert problems[0] == f"a response line longer than {transport.MAX_LINE} bytes (not parsed)"
    assert problems[1] is None  # the next line is read whole and passes
    assert grown_kb < 64 * 1024, grown_kb


def peak_kb() -> int:
    """This process's peak resident memory (VmHWM), in kB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    raise AssertionError("no VmHWM in /proc/self/status")


def test_an_early_exit_is_noticed_and_reported_with_its_stderr() -> None:
    code = "import sys; sys.stdin.readline(); sys.exit('port: cannot parse request')"
    outcomes, took, sub = run_hostile(program(code), [record(0), record(1)])
    assert took < BOUND
    assert_one_line(outcomes)
    assert outcomes[0].problem == (
        "the program exited (code 1); its stderr ended with 'port: cannot parse request'"
    )
    assert (outcomes[1].problem or "").startswith("not run: the program exited")
    assert_clean(sub)


@pytest.mark.slow
def test_a_flood_of_stderr_neither_hangs_nor_fills_memory() -> None:
    outcomes, took, sub = run_hostile("sh -c 'yes flood >&2'", [record(0), record(1)])
    assert took < BOUND
    assert_one_line(outcomes)
    assert outcomes[0].problem == (
        f"no answer within {TIMEOUT} s; the program was stopped; its stderr ended with 'flood'"
    )
    assert len(sub._stderr) <= transport.STDERR_TAIL
    assert_clean(sub)


def test_stderr_does_not_get_in_the_way_of_answers() -> None:
    code = (
        "import json, sys\n"
        "for line in sys.stdin:\n"
        "    sys.stderr.write('x' * 1_000_000 + '\\n'); sys.stderr.flush()\n"
        "    print(json.dumps({'id': json.loads(line)['id'], 'output': 1}), flush=True)\n"
    )
    outcomes, took, sub = run_hostile(program(code), [record(k) for k in range(3)])
    assert took < BOUND
    assert [o.problem for o in outcomes] == [None, None, None]
    assert_clean(sub)


def test_a_program_that_closes_stdout_and_lives_on() -> None:
    code = "import os, sys, time; os.close(1); sys.stdin.readline(); time.sleep(3600)"
    outcomes, took, sub = run_hostile(program(code), [record()])
    assert took < BOUND
    assert outcomes[0].problem == "the program closed its stdout and was stopped"
    assert_clean(sub)


def test_the_timeout_covers_judging() -> None:
    """A transport that answers just within its time leaves no time to judge."""

    def slow(line: str) -> str:
        time.sleep(0.3)
        return json.dumps({"id": json.loads(line)["id"], "output": [1] * 1000})

    outcome = harness.run([record()], slow, timeout=0.2)[0]
    assert outcome.problem == harness.LATE
    problem = harness.run([record()], slow, timeout=5.0)[0].problem or ""
    assert problem.startswith("at output: expected a int, got list [1, 1, 1, ")
    assert problem.endswith("...") and len(problem) < 300
    with pytest.raises(codec.DeadlineError):
        codec.decode([[0] * 10] * 10, deadline=time.monotonic() - 1.0)


@pytest.mark.parametrize(
    ("line", "problem"),
    [
        ('{"id": "hostile.0", "output": NaN}', "bare NaN is not JSON"),
        ('{"id": "hostile.0", "output": -Infinity}', "bare -Infinity is not JSON"),
        (
            '{"id": "hostile.0", "output": {"float": "1e999999"}}',
            "malformed output: float text '1e999999' overflows binary64 (write \"inf\")",
        ),
        (
            '{"id": "hostile.0", "output": {"float": "-2e308"}}',
            "malformed output: float text '-2e308' overflows binary64 (write \"inf\")",
        ),
    ],
)
def test_bare_constants_and_overflowing_floats_are_refused(line: str, problem: str) -> None:
    outcome = harness.judge(record(), line)
    assert outcome.problem is not None and problem in outcome.problem


def test_the_codec_keeps_the_floats_it_should() -> None:
    assert codec.parse_float("1e308") == 1e308
    assert codec.parse_float("inf") == math.inf
    assert codec.parse_float("1e-999999") == 0.0  # underflow rounds correctly: not refused
    assert math.isnan(codec.parse_float("nan"))


@pytest.mark.slow
def test_the_cli_ends_a_hostile_program_with_one_line_per_case(
    capsys: pytest.CaptureFixture[str],
) -> None:
    start = time.monotonic()
    argv = ["conformance", "--program", "yes", "--case", "d_circ.*", "--timeout", "2"]
    assert cli.main(argv) == 1
    assert time.monotonic() - start < BOUND
    out = capsys.readouterr().out
    problems = [line for line in out.splitlines() if line.startswith("  problem:")]
    assert problems and all("the response is not JSON" in line for line in problems)


RUN_VARIABLE = "SUBGOAL_RL_TEST_RUN"
"""Set to a fresh token in this test process's environment, so that the processes its
harnesses start carry it and those of another test run on the machine (a second CI) do not."""


def every_carrier() -> set[int]:
    """The live processes started by a harness of this test run (their environment has
    TREE_VARIABLE, and RUN_VARIABLE with this run's token)."""
    found = set()
    run = f"\0{RUN_VARIABLE}={os.environ[RUN_VARIABLE]}\0".encode()
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            env = b"\0" + Path(f"/proc/{name}/environ").read_bytes()
        except OSError:
            continue
        if f"\0{transport.TREE_VARIABLE}=".encode() in env and run in env and alive(int(name)):
            found.add(int(name))
    return found


@pytest.fixture(autouse=True, scope="module")
def _this_run() -> Iterator[None]:
    """Mark the processes this module's tests start (:data:`RUN_VARIABLE`)."""
    previous = os.environ.get(RUN_VARIABLE)
    os.environ[RUN_VARIABLE] = secrets.token_hex(8)
    yield
    if previous is None:
        del os.environ[RUN_VARIABLE]
    else:
        os.environ[RUN_VARIABLE] = previous


@pytest.fixture(autouse=True)
def _no_leftovers(_this_run: None) -> Iterator[None]:
    """No test here leaves a process started by a harness running."""
    before = every_carrier()
    yield
    assert every_carrier() - before == set()


def test_a_vector_file_over_the_cap_is_refused_before_it_is_read(tmp_path: Path) -> None:
    """A vector file of MAX_VECTOR_FILE + 1 bytes (sparse: no disk used) is one line, unread."""
    from subgoal_rl.conformance import harness as _harness

    suite = _harness.SUITES[0]
    path = tmp_path / f"{suite}.json"
    with path.open("wb") as file:
        file.truncate(_harness.MAX_VECTOR_FILE + 1)
    with pytest.raises(_harness.VectorError) as info:
        _harness.load(tmp_path, [suite])
    assert str(info.value) == (
        f"{path}: not a vector file: {_harness.MAX_VECTOR_FILE + 1} bytes, more than the "
        f"{_harness.MAX_VECTOR_FILE} the harness reads (MAX_VECTOR_FILE)"
    )
    assert "\n" not in str(info.value)
