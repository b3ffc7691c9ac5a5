"""Every option of every command is exercised by a test (issue 29, item 5).

The first test walks the command line's parser and fails when an option is named by no test
file of ``proofs_tests/`` (nor by the error catalogue, whose command lines ``test_errors.py``
runs); the others exercise the options that no other test named, each by the effect it is
meant to have (not only its exit code).
"""

from __future__ import annotations

import argparse
import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from subgoal_rl import __version__, api
from subgoal_rl.audit.report import AuditReport
from subgoal_rl.cli import build_parser
from subgoal_rl.commands.learn import result_json
from subgoal_rl.config import LearnConfig
from subgoal_rl.trials import jobs

from ..reliability.test_reliability import run_cli
from ..tools import TESTS, suite_files

AUDIT = ("audit", "--world", "gw2", "--subgoals", "key1 -> key2 -> F", "--seeds", "2")
"""A quick audit: two seeds of gw2 (with ``--episodes`` below)."""


def options(parser: argparse.ArgumentParser, path: str = "") -> Iterator[tuple[str, str]]:
    """(command, option) for every option of ``parser`` and its subcommands but ``--help``."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from options(sub, f"{path} {name}".strip())
        elif action.option_strings and action.dest != "help":
            yield path, max(action.option_strings, key=len)


def test_every_option_of_every_command_is_named_by_a_test() -> None:
    files = [*suite_files(), TESTS / "reliability" / "catalogue.py"]
    text = "\n".join(p.read_text(encoding="utf-8") for p in files)
    found = list(options(build_parser()))
    assert len(found) > 50
    unnamed = [(c, o) for c, o in found if not re.search(re.escape(o) + r"(?![\w-])", text)]
    assert unnamed == []


def test_version_prints_the_package_version(capsys: pytest.CaptureFixture[str]) -> None:
    from subgoal_rl import cli

    with pytest.raises(SystemExit) as exc:
        cli.main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"subgoal-rl {__version__}"


def test_learn_extension_runs_the_extension() -> None:
    argv = ("learn", "--world", "gw2-cost", "--subgoals", "key1 -> key2 -> F")
    argv += ("--episodes", "30", "--max-episodes", "30", "--seed", "2", "--json")
    code, out, _ = run_cli(*argv, "--extension", "E-1")
    assert code == 0
    code, plain, _ = run_cli(*argv)
    assert code == 0
    config = {"seed": 2, "episodes": 30, "max_episodes": 30}
    trial = api.learn("gw2-cost", "key1 -> key2 -> F", extensions=("E-1",), **config)
    assert json.loads(out) == json.loads(json.dumps(result_json(trial.result)))
    assert json.loads(out)["d"] != json.loads(plain)["d"]  # E-1 judges by Q_F on a cost world


def reproduce(tmp_path: Path, *extra: str) -> dict[str, Any]:
    argv = ("reproduce", "table2", "--seeds", "1", "--horizon", "5", "--max-episodes", "5")
    code, _, _ = run_cli(*argv, "--jobs", "1", "--no-plots", "--out", str(tmp_path), *extra)
    assert code == 0
    result: dict[str, Any] = json.loads((tmp_path / "table2.json").read_text(encoding="utf-8"))
    return result


def test_reproduce_reading_and_extension_reach_every_trial(tmp_path: Path) -> None:
    result = reproduce(tmp_path, "--reading", "one-key", "--extension", "E-1")
    assert result["world"] == "gw2@one-key"
    parameters = result["provenance"]["parameters"]
    assert parameters and all(p["extensions"] == ["E-1"] for p in parameters)


def counted(monkeypatch: pytest.MonkeyPatch) -> list[jobs.Job]:
    """The jobs run from now on (the cache's hits are not run)."""
    ran: list[jobs.Job] = []
    honest = jobs.run_job

    def run(job: jobs.Job) -> Any:
        ran.append(job)
        return honest(job)

    monkeypatch.setattr(jobs, "run_job", run)
    return ran


def test_reproduce_fresh_runs_the_cached_trials_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    first = reproduce(tmp_path)
    ran = counted(monkeypatch)
    assert reproduce(tmp_path)["rows"] == first["rows"] and ran == []
    assert reproduce(tmp_path, "--fresh")["rows"] == first["rows"] and len(ran) == 6


def test_sweep_fresh_runs_the_cached_trials_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    argv = ("sweep", "--episodes", "3", "--seeds", "2", "--jobs", "1", "--out", str(tmp_path))
    assert run_cli(*argv)[0] == 0
    ran = counted(monkeypatch)
    assert run_cli(*argv)[0] == 0 and ran == []
    assert run_cli(*argv, "--fresh")[0] == 0 and len(ran) == 2


def test_conformance_verbose_lists_the_cases_that_pass() -> None:
    program = ("conformance", "--program", "python -m subgoal_rl.conformance.reference")
    code, quiet, _ = run_cli(*program, "--suite", "rng")
    assert code == 0
    code, loud, _ = run_cli(*program, "--suite", "rng", "--verbose")
    assert code == 0
    assert len(loud.splitlines()) > len(quiet.splitlines()) + 10
    assert re.search(r"\bsplitmix64\b", loud) and not re.search(r"\bsplitmix64\b", quiet)


def audit_json(tmp_path: Path, *extra: str) -> AuditReport:
    argv = (*AUDIT, "--episodes", "40", "--jobs", "1", "--no-plots", "--out", str(tmp_path))
    code, _, _ = run_cli(*argv, *extra)
    assert code == 0
    return AuditReport.from_json(json.loads((tmp_path / "audit.json").read_text("utf-8")))


def test_audit_extension_evidence_and_bootstrap_seed_reach_the_report(tmp_path: Path) -> None:
    args = ("--extension", "E-1", "--evidence", "share", "--bootstrap-seed", "7")
    report = audit_json(tmp_path, *args)
    assert report.config.extensions == ("E-1",)
    assert report.thresholds.evidence == "share" and report.bootstrap_seed == 7
    same = api.audit_subgoals(
        "gw2",
        "key1 -> key2 -> F",
        seeds=2,
        episodes=40,
        config=LearnConfig(extensions=("E-1",)),
        evidence="share",
        bootstrap_seed=7,
    )
    assert report.to_json()["subgoal_audits"] == same.to_json()["subgoal_audits"]


def test_audit_fresh_runs_the_cached_trials_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    first = audit_json(tmp_path)
    ran = counted(monkeypatch)
    assert audit_json(tmp_path) == first and ran == []
    assert audit_json(tmp_path, "--fresh") == first and len(ran) > 0


@pytest.mark.slow
def test_audit_bench_split_and_horizons_choose_the_tasks(tmp_path: Path) -> None:
    argv = ("audit", "bench", "--split", "calibration", "--horizons", "4,6", "--seeds", "0..0")
    code, _, _ = run_cli(*argv, "--jobs", "1", "--out", str(tmp_path))
    assert code == 0
    report = (tmp_path / "bench.md").read_text(encoding="utf-8")
    assert report.startswith("Split `calibration`: generator seeds 0..4, trial seeds 0..0")
    assert "### Horizon 4" in report and "### Horizon 6" in report
    assert "### Horizon 1000" not in report


@pytest.mark.slow
def test_bench_compile_times_the_compile(tmp_path: Path) -> None:
    pytest.importorskip("numba")
    out = tmp_path / "bench.json"
    code, text, _ = run_cli("bench", "--quick", "--no-c", "--repeats", "1", "--json", str(out))
    assert code == 0 and "JIT: cold" not in text
    without = json.loads(out.read_text(encoding="utf-8"))
    code, text, _ = run_cli(
        "bench", "--quick", "--no-c", "--repeats", "1", "--compile", "--json", str(out)
    )
    assert code == 0 and "JIT: cold" in text
    added = set(json.loads(out.read_text(encoding="utf-8"))) - set(without)
    assert added and all("jit" in key.lower() or "compile" in key.lower() for key in added)
