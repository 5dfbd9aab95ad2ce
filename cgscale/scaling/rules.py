"""Scaling rules as data: one YAML file per rule in ``cgscale/scaling/rules/``.

A rule fixes the scale factors of three base quantities as powers of h
(``base``); the factor of any other quantity is lambda_L^a lambda_rho^b lambda_T^c
from its dimension [L]^a [rho]^b [T]^c. The base may name any three quantities
whose dimensions are independent (Bierwisch et al. use length, density and
Young's modulus); the engine solves for the exponents of L, rho and T.

A rule may ``override`` named quantities with the exponent its authors claim
(Sakai's contact force h^3); an override applies to the quantity and to every
quantity that ``is`` a kind of it, unless a more specific override exists. In the
plane (2D, per unit thickness) convention an override loses the rule's length
exponent once for each lost power of length, unless the rule gives a ``plane``
block of its own.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from functools import lru_cache
from importlib import resources
from pathlib import Path

import yaml

from cgscale.errors import RuleError, UnknownNameError
from cgscale.fileio import FAST_LOADER
from cgscale.scaling.quantities import catalogue, lineage, quantity
from cgscale.units import Dimension

_RULE_KEYS = {"name", "title", "citation", "base", "overrides", "plane", "reading"}


def _fraction(value: object, where: str, path: str) -> Fraction:
    try:
        return Fraction(str(value)).limit_denominator(1000)
    except (ValueError, ZeroDivisionError):
        raise RuleError(path, f"{where}: {value!r} is not a number or a fraction") from None


def _solve_base(base: dict[str, Fraction], path: str) -> Dimension:
    """Exponents (of h) of L, rho and T from three base quantities' exponents."""
    if len(base) != 3:
        raise RuleError(path, f"base: exactly three quantities are needed, got {len(base)}")
    rows = []
    rhs = []
    for name, exponent in base.items():
        if name not in catalogue():
            raise RuleError(path, f"base: {name!r} is not a known quantity")
        dim = quantity(name).dimension
        rows.append([dim.L, dim.rho, dim.T])
        rhs.append(exponent)
    solution = _gauss(rows, rhs)
    if solution is None:
        raise RuleError(path, f"base: the dimensions of {', '.join(base)} are not independent")
    return Dimension(L=solution[0], rho=solution[1], T=solution[2])


def _gauss(rows: list[list[Fraction]], rhs: list[Fraction]) -> list[Fraction] | None:
    """Exact Gaussian elimination over fractions; None if singular."""
    n = len(rows)
    m = [[Fraction(v) for v in row] + [Fraction(b)] for row, b in zip(rows, rhs, strict=True)]
    for col in range(n):
        pivot = next((r for r in range(col, n) if m[r][col] != 0), None)
        if pivot is None:
            return None
        m[col], m[pivot] = m[pivot], m[col]
        for r in range(n):
            if r != col and m[r][col] != 0:
                ratio = m[r][col] / m[col][col]
                m[r] = [a - ratio * b for a, b in zip(m[r], m[col], strict=True)]
    return [m[i][n] / m[i][i] for i in range(n)]


@dataclass(frozen=True)
class Rule:
    """A scaling rule: base exponents of L, rho and T, overrides, and its provenance."""

    name: str
    title: str
    citation: str
    reading: str
    base: Dimension
    base_declared: dict[str, Fraction]
    overrides: dict[str, Fraction] = field(default_factory=dict)
    plane_overrides: dict[str, Fraction] = field(default_factory=dict)
    path: str = ""

    def exponent_of_dimension(self, dimension: Dimension) -> Fraction:
        """The exponent of h for a quantity known only by its dimension (no overrides)."""
        return dimension.L * self.base.L + dimension.rho * self.base.rho + dimension.T * self.base.T

    def exponent(self, name: str, *, plane: bool = False) -> Fraction:
        """The exponent of h for a named quantity, overrides applied."""
        kind = quantity(name)
        if plane and kind.plane:
            for ancestor in lineage(name):
                if ancestor in self.plane_overrides:
                    return self.plane_overrides[ancestor]
        for ancestor in lineage(name):
            if ancestor in self.overrides:
                value = self.overrides[ancestor]
                if plane and kind.plane:
                    value -= self.base.L
                return value
        return self.exponent_of_dimension(kind.dimension_in(plane))

    def factor(self, name: str, h: float, *, plane: bool = False) -> float:
        """lambda_q(h) for a named quantity."""
        return _power(h, self.exponent(name, plane=plane))

    def factor_of_dimension(self, dimension: Dimension, h: float) -> float:
        """lambda(h) for a bare dimension (a unit given by the user)."""
        return _power(h, self.exponent_of_dimension(dimension))

    def is_overridden(self, name: str) -> bool:
        return any(a in self.overrides or a in self.plane_overrides for a in lineage(name))


def _power(h: float, exponent: Fraction) -> float:
    if exponent == 0:
        return 1.0
    if exponent.denominator == 1:
        return float(h) ** int(exponent)
    return math.pow(float(h), float(exponent))


def rules_dir() -> Path:
    return Path(str(resources.files("cgscale.scaling").joinpath("rules")))


def _load_rule_file(path: Path) -> Rule:
    where = str(path)
    try:
        raw = yaml.load(path.read_text(encoding="utf-8"), Loader=FAST_LOADER)
    except yaml.YAMLError as exc:
        raise RuleError(where, f"not valid YAML ({exc})") from None
    if not isinstance(raw, dict):
        raise RuleError(where, "a rule file must be a mapping")
    unknown = set(raw) - _RULE_KEYS
    if unknown:
        raise RuleError(where, f"unknown keys {sorted(unknown)}; valid: {sorted(_RULE_KEYS)}")
    for key in ("name", "title", "citation", "base"):
        if key not in raw:
            raise RuleError(where, f"missing key {key!r}")
    if raw["name"] != path.stem:
        raise RuleError(where, f"name {raw['name']!r} differs from the file name {path.stem!r}")
    base = {str(k): _fraction(v, f"base.{k}", where) for k, v in dict(raw["base"]).items()}
    overrides = {}
    for section in ("overrides", "plane"):
        entries = dict(raw.get(section) or {})
        parsed = {}
        for name, value in entries.items():
            if name not in catalogue():
                raise RuleError(where, f"{section}.{name}: not a known quantity")
            parsed[str(name)] = _fraction(value, f"{section}.{name}", where)
        overrides[section] = parsed
    return Rule(
        name=str(raw["name"]),
        title=str(raw["title"]),
        citation=" ".join(str(raw["citation"]).split()),
        reading=" ".join(str(raw.get("reading", "")).split()),
        base=_solve_base(base, where),
        base_declared=base,
        overrides=overrides["overrides"],
        plane_overrides=overrides["plane"],
        path=where,
    )


@lru_cache(maxsize=1)
def all_rules() -> dict[str, Rule]:
    """Every rule shipped with the package, by name, sorted."""
    return {p.stem: _load_rule_file(p) for p in sorted(rules_dir().glob("*.yaml"))}


def rule_names() -> list[str]:
    return list(all_rules())


def get_rule(name: str) -> Rule:
    rules = all_rules()
    if name not in rules:
        raise UnknownNameError("rule", name, list(rules))
    return rules[name]
