"""Calling a template's packing hooks, and checking what they return.

The hooks and what they take are :class:`cgscale.deck.sections.TemplateHooks` (checked
when the template loads: the function exists, its signature binds). Here cgscale calls them:
``packing.generate`` for a run's particles (:func:`generate`), ``packing.count`` for their
number without drawing them (:func:`count`). What comes back is checked (a
:class:`cgscale.packing.Packing` with finite positions and radii > 0, its records one value
per particle, its summary finite numbers; a count a whole number >= 0); a hook that returns
anything else, or raises, is one line naming the ``template.yaml``, the entry and the
function, exit 2.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from cgscale.deck.parameters import packing_values, radius_distribution
from cgscale.deck.templates import Template
from cgscale.errors import TemplateFileError
from cgscale.spec.models import CampaignSpec

if TYPE_CHECKING:
    from cgscale.packing import Packing, RadiusDistribution


class HookFailed(TemplateFileError):
    """A hook raised ``ValueError``: a packing that cannot be made from these values (the
    hook's own message is :attr:`reason`)."""

    def __init__(self, template: str, problem: str, reason: str) -> None:
        super().__init__(template, problem)
        self.reason = reason


def _hook(template: Template, entry: str) -> tuple[str, Any]:
    name = template.packing.get(entry.split(".", 1)[1])
    function = template.functions.get(str(name))
    if function is None:  # the loader checks it; a Template built by hand may not be
        raise TemplateFileError(
            str(template.path / "template.yaml"),
            f"{entry}: {name!r} is not a function of derive.py",
        )
    return str(name), function


def _call(template: Template, entry: str, *args: Any) -> tuple[str, Any]:
    name, function = _hook(template, entry)
    where = str(template.path / "template.yaml")
    try:
        return name, function(*args)
    except ValueError as exc:
        message = " ".join(str(exc).split())
        raise HookFailed(where, f"{entry}: {name}(): {message}", message) from None
    except Exception as exc:  # a template's function: any other failure is its defect
        raise TemplateFileError(
            where, f"{entry}: {name}() failed: {type(exc).__name__}: {' '.join(str(exc).split())}"
        ) from None


def generate(
    template: Template,
    values: Mapping[str, Any],
    distribution: RadiusDistribution | None,
    seed: int,
) -> Packing:
    """The template's ``packing.generate`` hook's packing, checked."""
    from cgscale.packing import check_packing

    name, packing = _call(template, "packing.generate", dict(values), distribution, int(seed))
    problem = check_packing(packing)
    if problem is not None:
        raise TemplateFileError(
            str(template.path / "template.yaml"), f"packing.generate: {name}() {problem}"
        )
    return packing


def count(
    template: Template, values: Mapping[str, Any], distribution: RadiusDistribution | None
) -> int:
    """The template's ``packing.count`` hook's count, checked."""
    name, value = _call(template, "packing.count", dict(values), distribution)
    whole = isinstance(value, numbers.Integral) or (
        isinstance(value, float) and math.isfinite(value) and value == int(value)
    )
    if isinstance(value, bool) or not whole or value < 0:
        raise TemplateFileError(
            str(template.path / "template.yaml"),
            f"packing.count: {name}() returned {value!r}, not a particle count (a whole number "
            ">= 0)",
        )
    return int(value)


def run_packing(
    template: Template, spec: CampaignSpec, params: Mapping[str, float], seed: int
) -> Packing:
    """The packing of a run whose parameters are ``params`` (h = 1 or scaled)."""
    return generate(
        template,
        packing_values(template, spec, params),
        radius_distribution(template, spec, params),
        seed,
    )


def run_count(template: Template, spec: CampaignSpec, params: Mapping[str, float]) -> int:
    """The particles the packing of a run whose parameters are ``params`` will hold."""
    return count(
        template,
        packing_values(template, spec, params),
        radius_distribution(template, spec, params),
    )


def summary_record(packing: Packing, seconds: float = 0.0) -> dict[str, float | int]:
    """``statepoint.json``'s ``packing``: the summary, the seconds it took, the extent; JSON
    numbers (a numpy scalar of a template's becomes a Python one)."""

    def plain(value: Any) -> float | int:
        return int(value) if isinstance(value, numbers.Integral) else float(value)

    return {
        **{k: plain(v) for k, v in packing.summary().items()},
        "seconds": float(seconds),
        **{k: plain(v) for k, v in packing.extent().items()},
    }
