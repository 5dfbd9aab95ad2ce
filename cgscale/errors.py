"""The project's exceptions: one small tree, messages built in ``__str__``.

Every user-facing failure is a :class:`CgscaleError`; the CLI turns it into one
red line on stderr and the exit code given by :attr:`CgscaleError.exit_code`.
Errors that correspond to a built-in category also subclass it (``ValueError``,
``KeyError`` ...) so library callers can catch either.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path


class CgscaleError(Exception):
    """Base of every error cgscale reports to a user."""

    exit_code: int = 1


class PathProblem(CgscaleError):
    """An error about one file or directory, shown as ``path: problem``.

    Parameters
    ----------
    path:
        The file or directory at fault.
    problem:
        What is wrong and, where it helps, what to do next, in one sentence.
    """

    def __init__(self, path: str | Path, problem: str) -> None:
        super().__init__(path, problem)
        self.path = str(path)
        self.problem = problem

    def __str__(self) -> str:
        return f"{self.path}: {self.problem}"


class SpecError(CgscaleError, ValueError):
    """A campaign file is missing, unreadable or invalid.

    Parameters
    ----------
    path:
        The campaign file.
    key:
        Dotted key path inside the file (``material.youngs_modulus``), or ``""``
        when the problem concerns the whole file.
    problem:
        What is wrong and what would be valid, in one sentence.
    """

    exit_code = 2

    def __init__(self, path: str | Path, key: str, problem: str) -> None:
        super().__init__(path, key, problem)
        self.path = str(path)
        self.key = key
        self.problem = problem

    def __str__(self) -> str:
        where = f"{self.path}: {self.key}" if self.key else self.path
        return f"{where}: {self.problem}"


class UnitError(CgscaleError, ValueError):
    """A quantity string cannot be parsed or has the wrong dimension."""

    exit_code = 2

    def __init__(self, text: str, problem: str) -> None:
        super().__init__(text, problem)
        self.text = text
        self.problem = problem

    def __str__(self) -> str:
        return f"{self.text!r}: {self.problem}"


class UnknownNameError(CgscaleError, KeyError):
    """A rule, template, quantity or mode name that does not exist."""

    exit_code = 2

    def __init__(self, kind: str, name: str, valid: Sequence[str]) -> None:
        super().__init__(kind, name, tuple(valid))
        self.kind = kind
        self.name = name
        self.valid = tuple(valid)

    def __str__(self) -> str:
        from cgscale.suggest import did_you_mean

        hint = did_you_mean(self.name, self.valid)
        return f"unknown {self.kind} {self.name!r}{hint}; valid: {', '.join(self.valid)}"


class RuleError(PathProblem, ValueError):
    """A rule file in the package is malformed (a defect of the package or a plug-in)."""


class TemplateError(CgscaleError, ValueError):
    """A template is malformed, or rendering it failed (undeclared or unset parameter)."""

    def __init__(self, template: str, problem: str) -> None:
        super().__init__(template, problem)
        self.template = template
        self.problem = problem

    def __str__(self) -> str:
        return f"template {self.template}: {self.problem}"


class TemplateFileError(TemplateError):
    """A ``template.yaml`` that does not load (a malformed entry): bad input, exit 2."""

    exit_code = 2
