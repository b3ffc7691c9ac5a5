"""The citation: CITATION.cff is valid Citation File Format 1.2.0 with the keys it requires,
names this version and license, and gives the paper as the preferred citation, with the
same reference as the README; LICENSE is the MIT license that pyproject declares.
"""

from __future__ import annotations

import tomllib
from typing import Any

import yaml

import subgoal_rl

from ..conftest import REPO

REQUIRED = {"cff-version", "message", "title", "authors"}
"""The keys CFF 1.2.0 requires of the file."""

PAPER = {
    "title": "Controlled Use of Subgoals in Reinforcement Learning",
    "authors": [{"family-names": "Murata", "given-names": "J."}],
    "collection-title": "Robotics, Automation and Control",
    "publisher": {"name": "InTech"},
    "year": 2008,
    "start": 167,
    "end": 182,
}
"""The paper as the seed's README gives it (its pages 167-182)."""


def _cff() -> dict[str, Any]:
    loaded = yaml.safe_load((REPO / "CITATION.cff").read_text(encoding="utf-8"))
    assert isinstance(loaded, dict)
    return loaded


def _pyproject() -> dict[str, Any]:
    return tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def test_citation_file_has_the_required_keys_and_this_release() -> None:
    cff = _cff()
    assert not REQUIRED - set(cff)
    assert cff["cff-version"] == "1.2.0"
    assert cff["type"] == "software"
    assert cff["title"] == _pyproject()["name"]
    assert cff["version"] == subgoal_rl.__version__
    assert cff["license"] == _pyproject()["license"]
    assert all("name" in a or "family-names" in a for a in cff["authors"])


def test_the_preferred_citation_is_the_paper() -> None:
    cited = _cff()["preferred-citation"]
    assert {k: cited.get(k) for k in PAPER} == PAPER
    readme = " ".join((REPO / "README.md").read_text(encoding="utf-8").split())
    reference = (
        f'J. Murata, "{PAPER["title"]}", in *{PAPER["collection-title"]}*, InTech, 2008, '
        "pp. 167-182."
    )
    assert reference in readme


def test_the_license_file_is_the_declared_mit_license() -> None:
    text = (REPO / "LICENSE").read_text(encoding="utf-8")
    assert _pyproject()["license"] == "MIT"
    assert text.startswith("MIT License\n")
    assert "Permission is hereby granted, free of charge" in text
