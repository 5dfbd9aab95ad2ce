"""Statistics stage: loading curves, gradients, Table 3, errors, Figures 4-6, rules, cost.

The names below are imported on first use (PEP 562), so that ``import cgscale.stats`` (or
one of its light modules: :mod:`~cgscale.stats.errors`, :mod:`~cgscale.stats.report`'s
check of ``results/inputs.json``) does not import pandas, scipy and matplotlib.
"""

from __future__ import annotations

from typing import Any

#: public name -> the module that defines it
_NAMES = {
    "ERROR_COLUMNS": "cgscale.stats.campaign",
    "SAMPLE_COLUMNS": "cgscale.stats.campaign",
    "TREND_COLUMNS": "cgscale.stats.campaign",
    "Measure": "cgscale.measure",
    "Settings": "cgscale.stats.campaign",
    "RunEntry": "cgscale.stats.entries",
    "RULES_COLUMNS": "cgscale.stats.compare",
    "COST_COLUMNS": "cgscale.stats.cost",
    "cost_exponents": "cgscale.stats.cost",
    "cost_ratio": "cgscale.stats.cost",
    "CURVE_FILE": "cgscale.stats.curve",
    "Gradient": "cgscale.stats.curve",
    "build_curve": "cgscale.stats.curve",
    "fit_measure": "cgscale.stats.curve",
    "least_squares": "cgscale.stats.curve",
    "read_curve": "cgscale.stats.curve",
    "write_curve": "cgscale.stats.curve",
    "StatsError": "cgscale.stats.errors",
    "ReportSummary": "cgscale.stats.report",
    "build_report": "cgscale.stats.report",
}

__all__ = sorted(_NAMES)


def __getattr__(name: str) -> Any:
    module = _NAMES.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_NAMES])
