"""Apply a rule to declared parameters, by mode and level.

Every template parameter declares the quantity it is (or a unit) and its level:

- ``particle``: tied to particle size or the particle model (radii, contact
  parameters, time step, neighbour skin ...);
- ``system``: a property of the experiment (domain, loading strain rate,
  durations, strains, confining stress ...).

In mode ``exact`` every parameter is scaled (the whole system is h times larger);
in mode ``coarse_grain`` the domain and the loading are kept and only
particle-level parameters are scaled.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from fractions import Fraction

from cgscale.errors import TemplateError, UnknownNameError
from cgscale.scaling.quantities import catalogue, quantity
from cgscale.scaling.rules import Rule, _power
from cgscale.units import Dimension


class Mode(StrEnum):
    """How a campaign applies the scale factor h."""

    COARSE_GRAIN = "coarse_grain"
    """Domain and loading kept; particles (and everything tied to them) scaled by the rule."""
    EXACT = "exact"
    """The whole system scaled: the exact-scaled twin of the h = 1 system."""


class Level(StrEnum):
    """Whether a parameter belongs to the particles or to the experiment."""

    PARTICLE = "particle"
    SYSTEM = "system"


@dataclass(frozen=True)
class ParameterDecl:
    """A template parameter's declaration: what it is physically and at which level."""

    name: str
    level: Level
    quantity: str | None = None
    unit: str | None = None
    doc: str = ""

    def __post_init__(self) -> None:
        if (self.quantity is None) == (self.unit is None):
            raise TemplateError(self.name, "declare exactly one of 'quantity' or 'unit'")
        if self.quantity is not None and self.quantity not in catalogue():
            raise UnknownNameError("quantity", self.quantity, list(catalogue()))

    @property
    def dimension(self) -> Dimension:
        if self.quantity is not None:
            return quantity(self.quantity).dimension
        assert self.unit is not None
        return Dimension.of_unit(self.unit)

    def exponent(self, rule: Rule, mode: Mode) -> Fraction:
        """The exponent of h this parameter is multiplied by."""
        if mode is Mode.COARSE_GRAIN and self.level is Level.SYSTEM:
            return Fraction(0)
        if self.quantity is not None:
            return rule.exponent(self.quantity)
        return rule.exponent_of_dimension(self.dimension)

    def factor(self, rule: Rule, h: float, mode: Mode) -> float:
        return _power(h, self.exponent(rule, mode))


def scale_parameters(
    declarations: Mapping[str, ParameterDecl],
    values: Mapping[str, float],
    rule: Rule,
    h: float,
    mode: Mode,
    *,
    template: str = "",
) -> dict[str, float]:
    """Multiply each h = 1 value by its parameter's factor.

    Raises :class:`TemplateError` for a value whose parameter is not declared,
    and for a declared parameter without a value.
    """
    undeclared = sorted(set(values) - set(declarations))
    if undeclared:
        raise TemplateError(
            template, f"parameter(s) without a declaration: {', '.join(undeclared)}"
        )
    missing = sorted(set(declarations) - set(values))
    if missing:
        raise TemplateError(
            template, f"declared parameter(s) without a value: {', '.join(missing)}"
        )
    return {
        name: float(values[name]) * declarations[name].factor(rule, h, Mode(mode))
        for name in declarations
    }


def scale_table(rule: Rule, h: float, *, plane: bool = False) -> dict[str, float]:
    """The factor of every named quantity under ``rule`` at ``h``."""
    return {name: rule.factor(name, h, plane=plane) for name in catalogue()}
