"""Errors of the statistics stage."""

from __future__ import annotations

from pathlib import Path

from cgscale.errors import CgscaleError


class StatsError(CgscaleError, ValueError):
    """A run or campaign directory cannot be analysed.

    Parameters
    ----------
    path:
        The run or campaign directory, or the file at fault.
    problem:
        What is wrong and, where it helps, what to do, in one sentence.
    """

    def __init__(self, path: str | Path, problem: str) -> None:
        super().__init__(path, problem)
        self.path = str(path)
        self.problem = problem

    def __str__(self) -> str:
        return f"{self.path}: {self.problem}"
