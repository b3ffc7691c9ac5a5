"""The benchmark of ``subgoal-rl bench``: the engines' speed side by side, and the scaling study.

- :mod:`subgoal_rl.benchmark.c_loop`: the C loop of the same arithmetic (``trial_loop.c``,
  shipped with the package), its input file, its build and the bit-for-bit comparison;
- :mod:`subgoal_rl.benchmark.timing`: the workloads, the timings of the engines and of the C
  loop on them, and the JIT compile time;
- :mod:`subgoal_rl.benchmark.scaling`: the cost per step against the number of subgoals, the
  grid size and the episode count (worlds from :mod:`subgoal_rl.worlds.builders`);
- :mod:`subgoal_rl.benchmark.tabulated`: the tabulated Gymnasium path beside the compiled
  engine on gw2, and the cost of tabulating Taxi beside a trial;
- :mod:`subgoal_rl.benchmark.system`: the machine, the peak memory and the wall time of
  ``subgoal-rl reproduce``;
- :mod:`subgoal_rl.benchmark.suite`: the whole benchmark, run and printed as the command does.
"""
