"""Errors and warnings of the parse stage (LIGGGHTS logs and screen files)."""

from __future__ import annotations

from pathlib import Path

from cgscale.errors import CgscaleError


class ParseError(CgscaleError, ValueError):
    """A LIGGGHTS log or screen file cannot be read.

    Parameters
    ----------
    path:
        The file.
    line:
        1-based line number of the offending line, or ``None`` when the problem concerns the
        whole file (an unreadable or corrupt ``.gz``).
    problem:
        What is wrong, in one sentence.
    """

    def __init__(self, path: str | Path, line: int | None, problem: str) -> None:
        super().__init__(path, line, problem)
        self.path = str(path)
        self.line = line
        self.problem = problem

    def __str__(self) -> str:
        where = self.path if self.line is None else f"{self.path}:{self.line}"
        return f"{where}: {self.problem}"


class TruncatedLineWarning(UserWarning):
    """The last line of a file was cut off (a run killed mid-write) and was dropped."""
