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


class NothingToReport(StatsError):
    """No run of the campaign is done and usable: there is nothing to report."""

    exit_code = 1

    def __init__(self, path: object, statuses: list[str]) -> None:
        counts: dict[str, int] = {}
        for status in statuses:
            counts[status] = counts.get(status, 0) + 1
        how = ", ".join(f"{n} {s}" for s, n in sorted(counts.items())) or "none planned"
        super().__init__(
            str(path),
            f"nothing to report: no run is done and usable ({how}); results/ left as it was",
        )
        self.statuses = list(statuses)
