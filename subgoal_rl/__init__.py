"""subgoal_rl: the reference implementation of Murata's controlled use of subgoals in RL.

The equations (3)-(16) are in :mod:`subgoal_rl.equations`, the subgoal DAG in
:mod:`subgoal_rl.graph`, one control step (Fig. 3) in :mod:`subgoal_rl.control`, the learner in
:mod:`subgoal_rl.learner` and the grid worlds in :mod:`subgoal_rl.worlds`.
"""

__version__ = "0.1.0"
SPEC_VERSION = "0.1.0"
"""The version of ``spec/`` that this code implements; test vectors carry it."""
