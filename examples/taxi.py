"""Worked example: controlled use of subgoals on Gymnasium's Taxi (``Taxi-v4``).

Subgoal ``pickup``: "the passenger gets into the taxi" (correct). Subgoal ``depot``: "the taxi
drives into a depot that is neither the passenger's nor the destination while the passenger
waits" (wrong). Structures: none, correct, wrong, and wrong -> correct. Each seed fixes the
layout (taxi, passenger, destination). Taxi is run twice: as registered (-1 a step), and with
its rewards in the paper's convention (+1 the delivery, -1 an illegal action, 0 otherwise).

    python examples/taxi.py --seeds 5 --plots out/ecosystem

(``docs/ecosystem``'s figures of the same names are drawn by ``examples/baselines.py
--report``, with the baselines: do not write over them.) Progress goes to stderr.

Needs the extra ``gym`` (and ``plot`` for --plots).
"""

from __future__ import annotations

import sys

from subgoal_rl.config import LearnConfig
from subgoal_rl.experiments.gym_baselines.report import example_main
from subgoal_rl.graph import SubgoalGraph
from subgoal_rl.gym.adapter import learn, shortest_episode
from subgoal_rl.gym.problems import (
    make_taxi,
    taxi_pickup,
    taxi_wrong_depot,
)

PROBLEMS = ("taxi", "taxi-paper")


def demo(seed: int) -> None:
    """The adapter in full on one seed: environment, graph, detectors, optimum, learning."""
    env = make_taxi(paper_rewards=True)
    graph = SubgoalGraph.parse("depot -> pickup -> F")
    detectors = {"pickup": taxi_pickup, "depot": taxi_wrong_depot}
    optimum = shortest_episode(env, seed)
    config = LearnConfig(episodes=300, max_episodes=3000, seed=seed)
    result = learn(env, graph, detectors, config, optimal_length=optimum)
    print(
        f"seed {seed}: optimal episode {optimum} steps; first greedy success after episode "
        f"{result.first_arrival}, first optimal after episode {result.first_optimal}"
    )
    for i, name in enumerate(graph.subgoals):
        print(f"  d_{name} after episode 300: {result.d[299, i]:.3g}")


if __name__ == "__main__":
    sys.exit(example_main(PROBLEMS, demo, __doc__.splitlines()[0], "taxi.png and taxi-paper.png"))
