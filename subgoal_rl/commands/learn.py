"""``subgoal-rl learn``: one learning trial, printed as a summary or as one JSON object."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from subgoal_rl import engine
from subgoal_rl.api import Trial
from subgoal_rl.audit.core import DEFAULT_HORIZON, default_horizon
from subgoal_rl.commands.options import (
    SubParsers,
    add_engine,
    add_extension,
    add_learning,
    add_world,
    check_at_least,
    extensions_of,
    parse_floats,
)
from subgoal_rl.config import LearnConfig
from subgoal_rl.experiments.paper import MAX_EPISODES
from subgoal_rl.graph import PRESETS
from subgoal_rl.learner import TrialResult
from subgoal_rl.worlds import load_world


def register(sub: SubParsers) -> None:
    """Add the ``learn`` subcommand."""
    p = sub.add_parser(
        "learn",
        help="run one learning trial",
        description="One learning trial with the protocol of `reproduce` (spec/protocol.md): "
        "the world's horizon (10000 episodes on gw1, 1000 on the others), then on until the "
        f"greedy path is optimal, at most --max-episodes ({MAX_EPISODES}); d_i is read after "
        "the horizon. A row of a table is `learn` with its world, graph, delta and a seed.",
    )
    add_world(p)
    p.add_argument(
        "--subgoals",
        default="none",
        help='subgoal graph, e.g. "key1 -> key2 -> F", or a preset of the paper: '
        + ", ".join(PRESETS)
        + " (default %(default)s)",
    )
    p.add_argument(
        "--delta",
        help="delta_i per subgoal, comma-separated (default: 0.01, halved once per subgoal "
        "downstream in series, I-9)",
    )
    defaults = LearnConfig()
    p.add_argument(
        "--seed",
        type=int,
        default=defaults.seed,
        help="the trial's random seed (default %(default)s)",
    )
    p.add_argument(
        "--episodes",
        type=int,
        help="the horizon: episodes before d_i is read (default: the world's, 10000 on gw1, "
        f"{DEFAULT_HORIZON} otherwise)",
    )
    p.add_argument(
        "--max-episodes",
        type=int,
        default=MAX_EPISODES,
        help="after the horizon, learning goes on until the greedy path is optimal, at most "
        "this many episodes (default %(default)s; set it to --episodes to stop at the horizon)",
    )
    add_learning(p)
    add_extension(p)
    p.add_argument(
        "--temperature",
        type=float,
        default=defaults.temperature,
        help="softmax temperature of the action selection (default %(default)s)",
    )
    p.add_argument(
        "--beta",
        type=float,
        default=defaults.beta,
        help="c_i decay factor of Eq. (11) (default %(default)s)",
    )
    add_engine(p)
    p.add_argument(
        "--json", action="store_true", help="print one JSON object instead of the summary"
    )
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
        "verdicts": result.verdicts.tolist(),
    }


def run(args: argparse.Namespace) -> int:
    """Run the trial and print it."""
    check_at_least(args, 1, "max_episodes")
    dynamics = load_world(args.world)
    graph = engine.as_graph(args.subgoals)
    episodes = default_horizon(args.world) if args.episodes is None else args.episodes
    config = LearnConfig(
        episodes=episodes,
        max_episodes=max(args.max_episodes, episodes),
        seed=args.seed,
        alpha=args.alpha,
        gamma=args.gamma,
        temperature=args.temperature,
        beta=args.beta,
        delta=None if args.delta is None else parse_floats("--delta", args.delta),
        control=args.control,
        **extensions_of(args),
    )
    result = engine.run(dynamics, graph, config, engine=args.engine)
    if args.json:
        json.dump(result_json(result), sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(Trial(dynamics.grid.name, graph, config, result))
    return 0
