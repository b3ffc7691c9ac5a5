"""The tables of ``docs/errors.md``, rendered from the error catalogue.

One table per part of :mod:`proofs_tests.reliability.catalogue` (maps, graphs, parameters,
arrays) and one of the command lines; ``reliability/test_errors.py`` checks they are fresh.
"""

from __future__ import annotations

import shlex
from pathlib import Path

from ..reliability.catalogue import CLI_CASES, INPUTS, SECTIONS, Case, CliCase
from . import COMMAND, replace_block

DOC = Path(__file__).resolve().parents[2] / "docs" / "errors.md"
BEGIN = "<!-- BEGIN GENERATED TABLE {}: " + COMMAND + " -->"
END = "<!-- END GENERATED TABLE -->"


def _cell(text: str) -> str:
    """``text`` as a table cell: its ``|`` escaped."""
    return text.replace("|", "\\|")


def case_input(case: Case) -> str:
    """The "bad input" cell of an entry: its own, or the hand-written one of :data:`INPUTS`."""
    return case.input or INPUTS.get(case.id, "")


def cli_command(case: CliCase) -> str:
    """The "command" cell of a command-line entry: the command as a shell would take it."""
    words = [
        shlex.quote(a) if a.isprintable() else "$'" + a.encode("unicode_escape").decode() + "'"
        for a in case.argv
    ]
    command = f"`subgoal-rl {' '.join(words)}`"
    return f"{command} {case.note}" if case.note else command


def render_table(name: str) -> str:
    """One generated table of docs/errors.md, markers included, in catalogue order."""
    if name == "cli":
        rows = ["| id | command | exit | last line on stderr |", "|---|---|---|---|"]
        rows += [
            f"| `{c.id}` | {_cell(cli_command(c))} | {'2 + usage' if c.usage else '2'} | "
            f"`{_cell(c.last)}` |"
            for c in CLI_CASES
        ]
    else:
        rows = ["| id | bad input | error | message |", "|---|---|---|---|"]
        rows += [
            f"| `{c.id}` | {_cell(case_input(c))} | {c.raises.__name__} | `{_cell(c.message)}` |"
            for c in SECTIONS[name]
        ]
    return "\n".join([BEGIN.format(name), *rows, END])


def render(text: str) -> str:
    """``text`` (docs/errors.md) with each generated table replaced by the catalogue's.

    Raises:
        ValueError: a table's BEGIN ... END markers are missing.
    """
    for name in [*SECTIONS, "cli"]:
        text = replace_block(text, BEGIN.format(name), END, render_table(name))
    return text
