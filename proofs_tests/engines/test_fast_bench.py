"""The benchmark's yardstick and worlds: the C loop does the engines' arithmetic, bit for bit.

Checks: ``subgoal_rl/benchmark/trial_loop.c`` (built with gcc -O2 as the benchmark builds it)
reproduces the compiled engine's Q, Q_i, final c and d, greedy lengths, steps and first arrival
/ optimal on random worlds and on GW2 correct->wrong, so that its speed is a fair comparison; the
scaling study's corridor and room worlds (``subgoal_rl.worlds.builders``) have the shape
``docs/performance.md`` says; ``subgoal-rl bench`` runs and reports bit identity.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given

from subgoal_rl import cli, fast
from subgoal_rl.benchmark.c_loop import (
    C_SOURCE,
    build_c_loop,
    fnv1a,
    run_c_loop,
    same_as_c,
    write_c_input,
)
from subgoal_rl.benchmark.timing import CASES
from subgoal_rl.config import LearnConfig
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.worlds import build_dynamics, load_world, parse_map
from subgoal_rl.worlds.builders import corridor_world, open_map

from ..conftest import budget
from ..strategies import TrialCase, trial_cases

needs_gcc = pytest.mark.skipif(
    shutil.which("gcc") is None or not C_SOURCE.is_file(),
    reason="gcc or subgoal_rl/benchmark/trial_loop.c not available",
)


@pytest.fixture(scope="module")
def c_loop(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The C loop, compiled once for this module."""
    binary = build_c_loop(tmp_path_factory.mktemp("c_loop"))
    assert binary is not None
    return binary


def _c_result(binary: Path, case: TrialCase, workdir: Path) -> dict[str, object]:
    path = workdir / "input.bin"
    write_c_input(path, case.dynamics, case.graph, case.config)
    return run_c_loop(binary, path)


@needs_gcc
@budget(0.05)
@given(trial_cases(max_episodes=20, max_steps=40))
def test_c_loop_is_bit_identical_on_random_worlds(
    c_loop: Path, tmp_path_factory: pytest.TempPathFactory, case: TrialCase
) -> None:
    out = _c_result(c_loop, case, tmp_path_factory.mktemp("case"))
    result = fast.run_trial(case.dynamics, case.graph, case.config)
    assert same_as_c(result, out)
    assert out["first_arrival"] == (result.first_arrival or -1)
    assert out["first_optimal"] == (result.first_optimal or -1)


@needs_gcc
def test_c_loop_is_bit_identical_on_gw2_correct_wrong(c_loop: Path, tmp_path: Path) -> None:
    dynamics, graph = load_world("gw2"), SubgoalGraph.parse("key1 -> key2 -> F")
    case = TrialCase(dynamics, graph, LearnConfig(episodes=300, seed=7), "")
    out = _c_result(c_loop, case, tmp_path)
    result = fast.run_trial(dynamics, graph, case.config)
    assert same_as_c(result, out)
    changed = same_as_c(fast.run_trial(dynamics, graph, LearnConfig(episodes=300, seed=8)), out)
    assert not changed  # the comparison can fail


def test_fnv1a_known_values() -> None:
    assert fnv1a(b"") == "cbf29ce484222325"
    assert fnv1a(b"a") == "af63dc4c8601ec8c"
    assert fnv1a(b"foobar") == "85944171f73967e8"


@pytest.mark.parametrize("keys", [1, 2, 3, 5])
def test_corridor_world_needs_every_key_in_order(keys: int) -> None:
    dynamics = build_dynamics(corridor_world(keys))
    width = 4 * keys + 7
    assert dynamics.n_states == 2**keys * width * 5
    assert dynamics.optimal_length == 4 * keys + 3
    grid = dynamics.grid
    for k, (x, y) in grid.keys.items():
        door = (x + 2, y)  # the door of room k, two cells east of its key
        assert grid.doors[door] == frozenset({k})
        held = frozenset(grid.keys) - {k}
        s = dynamics.state_index(door[0] - 1, y, held)
        assert dynamics.next_state[s, 1] == s and dynamics.reward[s, 1] == -1.0
        s = dynamics.state_index(door[0] - 1, y, frozenset({k}))
        assert dynamics.next_state[s, 1] == dynamics.state_index(door[0], y, frozenset({k}))


@pytest.mark.parametrize("size", [4, 10, 25])
def test_open_map_is_an_empty_room(size: int) -> None:
    dynamics = build_dynamics(parse_map(open_map(size), "room"))
    assert dynamics.grid.width == dynamics.grid.height == size
    assert dynamics.optimal_length == 2 * (size - 3)
    assert not dynamics.grid.keys and not dynamics.grid.doors


def test_run_with_keys_on_ten_keys_runs_the_chain() -> None:
    dynamics = build_dynamics(corridor_world(10), max_states=1 << 26)
    graph = SubgoalGraph.parse(" -> ".join(f"g{k}" for k in range(1, 11)) + " -> F")
    result = fast.run_with_keys(
        dynamics, graph, LearnConfig(episodes=20, seed=0), tuple(range(1, 11))
    )
    assert result.q_sub.shape == (10, dynamics.n_states, 4)
    assert (result.q_sub[0] > 0.0).any()  # key 1 was picked up and learnt
    assert np.isfinite(result.q_sub).all()


@pytest.mark.slow
def test_bench_command_quick_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "bench.json"
    assert cli.main(["bench", "--quick", "--repeats", "1", "--no-c", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert [case["world"] for case in report["cases"]] == [c.world for c in CASES]
    for case in report["cases"]:
        assert case["bit_identical"] == {"fast short": True}
        assert case["timings"]["fast long"]["steps"][0] > 0
    assert "peak memory" in capsys.readouterr().out
