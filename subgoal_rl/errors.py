"""The exception hierarchy: every bad input raises a subclass of :class:`SubgoalRLError`.

All of them are ``ValueError`` subclasses, so code that catches ``ValueError`` keeps working;
the command line turns each into one line on stderr and exit code 2.
"""

from __future__ import annotations


class SubgoalRLError(ValueError):
    """Base class of every documented input error of this package."""


class ParameterError(SubgoalRLError):
    """A parameter outside its domain (names the parameter, its value and the valid range)."""


class ArrayError(SubgoalRLError):
    """An action-value array of the wrong shape, or holding NaN or an infinity."""


class GraphError(SubgoalRLError):
    """An invalid subgoal graph: cycle, self-loop, unknown or duplicate name, bad edge."""


class MapError(SubgoalRLError):
    """An invalid grid-world map file (names the file, line and column where it can)."""
