"""Units and dimensions.

Quantities in campaign files are strings parsed by pint (``"100 MPa"``,
``"2650 kg/m^3"``, ``"0.01 1/s"``); a bare number is taken as SI. The scaling
engine works with dimensions written over the paper's three base quantities,
length [L], mass density [rho] and time [T] (Section 2): since
mass = density x length^3, a pint dimensionality ``[length]^l [mass]^m [time]^t``
is ``[L]^(l + 3m) [rho]^m [T]^t``.

What pint made of a unit or a quantity string is kept between commands (a
:class:`cgscale.memo.Memo` per pint version): importing pint and building its registry was
half a second of every command that reads a campaign, for the same strings every time. Only
what pint parsed is kept; a string it refuses goes to pint again (for its message).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from typing import TYPE_CHECKING, Any

from cgscale.errors import UnitError

if TYPE_CHECKING:
    import pint

    from cgscale.memo import Memo

_BASES = ("[length]", "[mass]", "[time]")


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The one pint registry of the package."""
    import pint

    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


def _dims(dimensionality: Any) -> dict[str, float]:
    return {str(k): float(v) for k, v in dict(dimensionality).items()}


def _valid_dims(value: Any) -> dict[str, float] | None:
    """A dimensionality as the memo keeps it, or None if ``value`` is not one."""
    if not isinstance(value, dict):
        return None
    if not all(isinstance(k, str) and type(v) in (int, float) for k, v in value.items()):
        return None
    return {k: float(v) for k, v in value.items()}


@lru_cache(maxsize=1)
def _memo() -> Memo:
    from cgscale.memo import Memo

    return Memo("units", ("pint",))


def _unit_dims(unit: str) -> dict[str, float]:
    """The dimensionality pint gives the unit expression ``unit`` (memo first)."""
    memo = _memo()
    dims = _valid_dims(memo.get(f"unit:{unit}"))
    if dims is None:
        try:
            quantity = registry().parse_expression(unit)
        except Exception as exc:  # pint raises several unrelated types
            raise UnitError(unit, f"not a unit pint understands ({exc})") from None
        dims = _dims(quantity.dimensionality if hasattr(quantity, "dimensionality") else {})
        memo.put(f"unit:{unit}", dims)
    return dims


def _quantity(text: str) -> tuple[float, dict[str, float]]:
    """The value in SI base units and the dimensionality pint gives ``text`` (memo first)."""
    memo = _memo()
    known = memo.get(f"quantity:{text}")
    if isinstance(known, list) and len(known) == 2 and type(known[0]) in (int, float):
        dims = _valid_dims(known[1])
        if dims is not None:
            return float(known[0]), dims
    try:
        quantity = registry().Quantity(text.strip())
        value, dims = float(quantity.to_base_units().magnitude), _dims(quantity.dimensionality)
    except Exception as exc:
        raise UnitError(text, f"unparsable quantity ({type(exc).__name__}: {exc})") from None
    if math.isfinite(value):
        memo.put(f"quantity:{text}", [value, dims])
    return value, dims


def _exponent(value: float | int | Fraction) -> Fraction:
    return Fraction(value).limit_denominator(1000)


@dataclass(frozen=True)
class Dimension:
    """Exponents of a dimension over length, density and time: [L]^L [rho]^rho [T]^T."""

    L: Fraction = Fraction(0)
    rho: Fraction = Fraction(0)
    T: Fraction = Fraction(0)

    def __post_init__(self) -> None:
        for name in ("L", "rho", "T"):
            object.__setattr__(self, name, _exponent(getattr(self, name)))

    @classmethod
    def of_unit(cls, unit: str) -> Dimension:
        """The dimension of a pint unit expression (``"N/m"``, ``"kg/m^3"``, ``"1"``)."""
        return cls.of_dimensionality(_unit_dims(unit), unit)

    @classmethod
    def of_dimensionality(cls, dims: dict[str, float], text: str = "") -> Dimension:
        """Convert a pint dimensionality mapping to [L], [rho], [T] exponents."""
        extra = sorted(k for k, v in dims.items() if k not in _BASES and v != 0)
        if extra:
            raise UnitError(
                text,
                f"dimension {', '.join(extra)} cannot be written over length, density and time",
            )
        length = _exponent(dims.get("[length]", 0))
        mass = _exponent(dims.get("[mass]", 0))
        time = _exponent(dims.get("[time]", 0))
        return cls(L=length + 3 * mass, rho=mass, T=time)

    def per_unit_thickness(self) -> Dimension:
        """The same quantity per unit length along z (a 2D 'per unit thickness' measure)."""
        return Dimension(L=self.L - 1, rho=self.rho, T=self.T)

    @property
    def is_dimensionless(self) -> bool:
        return self.L == 0 and self.rho == 0 and self.T == 0

    def __str__(self) -> str:
        parts = []
        for symbol, exp in (("[rho]", self.rho), ("[L]", self.L), ("[T]", self.T)):
            if exp == 0:
                continue
            parts.append(symbol if exp == 1 else f"{symbol}^{exp}")
        return " ".join(parts) if parts else "[1]"


def parse_quantity(text: object, expected: Dimension | str, *, key: str = "") -> float:
    """Parse ``text`` into a float in SI base units, checking its dimension.

    Parameters
    ----------
    text:
        A string with a unit (``"100 MPa"``), or a bare int/float (taken as SI).
    expected:
        The dimension the quantity must have, or a unit whose dimension it must have.
    """
    want = Dimension.of_unit(expected) if isinstance(expected, str) else expected
    if isinstance(text, bool):
        raise UnitError(str(text), f"expected a quantity of dimension {want}, got a boolean")
    if isinstance(text, int | float):
        value = float(text)
        if not math.isfinite(value):
            raise UnitError(str(text), "must be finite")
        return value
    if isinstance(text, str):
        try:  # YAML reads 1e8 (no dot) as a string: a bare number is still SI
            number: float | None = float(text)
        except ValueError:
            number = None
        if number is not None:
            return parse_quantity(number, want)
    if not isinstance(text, str):
        raise UnitError(
            str(text), f"expected a number or a string with a unit, got {type(text).__name__}"
        )
    value, dims = _quantity(text)
    got = Dimension.of_dimensionality(dims, text)
    if got != want:
        raise UnitError(text, f"has dimension {got}, expected {want}")
    if not math.isfinite(value):
        raise UnitError(text, "must be finite")
    return value
