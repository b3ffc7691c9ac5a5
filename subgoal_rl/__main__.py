"""``python -m subgoal_rl``: the same as the ``subgoal-rl`` command."""

import sys

from subgoal_rl.cli import main

sys.exit(main())
