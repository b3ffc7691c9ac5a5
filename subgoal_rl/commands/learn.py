"""``subgoal-rl learn``: one learning trial, printed as a summary or as one JSON object."""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from subgoal_rl import engine
from subgoal_rl.api import Trial, learn_on_env
from subgoal_rl.audit.plan import DEFAULT_HORIZON, default_horizon
from subgoal_rl.commands import tensorboard
from subgoal_rl.commands.options import (
    SubParsers,
    add_engine,
    add_env,
    add_extension,
    add_learning,
    add_world,
    check_at_least,
    env_options_of,
    extensions_of,
    parse_floats,
)
from subgoal_rl.config import LearnConfig
from subgoal_rl.graph import PRESETS
from subgoal_rl.loop import Episodes
from subgoal_rl.paper import MAX_EPISODES
from subgoal_rl.trials import store
from subgoal_rl.trials.jobs import Job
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
    where = p.add_mutually_exclusive_group()
    add_world(where)
    add_env(where, p)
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
    p.add_argument(
        "--out",
        help="also write a run folder: episodes.csv (one row per episode: the greedy rollout's "
        "length, arrival and optimality, c and d of each subgoal), run.json (the config, the "
        "results and the provenance), summary.txt and, when tensorboard is installed, "
        "TensorBoard scalars in tensorboard/ (default: none)",
    )
    p.set_defaults(func=run)


def result_json(result: Episodes) -> dict[str, Any]:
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


def episodes_csv(trial: Trial) -> str:
    """One CSV line per episode, header first (:meth:`Trial.episode_columns`).

    Floats are written with ``repr`` (they read back exactly); a failed rollout's length is
    an empty cell; ``pandas.read_csv`` loads the file as it is.
    """
    columns = trial.episode_columns()
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(columns)
    for row in zip(*columns.values(), strict=True):
        writer.writerow(["" if v is None else repr(v) if isinstance(v, float) else v for v in row])
    return out.getvalue()


def run_files(trial: Trial, job: Job, folder: Path, env: EnvRun | None = None) -> dict[Path, bytes]:
    """The files of a run folder (``learn --out``), by path.

    Args:
        trial: the trial.
        job: the trial as a job (world as given, or the env's id; graph text, config, engine
            name).
        folder: the run folder.
        env: on a Gymnasium environment, what else determines the trial (None: a world run).

    Returns:
        ``episodes.csv``, ``run.json`` and ``summary.txt``.
    """
    reading = trial.at_horizon()
    described = job.describe()
    where: dict[str, Any] = {"world": trial.world}
    if env is not None:
        where = {"env": trial.world, "path": trial.path, "detectors": env.detectors,
                 "state_key": env.state_key}  # fmt: skip
        described["engine"] = trial.path
    record = where | {
        "subgoals": trial.graph.to_text(),
        "engine": described["engine"],
        "config": described["config"],
        "results": {
            "first_arrival": trial.first_arrival,
            "first_optimal": trial.first_optimal,
            "optimal_length": trial.optimal_length,
            "episodes": trial.episodes,
            "steps": trial.steps,
            "horizon": {"episode": reading.episode, "c": reading.c, "d": reading.d},
            "final": {"c": trial.final("c"), "d": trial.final("d")},
        },
        "provenance": store.provenance([job]) if env is None else env_provenance(described),
    }
    return {
        folder / "episodes.csv": episodes_csv(trial).encode("utf-8"),
        folder / "run.json": store.json_bytes(record),
        folder / "summary.txt": (str(trial) + "\n").encode("utf-8"),
    }


@dataclass(frozen=True)
class EnvRun:
    """What determines a ``learn --env`` trial beyond its job: ``--detectors`` and
    ``--state-key`` as given (None: not given)."""

    detectors: str | None
    state_key: str | None


def env_provenance(described: dict[str, Any]) -> dict[str, Any]:
    """The provenance of an env run: a world run's fields, of this one trial, with no world
    hash (an environment has no map text; its id is in the record).

    Args:
        described: the job's description (:meth:`Job.describe`), its engine the path run.

    Returns:
        The provenance (:func:`~subgoal_rl.trials.store.provenance`'s keys).
    """
    config = described["config"]
    return store.provenance([]) | {
        "engines": [described["engine"]],
        "seeds": [config["seed"]],
        "parameters": [config | {"seed": None}],
    }


def run(args: argparse.Namespace) -> int:
    """Run the trial and print it (and write its run folder with ``--out``)."""
    check_at_least(args, 1, "max_episodes")
    env_options = env_options_of(args)
    folder = None if args.out is None else store.ensure_writable(args.out)
    dynamics = None if args.env is not None else load_world(args.world)
    graph = engine.as_graph(args.subgoals)
    episodes = default_horizon(args.env or args.world) if args.episodes is None else args.episodes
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
    if dynamics is None:
        trial = learn_on_env(args.env, graph, config, engine=args.engine, options=env_options)
    else:
        result = engine.run(dynamics, graph, config, engine=args.engine)
        trial = Trial(dynamics.grid.name, graph, config, result)
    board: Path | None = None
    if folder is not None:
        job = Job(args.env or args.world, graph.to_text(), config, args.engine)
        env = None if args.env is None else EnvRun(args.detectors, args.state_key)
        try:
            store.atomic_write_many(run_files(trial, job, folder, env))
            board = tensorboard.write_scalars(trial, folder)
        except OSError as exc:
            raise store.cannot_write(folder, exc) from None
    if args.json:
        json.dump(result_json(trial.result), sys.stdout)
        sys.stdout.write("\n")
    else:
        print(trial)
    if folder is not None:
        files = "episodes.csv, run.json, summary.txt" + (", tensorboard/" if board else "")
        print(f"run written to {folder}/ ({files})", file=sys.stderr)
    return 0
