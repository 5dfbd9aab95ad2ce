"""The report's one Markdown table writer and number formatter."""

from __future__ import annotations

import math

from cgscale.stats.markdown import number_or_dash, table


def test_table_lines() -> None:
    assert table(["a", "b"], [[1, "x"], ["-", 2.5]]) == [
        "| a | b |",
        "|---|---|",
        "| 1 | x |",
        "| - | 2.5 |",
    ]
    assert table(["only"], []) == ["| only |", "|---|"]


def test_number_or_dash() -> None:
    assert number_or_dash(0.12345, ".3f") == "0.123"
    assert number_or_dash(-2.0, "+.1f") == "-2.0"
    for missing in (None, math.nan, math.inf, -math.inf):
        assert number_or_dash(missing, ".3f") == "-"
