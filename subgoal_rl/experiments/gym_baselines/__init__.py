"""The Gymnasium baseline study (needs the extra ``gym``): the method beside its baselines.

- :mod:`~subgoal_rl.gym.problems`: the problems (the built-in worlds,
  Taxi, Minigrid DoorKey) with their subgoal detectors and structures;
- :mod:`~subgoal_rl.experiments.gym_baselines.baselines`: the methods (no subgoals, naive
  virtual rewards, potential-based shaping, the controlled method) run on the same seeds;
- :mod:`~subgoal_rl.experiments.gym_baselines.report`: their tables and plots, and the command
  line of the example scripts (``examples/``). ``docs/ecosystem.md`` has the results.

The integration itself (the environments and the adapter) is :mod:`subgoal_rl.gym`.
"""
