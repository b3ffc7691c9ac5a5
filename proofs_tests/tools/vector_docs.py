"""The parts of the docs generated from the committed test vectors.

The counts of ``docs/porting.md`` (cases, random cases, wrong readings) and the table of
``docs/errors.md`` on the error vectors of spec 0.4.0 / 0.5.0; ``porting/test_vectors.py``
checks they are fresh.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from subgoal_rl.conformance import cases, fuzz

from . import COMMAND, replace_block

REPO = Path(__file__).resolve().parents[2]
VECTORS = REPO / "subgoal_rl" / "conformance" / "vectors"
PORTING = REPO / "docs" / "porting.md"
ERRORS = REPO / "docs" / "errors.md"
RANDOM_COUNT = 200
"""The ``--random`` count that docs/porting.md quotes (seed 0)."""

VECTORS_OF_0_5_0 = (
    "splitmix64.seed_plain_2_53", "splitmix64.seed_plain_above_2_53",
    "splitmix64.seed_plain_2_64_minus_1", "splitmix64.seed_plain_2_64",
    "splitmix64.seed_u64_2_64", "splitmix64.integral_float_seed",
    "splitmix64.integral_float_count", "epsilon_greedy_draw.u_nan",
    "trial.seed_plain_2_64_minus_1", "trial.seed_u64_2_64", "trial.episodes_integral_float",
    "trial.tables_null", "control_step.judgement_null", "trial.extensions_repeated",
    "trial.extensions_null", "trial.verdicts_null", "trial.slip_null",
    "slipped_action.action_integral_float", "slipped_action.action_u64_tag",
    "harm_share.integral_float_count", "harm_share.u64_tag_count", "harm_share.count_2_53",
)  # fmt: skip
"""The error vectors added with spec 0.5.0 (the edges of the encoding); the other error cases
of the extensions suite came with 0.4.0."""

ERRORS_BEGIN = f"<!-- BEGIN GENERATED TABLE vectors: {COMMAND} -->"
ERRORS_END = "<!-- END GENERATED TABLE vectors -->"


def committed_records() -> list[dict[str, Any]]:
    """Every case of the committed vector files, in suite order."""
    return [
        case
        for suite in cases.SUITES
        for case in json.loads((VECTORS / f"{suite}.json").read_text(encoding="utf-8"))["cases"]
    ]


def porting_text(text: str, records: list[dict[str, Any]] | None = None) -> str:
    """docs/porting.md with its counts set: cases, random cases and wrong readings.

    Args:
        text: the page.
        records: the vectors' cases; None reads the committed ones.

    Returns:
        The page with the three counts replaced.

    Raises:
        ValueError: a count's sentence is not in the page exactly once.
    """
    records = committed_records() if records is None else records
    n_random = len(fuzz.random_cases(RANDOM_COUNT, 0))
    substitutions = (
        (r'(--program "node ports/js/main\.js"\n    \.\.\.\n    )\d+', len(records)),
        (rf"(--random {RANDOM_COUNT} --seed 0\n    )\d+", n_random),
        (r"(built to expose )\d+", len(cases.VARIANTS)),
    )
    for pattern, number in substitutions:
        text, n = re.subn(pattern, rf"\g<1>{number}", text)
        if n != 1:
            raise ValueError(f"docs/porting.md: {pattern!r} found {n} times")
    return text


def errors_table(records: list[dict[str, Any]]) -> str:
    """The generated table of docs/errors.md: the error vectors of spec 0.4.0 and 0.5.0."""
    rows = [
        "| vector | bad input | error | spec |",
        "|---|---|---|---|",
    ]
    for r in records:
        name = r["manifest"]["case"]
        if "error" in r and (r["manifest"]["suite"] == "extensions" or name in VECTORS_OF_0_5_0):
            what = r["manifest"]["description"].split(": ", 1)[1].replace("|", "\\|")
            since = "0.5.0" if name in VECTORS_OF_0_5_0 else "0.4.0"
            rows.append(f"| `{name}` | {what} | {r['error']} | {since} |")
    return "\n".join([ERRORS_BEGIN, *rows, ERRORS_END])


def errors_text(text: str, records: list[dict[str, Any]] | None = None) -> str:
    """docs/errors.md with the generated table of the vectors' errors replaced.

    Args:
        text: the page.
        records: the vectors' cases; None reads the committed ones.

    Returns:
        The page with the table replaced.
    """
    records = committed_records() if records is None else records
    return replace_block(text, ERRORS_BEGIN, ERRORS_END, errors_table(records))
