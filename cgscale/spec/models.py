"""The campaign spec as typed, frozen pydantic models.

Every quantity is a float in SI base units once validated. A quantity is given in
YAML as a string with a unit parsed by pint (``"100 MPa"``) or a bare number
(taken as SI). Defaults are documented on each field and in the README.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, StrictInt

from cgscale.scaling.engine import Mode
from cgscale.units import parse_quantity


def _quantity_parser(unit: str):
    def parse(value: object) -> float:
        return parse_quantity(value, unit)

    return BeforeValidator(parse)


def _as_list(value: object) -> object:
    return [value] if isinstance(value, str) else value


def _seeds(value: object) -> object:
    """A count n means seeds 0 .. n-1; a list is taken as given."""
    if isinstance(value, bool):
        raise ValueError("expected a count (integer >= 1) or a list of integers, got a boolean")
    if isinstance(value, int):
        if value < 1:
            raise ValueError(f"a seed count must be >= 1, got {value}")
        return list(range(value))
    if not isinstance(value, list):
        raise ValueError(f"expected a count (integer >= 1) or a list of integers, got {value!r}")
    return value


Length = Annotated[float, _quantity_parser("m")]
Time = Annotated[float, _quantity_parser("s")]
Stress = Annotated[float, _quantity_parser("Pa")]
Density = Annotated[float, _quantity_parser("kg/m^3")]
Rate = Annotated[float, _quantity_parser("1/s")]
Number = Annotated[float, _quantity_parser("1")]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RadiusSpec(_Section):
    """Particle radii at h = 1."""

    distribution: Literal["gaussian", "uniform"] = "gaussian"
    min: Annotated[Length, Field(gt=0)]
    max: Annotated[Length, Field(gt=0)]
    mean: Annotated[Length | None, Field(gt=0)] = None
    """Gaussian only: mean before truncation; default (min + max) / 2."""
    std: Annotated[Length | None, Field(gt=0)] = None
    """Gaussian only: standard deviation before truncation; default (max - min) / 6."""


class SampleSpec(_Section):
    width: Annotated[Length, Field(gt=0)]
    height: Annotated[Length, Field(gt=0)]
    porosity: Annotated[Number, Field(gt=0, lt=1)]
    radius: RadiusSpec


class MaterialSpec(_Section):
    density: Annotated[Density, Field(gt=0)]
    youngs_modulus: Annotated[Stress, Field(gt=0)]
    poisson_ratio: Annotated[Number, Field(gt=-1, lt=0.5)]
    restitution: Annotated[Number, Field(gt=0, le=1)]
    friction: Annotated[Number, Field(ge=0)]
    wall_friction: Annotated[Number, Field(ge=0)] = 0.0
    """Particle-wall friction; 0 (frictionless platens) is the usual choice for a biaxial test."""


class LoadingSpec(_Section):
    confining_stress: Annotated[Stress, Field(gt=0)]
    axial_strain_rate: Annotated[Rate, Field(gt=0)]
    max_axial_strain: Annotated[Number, Field(gt=0, lt=1)]


class NumericsSpec(_Section):
    timestep_fraction: Annotated[Number, Field(gt=0, le=1)] = 0.1
    """Time step as a fraction of the Rayleigh time of the smallest particle."""


class ConsolidationSpec(_Section):
    """Growth and consolidation before loading; durations default to multiples of the
    time an elastic wave takes to cross the sample height, H / sqrt(E / rho)."""

    growth_duration: Annotated[Time | None, Field(gt=0)] = None
    """Default: 20 wave transit times."""
    max_duration: Annotated[Time | None, Field(gt=0)] = None
    """Default: 200 wave transit times."""
    stress_tolerance: Annotated[Number, Field(gt=0, lt=1)] = 0.02
    """Relative deviation of every wall stress from the confining stress."""
    kinetic_energy_tolerance: Annotated[Number, Field(gt=0, lt=1)] = 0.01
    """Kinetic energy of the load-bearing particles (>= 2 contacts) over the kinetic energy
    they would have moving at the loading velocity (strain rate x sample height); 0.01 means
    an rms velocity below a tenth of the loading velocity."""


class OutputSpec(_Section):
    """Output intervals, in axial strain during loading (and the same time interval before)."""

    thermo_strain_interval: Annotated[Number | None, Field(gt=0)] = None
    """Default: max_axial_strain / 100."""
    dump_strain_interval: Annotated[Number | None, Field(gt=0)] = None
    """Contact-force dump local; default: max_axial_strain / 20."""


class AnalysisSpec(_Section):
    strain_window: tuple[Number, Number] = (0.0, 0.005)
    sample_counts: Annotated[list[Annotated[StrictInt, Field(ge=1)]], Field(min_length=1)] = [
        5,
        10,
        20,
    ]


class ExecutionSpec(_Section):
    workers: Annotated[StrictInt, Field(ge=1)] = 1
    mpi_ranks: Annotated[StrictInt, Field(ge=1)] = 1
    timeout: Annotated[Time, Field(gt=0)] = 3600.0


class CampaignSpec(_Section):
    campaign: Annotated[str, Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=100)]
    template: str
    mode: Mode
    rule: Annotated[list[str], BeforeValidator(_as_list), Field(min_length=1)]
    scale_factors: Annotated[
        list[Annotated[float, Field(allow_inf_nan=False)]], Field(min_length=1)
    ]
    seeds: Annotated[
        list[Annotated[StrictInt, Field(ge=0)]], BeforeValidator(_seeds), Field(min_length=1)
    ]
    campaign_seed: Annotated[StrictInt, Field(ge=0)] = 0
    """Root of every derived random seed (packings and LIGGGHTS)."""
    sample: SampleSpec
    material: MaterialSpec
    loading: LoadingSpec
    numerics: NumericsSpec = NumericsSpec()
    consolidation: ConsolidationSpec = ConsolidationSpec()
    output: OutputSpec = OutputSpec()
    analysis: AnalysisSpec = AnalysisSpec()
    execution: ExecutionSpec = ExecutionSpec()
