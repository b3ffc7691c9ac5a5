"""The subcommands of ``subgoal-rl``, one module each (see :mod:`subgoal_rl.cli`)."""
