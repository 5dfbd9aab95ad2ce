"""Disk packing generation for the coarse-graining experiments.

The radius distribution and the expected counts (:mod:`cgscale.packing.distribution`) are
imported at once; the generator (:mod:`cgscale.packing.generate`, numpy) on first use.
"""

from __future__ import annotations

from typing import Any

from cgscale.packing.distribution import (
    DEFAULT_LOOSE_FRACTION,
    MAX_LOOSE_FRACTION,
    RadiusDistribution,
    default_growth_ratio,
    expected_count,
)

_GENERATE = ("Packing", "generate_packing", "packing_summary", "read_packing", "write_packing")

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


def __getattr__(name: str) -> Any:  # PEP 562: the generator imported on first use
    if name in _GENERATE:
        from cgscale.packing import generate

        return getattr(generate, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_GENERATE])
