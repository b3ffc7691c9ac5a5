"""The user's env at the top level (issue 25, item 3): ``subgoal_rl.learn`` and
``subgoal_rl.audit_subgoals`` on an env object or a registered id, and the command line's
``--env``.

Checks: gw2 through Gymnasium (by id, as an object, on either path) gives the built-in world's
trial and audit; the baseline problems' audit trials on the tabulated path equal the adapter's;
the worked example (``examples/button_corridor.py``) runs from Python and from the command
line with the same numbers; the env options are refused with a grid world; FrozenLake gets
the tabulator's one line, not a MapError.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("gymnasium")

import gymnasium

import subgoal_rl
from subgoal_rl.api import ENGINE_PATHS, Trial, is_env
from subgoal_rl.audit.core import audit
from subgoal_rl.audit.env_trials import EnvTask, env_trials
from subgoal_rl.audit.gym_trials import problem_trials
from subgoal_rl.audit.trials import TrialRequest
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.gym import GridWorldEnv
from subgoal_rl.gym.detectors import InfoKey
from subgoal_rl.worlds import load_world

from ..conftest import REPO

GRAPH = "key1 -> key2 -> F"
KEYS = {"key1": InfoKey("picked", 1), "key2": InfoKey("picked", 2), "door": InfoKey("none")}
EXAMPLE = REPO / "examples" / "button_corridor.py"


def assert_same_trial(a: Trial, b: Trial) -> None:
    """Two trials equal in every reading (arrays bit for bit)."""
    assert (a.first_arrival, a.first_optimal, a.optimal_length) == (
        b.first_arrival,
        b.first_optimal,
        b.optimal_length,
    )
    assert a.greedy_lengths == b.greedy_lengths and a.steps == b.steps
    for x, y in [(a.c, b.c), (a.d, b.d), (a.result.verdicts, b.result.verdicts)]:
        assert x.shape == y.shape and x.tobytes() == y.tobytes()
    assert a.final("d") == b.final("d") and a.at_horizon() == b.at_horizon()


@pytest.mark.parametrize(("engine", "path"), [("auto", "tabulated"), ("reference", "adapter")])
@pytest.mark.slow
def test_gw2_through_gymnasium_is_the_built_in_worlds_trial(engine: str, path: str) -> None:
    params: dict[str, Any] = {"seed": 3, "episodes": 40, "max_episodes": 400}
    grid = subgoal_rl.learn("gw2", GRAPH, **params)
    by_id = subgoal_rl.learn("subgoal_rl/GW2-v0", GRAPH, detectors=KEYS, engine=engine, **params)
    assert by_id.path == path and grid.path is None and ENGINE_PATHS[engine] in ("auto", path)
    assert by_id.world == "subgoal_rl/GW2-v0" and by_id.subgoals == grid.subgoals
    assert by_id.first_optimal is not None  # it went on to the optimum, as the grid world did
    assert_same_trial(by_id, grid)
    env = GridWorldEnv(load_world("gw2"))  # no TimeLimit: max_steps ends the episodes
    as_object = subgoal_rl.learn(env, GRAPH, detectors=KEYS, engine=engine, **params)
    assert as_object.world == "GridWorldEnv"
    assert_same_trial(as_object, grid)
    assert str(by_id).splitlines()[1:] == str(grid).splitlines()[1:]
    assert str(by_id).startswith(f"env subgoal_rl/GW2-v0 ({by_id.path}), subgoals {GRAPH}")
    assert by_id.episode_columns() == grid.episode_columns()


def test_the_audit_on_gw2_through_gymnasium_is_the_built_in_worlds_audit() -> None:
    grid = subgoal_rl.audit_subgoals("gw2", GRAPH, seeds=2, episodes=60, workers=1)
    env = subgoal_rl.audit_subgoals("subgoal_rl/GW2-v0", GRAPH, seeds=2, episodes=60,
                                    detectors=KEYS)  # fmt: skip
    assert env.world == "subgoal_rl/GW2-v0"
    assert env.subgoal_audits[0].detour  # the walks were measured on the tabulated path
    assert replace(env, world="gw2") == grid  # every field but the provenance
    assert env.to_json()["subgoal_audits"] == grid.to_json()["subgoal_audits"]


@pytest.mark.parametrize(
    ("problem", "subgoals"),
    [("taxi-paper", "depot -> pickup -> F"), ("gw2", "key2 -> key1 -> F")],
)
@pytest.mark.slow
def test_the_problems_audit_on_the_tabulated_path_is_the_adapters(
    problem: str, subgoals: str
) -> None:
    reports = [
        audit(problem, subgoals, 2, 60, trials=problem_trials(problem, 1, path))
        for path in ("auto", "adapter")
    ]
    assert reports[0] == reports[1]
    assert any(s.detour for s in reports[0].subgoal_audits)


def test_is_env_tells_an_env_from_a_world(tmp_path: Path) -> None:
    for world in ("gw2", "gw2@accumulate", "maps/mine.txt", load_world("gw2"), Path("x-v1")):
        assert not is_env(world), world
    for world in ("FrozenLake-v1", "subgoal_rl/GW2-v0", "subgoal_rl.gym:subgoal_rl/GW2-v0"):
        assert is_env(world), world
    assert is_env(GridWorldEnv(load_world("gw2")))
    existing = tmp_path / "map-v1"
    existing.write_text("S.G\n")
    assert not is_env(str(existing))  # a file of that name is a map


def test_env_options_are_refused_with_a_grid_world() -> None:
    with pytest.raises(ParameterError, match=r"^detectors=, state_key= are for a Gymnasium"):
        subgoal_rl.learn("gw2", GRAPH, detectors=KEYS, state_key=lambda o, e: o, episodes=1)
    with pytest.raises(ParameterError, match=r"^optimal_length= are for a Gymnasium"):
        subgoal_rl.audit_subgoals("gw2", GRAPH, seeds=1, episodes=1, optimal_length=None)
    with pytest.raises(ParameterError, match=r"^world must be .* a Gymnasium environment"):
        subgoal_rl.learn(3, GRAPH)
    with pytest.raises(ParameterError, match=r"^engine must be one of \['auto', 'fast'"):
        subgoal_rl.learn("FrozenLake-v1", "none", engine="numba", episodes=1)
    with pytest.raises(ParameterError, match=r"^cache= cannot be given with a Gymnasium"):
        subgoal_rl.audit_subgoals("subgoal_rl/GW2-v0", GRAPH, detectors=KEYS, cache=object())
    with pytest.raises(GraphError, match=r"no detector for subgoal\(s\) \['key1', 'key2'\]"):
        subgoal_rl.learn("subgoal_rl/GW2-v0", GRAPH, episodes=1)


def test_frozenlake_runs_on_the_tabulated_path_not_a_map_error() -> None:
    env = gymnasium.make("FrozenLake-v1")
    assert subgoal_rl.learn(env, "none", episodes=2).path == "tabulated"  # its P, E-2.3
    trial = subgoal_rl.learn(env, "none", engine="reference", optimal_length=None, episodes=2)
    assert trial.path == "adapter" and trial.episodes == 2 and trial.first_optimal is None
    assert not any(trial.episode_columns()["optimal"])


def test_env_trials_in_worker_processes_equal_those_in_this_process() -> None:
    task = EnvTask("subgoal_rl/GW2-v0", KEYS)
    cfg = LearnConfig(episodes=15)
    requests = [TrialRequest(g, replace(cfg, seed=s), False) for g in (GRAPH, "none")
                for s in (0, 1)]  # fmt: skip
    here, there = (env_trials(task, workers=w)(requests) for w in (1, 2))
    for a, b in zip(here, there, strict=True):
        assert a.history("d").tobytes() == b.history("d").tobytes()
        assert (a.first_arrival, a.first_optimal) == (b.first_arrival, b.first_optimal)
    with pytest.raises(ParameterError, match=r"^to run the trials in worker processes"):
        env_trials(EnvTask("subgoal_rl/GW2-v0", {"key1": lambda *a: False}), workers=2)


def _example() -> Any:
    """The worked example's module (run as a file)."""
    from subgoal_rl.gym.learn_env import _module_of_file

    return _module_of_file(str(EXAMPLE), EXAMPLE.stat().st_mtime_ns)


@pytest.mark.slow
def test_the_example_from_the_command_line_is_the_python_run(tmp_path: Path) -> None:
    module = _example()
    trial = subgoal_rl.learn(module.ENV_ID, "door -> button -> F", detectors=module.DETECTORS,
                             state_key=module.state_key, seed=1, episodes=80,
                             max_episodes=80)  # fmt: skip
    common = [
        "--env", module.ENV_ID, "--detectors", f"{EXAMPLE}:DETECTORS",
        "--state-key", f"{EXAMPLE}:state_key", "--subgoals", "door -> button -> F",
    ]  # fmt: skip
    learn = subprocess.run(
        [sys.executable, "-m", "subgoal_rl", "learn", *common, "--seed", "1",
         "--episodes", "80", "--max-episodes", "80", "--json"],
        capture_output=True, text=True, check=True, cwd=REPO,
    )  # fmt: skip
    got = json.loads(learn.stdout)
    assert got["d"] == trial.d.tolist() and got["greedy_lengths"] == trial.greedy_lengths
    assert "Overriding" not in learn.stderr  # the file ran once
    out = tmp_path / "audit"
    subprocess.run(
        [sys.executable, "-m", "subgoal_rl", "audit", *common, "--seeds", "2",
         "--episodes", "80", "--out", str(out), "--no-plots"],
        capture_output=True, text=True, check=True, cwd=REPO,
    )  # fmt: skip
    report = subgoal_rl.audit_subgoals(module.ENV_ID, "door -> button -> F", seeds=2,
                                       episodes=80, detectors=module.DETECTORS,
                                       state_key=module.state_key)  # fmt: skip
    written = json.loads((out / "audit.json").read_text(encoding="utf-8"))
    assert written["subgoal_audits"] == report.to_json()["subgoal_audits"]


def test_the_command_line_refuses_env_options_without_env() -> None:
    from subgoal_rl.cli import main

    assert main(["learn", "--world", "gw2", "--detectors", "x:Y", "--episodes", "1"]) == 2


def _block(heading: str) -> str:
    """The first Python block of ``docs/ecosystem.md`` after ``heading``."""
    text = (REPO / "docs" / "ecosystem.md").read_text(encoding="utf-8")
    match = re.search(r"```python\n(.*?)```", text[text.index(heading) :], re.S)
    assert match is not None
    return match.group(1)


@pytest.mark.slow
def test_the_top_level_example_of_the_docs_runs_as_written() -> None:
    namespace: dict[str, Any] = {}
    for heading in ("### Your own environment in one call", "### Your own environment at the top"):
        exec(compile(_block(heading), "docs/ecosystem.md", "exec"), namespace)
    report, trial = namespace["report"], namespace["trial"]
    assert report.world == "ButtonCorridor" and trial.world == "ButtonCorridor"
    assert trial.path == "tabulated" and report.seeds == (0, 1, 2, 3, 4)
