"""The user's own env in one call (issue 25, item 3): ``learn_env`` and declarative detectors.

The worked example of ``docs/ecosystem.md`` (section "Your own environment in one call") is
run as written: its asserts are the test.
"""

from __future__ import annotations

import csv
import json
import pickle
import re
from operator import itemgetter
from pathlib import Path
from typing import Any

import gymnasium
import pytest

from subgoal_rl import engine
from subgoal_rl.config import LearnConfig
from subgoal_rl.errors import GraphError, ParameterError
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym import adapter
from subgoal_rl.gym.adapter import shortest_episode
from subgoal_rl.gym.detectors import Becomes, Enters, InfoKey
from subgoal_rl.gym.learn_env import choose_path, graph_detectors, learn_env, load_detectors
from subgoal_rl.gym.problems import PROBLEMS, HolesTruncate

from ..conftest import REPO

ECOSYSTEM = REPO / "docs" / "ecosystem.md"


def _example() -> str:
    text = ECOSYSTEM.read_text(encoding="utf-8")
    section = text[text.index("### Your own environment in one call") :]
    match = re.search(r"```python\n(.*?)```", section, re.S)
    assert match is not None
    return match.group(1)


def test_the_worked_example_runs_as_written() -> None:
    namespace: dict[str, Any] = {}
    exec(compile(_example(), str(ECOSYSTEM), "exec"), namespace)
    trial = namespace["trial"]
    assert trial.subgoals == ("door", "button")
    env, key = namespace["ButtonCorridor"](), namespace["state_key"]
    door = namespace["detectors"]["door"]
    assert shortest_episode(env, 0, state_key=key) == 11
    assert shortest_episode(env, 0, state_key=key, via=door) == 15  # the docs' 4-step detour


def test_declarative_detectors() -> None:
    enters = Enters((1, 2), where=itemgetter(0, 1))
    assert enters((0, 2, 5), 0, (1, 2, 0), {})
    assert not enters((1, 2, 5), 0, (1, 2, 0), {})  # already in the cell
    assert not enters((0, 2, 5), 0, (2, 2, 0), {})
    assert Enters(3)(2, 1, 3, {}) and not Enters(3)(3, 1, 3, {})
    assert InfoKey("picked", 1)(0, 0, 0, {"picked": 1})
    assert not InfoKey("picked", 1)(0, 0, 0, {"picked": 2})
    assert not InfoKey("picked")(0, 0, 0, {})
    assert InfoKey("pressed")(0, 0, 0, {"pressed": True})
    assert not InfoKey("pressed")(0, 0, 0, {"pressed": False})
    assert repr(InfoKey("picked", 1)) == "InfoKey('picked', 1)"
    assert repr(InfoKey("pressed")) == "InfoKey('pressed')"
    becomes = Becomes(bool)
    assert becomes(0, 0, 1, {}) and not becomes(1, 0, 1, {}) and not becomes(1, 0, 0, {})
    for detector in (Enters(3), InfoKey("picked", 1), InfoKey("x"), Becomes(bool)):
        assert pickle.loads(pickle.dumps(detector)) == detector


def test_info_key_detectors_give_the_key_detectors_results() -> None:
    graph = SubgoalGraph.parse("key1 -> key2 -> F")
    cfg = LearnConfig(seed=3, episodes=20)
    declared = {"key1": InfoKey("picked", 1), "key2": InfoKey("picked", 2)}
    got = learn_env("subgoal_rl/GW2-v0", "key1 -> key2 -> F", declared, cfg)
    want = adapter.learn(
        gymnasium.make("subgoal_rl/GW2-v0"), graph, PROBLEMS["gw2"]().detectors, cfg
    )
    assert got.path == "tabulated"
    assert got.result.d.tobytes() == want.d.tobytes()
    assert got.result.q.tobytes() == want.q.tobytes()


def test_the_shortest_episode_is_found_on_either_path() -> None:
    cfg = LearnConfig(seed=1, episodes=5, max_episodes=400)
    detectors = PROBLEMS["gw2"]().detectors
    trials = [
        learn_env(
            "subgoal_rl/GW2-v0", "key1 -> F", detectors, cfg, optimal_length="shortest", path=path
        )
        for path in ("auto", "adapter")
    ]
    assert trials[0].path == "tabulated"
    assert [t.result.optimal_length for t in trials] == [16, 16]
    assert trials[0].result.first_optimal == trials[1].result.first_optimal is not None
    assert trials[0].result.d.tobytes() == trials[1].result.d.tobytes()


def test_detectors_of_other_subgoals_are_ignored_and_missing_ones_named() -> None:
    detectors = PROBLEMS["gw2"]().detectors  # key1 and key2
    graph = SubgoalGraph.parse("key2 -> F")
    assert list(graph_detectors(graph, detectors)) == ["key2"]
    with pytest.raises(GraphError, match=r"no detector for subgoal\(s\) \['door'\]"):
        graph_detectors(SubgoalGraph.parse("door -> F"), detectors)
    with pytest.raises(GraphError):  # the adapter itself still wants exactly the graph's
        adapter.learn(gymnasium.make("subgoal_rl/GW2-v0"), graph, detectors, LearnConfig())


def test_the_path_choice() -> None:
    graph = SubgoalGraph.parse("a -> F")
    assert choose_path("auto", LearnConfig().checked(graph)) == "tabulated"
    assert choose_path("auto", LearnConfig(extensions=("E-1",)).checked(graph)) == "tabulated"
    assert choose_path("auto", LearnConfig(slip=0.1).checked(graph)) == "adapter"
    moved = LearnConfig(extensions=("E-1-moved",)).checked(graph)
    assert choose_path("auto", moved) == "adapter"
    assert choose_path("adapter", LearnConfig().checked(graph)) == "adapter"
    with pytest.raises(ParameterError, match='use path="adapter"'):
        choose_path("tabulated", moved)
    with pytest.raises(ParameterError, match="path must be one of"):
        choose_path("fast", LearnConfig().checked(graph))


def test_the_tabulated_path_without_numba_is_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(engine, "fast_available", lambda: False)
    cfg = LearnConfig().checked(SubgoalGraph.parse("a -> F"))
    with pytest.raises(ParameterError, match=r"the tabulated path needs numba .*path=\"adapter\""):
        choose_path("auto", cfg)
    assert choose_path("adapter", cfg) == "adapter"


def test_an_env_that_cannot_be_tabulated_is_an_error_unless_the_adapter_is_asked() -> None:
    detectors = {"east": Enters(7)}
    cfg = LearnConfig(seed=0, episodes=3)
    with pytest.raises(ParameterError, match=r"it is stochastic and wrapped in HolesTruncate"):
        learn_env(HolesTruncate(gymnasium.make("FrozenLake-v1")), "east -> F", detectors, cfg)
    env = HolesTruncate(gymnasium.make("FrozenLake-v1"))
    trial = learn_env(env, "east -> F", detectors, cfg, path="adapter")
    assert trial.path == "adapter" and trial.result.episodes == 3
    assert learn_env("FrozenLake-v1", "east -> F", detectors, cfg).path == "tabulated"
    with pytest.raises(ParameterError, match="no Gymnasium environment 'NoSuchEnv-v0'"):
        learn_env("NoSuchEnv-v0", "east -> F", detectors, cfg)


def test_detectors_are_loaded_from_a_module_or_a_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "my_detectors.py"
    path.write_text(
        "from subgoal_rl.gym.detectors import InfoKey\n"
        "DETECTORS = {'key1': InfoKey('picked', 1)}\n"
        "NOT_A_MAPPING = 3\n"
    )
    want = {"key1": InfoKey("picked", 1)}
    assert load_detectors(f"{path}:DETECTORS") == want
    monkeypatch.syspath_prepend(str(tmp_path))
    assert load_detectors("my_detectors:DETECTORS") == want
    for spec, message in [
        ("my_detectors", "must be given as module:object"),
        (f"{path}:NOT_A_MAPPING", "must name a mapping of subgoal names to detectors, got int"),
        (f"{path}:MISSING", "got NoneType"),
        ("no_such_module_here:X", "cannot load the detectors' module 'no_such_module_here'"),
        (f"{tmp_path / 'absent.py'}:X", "cannot load the detectors' module"),
    ]:
        with pytest.raises(ParameterError, match=re.escape(message)):
            load_detectors(spec)
    bad = tmp_path / "bad.py"
    bad.write_text("def (:\n")
    with pytest.raises(ParameterError, match="cannot load"):
        load_detectors(f"{bad}:X")


def test_learn_env_out_writes_the_run_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`learn --env ID --out DIR` writes the run folder a world run writes: episodes.csv (the
    --json trial's values), run.json (the env, the path, the detectors' spec, the results and
    a provenance without a world hash) and summary.txt (the printed summary)."""
    from subgoal_rl.cli import main

    path = tmp_path / "my_detectors.py"
    path.write_text(
        "from subgoal_rl.gym.detectors import InfoKey\nDETECTORS = {'key1': InfoKey('picked', 1)}\n"
    )
    argv = ["learn", "--env", "subgoal_rl/GW2-v0", "--detectors", f"{path}:DETECTORS"]
    argv += ["--subgoals", "key1 -> F", "--seed", "2", "--episodes", "6", "--max-episodes", "6"]
    assert main([*argv, "--json"]) == 0
    expected = json.loads(capsys.readouterr().out)
    run = tmp_path / "run"
    assert main([*argv, "--out", str(run)]) == 0
    captured = capsys.readouterr()
    assert (run / "summary.txt").read_text(encoding="utf-8") == captured.out
    assert captured.out.startswith("env subgoal_rl/GW2-v0 (tabulated), subgoals key1 -> F")
    with (run / "episodes.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [float(r["d:key1"]) for r in rows] == [d[0] for d in expected["d"]]
    assert [r["greedy_length"] or None for r in rows] == [
        None if v is None else str(v) for v in expected["greedy_lengths"]
    ]
    record = json.loads((run / "run.json").read_text(encoding="utf-8"))
    assert record["env"] == "subgoal_rl/GW2-v0" and "world" not in record
    assert record["path"] == record["engine"] == "tabulated"
    assert record["detectors"] == f"{path}:DETECTORS" and record["state_key"] is None
    assert record["config"]["seed"] == 2 and record["results"]["steps"] == expected["steps"]
    assert record["results"]["horizon"]["d"]["key1"] == expected["d"][5][0]
    provenance = record["provenance"]
    assert provenance["seeds"] == [2] and provenance["engines"] == ["tabulated"]
    assert provenance["parameters"][0]["episodes"] == 6 and provenance["world_sha256"] == {}
