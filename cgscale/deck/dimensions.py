"""The dimension of a parameter's ``from`` expression, checked when its template loads.

A parameter declares what it is (``quantity: length`` or ``unit: N/m``); its ``from``
expression must compute that, or the deck gets a number of another kind in SI units without
anyone noticing. :func:`check_dimensions` evaluates every ``from`` once over nominal values
of the campaign keys (their defaults, else 1 in SI), carrying each value's dimension along:
keys have their declared units, number literals are pure numbers, ``*``, ``/`` and ``**``
combine dimensions, ``+``, ``-``, comparisons and ``min``/``max`` need equal ones, ``sqrt``
halves them, and ``exp``/``log``/``floor``/``ceil`` need pure numbers. A function says what
it returns by its return annotation, ``Annotated[float, "time"]`` (a quantity of the
catalogue or a unit, as in :mod:`cgscale.physics`); a function without one returns a value
of unknown dimension, and an expression that uses it is not checked. A mismatch is one line
naming the file, the parameter and both dimensions.
"""

from __future__ import annotations

import ast
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

from cgscale.deck.expressions import _BINARY, _COMPARE, _UNARY, CONSTANTS, FUNCTIONS, parse
from cgscale.errors import CgscaleError
from cgscale.scaling.quantities import catalogue
from cgscale.units import Dimension

if TYPE_CHECKING:
    from cgscale.deck.schema import KeyDecl, Reader, SectionDecl
    from cgscale.deck.templates import Template

PURE = Dimension()


class _Unknown(Exception):
    """The expression's dimension cannot be known (a function that does not declare it)."""


class _Mismatch(Exception):
    def __init__(self, problem: str) -> None:
        super().__init__(problem)
        self.problem = problem


@dataclass(frozen=True)
class Dimensioned:
    """A nominal value and its dimension (``None``: not a number: a string, a bool, None)."""

    value: Any
    dim: Dimension | None = PURE


def _times(a: Dimension, b: Dimension, sign: int = 1) -> Dimension:
    return Dimension(L=a.L + sign * b.L, rho=a.rho + sign * b.rho, T=a.T + sign * b.T)


def _power(a: Dimension, exponent: Fraction) -> Dimension:
    return Dimension(L=a.L * exponent, rho=a.rho * exponent, T=a.T * exponent)


def _same(a: Dimensioned, b: Dimensioned, what: str) -> Dimension | None:
    if a.dim is None or b.dim is None:
        return a.dim if b.dim is None else b.dim
    if a.value is None or b.value is None:
        return a.dim
    if a.dim != b.dim:
        raise _Mismatch(f"{what} of {a.dim} and {b.dim}")
    return a.dim


def declared_result(function: Callable[..., Any]) -> Dimension | None:
    """The dimension a function's return annotation ``Annotated[float, "<quantity|unit>"]``
    declares, else None."""
    try:
        hints = typing.get_type_hints(function, include_extras=True)
    except Exception:  # a user's module: unresolvable hints declare nothing
        return None
    hint = hints.get("return")
    for meta in getattr(hint, "__metadata__", ()):
        if isinstance(meta, str):
            kinds = catalogue()
            if meta in kinds:
                return kinds[meta].dimension
            try:
                return Dimension.of_unit(meta)
            except CgscaleError:
                return None
    return None


_DIMENSIONLESS_ONLY = {"exp", "log", "floor", "ceil", "ceil_steps", "int"}


def _call(name: str, function: Callable[..., Any], args: list[Dimensioned]) -> Dimensioned:
    values = [a.value for a in args]
    value = function(*values)
    if name == "sqrt":
        (arg,) = args
        return Dimensioned(value, None if arg.dim is None else _power(arg.dim, Fraction(1, 2)))
    if name in ("abs", "float"):
        return Dimensioned(value, args[0].dim)
    if name in ("min", "max"):
        dim = args[0].dim
        for other in args[1:]:
            dim = _same(Dimensioned(None if dim is None else 1.0, dim), other, f"{name}()")
        return Dimensioned(value, dim)
    if name in _DIMENSIONLESS_ONLY:
        for arg in args:
            if arg.dim is not None and not arg.dim.is_dimensionless:
                raise _Mismatch(f"{name}() of {arg.dim} (it takes a pure number)")
        return Dimensioned(value, PURE)
    declared = declared_result(function)
    if declared is None:
        raise _Unknown(name)
    return Dimensioned(value, declared)


def _plain(value: Any) -> Any:
    """A nominal value as a function receives it (namespaces of plain numbers)."""
    if isinstance(value, Dimensioned):
        return _plain(value.value)
    if isinstance(value, SimpleNamespace):
        return SimpleNamespace(**{k: _plain(v) for k, v in vars(value).items()})
    return value


def _eval(node: ast.AST, names: Mapping[str, Any]) -> Dimensioned:
    if isinstance(node, ast.Constant):
        numeric = isinstance(node.value, int | float) and not isinstance(node.value, bool)
        return Dimensioned(node.value, PURE if numeric else None)
    if isinstance(node, ast.Name | ast.Attribute):
        found = _lookup(node, names)
        if isinstance(found, Dimensioned):
            return found
        numeric = isinstance(found, int | float) and not isinstance(found, bool)
        return Dimensioned(found, PURE if numeric else None)
    if isinstance(node, ast.BinOp):
        a, b = _eval(node.left, names), _eval(node.right, names)
        value = _BINARY[type(node.op)](a.value, b.value)
        if a.dim is None or b.dim is None:
            return Dimensioned(value, None)
        if isinstance(node.op, ast.Mult):
            return Dimensioned(value, _times(a.dim, b.dim))
        if isinstance(node.op, ast.Div | ast.FloorDiv):
            return Dimensioned(value, _times(a.dim, b.dim, -1))
        if isinstance(node.op, ast.Pow):
            if not b.dim.is_dimensionless:
                raise _Mismatch(f"a power of {b.dim}")
            return Dimensioned(value, _power(a.dim, Fraction(b.value).limit_denominator(1000)))
        what = "a difference" if isinstance(node.op, ast.Sub) else "a sum"
        if isinstance(node.op, ast.Mod):
            what = "a remainder"
        return Dimensioned(value, _same(a, b, what))
    if isinstance(node, ast.UnaryOp):
        a = _eval(node.operand, names)
        value = _UNARY[type(node.op)](a.value)
        return Dimensioned(value, PURE if isinstance(node.op, ast.Not) else a.dim)
    if isinstance(node, ast.BoolOp):
        last = Dimensioned(None, None)
        for item in node.values:
            last = _eval(item, names)
            if bool(last.value) == isinstance(node.op, ast.Or):
                return last
        return last
    if isinstance(node, ast.Compare):
        left = _eval(node.left, names)
        for op, right_node in zip(node.ops, node.comparators, strict=True):
            right = _eval(right_node, names)
            _same(left, right, "a comparison")
            if not _COMPARE[type(op)](left.value, right.value):
                return Dimensioned(False, None)
            left = right
        return Dimensioned(True, None)
    if isinstance(node, ast.IfExp):
        test = _eval(node.test, names)
        return _eval(node.body if test.value else node.orelse, names)
    if isinstance(node, ast.Call):
        name = ast.unparse(node.func)
        function = _lookup(node.func, names)
        args = [_eval(a, names) for a in node.args]
        if name in FUNCTIONS and FUNCTIONS[name] is function and name not in _PHYSICS:
            return _call(name, function, args)
        declared = declared_result(function)
        if declared is None:
            raise _Unknown(name)
        return Dimensioned(function(*[_plain(a) for a in args]), declared)
    raise _Unknown(type(node).__name__)  # subscripts, lists: not checked


_PHYSICS = {name for name, f in FUNCTIONS.items() if declared_result(f) is not None}


def _lookup(node: ast.AST, names: Mapping[str, Any]) -> Any:
    if isinstance(node, ast.Name):
        if node.id in names:
            return names[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        return FUNCTIONS[node.id]
    assert isinstance(node, ast.Attribute)
    base = _lookup(node.value, names)
    return getattr(base, node.attr)


class _Section(SimpleNamespace):
    """A campaign section of nominal values: attributes for expressions, plain numbers for
    the template's functions (which receive it through :func:`_plain`)."""


def nominal_scope(template: Template) -> dict[str, Any]:
    """Every campaign key the template declares, at its default (SI) or 1, with its unit's
    dimension; the template's functions by name."""
    from cgscale.deck.schema import SectionDecl

    def section(decl: SectionDecl) -> SimpleNamespace:
        out = {}
        for name, entry in decl.keys.items():
            out[name] = section(entry) if isinstance(entry, SectionDecl) else leaf(entry)
        return _Section(**out)

    def leaf(key: KeyDecl) -> Any:
        if key.unit is not None:
            if key.required:
                return Dimensioned(1.0, Dimension.of_unit(key.unit))
            return Dimensioned(key.default, Dimension.of_unit(key.unit))
        if key.choices:
            return key.default if not key.required else key.choices[0]
        if key.type == "integer":
            return Dimensioned(key.default if not key.required else 1, PURE)
        if key.type == "bool":
            return bool(key.default) if not key.required else False
        return key.default if not key.required else ""

    return {**template.functions, **{n: section(s) for n, s in template.keys.items()}}


def check_dimensions(template: Template, reader: Reader) -> None:
    """Every parameter's ``from`` against the dimension its declaration gives."""
    scope = nominal_scope(template)
    for name, decl in template.declarations.items():
        source = template.sources[name]
        if not isinstance(source, str):
            continue  # a number: a pure number in the declared unit, nothing to check
        try:
            got = _eval(parse(source).body, scope)
        except (_Unknown, ArithmeticError, TypeError, ValueError, AttributeError, KeyError):
            continue
        except _Mismatch as exc:
            raise reader.fail(f"parameters.{name}.from", f"{source!r}: {exc.problem}") from None
        if got.dim is None or got.value is None:
            continue
        want = decl.dimension
        if got.dim != want:
            what = decl.quantity or f"[{decl.unit}]"
            raise reader.fail(
                f"parameters.{name}.from",
                f"{source!r} has dimension {got.dim}, but {name} is declared {what} ({want})",
            )
