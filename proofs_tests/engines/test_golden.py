"""The learner reproduces the golden trajectories of an independent implementation exactly.

Checks: the whole learning step of the spec (dynamics with accumulating keys, splitmix64,
the softmax draw, Eqs. (3)-(16), the update order, the flush to zero, the greedy protocol).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from subgoal_rl.config import LearnConfig
from subgoal_rl.engine import run
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.rng import SplitMix64
from subgoal_rl.worlds import build_dynamics, parse_map

from ..conftest import GOLDEN

TRIALS = sorted(p for p in GOLDEN.glob("*.json") if not p.name.startswith("splitmix64"))


def _case(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    data = json.loads(path.read_text())
    return data["case"], data["expected"]


@pytest.mark.parametrize("engine", ["reference", "fast"])
@pytest.mark.parametrize("path", TRIALS, ids=[p.stem for p in TRIALS])
def test_golden_trial_bit_for_bit(path: Path, engine: str) -> None:
    """Both engines reproduce every golden trajectory exactly."""
    case, expected = _case(path)
    assert case["keys"] == "set" and case["ftz"] and case["control"]
    dynamics = build_dynamics(parse_map("\n".join(case["map"]), path.stem))
    graph = SubgoalGraph.from_indices([f"key{k}" for k in case["subgoals"]], case["edges"])
    config = LearnConfig(
        episodes=case["episodes"],
        seed=case["seed"],
        alpha=case["alpha"],
        gamma=case["gamma"],
        temperature=case["temperature"],
        beta=case["beta"],
        delta=tuple(case["delta"]),
        max_steps=case["max_steps"],
    )
    result = run(dynamics, graph, config, engine=engine)
    assert result.first_arrival == expected["first_arrival"]
    assert result.first_optimal == expected["first_optimal"]
    assert result.optimal_length == expected["optimal_length"]
    assert result.steps == expected["steps"]
    assert result.greedy_lengths == expected["greedy_lengths"]
    assert result.c.tolist() == expected["c"]
    assert result.d.tolist() == expected["d"]


def test_golden_splitmix64_seed0() -> None:
    data = json.loads((GOLDEN / "splitmix64_seed0.json").read_text())
    rng = SplitMix64(data["seed"])
    assert [hex(rng.next_u64()) for _ in data["outputs_hex"]] == data["outputs_hex"]
    rng = SplitMix64(data["seed"])
    assert [rng.uniform() for _ in data["uniforms"]] == data["uniforms"]
