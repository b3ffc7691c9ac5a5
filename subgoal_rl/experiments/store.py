"""Results that survive: atomic files, a cache of finished trials, and provenance.

Every result file is written to a temporary file in the same folder and renamed over the
target, so an interrupted run never leaves a half-written file. Each finished trial is cached
under a key derived from everything that determines it (world content, graph, parameters,
seed, engine, spec and package versions), so a rerun after a kill recomputes nothing that
finished and produces the same results.
"""

from __future__ import annotations

import gzip
import hashlib
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from functools import cache
from pathlib import Path
from typing import Any

from subgoal_rl._version import SPEC_VERSION, __version__
from subgoal_rl.errors import ParameterError
from subgoal_rl.experiments.backends import Job, Summary
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.worlds import load_map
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
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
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
    written: list[tuple[str, Path]] = []
    try:
        for path, data in files.items():
            written.append((_write_temporary(path, data), path))
        for tmp, path in written:
            os.replace(tmp, path)
    finally:
        for tmp, _ in written:
            Path(tmp).unlink(missing_ok=True)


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


def ensure_writable(folder: Path | str) -> Path:
    """Create ``folder`` if needed and check that files can be written in it.

    Args:
        folder: the ``--out`` folder (``""`` is refused rather than read as the current one).

    Returns:
        The folder as a path.

    Raises:
        ParameterError: an empty name, or the folder cannot be created or written.
    """
    if str(folder) == "":
        raise ParameterError("--out must name a folder, got ''")
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".write-test.")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ParameterError(f"--out {folder}: cannot write there ({exc.strerror})") from None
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
        """Use (and create) ``folder``; ``read=False`` recomputes every job but keeps results."""
        self.folder = folder
        self.read = read
        folder.mkdir(parents=True, exist_ok=True)

    def _path(self, job: Job) -> Path:
        return self.folder / f"{job_key(job)}.json"

    def get(self, job: Job) -> Summary | None:
        """The cached summary of ``job``, or None (missing, or damaged: then said on stderr)."""
        if not self.read:
            return None
        path = self._path(job)
        try:
            raw = path.read_bytes()
        except FileNotFoundError:
            return None
        except OSError as exc:
            _damaged(path, f"unreadable: {exc.strerror}")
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
                that does not match, or a summary of the wrong types or lengths.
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
        return check_summary(summary, SubgoalGraph.parse(job.subgoals).n)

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
