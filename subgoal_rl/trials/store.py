"""Results that survive: atomic files, a cache of finished trials, and provenance.

Every result file is written to a temporary file in the same folder and renamed over the
target, so an interrupted run never leaves a half-written file. One run at a time writes an
output folder (:func:`output_lock`), and the files of one result set are published with a
manifest written last (:func:`publish`, :func:`read_published`), so that a reader never
takes the files of two runs for one set. Each finished trial is cached
under a key derived from everything that determines it (world content, graph, parameters,
seed, engine, spec and package versions), so a rerun after a kill recomputes nothing that
finished and produces the same results.
"""

from __future__ import annotations

import contextlib
import fcntl
import gzip
import hashlib
import itertools
import json
import os
import re
import shlex
import stat
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Mapping, Sequence
from datetime import UTC, datetime
from functools import cache
from pathlib import Path
from typing import Any

from subgoal_rl._version import SPEC_VERSION, __version__
from subgoal_rl.config import TrialConfig
from subgoal_rl.errors import ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.trials.jobs import Job, Runs, Summary
from subgoal_rl.worlds import load_map, load_world
from subgoal_rl.worlds.dynamics import split_reading


def _umask() -> int:
    """The process's umask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _write_temporary(path: Path, data: bytes) -> str:
    """Write ``data`` to a new temporary file beside ``path``; return its name.

    The file gets the mode a plain ``open`` would give it (0666 less the umask), not the 0600
    of :func:`tempfile.mkstemp`, and is on disk (fsync) before the caller renames it.

    Raises:
        OSError: the folder cannot be written (the temporary file is removed).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    prefix = f".{path.name}.{os.getpid()}."
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=prefix, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), 0o666 & ~_umask())
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return tmp


_TEMPORARY = re.compile(r"\..+\.(?P<pid>[0-9]+)\.[A-Za-z0-9_]+\.tmp\Z")
"""The name of a temporary file of :func:`_write_temporary`: ``.TARGET.PID.RANDOM.tmp``."""


def _running(pid: int) -> bool:
    """Whether a process ``pid`` exists on this machine (of any user)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return pid > 0
    return True


def remove_stale_temporaries(folder: Path) -> list[Path]:
    """Remove the temporary files that a killed writer left in ``folder``.

    A temporary file's name carries its writer's pid; it is left behind only when the writer
    was killed between writing it and renaming it (kill -9). One whose writer no longer runs
    is removed; one of a running process (another run writing now) is kept.

    Args:
        folder: a folder of result files or of cache records.

    Returns:
        The files removed.
    """
    removed: list[Path] = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        match = _TEMPORARY.match(name)
        if match and not _running(int(match["pid"])):
            with contextlib.suppress(OSError):
                (folder / name).unlink()
                removed.append(folder / name)
    return removed


def read_regular(path: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes, never blocking on what it is.

    A FIFO, a device, a socket or a folder (or a link to one) is refused before it is read:
    the file is checked before it is opened, opened without blocking (a FIFO without a writer
    would block), and checked again once open. Reading stops past ``limit``.

    Args:
        path: the file.
        limit: the most bytes accepted.

    Returns:
        The content.

    Raises:
        FileNotFoundError: no such file (or a dangling link).
        ValueError: not a regular file, or more than ``limit`` bytes.
        OSError: it cannot be read.
    """
    if not stat.S_ISREG(os.stat(path).st_mode):
        raise ValueError("not a regular file (a FIFO, a device or a folder)")
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ValueError("not a regular file (a FIFO, a device or a folder)")
        if info.st_size > limit:
            raise ValueError(f"{info.st_size} bytes, more than the {limit} allowed")
        chunks, size = [], 0
        while chunk := os.read(fd, min(1 << 20, limit + 1 - size)):
            chunks.append(chunk)
            size += len(chunk)
            if size > limit:
                raise ValueError(f"more than the {limit} bytes allowed")
        return b"".join(chunks)
    finally:
        os.close(fd)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename).

    Raises:
        ParameterError: the file cannot be written (a full disk, say); ``path`` is unchanged.
    """
    try:
        atomic_write_many({path: data})
    except OSError as exc:
        raise cannot_write(path, exc) from None


def atomic_write_many(files: Mapping[Path, bytes]) -> None:
    """Write several files so that either all are replaced or none is.

    Every file is first written in full to a temporary file beside it; only when all are on
    disk are they renamed over their targets. A failure while writing (a full disk, say)
    leaves every target as it was.

    Args:
        files: the content of each path.

    Raises:
        OSError: a file cannot be written (no target has been changed, temporaries removed).
    """
    _write_all(files)


def _write_all(files: Mapping[Path, bytes], last: tuple[Path, bytes] | None = None) -> None:
    """Write every temporary file, then rename them over their targets, ``last`` last.

    When ``last`` is given, its old target is removed once every temporary is on disk and
    before the first rename, so that it never stands beside a half-replaced set.

    Raises:
        OSError: a file cannot be written (temporaries removed; if no rename had begun, every
            target is as it was).
    """
    written: list[tuple[str, Path]] = []
    try:
        for path, data in [*files.items(), *([last] if last else [])]:
            written.append((_write_temporary(path, data), path))
        if last is not None:
            last[0].unlink(missing_ok=True)
        for tmp, path in written:
            os.replace(tmp, path)
    finally:
        for tmp, _ in written:
            Path(tmp).unlink(missing_ok=True)


def manifest_path(out: Path, name: str) -> Path:
    """The manifest of the result set ``name`` (``sweep``, ``reproduce``, ...) in ``out``."""
    return out / f"{name}.manifest.json"


def publish(out: Path, name: str, files: Mapping[Path, bytes]) -> list[Path]:
    """Write the files of one result set, and then its manifest, all or none.

    The manifest (:func:`manifest_path`) names each file (relative to ``out``) with the
    SHA-256 of its bytes. It is removed before the first file is replaced and written after
    the last, so while a set is replaced, and after a run killed in the middle, there is none:
    :func:`read_published` then refuses the folder rather than mix two runs' files. A failure
    while writing (a full disk) keeps the old set, manifest included. Call it holding
    :func:`output_lock`: the manifest orders readers, the lock writers.

    Args:
        out: the output folder.
        name: the result set's name.
        files: the content of each path, every path inside ``out``.

    Returns:
        The paths written, the manifest last.

    Raises:
        OSError: a file cannot be written.
        ValueError: a path outside ``out``.
    """
    entries = {
        path.relative_to(out).as_posix(): hashlib.sha256(data).hexdigest()
        for path, data in files.items()
    }
    manifest = manifest_path(out, name)
    _write_all(files, (manifest, json_bytes({"files": entries})))
    return [*files, manifest]


def read_published(out: Path, name: str, limit: int = 1 << 30) -> dict[str, bytes]:
    """The files of the result set ``name`` in ``out``, each checked against its manifest.

    Args:
        out: the output folder.
        name: the result set's name.
        limit: the most bytes read of any one file.

    Returns:
        The content of each file of the set, by its path relative to ``out``.

    Raises:
        ValueError: no manifest (no set was published, one is being replaced, or a run was
            killed while replacing it: run it again), or a file that does not match it (it
            changed while it was read: read again).
    """
    path = manifest_path(out, name)
    try:
        manifest = json.loads(read_regular(path, 1 << 20))
    except FileNotFoundError:
        raise ValueError(f"no {path.name} in {out}: the {name} results are incomplete") from None
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path} cannot be read ({exc})") from None
    files = manifest.get("files") if isinstance(manifest, dict) else None
    if not isinstance(files, dict):
        raise ValueError(f"{path} is not a manifest")
    content = {}
    for relative, digest in files.items():
        try:
            data = read_regular(out / relative, limit)
        except (OSError, ValueError) as exc:
            raise ValueError(f"{out / relative}, listed in {path.name}: {exc}") from None
        if hashlib.sha256(data).hexdigest() != digest:
            raise ValueError(f"{out / relative} does not match {path.name}: it changed")
        content[relative] = data
    return content


LOCK_NAME = ".subgoal-rl.lock"
"""The lock file of an output folder (:func:`output_lock`)."""

_HELD: dict[tuple[int, int], int] = {}
"""The output folders this process has locked (device and inode of the lock file), with how
many :func:`output_lock` blocks hold each."""


def command_line() -> str:
    """This process's command, as a second run is told it (``subgoal-rl sweep --beta 0.9``)."""
    return shlex.join(["subgoal-rl", *sys.argv[1:]])


def _holder(fd: int) -> str:
    """``pid N: COMMAND`` of the run that holds a lock file, from what it wrote there."""
    for _ in range(20):  # the holder writes its line just after taking the lock
        os.lseek(fd, 0, os.SEEK_SET)
        try:
            data = json.loads(os.read(fd, 1 << 16).decode("utf-8"))
            return f"pid {int(data['pid'])}: {str(data['command'])!r}"
        except (ValueError, KeyError, TypeError, UnicodeDecodeError):
            time.sleep(0.05)
    return "a run that has not said which"


@contextlib.contextmanager
def output_lock(out: Path | None, command: str | None = None) -> Iterator[None]:
    """Hold the output folder ``out`` for this run: a second run on it refuses to start.

    An OS lock (``flock``) on ``OUT/.subgoal-rl.lock``, which also records this run's pid and
    command for the message of a second run. The kernel drops the lock when its process ends,
    however it ends (kill -9 included), so the lock of a dead run is simply taken over. The
    same process may nest blocks on one folder (only the outermost locks). On the way in, the
    temporary files a killed run left in ``out`` are removed (:func:`remove_stale_temporaries`).

    Args:
        out: the folder (made if missing: :func:`ensure_writable` checks it first); None
            locks nothing.
        command: this run's command, shown to a second run (default :func:`command_line`).

    Raises:
        ParameterError: another run holds the folder: ``--out OUT is in use by another run
            (pid N: COMMAND); wait for it to end or choose another --out``; or the lock file
            cannot be made.
    """
    if out is None:
        yield
        return
    path = out / LOCK_NAME
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
    except OSError as exc:
        raise ParameterError(f"--out {out}: cannot make its lock file ({exc.strerror})") from None
    try:
        key = (os.fstat(fd).st_dev, os.fstat(fd).st_ino)
        if key not in _HELD:
            _lock(fd, out, command or command_line())
        _HELD[key] = _HELD.get(key, 0) + 1
        try:
            yield
        finally:
            _HELD[key] -= 1
            if not _HELD[key]:
                del _HELD[key]
                with contextlib.suppress(OSError):  # closing the file would drop it too
                    fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def _lock(fd: int, out: Path, command: str) -> None:
    """Take the lock of ``out`` on ``fd`` and write this run's line, or refuse.

    On a file system without ``flock`` (some network mounts) the run goes on unlocked, with
    a one-line notice on stderr.

    Raises:
        ParameterError: another run holds it.
    """
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        raise ParameterError(
            f"--out {out} is in use by another run ({_holder(fd)}); wait for it to end or "
            "choose another --out"
        ) from None
    except OSError as exc:
        print(
            f"subgoal-rl: --out {out} cannot be locked ({exc.strerror or exc}); run one "
            "command at a time on it",
            file=sys.stderr,
        )
        return
    with contextlib.suppress(OSError):  # the line only informs a second run
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps({"pid": os.getpid(), "command": command}).encode() + b"\n", 0)
    remove_stale_temporaries(out)


def cannot_write(path: Path, exc: OSError) -> ParameterError:
    """The one-line error for a result file that cannot be written (old files are kept).

    Args:
        path: the file.
        exc: what the system said.

    Returns:
        ``cannot write PATH (REASON); the files already there are kept``.
    """
    reason = exc.strerror or str(exc)
    return ParameterError(f"cannot write {path} ({reason}); the files already there are kept")


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically.

    Raises:
        ParameterError: the file cannot be written (``path`` is unchanged).
    """
    atomic_write_bytes(path, text.encode("utf-8"))


def json_bytes(data: Any) -> bytes:
    """``data`` as the indented JSON file :func:`write_json` writes (floats round-trip)."""
    return (json.dumps(data, indent=1, sort_keys=True, allow_nan=False) + "\n").encode("utf-8")


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON atomically (floats round-trip exactly).

    Raises:
        ParameterError: the file cannot be written (``path`` is unchanged).
    """
    atomic_write_bytes(path, json_bytes(data))


def write_records(path: Path, payload: Any) -> None:
    """Write a study's records file: JSON, gzip-compressed reproducibly if the name ends in .gz.

    The example scripts (``examples/``) keep their runs in such files; the parent folder is made.
    """
    raw = (json.dumps(payload) + "\n").encode("utf-8")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(gzip.compress(raw, mtime=0) if path.suffix == ".gz" else raw)


def write_study(
    path: Path | None, script: str, seconds: float, rows: Any, key: str = "rows"
) -> None:
    """Keep a study's rows in a records file with the command that made them and its time.

    Args:
        path: the records file (:func:`write_records`); None keeps nothing.
        script: the script as run, e.g. ``examples/slip.py``; the command line is
            ``python SCRIPT`` and this process's arguments.
        seconds: the study's wall time.
        rows: the rows (JSON-able), stored under ``key``.
    """
    if path is None:
        return
    command = f"python {script} " + " ".join(sys.argv[1:])
    write_records(path, {"command": command, "seconds": round(seconds, 1), key: rows})


def read_records(path: Path) -> Any:
    """Load a records file of :func:`write_records` (gzip-compressed if the name ends in .gz)."""
    raw = path.read_bytes()
    return json.loads(gzip.decompress(raw) if path.suffix == ".gz" else raw)


def shown_path(path: Path | str) -> str:
    """A path as messages print it: as is, or quoted with ``repr`` if unprintable (a newline in
    it would break the one-line message)."""
    text = str(path)
    return text if text and text.isprintable() else repr(text)


def ensure_writable(folder: Path | str) -> Path:
    """Create ``folder`` if needed and check that files can be written in it.

    Args:
        folder: the ``--out`` folder (``""`` is refused rather than read as the current one).

    Returns:
        The folder as a path.

    Raises:
        ParameterError: an empty name, a symbolic link to nothing, a file (or a path under
            one), or the folder cannot be created or written.
    """
    if str(folder) == "":
        raise ParameterError("--out must name a folder, got ''")
    folder = Path(folder)
    shown = shown_path(folder)
    if folder.is_symlink() and not folder.exists():
        raise ParameterError(
            f"--out {shown}: a symbolic link to a folder that does not exist "
            f"({shown_path(os.readlink(folder))}); make that folder or choose another --out"
        )
    for path in (folder, *folder.parents):
        if path.exists() and not path.is_dir():
            what = "a file" if path == folder else f"{shown_path(path)} is a file"
            raise ParameterError(
                f"--out {shown}: {what}, not a folder; --out names a folder (made if missing)"
            )
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".write-test.")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ParameterError(f"--out {shown}: cannot write there ({exc.strerror})") from None
    return folder


@cache
def world_sha256(world: str) -> str:
    """The SHA-256 of a world's map text (built-in name or path, with or without ``@READING``).

    The reading of I-10 is not in the map text: it is in the world name (``NAME@READING``),
    which the job key and the provenance's ``world_sha256`` mapping carry beside this hash.
    """
    return load_map(split_reading(world)[0]).sha256


SUMMARY_FORMAT = 3
"""The layout of a cached :class:`Summary` (2 added ``verdicts``, 3 ``walks``). Part of the
cache key, so that a cache written before a layout change is recomputed, not read as
damaged."""


def job_key(job: Job) -> str:
    """The cache key of a job: a hash of everything that determines its result."""
    payload = {
        "job": job.describe(),
        "world_sha256": world_sha256(job.world),
        "spec_version": SPEC_VERSION,
        "package_version": __version__,
        "summary_format": SUMMARY_FORMAT,
    }
    text = json.dumps(payload, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


def summary_sha256(summary: dict[str, Any]) -> str:
    """The SHA-256 of a summary's JSON form (keys sorted), as stored beside it in the cache."""
    text = json.dumps(summary, sort_keys=True, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _normal(data: Any) -> Any:
    """``data`` as it reads back from JSON (tuples become lists), for comparisons."""
    return json.loads(json.dumps(data, sort_keys=True))


def _is_int(value: Any, low: int = 0) -> bool:
    """Whether ``value`` is an int (not a bool) of at least ``low``."""
    return isinstance(value, int) and not isinstance(value, bool) and value >= low


def _check_runs(
    runs: Any, episodes: int, kind: type | tuple[type, ...], what: str, *, none_ok: bool = False
) -> None:
    """Check a run-length encoded history: [[value, count >= 1], ...] covering ``episodes``.

    Values are of type ``kind`` (never a bool), or None if ``none_ok``.

    Raises:
        ValueError: not of that form.
    """
    if not isinstance(runs, list):
        raise ValueError(f"{what} is not a list of runs")
    total = 0
    for run in runs:
        if not (isinstance(run, list) and len(run) == 2 and _is_int(run[1], 1)):
            raise ValueError(f"{what} holds a run that is not [value, count >= 1]")
        value = run[0]
        if value is None and none_ok:
            pass
        elif isinstance(value, bool) or not isinstance(value, kind):
            raise ValueError(f"{what} holds a value of type {type(value).__name__}")
        total += run[1]
    if total != episodes:
        raise ValueError(f"{what} covers {total} episodes, not {episodes}")


def check_summary(data: Any, n: int) -> Summary:
    """Decode a cached summary, checking every field's type and the histories' lengths.

    Args:
        data: the ``summary`` of a cache file, as read from JSON.
        n: the number of subgoals of the job's graph.

    Returns:
        The summary.

    Raises:
        ValueError: a missing field, a value of the wrong type, or histories of the wrong
            number of episodes or subgoals.
    """
    if not isinstance(data, dict):
        raise ValueError("the summary is not an object")
    for name in ("optimal_length", "steps", "episodes"):
        if not _is_int(data.get(name)):
            raise ValueError(f"{name} is not an integer >= 0")
    for name in ("first_arrival", "first_optimal"):
        if data.get(name) is not None and not _is_int(data.get(name), 1):
            raise ValueError(f"{name} is neither null nor an integer >= 1")
    episodes = data["episodes"]
    _check_runs(data.get("lengths"), episodes, int, "lengths", none_ok=True)
    for kind in ("c", "d"):
        cols = data.get(kind)
        if not (isinstance(cols, list) and len(cols) == n):
            raise ValueError(f"{kind} does not hold one history per subgoal ({n})")
        for i, col in enumerate(cols):
            _check_runs(col, episodes, (int, float), f"{kind}[{i}]")
    path = data.get("path")
    if not (isinstance(path, list) and all(_is_int(s) for s in path)):
        raise ValueError("path is not a list of state indices")
    tally = data.get("verdicts")
    if not (
        isinstance(tally, list)
        and len(tally) == n
        and all(isinstance(p, list) and len(p) == 2 and all(_is_int(k) for k in p) for p in tally)
    ):
        raise ValueError(f"verdicts does not hold one pair of counts per subgoal ({n})")
    walks = data.get("walks")
    if not (
        isinstance(walks, list)
        and len(walks) in (0, n)
        and all(w is None or _is_int(w, 1) for w in walks)
    ):
        raise ValueError(f"walks holds neither nothing nor one length (or null) per subgoal ({n})")
    return Summary.from_json(data)


@cache
def _world_facts(world: str, walled_key: int) -> tuple[int, int, int]:
    """The start state, the number of states and the optimal length of a job's world."""
    dynamics = load_world(world, walled_key=walled_key)
    return dynamics.start, dynamics.n_states, dynamics.optimal_length


def _first(lengths: Sequence[int | None], wanted: Any) -> int | None:
    """The 1-based episode of the first length that ``wanted`` accepts, or None."""
    return next((k + 1 for k, length in enumerate(lengths) if wanted(length)), None)


def _check_episodes(summary: Summary, cfg: TrialConfig, lengths: Sequence[int | None]) -> None:
    """Check the greedy lengths, first arrival and first optimal, and the stop rule.

    Raises:
        ValueError: a field that the others contradict.
    """
    optimal = summary.optimal_length
    for k, length in enumerate(lengths):
        if length is not None and not optimal <= length <= cfg.max_steps:
            raise ValueError(
                f"the greedy length after episode {k + 1} is {length}, outside "
                f"{optimal}..{cfg.max_steps} (the optimal length to max_steps)"
            )
    arrival = _first(lengths, lambda length: length is not None)
    if summary.first_arrival != arrival:
        raise ValueError(
            f"first_arrival is {summary.first_arrival}, but the greedy lengths first reach "
            f"the goal after episode {arrival}"
        )
    best = _first(lengths, lambda length: length == optimal)
    if summary.first_optimal != best:
        raise ValueError(
            f"first_optimal is {summary.first_optimal}, but the greedy lengths are first "
            f"optimal after episode {best}"
        )
    stop = cfg.max_episodes if best is None else max(cfg.episodes, best)
    if summary.episodes != stop:
        raise ValueError(
            f"{summary.episodes} episodes, but the stop rule ends this trial after {stop}"
        )
    if not summary.episodes <= summary.steps <= summary.episodes * cfg.max_steps:
        raise ValueError(
            f"{summary.steps} steps in {summary.episodes} episodes of at most {cfg.max_steps}"
        )


def _changes(runs: Runs) -> int:
    """How many times a run-length encoded history changes value."""
    return sum(a[0] != b[0] for a, b in itertools.pairwise(runs))


def _check_coefficients(summary: Summary, cfg: TrialConfig) -> None:
    """Check c and d: in [0, 1], never rising, fixed when not updated, changed only by verdicts.

    Each change of c_i needs a redundant verdict of subgoal i, each change of d_i a harmful
    one; a subgoal gets at most one verdict a step; no verdict without the control.

    Raises:
        ValueError: a history or a count that the rest contradicts.
    """
    for kind, histories, updated in (
        ("c", summary.c, cfg.update_c),
        ("d", summary.d, cfg.update_d),
    ):
        for i, runs in enumerate(histories):
            values = [float(value) for value, _ in runs]
            if not all(0.0 <= v <= 1.0 for v in values):
                raise ValueError(f"{kind}[{i}] leaves [0, 1]")
            if any(b > a for a, b in itertools.pairwise(values)):
                raise ValueError(f"{kind}[{i}] rises (c and d never grow)")
            if not updated and values != [1.0] * len(values):
                raise ValueError(f"{kind}[{i}] changes, but control {cfg.control!r} keeps it 1")
    for i, (redundant, harmful) in enumerate(summary.verdicts):
        if not cfg.controlled and redundant + harmful:
            raise ValueError(f"verdicts of subgoal {i}, but control {cfg.control!r} runs none")
        if redundant + harmful > summary.steps:
            raise ValueError(f"subgoal {i} has more verdicts than the {summary.steps} steps")
        if _changes(summary.c[i]) > redundant or _changes(summary.d[i]) > harmful:
            raise ValueError(f"c[{i}] or d[{i}] changes more often than its verdicts allow")


def _check_path(summary: Summary, cfg: TrialConfig, job: Job, last: int | None) -> None:
    """Check the world's optimal length, and the final greedy path against the world and the
    last greedy length (a walk that reached the goal has that many states; one that failed at
    the cap has the start and a state after each of max_steps steps).

    Raises:
        ValueError: an optimal length not the world's, or a path that cannot be the greedy
            walk recorded.
    """
    start, n_states, optimal = _world_facts(job.world, job.walled_key)
    if summary.optimal_length != optimal:
        raise ValueError(
            f"optimal_length is {summary.optimal_length}, but the world's is {optimal}"
        )
    path = summary.path
    if not path or path[0] != start:
        raise ValueError(f"the path does not begin at the start state {start}")
    if any(state >= n_states for state in path) or len(set(path)) != len(path):
        raise ValueError(f"the path holds a state twice or beyond the {n_states} states")
    if len(path) > cfg.max_steps + 1 or (last is not None and len(path) != last):
        raise ValueError(
            f"the path has {len(path)} states, but the last greedy length is {last} "
            f"(max_steps {cfg.max_steps}: a failed walk has at most {cfg.max_steps + 1})"
        )


def check_invariants(summary: Summary, job: Job) -> None:
    """Check that a summary's fields agree with each other and with its job.

    What :func:`check_summary` cannot see: a field edited to another value of the right type
    (and the hash recomputed). Checked: the greedy lengths lie between the world's optimal
    length and max_steps; first_arrival and first_optimal are the first episodes they name
    in the lengths; the number of episodes is the one the stop rule gives; the steps fit the
    episodes; c and d lie in [0, 1], never rise, stay 1 when the control mode does not update
    them and change no more often than their verdicts; no subgoal has more verdicts than
    steps; the final path begins at the start, repeats no state and has the last greedy
    length. A record edited consistently in every field is not caught: see docs/errors.md.

    Args:
        summary: a summary of the right types and lengths (:func:`check_summary`).
        job: the job it is read for.

    Raises:
        ValueError: the first contradiction found.
    """
    cfg = job.config.checked(SubgoalGraph.parse(job.subgoals))
    lengths = summary.greedy_lengths()
    _check_path(summary, cfg, job, lengths[-1] if lengths else None)
    _check_episodes(summary, cfg, lengths)
    _check_coefficients(summary, cfg)


MAX_RECORD_BYTES = 1 << 30
"""The largest cache file read whatever its job (bytes)."""

RUN_BYTES = 128
"""More than one run ``[value, count]`` takes in a cache file (about 50 bytes, indent included)."""


def max_record_bytes(job: Job) -> int:
    """The largest cache file ``job``'s record can fill, with room to spare (bytes).

    1 MiB for the job and the fixed fields, :data:`RUN_BYTES` for each run of the ``2n + 1``
    histories over ``max_episodes`` episodes (one run an episode at most), 32 bytes for each
    state of the path and :data:`RUN_BYTES` for each subgoal's counts; at most
    :data:`MAX_RECORD_BYTES`.

    Args:
        job: the job whose record is read.

    Returns:
        The bound in bytes.
    """
    graph = SubgoalGraph.parse(job.subgoals)
    cfg = job.config.checked(graph)
    bound = (1 << 20) + RUN_BYTES * ((2 * graph.n + 1) * cfg.max_episodes + graph.n)
    return min(MAX_RECORD_BYTES, bound + 32 * cfg.max_steps)


def _damaged(path: Path, reason: str) -> None:
    """Say on one line that a cache file is damaged and will be recomputed."""
    print(
        f"subgoal-rl: cache file {path} is damaged ({reason}); recomputing that trial",
        file=sys.stderr,
    )


class ResultCache:
    """Finished trials as one JSON file each under ``folder``, keyed by :func:`job_key`.

    Each file holds the job it is the result of and the SHA-256 of its summary; a file read
    for a job must name that very job and match its hash, else it is damage (a file copied
    over another, a number edited, a truncated write): the trial is recomputed and the
    damage reported on one line.
    """

    def __init__(self, folder: Path, *, read: bool = True) -> None:
        """Use (and create) ``folder``; ``read=False`` recomputes every job but keeps results.

        The temporary files a killed run left there are removed
        (:func:`remove_stale_temporaries`).

        Raises:
            ParameterError: ``folder`` exists and is not a folder, or cannot be created.
        """
        self.folder = folder
        self.read = read
        if os.path.lexists(folder) and not folder.is_dir():
            raise ParameterError(
                f"the cache folder {folder} exists and is not a folder; move it away"
            )
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ParameterError(
                f"cannot make the cache folder {folder} ({exc.strerror or exc})"
            ) from None
        remove_stale_temporaries(folder)

    def _path(self, job: Job) -> Path:
        return self.folder / f"{job_key(job)}.json"

    def get(self, job: Job) -> Summary | None:
        """The cached summary of ``job``, or None (missing, or damaged: then said on stderr)."""
        if not self.read:
            return None
        path = self._path(job)
        try:
            raw = read_regular(path, max_record_bytes(job))
        except FileNotFoundError:
            return None
        except OSError as exc:
            _damaged(path, f"unreadable: {exc.strerror}")
            return None
        except ValueError as exc:
            _damaged(path, str(exc))
            return None
        try:
            return self.decode(raw, job)
        except (ValueError, KeyError, TypeError, IndexError, RecursionError) as exc:
            _damaged(path, str(exc).splitlines()[0][:120] if str(exc) else type(exc).__name__)
            return None

    @staticmethod
    def decode(raw: bytes, job: Job) -> Summary:
        """The summary a cache file's bytes hold for ``job``, every field checked.

        Args:
            raw: the file's content.
            job: the job the file is read for.

        Returns:
            The summary.

        Raises:
            ValueError: not JSON, not the layout of a cache file, another job's result, a hash
                that does not match, a summary of the wrong types or lengths, or fields that
                contradict each other (:func:`check_invariants`).
        """
        try:
            data = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            raise ValueError("not JSON") from None
        if not isinstance(data, dict) or not {"job", "summary", "sha256"} <= data.keys():
            raise ValueError("not a cache file: job, summary and sha256 expected")
        if data["job"] != _normal(job.describe()):
            raise ValueError("it holds the result of another job")
        summary = data["summary"]
        if not isinstance(summary, dict) or data["sha256"] != summary_sha256(summary):
            raise ValueError("its content does not match its hash")
        decoded = check_summary(summary, SubgoalGraph.parse(job.subgoals).n)
        check_invariants(decoded, job)
        return decoded

    def put(self, job: Job, summary: Summary) -> None:
        """Cache the summary of a finished job (atomically), with the job and a content hash.

        Raises:
            ParameterError: the file cannot be written (a full disk, say).
        """
        data = summary.to_json()
        path = self._path(job)
        record = {"job": job.describe(), "summary": data, "sha256": summary_sha256(data)}
        write_json(path, record)


def git_commit() -> str | None:
    """The git commit of the checkout this package runs from, or None."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def provenance(jobs: Sequence[Job], argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Where a result came from: versions, engine, parameters, seeds, world hashes, command."""
    worlds = sorted({job.world for job in jobs})
    return {
        "package_version": __version__,
        "spec_version": SPEC_VERSION,
        "engines": sorted({job.describe()["engine"] for job in jobs}),
        "seeds": sorted({job.config.seed for job in jobs}),
        "parameters": [
            json.loads(text)
            for text in sorted(
                {
                    json.dumps(job.describe()["config"] | {"seed": None}, sort_keys=True)
                    for job in jobs
                }
            )
        ],
        "world_sha256": {world: world_sha256(world) for world in worlds},
        "command": list(sys.argv if argv is None else argv),
        "time_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "git_commit": git_commit(),
        "python": sys.version.split()[0],
    }
