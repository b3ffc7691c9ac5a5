"""Build the test-vector files deterministically from the reference.

One file per suite, ``<suite>.json``: a JSON object whose ``cases`` list holds one case a line
(keys sorted, cases in a stable order), so that the files diff well; plus ``index.json``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from subgoal_rl._version import SPEC_VERSION
from subgoal_rl.conformance import codec
from subgoal_rl.conformance.cases import FUNCTIONS, SUITES, VARIANTS, Case, all_cases
from subgoal_rl.conformance.reference import answer

FORMAT = "subgoal-rl-vectors/1"
"""The format identifier written into every vector file."""


VECTORS_DIR = Path(__file__).resolve().parent / "vectors"
"""Where the vector files live: inside the package (``subgoal_rl/conformance/vectors``), so
that an installed wheel carries them; ``spec/vectors/README.md`` describes them."""


def default_dir() -> Path:
    """The package's vector directory, :data:`VECTORS_DIR` (in a checkout or a wheel)."""
    return VECTORS_DIR


def vector(case: Case) -> dict[str, Any]:
    """One case as stored: manifest, encoded input and the reference's output or error kind.

    Raises:
        SubgoalRLError: the case is malformed (a protocol error of the case itself).
    """
    encoded = {**codec.encode(case.input), **dict(case.raw)}
    response = answer(case.function, encoded)
    record: dict[str, Any] = {"manifest": case.manifest(SPEC_VERSION), "input": encoded}
    if "output" in response:
        record["output"] = response["output"]
    else:
        record["error"] = response["error"].split(":", 1)[0]
    return record


def _dumps(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def suite_text(suite: str, records: Iterable[dict[str, Any]]) -> str:
    """The text of one suite file."""
    lines = ",\n".join(_dumps(r) for r in records)
    return (
        f'{{"cases": [\n{lines}\n],\n"format": {_dumps(FORMAT)},\n'
        f'"spec_version": {_dumps(SPEC_VERSION)},\n"suite": {_dumps(suite)}}}\n'
    )


def build(cases: Iterable[Case] | None = None) -> dict[str, str]:
    """Every vector file's name and text.

    Args:
        cases: the cases to build (default: :func:`~.cases.all_cases`).

    Returns:
        ``{"equations.json": text, ..., "index.json": text}``.
    """
    by_suite: dict[str, list[dict[str, Any]]] = {suite: [] for suite in SUITES}
    for case in all_cases() if cases is None else cases:
        by_suite[case.suite].append(vector(case))
    files = {f"{suite}.json": suite_text(suite, recs) for suite, recs in by_suite.items()}
    index = {
        "format": FORMAT,
        "spec_version": SPEC_VERSION,
        "suites": [
            {
                "suite": suite,
                "file": f"{suite}.json",
                "cases": len(recs),
                "functions": sorted({r["manifest"]["function"] for r in recs}),
            }
            for suite, recs in by_suite.items()
        ],
        "functions": {
            name: {"suite": info.suite, "equations": list(info.equations)}
            for name, info in FUNCTIONS.items()
        },
        "variants": list(VARIANTS),
    }
    files["index.json"] = json.dumps(index, sort_keys=True, indent=1) + "\n"
    return files


def write(out: Path, files: dict[str, str]) -> list[Path]:
    """Write the files into ``out`` (created if needed); return the paths written."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in files.items():
        path = out / name
        path.write_text(text, encoding="utf-8")
        paths.append(path)
    return paths


def missing(out: Path, files: dict[str, str]) -> list[str]:
    """The names of the files of ``files`` that ``out`` does not hold."""
    return [name for name in files if not (out / name).is_file()]


def stale(out: Path, files: dict[str, str]) -> list[str]:
    """The names of the files in ``out`` that are missing or differ from ``files``."""
    return [
        name
        for name, text in files.items()
        if not (out / name).is_file() or (out / name).read_text(encoding="utf-8") != text
    ]
