"""Errors of the dispatch stage: a run directory or its record that cannot be used.

A simulation that fails is *not* an exception: it is a ``FAILED.json`` record and a
:class:`~cgscale.dispatch.run_one.RunOutcome` with ``status == "failed"``. These errors are
for problems that stop cgscale from starting or judging a run at all.
"""

from __future__ import annotations

from pathlib import Path

from cgscale.errors import CgscaleError, PathProblem


class RunDirError(PathProblem, ValueError):
    """A run directory breaks its contract (missing or invalid ``statepoint.json``, no deck)."""

    exit_code = 2


class RecordError(PathProblem, ValueError):
    """A ``DONE.json``/``FAILED.json`` is unreadable, or a ``DONE.json`` no longer matches
    its run directory. cgscale never overwrites a ``DONE.json``; the message says what to do."""


class ExecutableError(CgscaleError, FileNotFoundError):
    """``liggghts``, ``mpirun`` or ``stdbuf`` is not on the PATH."""

    def __init__(self, name: str, hint: str) -> None:
        super().__init__(name, hint)
        self.name = name
        self.hint = hint

    def __str__(self) -> str:
        return f"{self.name!r} not found on the PATH; {self.hint}"


class RunBusyError(CgscaleError, RuntimeError):
    """Another process is running the same run directory (its lock is held)."""

    def __init__(self, path: str | Path) -> None:
        super().__init__(path)
        self.path = str(path)

    def __str__(self) -> str:
        return f"{self.path}: another cgscale process is running this directory (lock held)"


class DispatchError(CgscaleError, ValueError):
    """An invalid dispatch setting (``mpi_ranks < 1``, a non-positive timeout)."""

    exit_code = 2

    def __init__(self, problem: str) -> None:
        super().__init__(problem)
        self.problem = problem

    def __str__(self) -> str:
        return self.problem


class SlurmError(CgscaleError, RuntimeError):
    """A Slurm command (``sbatch``, ``squeue``, ``sacct``, ``scontrol``) failed.

    The message names the command, quotes the tail of its stderr and says what to do next.
    """

    def __init__(self, command: str, stderr_tail: str, hint: str) -> None:
        super().__init__(command, stderr_tail, hint)
        self.command = command
        self.stderr_tail = stderr_tail
        self.hint = hint

    def __str__(self) -> str:
        said = f": {self.stderr_tail}" if self.stderr_tail else ""
        return f"{self.command} failed{said}; {self.hint}"


class TaskError(PathProblem, ValueError):
    """An array task cannot find its run: the list file is missing or the index is out of range."""

    exit_code = 2
