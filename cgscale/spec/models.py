"""The campaign spec as typed, frozen pydantic models.

:class:`CampaignSpec` holds the keys cgscale itself owns (campaign, template, mode, rule,
scale factors, seeds, analysis, execution). The sections a template accepts (``sample``,
``material`` ... for the biaxial test) are declared in its ``template.yaml`` and added
by :func:`spec_model`, which builds the campaign model of that template, so every key is
validated the same way, with the same one-line errors.

Every quantity is a float in SI base units once validated. A quantity is given in
YAML as a string with a unit parsed by pint (``"100 MPa"``) or a bare number
(taken as SI). Defaults are documented on each field and in the README.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    StrictBool,
    StrictInt,
    create_model,
)

from cgscale.scaling.engine import Mode
from cgscale.units import parse_quantity

if TYPE_CHECKING:
    from cgscale.deck.schema import KeyDecl, SectionDecl
    from cgscale.deck.templates import Template


def _quantity_parser(unit: str):
    def parse(value: object) -> float:
        return parse_quantity(value, unit)

    return BeforeValidator(parse)


def _as_list(value: object) -> object:
    return [value] if isinstance(value, str) else value


#: The most seeds a campaign may have: a count above it is refused before any list is made.
MAX_SEEDS = 100_000


def _seeds(value: object) -> object:
    """A count n means seeds 0 .. n-1; a list is taken as given."""
    if isinstance(value, bool):
        raise ValueError("expected a count (integer >= 1) or a list of integers, got a boolean")
    if isinstance(value, int):
        if value < 1:
            raise ValueError(f"a seed count must be >= 1, got {value}")
        if value > MAX_SEEDS:
            raise ValueError(f"a seed count must be at most {MAX_SEEDS:,}, got {value:,}")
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


class AnalysisSpec(_Section):
    strain_window: tuple[Number, Number] = (0.0, 0.005)
    sample_counts: Annotated[list[Annotated[StrictInt, Field(ge=1)]], Field(min_length=1)] = [
        5,
        10,
        20,
    ]
    series: str | None = None
    """The series of the primary measure its gradients are taken from, alone (e.g.
    ``thermo``); default: its first series, the next ones where the first has too few points."""
    tolerance: Annotated[Number, Field(gt=0, lt=1)] = 0.05
    """eps of h_max(eps): the largest |signed bias| of a measure still accepted."""
    target_halfwidth: Annotated[Number | None, Field(gt=0, lt=1)] = None
    """Seeds where they are needed: add seeds at each h until the 95 % half-width of the
    primary measure's mean signed error is at most this (or ``max_seeds`` is reached)."""
    max_seeds: Annotated[StrictInt | None, Field(ge=1, le=MAX_SEEDS)] = None
    """The most seeds adaptive seeding gives one h (default 4 x the campaign's seeds)."""


def _launcher(value: str) -> str:
    from cgscale.dispatch.launch import check_launcher

    return check_launcher(value)


class ExecutionSpec(_Section):
    workers: Annotated[StrictInt, Field(ge=1)] = 1
    mpi_ranks: Annotated[StrictInt, Field(ge=1)] = 1
    timeout: Annotated[Time, Field(gt=0)] = 3600.0
    launcher: Annotated[str, AfterValidator(_launcher)] = "mpirun"
    """How more than one MPI rank is started: mpirun, mpiexec, srun, or a template string
    with ``{command}`` and ``{ranks}`` (:mod:`cgscale.dispatch.launch`)."""
    prepared_cache: str | None = None
    """A directory of prepared states shared by campaigns (relative to the campaign file);
    default ``OUT/<campaign>/prepared`` (:mod:`cgscale.dispatch.prepared`)."""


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
    analysis: AnalysisSpec = AnalysisSpec()
    execution: ExecutionSpec = ExecutionSpec()
    sweep: Any = None
    """Points of a sweep over campaign keys (:mod:`cgscale.spec.sweep`), as written."""
    _template: Any = PrivateAttr(default=None)
    _base_dir: Any = PrivateAttr(default=None)
    _points: Any = PrivateAttr(default=None)
    _seed_counts: Any = PrivateAttr(default=None)
    """Adaptive seeding's plan: seeds per (rule, point, h) (:mod:`cgscale.dispatch.adaptive`)."""

    def points(self) -> list[tuple[dict[str, Any], CampaignSpec]]:
        """``(point, campaign of that point)`` for every sweep point; one ``({}, self)``
        without a sweep."""
        return list(self._points) if self._points else [({}, self)]

    def template_sections(self) -> dict[str, Any]:
        """The template's sections of this campaign (everything not owned by cgscale)."""
        return {
            name: getattr(self, name)
            for name in type(self).model_fields
            if name not in CampaignSpec.model_fields
        }


def _leaf_annotation(key: KeyDecl) -> tuple[Any, Any]:
    """(annotation, default) of one template key."""
    bounds = {op: value for op, value in key.bounds.items()}
    if key.choices:
        annotation: Any = Literal[tuple(key.choices)]  # type: ignore[valid-type]
    elif key.unit is not None:
        annotation = Annotated[float, _quantity_parser(key.unit), Field(**bounds)]
    elif key.type == "integer":
        annotation = Annotated[StrictInt, Field(**bounds)]
    elif key.type == "bool":
        annotation = StrictBool
    elif key.type == "string":
        annotation = str
    else:  # a pure number without a unit is declared with unit "1"
        annotation = Annotated[float, _quantity_parser("1"), Field(**bounds)]
    if key.required:
        return annotation, ...
    if key.default is None:
        return annotation | None, None
    return annotation, key.default


def _section_model(section: SectionDecl, prefix: str) -> type[BaseModel]:
    from cgscale.deck.schema import SectionDecl as Section

    fields: dict[str, Any] = {}
    for name, entry in section.keys.items():
        if isinstance(entry, Section):
            model = _section_model(entry, f"{prefix}_{name}")
            fields[name] = (model, ...) if entry.required else (model, model())
        else:
            fields[name] = _leaf_annotation(entry)
    return create_model(prefix, __base__=_Section, __doc__=section.help or None, **fields)


_MODELS: dict[tuple[str, str], type[CampaignSpec]] = {}


def _spec_model(template: Template) -> type[CampaignSpec]:
    key = (str(template.path), template.content_hash)
    if key in _MODELS:
        return _MODELS[key]
    fields: dict[str, Any] = {}
    for name, section in template.keys.items():
        model = _section_model(section, f"{template.name}_{name}")
        fields[name] = (model, ...) if section.required else (model, model())
    model = create_model(f"CampaignSpec_{template.name}", __base__=CampaignSpec, **fields)
    _MODELS[key] = model
    return model


def spec_model(template: Template | None) -> type[CampaignSpec]:
    """The campaign model of ``template``: the core keys plus the template's sections."""
    return CampaignSpec if template is None else _spec_model(template)
