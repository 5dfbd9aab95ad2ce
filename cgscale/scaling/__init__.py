"""The dimension-aware scaling engine (paper, Sections 2 and 3)."""

from cgscale.scaling.engine import Level, Mode, ParameterDecl, scale_parameters, scale_table
from cgscale.scaling.quantities import QuantityKind, catalogue, quantity
from cgscale.scaling.rules import Rule, all_rules, get_rule, rule_names

__all__ = [
    "Level",
    "Mode",
    "ParameterDecl",
    "QuantityKind",
    "Rule",
    "all_rules",
    "catalogue",
    "get_rule",
    "quantity",
    "rule_names",
    "scale_parameters",
    "scale_table",
]
