"""What both studies (:mod:`subgoal_rl.audit`, :mod:`subgoal_rl.experiments`) share: trials
as data and how they run and are kept.

- :mod:`~subgoal_rl.trials.jobs`: the :class:`~subgoal_rl.trials.jobs.Job` that determines a
  trial, the :class:`~subgoal_rl.trials.jobs.Summary` kept of it, running one;
- :mod:`~subgoal_rl.trials.pools`: running many, on local processes or on Dask;
- :mod:`~subgoal_rl.trials.store`: atomic files, the output lock, the cache of finished
  trials and provenance;
- :mod:`~subgoal_rl.trials.progress` and :mod:`~subgoal_rl.trials.figures`: the progress line
  and PNG figures.
- :mod:`~subgoal_rl.trials.bootstrap`: the percentile bootstrap over seeds of both studies.

The studies import this package and not each other (import-linter's contracts in
``pyproject.toml``).
"""
