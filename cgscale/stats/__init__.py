"""Statistics stage: loading curves, gradients, Table 3, errors and Figures 4-6."""

from cgscale.stats.campaign import (
    ERROR_COLUMNS,
    SAMPLE_COLUMNS,
    TREND_COLUMNS,
    Measure,
    RunEntry,
    Settings,
)
from cgscale.stats.curve import (
    CURVE_COLUMNS,
    CURVE_FILE,
    Gradient,
    build_curve,
    fit_gradient,
    least_squares,
    read_curve,
    write_curve,
)
from cgscale.stats.errors import StatsError
from cgscale.stats.report import ReportSummary, build_report

__all__ = [
    "CURVE_COLUMNS",
    "CURVE_FILE",
    "ERROR_COLUMNS",
    "SAMPLE_COLUMNS",
    "TREND_COLUMNS",
    "Gradient",
    "Measure",
    "ReportSummary",
    "RunEntry",
    "Settings",
    "StatsError",
    "build_curve",
    "build_report",
    "fit_gradient",
    "least_squares",
    "read_curve",
    "write_curve",
]
