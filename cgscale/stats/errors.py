"""Errors of the statistics stage."""

from __future__ import annotations

from cgscale.errors import PathProblem


class StatsError(PathProblem, ValueError):
    """A run or campaign directory cannot be analysed.

    Parameters
    ----------
    path:
        The run or campaign directory, or the file at fault.
    problem:
        What is wrong and, where it helps, what to do, in one sentence.
    """

    exit_code = 2  # a directory that is not a usable campaign is bad input
