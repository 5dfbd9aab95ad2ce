"""The particles of a run: the contract between cgscale and a template's packing hooks.

The packing is the template's: its ``template.yaml`` ``packing:`` section names the
``derive.py`` functions that make it (``generate``) and count it (``count``), and what they
are given (:class:`cgscale.deck.sections.TemplateHooks`). cgscale knows no shape and no
dimension; it gives the hooks the run's ``packing.values``, a :class:`RadiusDistribution`
and the seed, and takes back a :class:`Packing` (``(n, dim)`` positions, radii, the box) or
a count, which it checks (:mod:`cgscale.deck.hooks`). The radius distribution is imported
at once; the particle table (:mod:`cgscale.packing.table`, numpy) on first use.
"""

from __future__ import annotations

from typing import Any

from cgscale.packing.distribution import RadiusDistribution

_TABLE = ("AXES", "Packing", "check_packing")

__all__ = ["AXES", "Packing", "RadiusDistribution", "check_packing"]


def __getattr__(name: str) -> Any:  # PEP 562: the table imported on first use
    if name in _TABLE:
        from cgscale.packing import table

        return getattr(table, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_TABLE])
