"""The report's one Markdown table writer and its one number formatter.

Every table of a ``.md`` file the statistics stage writes (``table3.md``, ``hmax.md``,
``state.md``, ``cost.md``, ``rules.md``, ``measures.md``, ``windows.md``, ``README.md``) is
made by :func:`table` from cells the caller formats with :func:`number_or_dash`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence


def number_or_dash(value: float | None, spec: str) -> str:
    """``value`` formatted by ``spec``; ``-`` where it is missing or not finite (tables)."""
    return "-" if value is None or not math.isfinite(value) else format(value, spec)


def table(head: Sequence[str], rows: Iterable[Sequence[object]]) -> list[str]:
    """A GitHub Markdown table's lines: the header, its rule and a line per row (cells
    written by ``str``)."""
    lines = [_line(head), "|" + "|".join(["---"] * len(head)) + "|"]
    lines += [_line(row) for row in rows]
    return lines


def _line(cells: Iterable[object]) -> str:
    return "| " + " | ".join(str(cell) for cell in cells) + " |"
