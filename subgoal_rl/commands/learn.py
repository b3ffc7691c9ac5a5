"""``subgoal-rl learn``: one learning trial, printed as a summary or as one JSON object."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from subgoal_rl import engine
from subgoal_rl.commands.options import (
    SubParsers,
    add_engine,
    add_learning,
    add_world,
    parse_floats,
)
from subgoal_rl.config import LearnConfig
from subgoal_rl.graph import PRESETS, SubgoalGraph
from subgoal_rl.learner import TrialResult
from subgoal_rl.worlds import load_world


def register(sub: SubParsers) -> None:
    """Add the ``learn`` subcommand."""
    p = sub.add_parser("learn", help="run one learning trial")
    add_world(p)
    p.add_argument(
        "--subgoals",
        default="none",
        help='subgoal graph, e.g. "key1 -> key2 -> F", or a preset of the paper: '
        + ", ".join(PRESETS),
    )
    p.add_argument("--delta", help="delta_i per subgoal, comma-separated (default: I-9)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--episodes", type=int, default=1000)
    add_learning(p)
    p.add_argument("--temperature", type=float, default=0.1)
    p.add_argument("--beta", type=float, default=0.99)
    add_engine(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def result_json(result: TrialResult) -> dict[str, Any]:
    """The JSON object of a trial (floats round-trip exactly through ``json``)."""
    return {
        "first_arrival": result.first_arrival,
        "first_optimal": result.first_optimal,
        "optimal_length": result.optimal_length,
        "greedy_lengths": result.greedy_lengths,
        "c": result.c.tolist(),
        "d": result.d.tolist(),
        "steps": result.steps,
    }


def run(args: argparse.Namespace) -> int:
    """Run the trial and print it."""
    dynamics = load_world(args.world)
    graph = SubgoalGraph.parse(PRESETS.get(args.subgoals, args.subgoals))
    config = LearnConfig(
        episodes=args.episodes,
        seed=args.seed,
        alpha=args.alpha,
        gamma=args.gamma,
        temperature=args.temperature,
        beta=args.beta,
        delta=None if args.delta is None else parse_floats("--delta", args.delta),
        control=args.control,
    )
    result = engine.run(dynamics, graph, config, engine=args.engine)
    if args.json:
        json.dump(result_json(result), sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(f"world {dynamics.grid.name}, subgoals {graph.to_text()}, seed {args.seed}")
    print(
        f"first arrival: {result.first_arrival}, first optimal: {result.first_optimal} "
        f"(optimal length {result.optimal_length}), steps {result.steps}"
    )
    for i, name in enumerate(graph.subgoals):
        print(f"  {name}: c = {result.c[-1, i]:.3e}, d = {result.d[-1, i]:.3e}")
    return 0
