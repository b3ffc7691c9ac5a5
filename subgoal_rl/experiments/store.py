"""Results that survive: atomic files, a cache of finished trials, and provenance.

Every result file is written to a temporary file in the same folder and renamed over the
target, so an interrupted run never leaves a half-written file. Each finished trial is cached
under a key derived from everything that determines it (world content, graph, parameters,
seed, engine, spec and package versions), so a rerun after a kill recomputes nothing that
finished and produces the same results.
"""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from datetime import UTC, datetime
from functools import cache
from pathlib import Path
from typing import Any

from subgoal_rl import SPEC_VERSION, __version__
from subgoal_rl.errors import ParameterError
from subgoal_rl.experiments.backends import Job, Summary
from subgoal_rl.worlds import load_map


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON atomically (floats round-trip exactly)."""
    atomic_write_text(path, json.dumps(data, indent=1, sort_keys=True, allow_nan=False) + "\n")


def ensure_writable(folder: Path) -> Path:
    """Create ``folder`` if needed and check that files can be written in it.

    Raises:
        ParameterError: the folder cannot be created or written.
    """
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
    """The SHA-256 of a world's map text (built-in name or path)."""
    return load_map(world).sha256


def job_key(job: Job) -> str:
    """The cache key of a job: a hash of everything that determines its result."""
    payload = {
        "job": job.describe(),
        "world_sha256": world_sha256(job.world),
        "spec_version": SPEC_VERSION,
        "package_version": __version__,
    }
    text = json.dumps(payload, sort_keys=True)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]


class ResultCache:
    """Finished trials as one JSON file each under ``folder``, keyed by :func:`job_key`."""

    def __init__(self, folder: Path, *, read: bool = True) -> None:
        """Use (and create) ``folder``; ``read=False`` recomputes every job but keeps results."""
        self.folder = folder
        self.read = read
        folder.mkdir(parents=True, exist_ok=True)

    def _path(self, job: Job) -> Path:
        return self.folder / f"{job_key(job)}.json"

    def get(self, job: Job) -> Summary | None:
        """The cached summary of ``job``, or None (a damaged file counts as missing)."""
        if not self.read:
            return None
        path = self._path(job)
        try:
            data = json.loads(path.read_text("utf-8"))
            return Summary.from_json(data["summary"])
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def put(self, job: Job, summary: Summary) -> None:
        """Cache the summary of a finished job (atomically)."""
        write_json(self._path(job), {"job": job.describe(), "summary": summary.to_json()})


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
