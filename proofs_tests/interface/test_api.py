"""The top-level API (``subgoal_rl.learn``, ``subgoal_rl.audit_subgoals``) and the README's Python.

Checks: the same trial whatever form the world and subgoals are given in, and the same as
:func:`subgoal_rl.engine.run`; the columns of c and d are named; ``import subgoal_rl`` imports
neither the engines nor numba, matplotlib or Gymnasium; the root's ``__all__`` is curated and
documented; ``subgoal_rl.audit`` is the package and ``subgoal_rl.audit_subgoals`` the function,
with the evidence as a keyword; every Python block of the README runs.
"""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from dataclasses import replace

import pytest

import subgoal_rl
from subgoal_rl import engine
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.worlds import load_world
from subgoal_rl.worlds.maps import load_map

from ..conftest import REPO as ROOT

QUICK = {"episodes": 30, "seed": 2, "engine": "reference"}


def test_learn_is_engine_run_with_named_columns() -> None:
    """learn(world, subgoals, **params) is engine.run with LearnConfig(**params)."""
    trial = subgoal_rl.learn("gw2", "key2 -> key1 -> F", **QUICK)
    graph = SubgoalGraph.parse("key2 -> key1 -> F")
    direct = engine.run(
        load_world("gw2"), graph, LearnConfig(episodes=30, seed=2), engine="reference"
    )
    assert trial.d.tobytes() == direct.d.tobytes() and trial.c.tobytes() == direct.c.tobytes()
    assert trial.greedy_lengths == direct.greedy_lengths
    assert trial.subgoals == ("key2", "key1") and trial.column("key1") == 1
    assert trial.d_of("key1").tolist() == direct.d[:, 1].tolist()
    assert trial.final("d") == {"key2": direct.d[-1, 0], "key1": direct.d[-1, 1]}
    assert trial.final("c") == {"key2": direct.c[-1, 0], "key1": direct.c[-1, 1]}
    with pytest.raises(GraphError):
        trial.column("key3")


def test_learn_takes_names_paths_objects_and_presets() -> None:
    """A built-in name, a map path and a Dynamics; graph text, a preset and a SubgoalGraph."""
    base = subgoal_rl.learn("gw2", "key1 -> key2 -> F", **QUICK)
    path = ROOT / "subgoal_rl" / "worlds" / "maps" / "gw2.txt"
    assert load_map(path).rows == load_world("gw2").grid.rows
    for world in (path, str(path), load_world("gw2")):
        for subgoals in ("correct-wrong", SubgoalGraph.parse("key1 -> key2 -> F")):
            again = subgoal_rl.learn(world, subgoals, **QUICK)
            assert again.d.tobytes() == base.d.tobytes(), (world, subgoals)
            assert again.greedy_lengths == base.greedy_lengths


def test_learn_rejects_an_unknown_parameter() -> None:
    """A misspelt parameter is a ParameterError naming LearnConfig's fields."""
    with pytest.raises(ParameterError, match=r"unknown parameter.*epsiodes.*episodes"):
        subgoal_rl.learn("gw2", epsiodes=3)


def _run(code: str) -> str:
    """The output of ``code`` run by a fresh interpreter in the checkout."""
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    ).stdout


def test_audit_subgoals_is_the_audit_of_any_form_of_world_and_subgoals() -> None:
    """subgoal_rl.audit_subgoals(world, subgoals, ...) is subgoal_rl.audit.core.audit of the
    graph text, for graph text, a preset and a SubgoalGraph, a name and a map path."""
    from subgoal_rl.audit.core import audit

    quick = {"episodes": 20, "engine": "reference", "workers": 1}
    path = ROOT / "subgoal_rl" / "worlds" / "maps" / "gw2.txt"
    direct = audit(str(path), "key1 -> F", 2, **quick)
    for subgoals in ("key1 -> F", "correct", SubgoalGraph.parse("key1 -> F")):
        report = subgoal_rl.audit_subgoals(path, subgoals, 2, **quick)
        assert report == direct, subgoals
    by_name = subgoal_rl.audit_subgoals("gw2", "key1 -> F", seeds=2, **quick)
    assert by_name.findings() == direct.findings()


@pytest.mark.slow
def test_audit_takes_the_evidence_as_a_keyword() -> None:
    """evidence= is thresholds=Thresholds(evidence=...) (and sets the evidence of given
    thresholds); a value outside EVIDENCE is a ParameterError naming the valid ones."""
    from subgoal_rl.audit.rule import EVIDENCE, Thresholds

    assert EVIDENCE == ("combined", "d", "share")
    quick = {"seeds": 2, "episodes": 20, "engine": "reference", "workers": 1}
    graph = "key1 -> key2 -> F"
    for evidence in EVIDENCE:
        keyword = subgoal_rl.audit_subgoals("gw2", graph, evidence=evidence, **quick)
        spelt = subgoal_rl.audit_subgoals(
            "gw2", graph, thresholds=Thresholds(evidence=evidence), **quick
        )
        assert keyword == spelt and keyword.thresholds.evidence == evidence
    loose = Thresholds(decayed=1e-2, soft=0.5)
    both = subgoal_rl.audit_subgoals("gw2", graph, evidence="d", thresholds=loose, **quick)
    assert both.thresholds == replace(loose, evidence="d")
    with pytest.raises(ParameterError, match="evidence must be one of combined, d, share"):
        subgoal_rl.audit_subgoals("gw2", graph, evidence="dd", **quick)  # type: ignore[arg-type]


def test_subgoal_rl_audit_is_the_package_only() -> None:
    """subgoal_rl.audit is the audit package, an ordinary module (no callable module class)."""
    import types

    import subgoal_rl.audit

    assert type(subgoal_rl.audit) is types.ModuleType
    assert subgoal_rl.audit.Thresholds is subgoal_rl.Thresholds
    assert not callable(subgoal_rl.audit)


def test_import_subgoal_rl_stays_light() -> None:
    """`import subgoal_rl` imports neither Gymnasium, matplotlib, numba nor pandas, nor the
    API, the engines or the studies: the public names are imported on first use."""
    heavy = (
        "gymnasium", "matplotlib", "numba", "pandas", "subgoal_rl.api", "subgoal_rl.engine",
        "subgoal_rl.fast", "subgoal_rl.gym", "subgoal_rl.audit", "subgoal_rl.experiments",
    )  # fmt: skip
    code = f"import sys, subgoal_rl\nprint([m for m in {heavy!r} if m in sys.modules])\n"
    assert _run(code).strip() == "[]"
    code = "import sys, subgoal_rl\nsubgoal_rl.learn\nprint('subgoal_rl.api' in sys.modules)\n"
    assert _run(code).strip() == "True"


def test_the_public_api_is_curated() -> None:
    """Every name of __all__ exists, has a docstring and a row in the API reference's top
    page; dir() shows no helper of the root module (Any, TYPE_CHECKING, annotations ...)."""
    page = (ROOT / "docs" / "api" / "top-level.md").read_text(encoding="utf-8")
    for name in subgoal_rl.__all__:
        value = getattr(subgoal_rl, name)
        if name not in ("SPEC_VERSION", "__version__"):
            assert (value.__doc__ or "").strip(), name
        assert f"| `{name}` |" in page, f"docs/api/top-level.md has no row for {name}"
    code = "import subgoal_rl\nprint(' '.join(n for n in dir(subgoal_rl) if n[0] != '_'))\n"
    public = set(_run(code).split())
    assert public == set(subgoal_rl.__all__) - {"__version__"}
    with pytest.raises(AttributeError, match="has no attribute 'Trail'"):
        subgoal_rl.Trail  # noqa: B018


def test_the_lazy_names_are_the_checkers_imports() -> None:
    """The root's lazy table (_HOMES) is its TYPE_CHECKING imports, name for name and module
    for module, and together with the versions it is __all__ (so mypy sees what runs)."""
    import ast

    tree = ast.parse((ROOT / "subgoal_rl" / "__init__.py").read_text(encoding="utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If))
    imported = {
        alias.name: node.module
        for node in block.body
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    assert imported == subgoal_rl._HOMES
    assert set(subgoal_rl.__all__) == {*subgoal_rl._HOMES, "SPEC_VERSION", "__version__"}
    for name, home in subgoal_rl._HOMES.items():
        assert getattr(subgoal_rl, name) is getattr(importlib.import_module(home), name)


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)


def test_every_python_block_of_the_readme_runs() -> None:
    """The README's Python examples run as they are written (each in a fresh namespace)."""
    blocks = _python_blocks((ROOT / "README.md").read_text(encoding="utf-8"))
    assert any("subgoal_rl.learn(" in block for block in blocks)
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {"__name__": "readme"})


def test_engine_run_takes_names_as_learn_does() -> None:
    """engine.run with a world name and graph text (or a preset) is engine.run with the
    loaded world and the parsed graph; other types are a ParameterError naming the forms."""
    config = LearnConfig(episodes=20, seed=1)
    by_name = engine.run("gw2", "key1 -> F", config, engine="reference")
    by_preset = engine.run("gw2", "correct", config, engine="reference")
    direct = engine.run(
        load_world("gw2"), SubgoalGraph.parse("key1 -> F"), config, engine="reference"
    )
    assert by_name.d.tobytes() == by_preset.d.tobytes() == direct.d.tobytes()
    assert by_name.greedy_lengths == direct.greedy_lengths
    with pytest.raises(ParameterError, match=r"subgoals must be graph text .* got list"):
        engine.run("gw2", ["key1"], config)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match=r"world must be a built-in name .* got int"):
        engine.run(2, "key1 -> F", config)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="subgoals must be graph text"):
        subgoal_rl.learn("gw2", ["key1"], **QUICK)  # type: ignore[arg-type]


def test_at_horizon_reads_c_and_d_where_the_tables_do() -> None:
    """at_horizon() is c and d after the config's episodes (the horizon), also when the
    trial ran on to the optimal path; an explicit episode, 0 and one past the end."""
    trial = subgoal_rl.learn(
        "gw2", "key1 -> key2 -> F", seed=3, episodes=40, max_episodes=400, engine="reference"
    )
    assert trial.episodes > 40
    reading = trial.at_horizon()
    assert reading.episode == 40
    assert reading.d == {"key1": trial.d[39, 0], "key2": trial.d[39, 1]}
    assert reading.c == {"key1": trial.c[39, 0], "key2": trial.c[39, 1]}
    assert reading.d != trial.final("d")
    assert trial.at_horizon(7).d == {"key1": trial.d[6, 0], "key2": trial.d[6, 1]}
    assert trial.at_horizon(10**9) == trial.at_horizon(trial.episodes)
    assert trial.at_horizon(trial.episodes).d == trial.final("d")
    assert trial.at_horizon(0).d == {"key1": 1.0, "key2": 1.0}
    for bad in (-1, 2.5, True):
        with pytest.raises(ParameterError, match="horizon must be an integer >= 0"):
            trial.at_horizon(bad)  # type: ignore[arg-type]


@pytest.mark.slow
def test_print_trial_is_the_command_lines_summary(capsys: pytest.CaptureFixture[str]) -> None:
    """str(trial) is what `subgoal-rl learn` prints for the same trial; repr is one line."""
    from subgoal_rl.cli import main

    trial = subgoal_rl.learn(
        "gw2", "key1 -> key2 -> F", seed=3, episodes=40, max_episodes=400, engine="reference"
    )
    argv = ["learn", "--world", "gw2", "--subgoals", "key1 -> key2 -> F", "--seed", "3"]
    assert main([*argv, "--episodes", "40", "--max-episodes", "400", "--engine", "reference"]) == 0
    assert str(trial) + "\n" == capsys.readouterr().out
    assert "after episode 40 (the horizon" in str(trial)
    assert "\n" not in repr(trial) and len(repr(trial)) < 200
    assert repr(trial).startswith("Trial(world='gw2', subgoals='key1 -> key2 -> F', seed=3,")


def test_to_frame_is_one_row_per_episode() -> None:
    """to_frame(): episode, greedy_length (nullable), arrived, optimal, c:NAME and d:NAME."""
    pandas = pytest.importorskip("pandas")
    trial = subgoal_rl.learn("gw2", "key1 -> key2 -> F", **QUICK)
    frame = trial.to_frame()
    assert list(frame.columns) == [
        "episode", "greedy_length", "arrived", "optimal", "c:key1", "c:key2", "d:key1", "d:key2",
    ]  # fmt: skip
    assert len(frame) == trial.episodes and frame["episode"].tolist()[:2] == [1, 2]
    assert str(frame["greedy_length"].dtype) == "Int64"
    lengths = [None if v is pandas.NA else int(v) for v in frame["greedy_length"]]
    assert lengths == trial.greedy_lengths
    assert frame["arrived"].tolist() == [v is not None for v in trial.greedy_lengths]
    assert frame["d:key2"].tolist() == trial.d_of("key2").tolist()
    assert frame["c:key1"].tolist() == trial.c_of("key1").tolist()


def test_an_audit_to_frame_is_one_row_per_subgoal_and_seed() -> None:
    """AuditReport.to_frame (issue 28): tidy rows of the per-seed evidence and findings."""
    pytest.importorskip("pandas")
    report = subgoal_rl.audit_subgoals("gw2", "key1 -> key2 -> F", seeds=3, episodes=60)
    frame = report.to_frame()
    assert len(frame) == 2 * 3 and frame["seed"].tolist() == [0, 1, 2, 0, 1, 2]
    for sub in report.subgoal_audits:
        rows = frame[frame["subgoal"] == sub.name]
        assert rows["d"].tolist() == list(sub.d_final)
        assert rows["label"].tolist() == list(sub.labels)
        assert rows["effect"].tolist() == list(sub.effect)
        assert set(rows["finding"]) == {sub.finding}
    assert report.seed_rows()[0]["subgoal"] == "key1"


def test_to_frame_without_pandas_says_how_to_get_it(monkeypatch: pytest.MonkeyPatch) -> None:
    trial = subgoal_rl.learn("gw2", "key1 -> F", **QUICK)
    monkeypatch.setitem(sys.modules, "pandas", None)  # makes `import pandas` fail
    with pytest.raises(ModuleNotFoundError, match=r"Trial.to_frame needs pandas.*pip install"):
        trial.to_frame()
    assert trial.episode_columns()["d:key1"] == trial.d_of("key1").tolist()


@pytest.mark.slow
def test_at_horizon_is_what_a_table_row_reads() -> None:
    """A table row's d (Summary.at at the table's horizon) is the same trial's at_horizon()."""
    from subgoal_rl.experiments.reproduce import row_jobs
    from subgoal_rl.paper import TABLE2
    from subgoal_rl.trials.jobs import run_job

    table = replace(TABLE2, horizon=40)
    row = next(r for r in table.rows if r.subgoals == "key1 -> key2 -> F")
    (job,) = row_jobs(table, row, [3], "reference", max_episodes=400)
    summary = run_job(job)
    trial = subgoal_rl.learn(
        "gw2", row.subgoals, seed=3, episodes=40, max_episodes=400, delta=row.delta,
        engine="reference",
    )  # fmt: skip
    assert summary.episodes == trial.episodes > 40
    assert summary.at("d", 40) == tuple(trial.at_horizon().d.values())
    assert summary.at("c", 40) == tuple(trial.at_horizon().c.values())
