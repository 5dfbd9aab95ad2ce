"""h = 1 values of a template's parameters, its step plan and its packing's inputs.

A parameter's ``from`` is an expression over the campaign keys (``sample.width``,
``2.0 * sample.radius.max``, a call of a function of the template's ``derive.py``).
Derivations use only the spec's h = 1 values; the scaling engine then scales their results
like any other parameter, so a rule's claim about a derived quantity (Sakai's time step
h^(3/2)) is what the deck gets. Step counts are computed afterwards from the *scaled*
parameters (:func:`step_plan`), by the template's ``steps`` expressions.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from cgscale.deck.expressions import ExpressionError, evaluate, format_message
from cgscale.deck.templates import Template
from cgscale.errors import TemplateError
from cgscale.packing import RadiusDistribution
from cgscale.spec.models import CampaignSpec


def _where(template: Template) -> str:
    return str(template.path / "template.yaml")


def key_scope(spec: CampaignSpec, template: Template) -> dict[str, Any]:
    """What ``from`` expressions read: every campaign section by name, and the template's
    functions."""
    return {
        **template.functions,
        **{name: getattr(spec, name) for name in type(spec).model_fields},
    }


def parameter_scope(
    spec: CampaignSpec, template: Template, params: Mapping[str, float]
) -> dict[str, Any]:
    """What expressions over one run's scaled parameters read: the parameters by name,
    the campaign keys under ``keys`` and the template's functions."""
    keys = {name: getattr(spec, name) for name in type(spec).model_fields}
    return {**template.functions, "keys": keys, **params}


def active_parameters(spec: CampaignSpec, template: Template) -> list[str]:
    """Declared parameters whose ``when`` holds for this campaign (all without one)."""
    scope = key_scope(spec, template)
    active = []
    for name in template.declarations:
        condition = template.conditions.get(name)
        if condition is not None:
            try:
                if not evaluate(condition, scope):
                    continue
            except ExpressionError as exc:
                raise TemplateError(
                    _where(template), f"parameters.{name}.when: {condition!r}: {exc}"
                ) from None
        active.append(name)
    return active


def base_values(spec: CampaignSpec, template: Template) -> dict[str, float]:
    """Every active declared parameter's h = 1 value, in SI."""
    scope = key_scope(spec, template)
    values: dict[str, float] = {}
    for name in active_parameters(spec, template):
        source = template.sources[name]
        try:
            value = evaluate(source, scope)
        except ExpressionError as exc:
            raise TemplateError(_where(template), f"parameters.{name}: {source!r}: {exc}") from None
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise TemplateError(
                _where(template),
                f"parameters.{name}: {source!r} gives {value!r}, not a number",
            )
        if not math.isfinite(value):
            raise TemplateError(_where(template), f"parameters.{name}: {source!r} is {value}")
        values[name] = float(value)
    return values


def _integral(value: Any, entry: str, template: Template) -> int:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise TemplateError(_where(template), f"{entry} gives {value!r}, not a step count")
    if value != int(value):
        raise TemplateError(_where(template), f"{entry} gives {value!r}, not a whole number")
    return int(value)


def step_plan(
    template: Template, params: Mapping[str, float], spec: CampaignSpec | None = None
) -> dict[str, int]:
    """Step counts from the scaled parameters by the template's ``steps`` expressions."""
    scope: dict[str, Any] = (
        parameter_scope(spec, template, params)
        if spec is not None
        else {**template.functions, **params}
    )
    steps: dict[str, int] = {}
    for name, text in template.steps.items():
        try:
            value = evaluate(text, scope)
        except ExpressionError as exc:
            raise TemplateError(_where(template), f"steps.{name}: {text!r}: {exc}") from None
        steps[name] = _integral(value, f"steps.{name}", template)
        scope[name] = steps[name]
    return steps


def run_value(
    template: Template, key: str, spec: CampaignSpec, params: Mapping[str, float]
) -> float | None:
    """The template's ``run.<key>`` expression (time step, inertial number) for one run."""
    text = template.run.get(key)
    if text is None:
        return None
    try:
        value = evaluate(text, parameter_scope(spec, template, params))
    except ExpressionError as exc:
        raise TemplateError(_where(template), f"run.{key}: {text!r}: {exc}") from None
    return float(value)


def failed_render_check(
    template: Template, spec: CampaignSpec, params: Mapping[str, float]
) -> str | None:
    """The message of the first ``render_checks`` entry that does not hold, else None."""
    scope = parameter_scope(spec, template, params)
    for check in template.render_checks:
        try:
            ok = evaluate(check.require, scope)
        except ExpressionError as exc:
            raise TemplateError(
                _where(template), f"render_checks: {check.require!r}: {exc}"
            ) from None
        if not ok:
            return " ".join(format_message(check.message, scope).split())
    return None


# ---------------------------------------------------------------- packing


def packing_value(
    template: Template, spec: CampaignSpec, params: Mapping[str, float], key: str
) -> Any:
    """The packing's ``key`` for one run: a parameter name or an expression over them."""
    entry = template.packing.get(key)
    if entry is None:
        raise TemplateError(_where(template), f"packing.{key} is missing")
    try:
        return evaluate(entry, parameter_scope(spec, template, params))
    except ExpressionError as exc:
        raise TemplateError(_where(template), f"packing.{key}: {entry!r}: {exc}") from None


def packing_values(
    template: Template, spec: CampaignSpec, params: Mapping[str, float]
) -> dict[str, Any]:
    """The packing's ``values`` for one run, by name: what its hooks are given."""
    scope = parameter_scope(spec, template, params)
    values: dict[str, Any] = {}
    for name, entry in (template.packing.get("values") or {}).items():
        try:
            values[name] = evaluate(entry, scope)
        except ExpressionError as exc:
            raise TemplateError(
                _where(template), f"packing.values.{name}: {entry!r}: {exc}"
            ) from None
    return values


def radius_distribution(
    template: Template, spec: CampaignSpec, params: Mapping[str, float]
) -> RadiusDistribution | None:
    """The radius distribution of the packing described by ``params`` (h = 1 or scaled);
    None for a packing without ``radius``."""
    radius = template.packing.get("radius")
    if radius is None:
        return None
    scope = parameter_scope(spec, template, params)

    def value(name: str) -> float | None:
        if name not in radius:
            return None
        try:
            return float(evaluate(radius[name], scope))
        except ExpressionError as exc:
            raise TemplateError(_where(template), f"packing.radius.{name}: {exc}") from None

    rmin, rmax = value("min"), value("max")
    if rmin is None or rmax is None:
        raise TemplateError(_where(template), "packing.radius needs min and max")
    try:
        return RadiusDistribution(
            kind=str(packing_value(template, spec, params, "distribution")),  # type: ignore[arg-type]
            rmin=rmin,
            rmax=rmax,
            mean=value("mean"),
            std=value("std"),
        )
    except ValueError as exc:
        raise TemplateError(_where(template), f"packing.radius: {exc}") from None
