"""One exception base for everything this package raises on purpose.

``robotctl`` and the nodes catch :class:`RobotctlError`: a :class:`UsageError` is what was given
(a key, a file, a value: the CLI's exit status 2), any other a run that failed (exit status 1).
Each class also keeps the builtin it has always been (``ValueError``, ``RuntimeError``), so a
caller catching that still does.
"""
from __future__ import annotations


class RobotctlError(Exception):
    """Raised on purpose by robotctl_ros or plant_sim; the message says what to do."""


class UsageError(RobotctlError):
    """What was given is wrong (a parameter, a file, a bag): fix the input and run again."""
