"""Your own Gymnasium environment, audited: a corridor with a button that opens a door.

The file is all a user writes: the environment (registered as ``ButtonCorridor-v0``), the
detectors of its subgoals (declarative: no function) and a state key. From the command line
(the detectors' file is run once, and registers the environment)::

    subgoal-rl learn --env ButtonCorridor-v0 --detectors examples/button_corridor.py:DETECTORS \\
        --state-key examples/button_corridor.py:state_key --subgoals "door -> button -> F" \\
        --episodes 300
    subgoal-rl audit --env ButtonCorridor-v0 --detectors examples/button_corridor.py:DETECTORS \\
        --state-key examples/button_corridor.py:state_key --subgoals "door -> button -> F" \\
        --seeds 5 --episodes 300 --out out/button-audit

From Python, ``python examples/button_corridor.py`` runs one trial and the audit with
``subgoal_rl.learn`` and ``subgoal_rl.audit_subgoals`` (docs/ecosystem.md, section "Your own
environment at the top level"). Needs the extra ``gym``.
"""

from __future__ import annotations

from operator import itemgetter
from typing import Any

import gymnasium
import numpy as np

from subgoal_rl.gym.detectors import Enters, InfoKey

ENV_ID = "ButtonCorridor-v0"


class ButtonCorridor(gymnasium.Env[Any, int]):
    """Cells 0..7, start 3, goal 7 (reward 1); the door between 5 and 6 opens when the
    button at cell 0 is pressed. Actions: 0 left, 1 right, 2 press."""

    observation_space = gymnasium.spaces.MultiDiscrete([8, 2])  # (cell, door open)
    action_space = gymnasium.spaces.Discrete(3)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        """Back to cell 3, the door closed."""
        super().reset(seed=seed)
        self.cell, self.open = 3, 0
        return np.array([self.cell, self.open]), {}

    def step(self, action: int) -> Any:
        """Move left or right (the closed door blocks 5 -> 6), or press the button at 0."""
        pressed = action == 2 and self.cell == 0 and not self.open
        if pressed:
            self.open = 1
        elif action in (0, 1):
            nxt = self.cell + (1 if action == 1 else -1)
            if 0 <= nxt <= 7 and (nxt != 6 or self.open):
                self.cell = nxt
        done = self.cell == 7
        return np.array([self.cell, self.open]), float(done), done, False, {"pressed": pressed}


def state_key(obs: Any, env: Any) -> tuple[int, ...]:
    """The observation is an array: make it hashable."""
    return tuple(int(v) for v in obs)


DETECTORS = {
    "button": InfoKey("pressed"),  # a key of info
    "door": Enters((5, 0)),  # at the closed door: a wrong subgoal
    "far_side": Enters(6, where=itemgetter(0)),  # not in the graph "door -> button -> F"
}

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point=ButtonCorridor)


def main() -> None:
    """One trial and the audit of "door -> button -> F", printed."""
    import subgoal_rl

    graph = "door -> button -> F"
    trial = subgoal_rl.learn(
        ENV_ID, graph, detectors=DETECTORS, state_key=state_key, seed=0, episodes=300
    )
    print(trial)
    report = subgoal_rl.audit_subgoals(
        ENV_ID, graph, seeds=5, episodes=300, detectors=DETECTORS, state_key=state_key
    )
    print(report)


if __name__ == "__main__":
    main()
