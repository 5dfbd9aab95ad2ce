"""Typed models of the ``template.yaml`` sections that were read as plain mappings.

``curve``, ``state``, ``verify``, ``thermo``, ``completion``, ``packing``, ``run`` and
``phases`` are checked here when a template loads: an unknown key (``bulk_margn``,
``phase_colum``, ``markr``) or a value of the wrong type is one line naming the file, the
entry and what is valid there, with a "did you mean". The sections keep their mapping form
afterwards (the statepoint records them as written), so validation changes no deck and no
run id.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

from pydantic import BaseModel, ConfigDict, Field, StrictFloat, StrictInt, ValidationError

if TYPE_CHECKING:
    import pandas as pd

    from cgscale.deck.schema import Reader
    from cgscale.packing import Packing, RadiusDistribution

#: an expression over the template's names, or a number
Expr = str | StrictInt | StrictFloat


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# ---------------------------------------------------------------- curve


class CurveStart(_Strict):
    """Where the curve starts: a marker, its step field, and the field of its length."""

    marker: str
    step: str = "step"
    steps: str | None = None


class CurveDump(_Strict):
    """A local dump whose per-contact vectors give the curve's exact mean force."""

    file: str
    vector: list[str] = Field(min_length=1, max_length=3)
    mean_norm: str
    count: str


class CurveSection(_Strict):
    """How a run's ``curve.csv`` is read from its thermo rows (and a dump)."""

    phase_column: str = "phase"
    phase: str | StrictInt | StrictFloat | None = None
    start: CurveStart | None = None
    x: str = "strain"
    columns: dict[str, str] = Field(min_length=1)
    dump: CurveDump | None = None
    derived: dict[str, Expr] = {}
    order: list[str] = []


# ---------------------------------------------------------------- state


class StateContacts(_Strict):
    """The contact dump columns the state's coordination and overlaps come from."""

    file: str
    id1: str
    id2: str
    overlap: str


class StateSection(_Strict):
    """How the tested state of a run is recorded (:mod:`cgscale.stats.state`)."""

    marker: str | None = None
    particles: str | None = None
    cell: dict[str, str] = {}
    walls: list[str] = []
    bulk_margin: StrictInt | StrictFloat = Field(default=2, ge=0)
    contacts: StateContacts | None = None
    stresses: dict[str, str] = {}
    values: dict[str, Expr] = {}
    window_values: dict[str, Expr] = {}
    steps: dict[str, Expr] = {}
    marker_values: dict[str, Expr] = {}
    """Values read from the markers' fields (``discharge_done.clogged``), like ``steps``,
    recorded with the state's ``values`` (``state.csv``: their mean, min and max per h)."""
    basis: str | None = None
    porosity: str | None = None
    """A function of the template's ``derive.py``, ``f(particles, cell, bulk, walls)`` ->
    ``{"porosity_global", "porosity_bulk"}``: how the sample's porosities are computed (the
    core has no default: discs, spheres, a cell or a bed are the template's to say)."""


# ---------------------------------------------------------------- the others


class VerifySection(_Strict):
    """What ``cgscale verify`` compares between an h = 1 run and its twin."""

    phase: str | StrictInt | StrictFloat | None = None
    measure: str | None = None


class ThermoColumn(_Strict):
    """What one thermo column holds: its quantity (scaled back to h = 1 by its factor), and
    the ``floor`` below which ``cgscale verify`` counts two values equal (a number, or an
    expression over the h = 1 run's parameters)."""

    quantity: str | None = None
    plane: bool = False
    floor: Expr | None = None


class CompletionSection(_Strict):
    """When a run counts as complete (:class:`cgscale.dispatch.records.Completion`)."""

    marker: str
    start_marker: str | None = None
    length_key: str | None = None
    failure: str | None = None
    particles_may_leave: bool = False
    """The deck removes particles on purpose (a silo's outflow)."""


class PackingRadius(_Strict):
    min: Expr
    max: Expr
    mean: Expr | None = None
    std: Expr | None = None


class PackingSection(_Strict):
    """The packing of a run, the template's: the ``derive.py`` functions that make it
    (:class:`TemplateHooks`) and what they are given, each value a parameter name or an
    expression over the run's parameters."""

    generate: str
    """``f(values, distribution, seed)`` -> :class:`cgscale.packing.Packing`: a run's particles."""
    count: str
    """``f(values, distribution)`` -> int: how many particles ``generate`` will make, for
    ``expand`` and the cost model (no packing drawn)."""
    values: dict[str, Expr] = {}
    """What the hooks get as ``values``, by name (``width: width``)."""
    distribution: Expr | None = None
    """The radius distribution's kind, ``gaussian`` or ``uniform``."""
    radius: PackingRadius | None = None
    """The radii (min, max; a gaussian's mean and std before truncation): the hooks get
    their :class:`cgscale.packing.RadiusDistribution` (None without ``radius``)."""


class RunSection(_Strict):
    """What cgscale computes of each run (expressions over its parameters and steps)."""

    timestep: Expr
    inertial_number: Expr | None = None
    """Shown by ``cgscale expand`` and checked against the quasi-static limit."""
    planned_steps: Expr | None = None
    """The steps a run is planned to take: the cost model's and the progress estimate's."""
    particles: Expr | None = None
    """The particles a run will have, when LIGGGHTS inserts them (no ``packing``): an
    estimate for ``expand`` and the cost model; the run's record counts them."""
    dimension: Expr | None = None
    """How many dimensions the particles fill, 2 (a monolayer: their count goes as (domain
    / particle size)^2) or 3 (a volume); the cost model's exponent. Default 2."""


MODELS: dict[str, type[BaseModel]] = {
    "run": RunSection,
    "curve": CurveSection,
    "state": StateSection,
    "verify": VerifySection,
    "completion": CompletionSection,
    "packing": PackingSection,
}


def check_section(reader: Reader, name: str, raw: dict[str, Any]) -> None:
    """``raw`` (the section ``name``, as merged along ``extends``) against its model."""
    if not raw:
        return
    _validate(reader, name, MODELS[name], raw)


class TemplateHooks(Protocol):
    """The functions a template's ``derive.py`` may bring for cgscale to call, its hooks.

    Each is named by the ``template.yaml`` entry given with it (``packing.generate:
    disc_packing``) and is optional with its entry. When the template loads, cgscale checks
    that the function exists and takes these parameters (their names are free, their number
    is not); when it calls it, what it returns (:mod:`cgscale.deck.hooks`). A failure of
    either is one line naming the ``template.yaml`` and the entry, exit 2. The core has no
    default: discs, spheres, a cell or a bed are the template's to say.
    """

    def porosity(
        self, particles: pd.DataFrame, cell: Sequence[float], bulk: Sequence[float], walls: Any
    ) -> Mapping[str, float]:
        """``state.porosity``: the sample's porosities from the state dump's particles
        (``x``, ``y``, ``z``, ``radius`` ... columns), the cell (``xlo, xhi, ylo, yhi[, zlo,
        zhi]``), its bulk region (the cell less ``bulk_margin`` largest diameters along each
        of ``walls``) and the walls' names: ``{"porosity_global", "porosity_bulk"}``."""
        ...

    def generate(
        self, values: Mapping[str, Any], distribution: RadiusDistribution | None, seed: int
    ) -> Packing:
        """``packing.generate``: the particles of one run from its ``packing.values`` (the
        run's scaled ones; in mode exact the h = 1 ones, cgscale scales the packing), the
        radius distribution and the packing seed; the same arguments, the same packing. A
        :class:`cgscale.packing.Packing` (or a subclass): ``(n, dim)`` positions, radii, the
        box; its ``records()`` are the deck's ``particles``, its ``summary()`` and
        ``extent()`` ``statepoint.json``'s ``packing``. A ``ValueError`` is a packing that
        cannot be made from these values (one line naming the entry)."""
        ...

    def count(self, values: Mapping[str, Any], distribution: RadiusDistribution | None) -> int:
        """``packing.count``: how many particles ``generate`` makes from these values, or
        its expected number, without making them (``expand`` and the cost model)."""
        ...


def _parameters(method: Any) -> tuple[str, ...]:
    import inspect

    return tuple(inspect.signature(method).parameters)[1:]  # less self


#: the functions a template's ``derive.py`` may bring for cgscale to call, by the entry
#: that names them, and the parameters each takes (:class:`TemplateHooks`)
HOOKS: dict[str, tuple[str, ...]] = {
    "state.porosity": _parameters(TemplateHooks.porosity),
    "packing.generate": _parameters(TemplateHooks.generate),
    "packing.count": _parameters(TemplateHooks.count),
}


def check_hooks(
    reader: Reader, sections: Mapping[str, Mapping[str, Any]], functions: Mapping[str, Any]
) -> None:
    """Every function a section names (``sections``: ``{"state": ..., "packing": ...}``)
    exists in ``derive.py`` and takes what cgscale passes."""
    import inspect

    for entry, params in HOOKS.items():
        section, key = entry.split(".", 1)
        name = (sections.get(section) or {}).get(key)
        if not name:
            continue
        if not isinstance(name, str) or name not in functions:
            known = ", ".join(sorted(functions)) or "none"
            raise reader.fail(entry, f"{name!r} is not a function of derive.py (it has: {known})")
        try:
            inspect.signature(functions[name]).bind(*params)
        except TypeError:
            raise reader.fail(
                entry, f"{name}() must take {len(params)} arguments ({', '.join(params)})"
            ) from None
        except ValueError:  # no signature (a builtin): cgscale cannot check it
            raise reader.fail(entry, f"{name} is not a Python function") from None


def check_thermo(reader: Reader, raw: dict[str, dict[str, Any]]) -> None:
    for column, decl in raw.items():
        _validate(reader, f"thermo.{column}", ThermoColumn, decl)


def check_phases(reader: Reader, raw: dict[str, Any]) -> None:
    for name, value in raw.items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise reader.fail(f"phases.{name}", "the value of the phase column in this phase")


def _validate(reader: Reader, entry: str, model: type[BaseModel], raw: dict[str, Any]) -> None:
    from cgscale.spec.load import _describe

    try:
        model.model_validate(raw)
    except ValidationError as exc:
        errors = sorted(exc.errors(), key=lambda e: e["type"] != "extra_forbidden")
        loc, problem = _describe(dict(errors[0]), model)
        where = ".".join([entry, *(str(p) for p in loc)])
        raise reader.fail(where, problem) from None
