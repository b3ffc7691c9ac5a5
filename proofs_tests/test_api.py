"""The top-level API (``subgoal_rl.learn``, ``subgoal_rl.audit``) and the README's Python.

Checks: the same trial whatever form the world and subgoals are given in, and the same as
:func:`subgoal_rl.engine.run`; the columns of c and d are named; ``import subgoal_rl`` does not
import the engines; ``subgoal_rl.audit`` is callable before and after its sub-package is
imported; every Python block of the README runs.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import subgoal_rl
from subgoal_rl import engine
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.worlds import load_world
from subgoal_rl.worlds.maps import load_map

ROOT = Path(__file__).resolve().parent.parent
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


def test_audit_is_callable_before_and_after_its_subpackage_is_imported() -> None:
    """subgoal_rl.audit(...) is the function, and after `import subgoal_rl.audit.core` the
    sub-package, callable alike; both give the report of subgoal_rl.audit.core.audit."""
    code = (
        "import subgoal_rl, types\n"
        "kind = isinstance(subgoal_rl.audit, types.ModuleType)\n"
        "a = subgoal_rl.audit('gw2', 'key1 -> F', seeds=2, episodes=20, engine='reference',"
        " workers=1)\n"
        "import subgoal_rl.audit.core as core\n"
        "b = subgoal_rl.audit('gw2', 'correct', 2, episodes=20, engine='reference', workers=1)\n"
        "c = core.audit('gw2', 'key1 -> F', 2, 20, engine='reference', workers=1)\n"
        "strip = lambda r: [(s.name, s.verdict, s.d_median) for s in r.subgoal_audits]\n"
        "print(kind, isinstance(subgoal_rl.audit, types.ModuleType), strip(a) == strip(b) =="
        " strip(c))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    ).stdout
    assert out.split() == ["False", "True", "True"]


def test_import_subgoal_rl_stays_cheap() -> None:
    """`import subgoal_rl` imports neither the API nor the engine choice nor the studies (the
    Gymnasium registration of the extra "gym" imports the reference engine, no more)."""
    code = (
        "import sys, subgoal_rl\n"
        "print([m for m in ('subgoal_rl.api', 'subgoal_rl.engine', 'subgoal_rl.fast',"
        " 'subgoal_rl.audit', 'subgoal_rl.experiments', 'numba', 'matplotlib')"
        " if m in sys.modules])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
    ).stdout
    assert out.strip() == "[]"


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)


def test_every_python_block_of_the_readme_runs() -> None:
    """The README's Python examples run as they are written (each in a fresh namespace)."""
    blocks = _python_blocks((ROOT / "README.md").read_text(encoding="utf-8"))
    assert any("subgoal_rl.learn(" in block for block in blocks)
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {"__name__": "readme"})
