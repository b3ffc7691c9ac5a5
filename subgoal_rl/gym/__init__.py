"""Gymnasium integration (the optional extra ``gym``): the built-in worlds and the adapter.

Importing this package registers the built-in worlds with Gymnasium, as
``subgoal_rl/GW1-v0``, ``subgoal_rl/GW2-v0``, ``subgoal_rl/GW2X-v0``, ``subgoal_rl/GW3-v0``
and ``subgoal_rl/GW2Two-v0`` (:data:`ENV_IDS`). The adapter learner
(:func:`subgoal_rl.gym.adapter.learn`) runs controlled subgoal use on any Gymnasium
environment with a discrete observation space or a user-given state key; on a deterministic
one the tabulated path (:mod:`subgoal_rl.gym.tabulate` makes the tables once,
:func:`subgoal_rl.gym.compiled.learn` learns on them compiled) gives the adapter's results bit
for bit at the compiled engine's speed. The baseline study
on these environments is :mod:`subgoal_rl.experiments.gym_baselines`.
"""

from subgoal_rl.gym.envs import ENV_IDS, MAX_EPISODE_STEPS, GridWorldEnv, register_envs

__all__ = ["ENV_IDS", "MAX_EPISODE_STEPS", "GridWorldEnv", "register_envs"]

register_envs()
