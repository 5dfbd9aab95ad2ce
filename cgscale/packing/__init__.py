"""Disk packing generation for the coarse-graining experiments."""

from cgscale.packing.generate import (
    DEFAULT_LOOSE_FRACTION,
    MAX_LOOSE_FRACTION,
    Packing,
    RadiusDistribution,
    default_growth_ratio,
    expected_count,
    generate_packing,
    packing_summary,
    read_packing,
    write_packing,
)

__all__ = [
    "DEFAULT_LOOSE_FRACTION",
    "MAX_LOOSE_FRACTION",
    "Packing",
    "RadiusDistribution",
    "default_growth_ratio",
    "expected_count",
    "generate_packing",
    "packing_summary",
    "read_packing",
    "write_packing",
]
