"""The catalogue of named quantities (``quantities.yaml``), dimensions derived by pint."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import yaml

from cgscale.errors import RuleError, UnknownNameError
from cgscale.fileio import FAST_LOADER
from cgscale.units import Dimension


@dataclass(frozen=True)
class QuantityKind:
    """A named quantity: its SI unit, dimension and place in the override hierarchy."""

    name: str
    unit: str
    dimension: Dimension
    parent: str | None
    plane: bool
    doc: str

    def dimension_in(self, plane: bool) -> Dimension:
        """Its dimension, per unit thickness when ``plane`` and the quantity is extensive in z."""
        return self.dimension.per_unit_thickness() if plane and self.plane else self.dimension


@lru_cache(maxsize=1)
def catalogue() -> dict[str, QuantityKind]:
    """Every named quantity, in file order."""
    source = resources.files("cgscale.scaling").joinpath("quantities.yaml")
    raw = yaml.load(source.read_text(encoding="utf-8"), Loader=FAST_LOADER)
    kinds: dict[str, QuantityKind] = {}
    for name, entry in raw.items():
        unit = str(entry["unit"])
        kinds[name] = QuantityKind(
            name=name,
            unit=unit,
            dimension=Dimension.of_unit(unit),
            parent=entry.get("is"),
            plane=bool(entry.get("plane", False)),
            doc=str(entry.get("doc", "")),
        )
    for kind in kinds.values():
        if kind.parent is not None and kind.parent not in kinds:
            raise RuleError(str(source), f"{kind.name}: parent {kind.parent!r} is not a quantity")
        if kind.parent is not None and kinds[kind.parent].dimension != kind.dimension:
            raise RuleError(str(source), f"{kind.name}: dimension differs from its parent's")
    return kinds


def quantity(name: str) -> QuantityKind:
    """Look a quantity up by name; unknown names raise with a suggestion."""
    kinds = catalogue()
    if name not in kinds:
        raise UnknownNameError("quantity", name, list(kinds))
    return kinds[name]


def lineage(name: str) -> list[str]:
    """The quantity's name followed by its ancestors' (``contact_force, force``)."""
    chain = []
    current: str | None = name
    while current is not None:
        chain.append(current)
        current = quantity(current).parent
    return chain
