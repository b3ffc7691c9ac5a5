"""The exception hierarchy: every bad input raises a subclass of :class:`SubgoalRLError`.

All of them are ``ValueError`` subclasses, so code that catches ``ValueError`` keeps working;
the command line turns each into one line on stderr and exit code 2. Every message names where
the problem is (file, line and column; subgoal; parameter or array entry), the offending value
and what would be valid, on one line. The catalogue of bad inputs and their exact messages is
``docs/errors.md``.
"""

from __future__ import annotations


class SubgoalRLError(ValueError):
    """Base class of every documented input error of this package."""


class ParameterError(SubgoalRLError):
    """A parameter outside its domain (names the parameter, its value and the valid range)."""


class ArrayError(SubgoalRLError):
    """An action-value array of the wrong shape, holding NaN or an infinity, or not numbers."""


class GraphError(SubgoalRLError):
    """An invalid subgoal graph: cycle, self-loop, unknown or duplicate name, bad edge."""


class MapError(SubgoalRLError):
    """An invalid grid-world map file or world (names the file, line and column where it can)."""
