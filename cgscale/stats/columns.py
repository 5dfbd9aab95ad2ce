"""Units in the column names of the CSV files the statistics stage writes.

A column that holds a dimensional number carries its SI unit at the end of its name, as
``wall_s`` always has: ``gradient_N``, ``theory_N`` (a gradient of a force against the
dimensionless axial strain), a curve's ``force_2d_N_per_m`` or ``stress_Pa``. ``/`` is
spelt ``_per_``, ``*`` ``_`` and powers lose their ``^`` (``kg/m^3`` -> ``kg_per_m3``). A
column without a unit is dimensionless (strains, errors, ratios, porosities) or a count. A
table whose rows hold different units (``measures.csv``) has a ``unit`` column instead.

The tables are built with the bare names (``gradient``, ``theory``) and renamed only when
written: the names inside cgscale and in ``summary.json`` do not carry units (there each
measure's record has its ``unit``).
"""

from __future__ import annotations

import re
from typing import Any

import pandas as pd

GRADIENT_COLUMNS = ("reference_mean", "theory", "mean_gradient")
"""Columns of the per-measure tables that hold a gradient of the measure (its unit), beside
``gradient`` and every ``gradient_<x>`` (its standard error, each series' cross-check)."""

_SAMPLE_MEAN = re.compile(r"^mean_n\d+$")  # table3.csv: the mean of the first n samples


def unit_suffix(unit: str | None) -> str:
    """``_N``, ``_N_per_m``, ``_kg_per_m3``; ``""`` for a dimensionless or unknown unit."""
    text = (unit or "").strip().replace(" ", "")
    if text in ("", "1", "-", "dimensionless"):
        return ""
    text = text.replace("**", "").replace("^", "").replace("/", "_per_").replace("*", "_")
    return "_" + re.sub(r"[^0-9A-Za-z_]", "", text)


def gradient_unit(measure_unit: str, x_unit: str = "1") -> str:
    """The unit of d(measure) / d(x): the measure's own against a dimensionless x (strain)."""
    if unit_suffix(x_unit) == "":
        return measure_unit
    return f"{measure_unit}/{x_unit}" if unit_suffix(measure_unit) else f"1/{x_unit}"


def value_unit(measure_unit: str, method: str, x: str, units: dict[str, str]) -> str:
    """The unit of a measure's per-run value (the ``gradient`` column and what is built on
    it): for ``method: gradient`` the measure's unit over that of its x column (``units``:
    :func:`curve_units`; a strain has none), else the measure's own."""
    return gradient_unit(measure_unit, units.get(x, "1")) if method == "gradient" else measure_unit


def is_gradient_column(name: str) -> bool:
    return (
        name in GRADIENT_COLUMNS
        or name == "gradient"
        or name.startswith("gradient_")
        or bool(_SAMPLE_MEAN.match(name))
    )


def value_column(frame: pd.DataFrame) -> str:
    """The column of a measure's per-run value in a ``samples.csv``: ``gradient`` or
    ``gradient_<unit>`` (not its standard error nor its cross-check series)."""
    names = [
        c
        for c in frame.columns
        if c == "gradient"
        or (c.startswith("gradient_") and not c.startswith(("gradient_se", "gradient_thermo")))
    ]
    if len(names) != 1:
        raise ValueError(f"no single value column among {list(frame.columns)}")
    return names[0]


def with_gradient_units(frame: pd.DataFrame, unit: str) -> pd.DataFrame:
    """``frame`` with every gradient column named with ``unit`` (a copy; bare names kept
    where the unit is dimensionless)."""
    suffix = unit_suffix(unit)
    if not suffix:
        return frame
    return frame.rename(columns={c: c + suffix for c in frame.columns if is_gradient_column(c)})


def without_gradient_units(frame: pd.DataFrame, unit: str) -> pd.DataFrame:
    """The inverse of :func:`with_gradient_units`: a table as written back to the bare
    names the statistics functions take (bare columns are kept)."""
    suffix = unit_suffix(unit)
    if not suffix:
        return frame
    renames = {
        c: c[: -len(suffix)]
        for c in frame.columns
        if c.endswith(suffix) and is_gradient_column(c[: -len(suffix)])
    }
    return frame.rename(columns=renames)


def with_units(frame: pd.DataFrame, units: dict[str, str]) -> pd.DataFrame:
    """``frame`` with each column of ``units`` named with its unit (a copy)."""
    renames = {c: c + unit_suffix(units[c]) for c in frame.columns if c in units}
    return frame.rename(columns={k: v for k, v in renames.items() if k != v})


def without_units(frame: pd.DataFrame, units: dict[str, str]) -> pd.DataFrame:
    """The inverse of :func:`with_units`: columns named with their unit back to the bare
    name (columns already bare are kept, so files of either spelling read the same)."""
    renames = {c + unit_suffix(u): c for c, u in units.items() if unit_suffix(u)}
    return frame.rename(columns={k: v for k, v in renames.items() if k in frame.columns})


def curve_units(declarations: dict[str, Any]) -> dict[str, str]:
    """The unit of each loading-curve column, from a run's ``curve``, ``measures`` and
    ``thermo`` declarations: a measure's series columns have the measure's unit; a column
    taken from the thermo output has the unit of the thermo column's quantity (per unit
    thickness where it is declared ``plane``); other columns (counts, undeclared derived
    columns) have none."""
    from cgscale.errors import CgscaleError
    from cgscale.scaling.quantities import quantity

    units: dict[str, str] = {}
    for measure in (declarations.get("measures") or {}).values():
        unit = str((measure or {}).get("unit") or "")
        series = (measure or {}).get("series") or {}  # as normalised in statepoint.json
        for column in series.values():
            if unit:
                units.setdefault(str(column), unit)
    thermo = declarations.get("thermo") or {}
    curve = declarations.get("curve") or {}
    for name, source in (curve.get("columns") or {}).items():
        decl = thermo.get(str(source)) or {}
        if str(name) in units or not decl.get("quantity"):
            continue
        try:
            kind = quantity(str(decl["quantity"]))
        except CgscaleError:
            continue
        plane = bool(decl.get("plane")) and kind.plane
        units[str(name)] = f"{kind.unit}/m" if plane and unit_suffix(kind.unit) else kind.unit
    return {k: v for k, v in units.items() if unit_suffix(v)}
