"""Worked example: controlled use of subgoals on Minigrid's DoorKey 5x5 and 6x6.

The tabular state is read from the unwrapped environment (position, direction, carrying,
door state), not from the image; the actions are left, right, forward, pickup and toggle.
Subgoals ``key`` "the key is picked up" and ``door`` "the door is opened" (correct, in series);
``corner`` "the agent walks into the bottom-left cell" (wrong). Structures: none, correct,
wrong, and wrong -> correct. Each seed fixes the layout (wall, door, key, start).

    python examples/doorkey.py --seeds 5 --plots out/ecosystem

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
    DOORKEY_ACTIONS,
    doorkey_corner,
    doorkey_door,
    doorkey_key,
    doorkey_state,
    make_doorkey,
)

PROBLEMS = ("doorkey5", "doorkey6")


def demo(seed: int) -> None:
    """The adapter in full on one seed of DoorKey 5x5."""
    env = make_doorkey(5)
    graph = SubgoalGraph.parse("corner -> key -> door -> F")
    detectors = {"key": doorkey_key, "door": doorkey_door, "corner": doorkey_corner(5)}
    kw = {"state_key": doorkey_state, "actions": DOORKEY_ACTIONS}
    optimum = shortest_episode(env, seed, **kw)
    config = LearnConfig(episodes=300, max_episodes=1500, seed=seed)
    result = learn(env, graph, detectors, config, optimal_length=optimum, **kw)
    print(
        f"seed {seed}: optimal episode {optimum} steps; first greedy success after episode "
        f"{result.first_arrival}, first optimal after episode {result.first_optimal}"
    )
    for i, name in enumerate(graph.subgoals):
        print(f"  d_{name} after episode 300: {result.d[299, i]:.3g}")


if __name__ == "__main__":
    sys.exit(example_main(PROBLEMS, demo, __doc__.splitlines()[0], "doorkey5.png and doorkey6.png"))
