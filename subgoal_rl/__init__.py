"""subgoal_rl: the reference implementation of Murata's controlled use of subgoals in RL.

The equations (3)-(16) are in :mod:`subgoal_rl.equations`, the subgoal DAG in
:mod:`subgoal_rl.graph`, one control step (Fig. 3) in :mod:`subgoal_rl.control`, the learner in
:mod:`subgoal_rl.learner` and the grid worlds in :mod:`subgoal_rl.worlds`.
"""

import importlib.util as _importlib_util

__version__ = "0.1.0"
SPEC_VERSION = "0.2.0"
"""The version of ``spec/`` that this code implements; test vectors carry it."""

if _importlib_util.find_spec("gymnasium") is not None:
    # The extra "gym": register subgoal_rl/GW1-v0 ... with Gymnasium, so that gymnasium.make
    # works after `import subgoal_rl`. Gymnasium 1.x has no plugin hook to do it instead: the
    # `gymnasium.envs` entry-point group of Gym 0.23 and Gymnasium 0.26-0.29 was removed in 1.0.0.
    import subgoal_rl.gym  # noqa: F401
