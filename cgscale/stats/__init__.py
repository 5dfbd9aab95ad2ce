"""Statistics stage: loading curves, gradients, Table 3, errors, Figures 4-6, rules, cost."""

from cgscale.stats.campaign import (
    ERROR_COLUMNS,
    SAMPLE_COLUMNS,
    TREND_COLUMNS,
    Measure,
    RunEntry,
    Settings,
)
from cgscale.stats.compare import RULES_COLUMNS
from cgscale.stats.cost import COST_COLUMNS, cost_exponents, cost_ratio
from cgscale.stats.curve import (
    CURVE_FILE,
    Gradient,
    MeasureSpec,
    build_curve,
    fit_measure,
    least_squares,
    read_curve,
    write_curve,
)
from cgscale.stats.errors import StatsError
from cgscale.stats.report import ReportSummary, build_report

__all__ = [
    "COST_COLUMNS",
    "CURVE_FILE",
    "ERROR_COLUMNS",
    "RULES_COLUMNS",
    "SAMPLE_COLUMNS",
    "TREND_COLUMNS",
    "Gradient",
    "Measure",
    "MeasureSpec",
    "ReportSummary",
    "RunEntry",
    "Settings",
    "StatsError",
    "build_curve",
    "build_report",
    "cost_exponents",
    "cost_ratio",
    "fit_measure",
    "least_squares",
    "read_curve",
    "write_curve",
]
