"""One measure of the runs: a template's ``measures:`` entry, from its declaration to the tables.

The one type for it. The template's reader (:meth:`cgscale.deck.schema.Reader.measure`)
makes it from ``template.yaml``; :meth:`Measure.to_json` is what each run's
``statepoint.json`` records and :meth:`Measure.from_json` reads that back;
:func:`cgscale.stats.curve.fit_measure` obtains it from a run's curve (its method, x,
series, window, at, fraction); its scaling factor (:meth:`Measure.factor`, of its quantity
under a rule, 1 for a system-level measure in mode ``coarse_grain``) gives the theory value
of the statistics. Light on purpose (no numpy or pandas): the deck imports it.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from cgscale.scaling.engine import Level
from cgscale.scaling.rules import get_rule

#: How a measure is obtained from a curve (exactly one per template entry).
METHODS = ("gradient", "value", "mean", "peak", "secant")


@functools.lru_cache(maxsize=4096)
def _rule_factor(rule: str, quantity: str, h: float, plane: bool) -> float:
    """lambda(h) of a quantity under a rule (cached: every sample of a table asks for it)."""
    return get_rule(rule).factor(quantity, h, plane=plane)


@dataclass(frozen=True)
class Measure:
    """A quantity the statistics are computed of, from each run's curve, and its scaling."""

    name: str
    quantity: str
    level: Level = Level.PARTICLE
    """``particle`` or ``system`` (a str is taken and made a :class:`Level`, which compares
    equal to its value and prints as it)."""
    plane: bool = False
    method: str = "gradient"
    """``gradient`` (of y against x over the window), ``value`` (y at x = at), ``mean``,
    ``peak`` (the largest y in the window) or ``secant`` (from the window's first point to
    where y first reaches ``fraction`` of its peak: E50 at 0.5)."""
    x: str = "strain"
    series: dict[str, str] = field(default_factory=dict)
    """Series name -> curve column, in order of preference (the first is the estimator)."""
    window: tuple[float, float] | None = None
    """The measure's own window, which wins over the campaign's."""
    at: float | None = None
    unit: str = ""
    doc: str = ""
    fraction: float | None = None
    """``secant`` only: the fraction of the peak the secant reaches."""
    mode: str = "coarse_grain"
    """The campaign's mode (not the template's): ``exact`` scales a system-level measure
    too. Not part of :meth:`to_json`."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "level", Level(self.level))

    def to_json(self) -> dict[str, Any]:
        """The declaration as each run's ``statepoint.json`` records it."""
        return {
            "quantity": self.quantity,
            "level": self.level.value,
            "plane": self.plane,
            "method": self.method,
            "x": self.x,
            "series": dict(self.series),
            "window": list(self.window) if self.window else None,
            "at": self.at,
            "unit": self.unit,
            "doc": self.doc,
            # only where it means something: every other measure's record stays as it was
            **({"fraction": self.fraction} if self.method == "secant" else {}),
        }

    @classmethod
    def from_json(cls, name: str, data: dict[str, Any], mode: str = "coarse_grain") -> Measure:
        """A measure from its record (:meth:`to_json`, or an older one: what is missing
        takes its default)."""
        window = data.get("window")
        return cls(
            name=name,
            quantity=str(data.get("quantity", "")),
            level=Level(str(data.get("level", "particle"))),
            plane=bool(data.get("plane", False)),
            method=str(data.get("method", "gradient")),
            x=str(data.get("x", "strain")),
            series={str(k): str(v) for k, v in dict(data.get("series") or {}).items()},
            window=(float(window[0]), float(window[1])) if window else None,
            at=None if data.get("at") is None else float(data["at"]),
            unit=str(data.get("unit", "")),
            doc=str(data.get("doc", "")),
            fraction=None if data.get("fraction") is None else float(data["fraction"]),
            mode=mode,
        )

    def in_mode(self, mode: str) -> Measure:
        """The same measure in a campaign of that mode."""
        return self if mode == self.mode else dataclasses.replace(self, mode=mode)

    @property
    def convention(self) -> str:
        return "2D" if self.plane else "3D"

    @property
    def kept(self) -> bool:
        """A system-level measure in mode coarse_grain: coarse graining must keep it."""
        return self.level == "system" and self.mode == "coarse_grain"

    def exponent(self, rule: str) -> Fraction:
        if self.kept:
            return Fraction(0)
        return get_rule(rule).exponent(self.quantity, plane=self.plane)

    def factor_text(self, rule: str) -> str:
        e = self.exponent(rule)
        return "1" if e == 0 else ("h" if e == 1 else f"h^{e}")

    def factor(self, rule: str, h: float) -> float:
        if self.kept:
            return 1.0
        return _rule_factor(rule, self.quantity, float(h), self.plane)

    def describe(self, rule: str) -> str:
        return (
            f"{self.name}, {self.quantity}, {self.convention}, {self.factor_text(rule)} "
            f"({self.level} level)"
        )
