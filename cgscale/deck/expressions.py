"""Small, safe arithmetic expressions for ``template.yaml``.

A template derives its deck parameters, step counts, checks and curve columns with
expressions such as ``2 * sample.radius.max`` or
``numerics.timestep_fraction * rayleigh_time(sample.radius.min, material.density,
material.youngs_modulus, material.poisson_ratio)``. They are parsed by Python's
:mod:`ast` and evaluated by walking only the nodes listed here: numbers, strings,
``None``, names, attribute access (``sample.radius.min``), subscripts, arithmetic,
comparisons, ``and``/``or``/``not``, ``a if c else b`` and calls of the functions in the
namespace (the math functions of :data:`FUNCTIONS`, cgscale's :mod:`cgscale.physics` and
the public functions of the template's own ``derive.py``). No attribute starting with
``_``, no keyword arguments, no comprehensions, no assignment: an expression can only
compute a value.
"""

from __future__ import annotations

import ast
import math
import operator
import string
from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

from cgscale import physics

_BINARY: dict[type[ast.operator], Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: operator.mod,
    ast.Pow: operator.pow,
}
_UNARY: dict[type[ast.unaryop], Callable[[Any], Any]] = {
    ast.USub: operator.neg,
    ast.UAdd: operator.pos,
    ast.Not: operator.not_,
}
_COMPARE: dict[type[ast.cmpop], Callable[[Any, Any], bool]] = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
    ast.Is: operator.is_,
    ast.IsNot: operator.is_not,
    ast.In: lambda a, b: a in b,
    ast.NotIn: lambda a, b: a not in b,
}


def ceil_steps(x: float) -> int:
    """Whole steps covering x (at least 1); an exact multiple is not rounded up by float noise."""
    return max(1, math.ceil(x * (1.0 - 1e-12)))


#: Functions every expression may call, beside :mod:`cgscale.physics` and the template's own.
FUNCTIONS: dict[str, Callable[..., Any]] = {
    "sqrt": math.sqrt,
    "log": math.log,
    "exp": math.exp,
    "abs": abs,
    "min": min,
    "max": max,
    "floor": math.floor,
    "ceil": math.ceil,
    "ceil_steps": ceil_steps,
    "int": int,
    "float": float,
    **{
        name: value
        for name, value in vars(physics).items()
        if callable(value)
        and not name.startswith("_")
        and getattr(value, "__module__", "") == physics.__name__
    },
}
CONSTANTS: dict[str, Any] = {"pi": math.pi, "None": None, "True": True, "False": False}


class ExpressionError(ValueError):
    """An expression that cannot be parsed or evaluated; the message is one sentence."""


@lru_cache(maxsize=4096)
def parse(text: str) -> ast.Expression:
    """Parse once; refuse any construct :func:`evaluate` would not walk."""
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"not a valid expression ({exc.msg})") from None
    allowed = (
        ast.Expression,
        ast.Constant,
        ast.Name,
        ast.Load,
        ast.Attribute,
        ast.Subscript,
        ast.Slice,
        ast.Tuple,
        ast.List,
        ast.BinOp,
        ast.UnaryOp,
        ast.BoolOp,
        ast.Compare,
        ast.IfExp,
        ast.Call,
        ast.And,
        ast.Or,
        *_BINARY,
        *_UNARY,
        *_COMPARE,
    )
    for node in ast.walk(tree):
        if not isinstance(node, allowed):
            raise ExpressionError(f"{type(node).__name__} is not allowed in an expression")
        if isinstance(node, ast.Attribute) and node.attr.startswith("_"):
            raise ExpressionError(f"attribute {node.attr!r} is not allowed")
        if isinstance(node, ast.Call) and node.keywords:
            raise ExpressionError("keyword arguments are not allowed in an expression")
    return tree


def names_in(text: str) -> set[str]:
    """Dotted names an expression reads (``sample.radius.min``, ``timestep``); calls excluded."""
    tree = parse(text)
    called = {id(n.func) for n in ast.walk(tree) if isinstance(n, ast.Call)}
    found: set[str] = set()

    def dotted(node: ast.AST) -> str | None:
        if isinstance(node, ast.Name):
            return node.id
        if isinstance(node, ast.Attribute):
            base = dotted(node.value)
            return None if base is None else f"{base}.{node.attr}"
        return None

    def walk(node: ast.AST) -> None:
        if isinstance(node, ast.Attribute | ast.Name) and id(node) not in called:
            name = dotted(node)
            if name is not None:
                if name not in CONSTANTS:
                    found.add(name)
                return
        for child in ast.iter_child_nodes(node):
            walk(child)

    walk(tree)
    return found


def evaluate(text: str | int | float, names: Mapping[str, Any]) -> Any:
    """The value of ``text`` with ``names`` (and :data:`FUNCTIONS`, :data:`CONSTANTS`) in scope.

    A number is returned as it is. Raises :class:`ExpressionError` naming what is undefined
    or what failed.
    """
    if isinstance(text, bool):
        return text
    if isinstance(text, int | float):
        return text
    tree = parse(str(text))
    return _eval(tree.body, names)


def _eval(node: ast.AST, names: Mapping[str, Any]) -> Any:
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.Name):
        if node.id in names:
            return names[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        if node.id in FUNCTIONS:
            return FUNCTIONS[node.id]
        raise ExpressionError(f"{node.id!r} is not defined")
    if isinstance(node, ast.Attribute):
        base = _eval(node.value, names)
        if isinstance(base, Mapping):
            if node.attr in base:
                return base[node.attr]
        elif hasattr(base, node.attr):
            return getattr(base, node.attr)
        raise ExpressionError(f"{ast.unparse(node)!r} is not defined")
    if isinstance(node, ast.Subscript):
        base = _eval(node.value, names)
        try:
            return base[_eval(node.slice, names)]
        except (IndexError, KeyError, TypeError) as exc:
            raise ExpressionError(f"{ast.unparse(node)!r}: {exc}") from None
    if isinstance(node, ast.Tuple | ast.List):
        return [_eval(e, names) for e in node.elts]
    if isinstance(node, ast.BinOp):
        left, right = _eval(node.left, names), _eval(node.right, names)
        try:
            return _BINARY[type(node.op)](left, right)
        except (ArithmeticError, TypeError, ValueError) as exc:
            raise ExpressionError(f"{ast.unparse(node)!r}: {exc}") from None
    if isinstance(node, ast.UnaryOp):
        return _UNARY[type(node.op)](_eval(node.operand, names))
    if isinstance(node, ast.BoolOp):
        if isinstance(node.op, ast.And):
            value: Any = True
            for item in node.values:
                value = _eval(item, names)
                if not value:
                    return value
            return value
        value = False
        for item in node.values:
            value = _eval(item, names)
            if value:
                return value
        return value
    if isinstance(node, ast.Compare):
        left = _eval(node.left, names)
        for op, right_node in zip(node.ops, node.comparators, strict=True):
            right = _eval(right_node, names)
            try:
                if not _COMPARE[type(op)](left, right):
                    return False
            except TypeError as exc:
                raise ExpressionError(f"{ast.unparse(node)!r}: {exc}") from None
            left = right
        return True
    if isinstance(node, ast.IfExp):
        return _eval(node.body if _eval(node.test, names) else node.orelse, names)
    if isinstance(node, ast.Call):
        func = _eval(node.func, names)
        if not callable(func):
            raise ExpressionError(f"{ast.unparse(node.func)!r} is not a function")
        args = [_eval(a, names) for a in node.args]
        try:
            return func(*args)
        except ExpressionError:
            raise
        except (ArithmeticError, TypeError, ValueError) as exc:
            raise ExpressionError(f"{ast.unparse(node)!r}: {exc}") from None
    raise ExpressionError(f"{type(node).__name__} is not allowed in an expression")


def format_message(template: str, names: Mapping[str, Any]) -> str:
    """``str.format`` where every field is an expression: ``"{a / b:.3g} m/s"``."""
    out: list[str] = []
    for literal, field, spec, conversion in string.Formatter().parse(template):
        out.append(literal)
        if field is None:
            continue
        try:
            value = evaluate(field, names)
        except ExpressionError as exc:
            value = f"<{field}: {exc}>"
            spec = ""
        if conversion == "r":
            value = repr(value)
        try:
            out.append(format(value, spec or ""))
        except (TypeError, ValueError):
            out.append(str(value))
    return "".join(out)
