"""The table of scores of ``docs/mutation.md``, rendered from the mutation runner's results.

``proofs_tests/mutation/results.json`` is what ``python proofs_tests/mutation/run.py`` writes
(its ``--summarize`` recounts it from ``outcomes.jsonl`` for the code as it stands); the table
has one row per module with the command that reruns it. ``docs/test_docs_sync.py`` checks the
table is fresh.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from . import COMMAND, replace_block

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "mutation.md"
RESULTS = REPO / "proofs_tests" / "mutation" / "results.json"
BEGIN = f"<!-- BEGIN GENERATED SCORES: {COMMAND} -->"
END = "<!-- END GENERATED SCORES -->"


def _score(module: dict[str, Any]) -> str:
    """The score as a percentage with one decimal, or "-" when no mutant was judged."""
    score = module["score"]
    return "-" if score is None else f"{100 * score:.1f}%"


def scores_table(results: dict[str, Any]) -> str:
    """The generated table: one row per module of ``results`` (``results.json``), in its order.

    Args:
        results: the runner's results, with ``modules`` (counts per module, its ``tests``).

    Returns:
        The block, markers included. Killed counts time-outs and errors (the method, below);
        "by new tests" counts the mutants killed only by tests written for the survivors.
    """
    rows = [
        "| module | mutants | killed (by new tests) | equivalent | surviving | not run | score "
        "| rerun |",
        "|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for name, m in results["modules"].items():
        killed = m["killed"] + m["timeout"] + m["error"] + m["killed_by_new_test"]
        rows.append(
            f"| `{name}` | {m['total']} | {killed} ({m['killed_by_new_test']}) | "
            f"{m['equivalent']} | {m['survived']} | {m['not_run']} | {_score(m)} | "
            f"`python proofs_tests/mutation/run.py --module {name}` |"
        )
    return "\n".join([BEGIN, *rows, END])


def render(text: str) -> str:
    """``text`` (docs/mutation.md) with its table of scores replaced by ``results.json``'s."""
    results = json.loads(RESULTS.read_text(encoding="utf-8"))
    return replace_block(text, BEGIN, END, scores_table(results))
