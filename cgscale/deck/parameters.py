"""h = 1 values of a template's parameters, from campaign keys or derivations.

A declaration's ``from`` is either a dotted campaign key (``material.density``)
or ``derived.<name>``, one of the functions in :data:`DERIVED`. Derivations use
only the spec's h = 1 values; the scaling engine then scales their results like
any other parameter, so a rule's claim about a derived quantity (Sakai's time
step h^(3/2)) is what the deck gets. Step counts are computed afterwards from the
*scaled* durations and time step (:func:`step_plan`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from cgscale import physics
from cgscale.deck.templates import Template
from cgscale.errors import TemplateError
from cgscale.packing import RadiusDistribution, default_growth_ratio
from cgscale.spec.models import CampaignSpec

#: Growth and consolidation durations, and the consolidation check interval, as
#: multiples of the time a bar wave takes to cross the sample height.
GROWTH_TRANSITS = 20.0
CONSOLIDATION_TRANSITS = 200.0
CHECK_TRANSITS = 2.0
#: Neighbour skin as a fraction of the smallest radius.
SKIN_FRACTION = 0.5
#: Thermo and contact-dump intervals as fractions of the maximum axial strain.
THERMO_STRAIN_FRACTION = 1 / 100
DUMP_STRAIN_FRACTION = 1 / 20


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


def _servo_velocity(spec: CampaignSpec) -> float:
    """sigma_c / sqrt(rho E): the particle velocity of an elastic wave carrying the
    confining stress, the natural speed limit of a stress-controlled wall."""
    m = spec.material
    return spec.loading.confining_stress / math.sqrt(m.density * m.youngs_modulus)


def _thermo_strain(spec: CampaignSpec) -> float:
    return spec.output.thermo_strain_interval or (
        THERMO_STRAIN_FRACTION * spec.loading.max_axial_strain
    )


def _dump_strain(spec: CampaignSpec) -> float:
    return spec.output.dump_strain_interval or (
        DUMP_STRAIN_FRACTION * spec.loading.max_axial_strain
    )


DERIVED: dict[str, Callable[[CampaignSpec], float]] = {
    "timestep": _timestep,
    "radius_mean": _radius_mean,
    "radius_std": _radius_std,
    "thickness": lambda s: 2.0 * s.sample.radius.max,
    "neighbor_skin": lambda s: SKIN_FRACTION * s.sample.radius.min,
    "growth_ratio": lambda s: 1.0 / default_growth_ratio(s.sample.porosity),
    "servo_velocity": _servo_velocity,
    "growth_duration": lambda s: (
        s.consolidation.growth_duration or GROWTH_TRANSITS * _transit_time(s)
    ),
    "consolidation_max_duration": lambda s: (
        s.consolidation.max_duration or CONSOLIDATION_TRANSITS * _transit_time(s)
    ),
    "check_interval": lambda s: CHECK_TRANSITS * _transit_time(s),
    "loading_duration": lambda s: s.loading.max_axial_strain / s.loading.axial_strain_rate,
    "thermo_interval": lambda s: _thermo_strain(s) / s.loading.axial_strain_rate,
    "dump_interval": lambda s: _dump_strain(s) / s.loading.axial_strain_rate,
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
        if source.startswith("const."):
            try:
                values[name] = float(source.removeprefix("const."))
            except ValueError:
                raise TemplateError(
                    template.name, f"parameter {name}: {source!r} is not a number"
                ) from None
            continue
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


def _ceil(x: float) -> int:
    """Whole steps covering x; an exact multiple is not rounded up by float noise."""
    return max(1, math.ceil(x * (1.0 - 1e-12)))


def step_plan(p: dict[str, float]) -> dict[str, int]:
    """Step counts of the biaxial deck from the scaled durations and time step.

    thermo and dump intervals are whole multiples of each other, the loading is a whole
    number of dump intervals, growth a whole number of chunks of ``adapt_interval`` steps.
    """
    dt = p["timestep"]
    thermo = _ceil(p["thermo_interval"] / dt)
    dump = _ceil(p["dump_interval"] / (thermo * dt)) * thermo
    adapt = int(p["adapt_interval"])
    chunks = int(p["growth_chunks"])
    growth_chunk = _ceil(p["growth_duration"] / (chunks * adapt * dt)) * adapt
    check = _ceil(p["check_interval"] / dt)
    check_max = _ceil(p["consolidation_max_duration"] / (check * dt))
    loading = _ceil(p["loading_duration"] / (dump * dt)) * dump
    return {
        "thermo": thermo,
        "dump": dump,
        "growth_chunk": growth_chunk,
        "growth": growth_chunk * chunks,
        "check": check,
        "check_max": check_max,
        "consolidation_max": check * check_max,
        "loading": loading,
    }


def radius_distribution(spec: CampaignSpec, p: dict[str, float]) -> RadiusDistribution:
    """The radius distribution described by parameters ``p`` (h = 1 or scaled)."""
    return RadiusDistribution(
        kind=spec.sample.radius.distribution,
        rmin=p["radius_min"],
        rmax=p["radius_max"],
        mean=p["radius_mean"],
        std=p["radius_std"],
    )
