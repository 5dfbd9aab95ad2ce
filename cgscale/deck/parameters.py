"""h = 1 values of a template's parameters, from campaign keys or derivations.

A declaration's ``from`` is either a dotted campaign key (``material.density``)
or ``derived.<name>``, one of the functions in :data:`DERIVED`. Derivations use
only the spec's h = 1 values; the scaling engine then scales their results like
any other parameter, so a rule's claim about a derived quantity (Sakai's time
step h^(3/2)) is what the deck gets.
"""

from __future__ import annotations

from collections.abc import Callable

from cgscale import physics
from cgscale.deck.templates import Template
from cgscale.errors import TemplateError
from cgscale.spec.models import CampaignSpec

#: Growth and consolidation durations as multiples of the wave transit time H / c.
GROWTH_TRANSITS = 20.0
CONSOLIDATION_TRANSITS = 200.0


def _transit_time(spec: CampaignSpec) -> float:
    """Time for a bar wave in the particle material to cross the sample height."""
    return spec.sample.height / physics.wave_speed(
        spec.material.youngs_modulus, spec.material.density
    )


def _timestep(spec: CampaignSpec) -> float:
    m = spec.material
    t_r = physics.rayleigh_time(
        spec.sample.radius.min, m.density, m.youngs_modulus, m.poisson_ratio
    )
    return spec.numerics.timestep_fraction * t_r


def _radius_mean(spec: CampaignSpec) -> float:
    r = spec.sample.radius
    return r.mean if r.mean is not None else 0.5 * (r.min + r.max)


def _radius_std(spec: CampaignSpec) -> float:
    r = spec.sample.radius
    if r.distribution == "uniform":
        return (r.max - r.min) / 12**0.5
    return r.std if r.std is not None else (r.max - r.min) / 6.0


DERIVED: dict[str, Callable[[CampaignSpec], float]] = {
    "timestep": _timestep,
    "radius_mean": _radius_mean,
    "radius_std": _radius_std,
    "growth_duration": lambda s: (
        s.consolidation.growth_duration or GROWTH_TRANSITS * _transit_time(s)
    ),
    "consolidation_max_duration": lambda s: (
        s.consolidation.max_duration or CONSOLIDATION_TRANSITS * _transit_time(s)
    ),
    "loading_duration": lambda s: s.loading.max_axial_strain / s.loading.axial_strain_rate,
}


def _spec_value(spec: CampaignSpec, dotted: str) -> object:
    value: object = spec
    for part in dotted.split("."):
        if not hasattr(value, part):
            raise KeyError(dotted)
        value = getattr(value, part)
    return value


def base_values(spec: CampaignSpec, template: Template) -> dict[str, float]:
    """Every declared parameter's h = 1 value, in SI."""
    values: dict[str, float] = {}
    for name, source in template.sources.items():
        if source.startswith("derived."):
            derive = DERIVED.get(source.removeprefix("derived."))
            if derive is None:
                raise TemplateError(
                    template.name,
                    f"parameter {name}: unknown derivation {source!r}; "
                    f"valid: {', '.join('derived.' + k for k in DERIVED)}",
                )
            values[name] = float(derive(spec))
            continue
        try:
            value = _spec_value(spec, source)
        except KeyError:
            raise TemplateError(
                template.name, f"parameter {name}: {source!r} is not a campaign key"
            ) from None
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise TemplateError(template.name, f"parameter {name}: {source!r} is not a number")
        values[name] = float(value)
    return values
