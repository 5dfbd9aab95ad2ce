"""(a) Thermo, step by step: every column of the twin over its factor against h = 1."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from cgscale.deck.expressions import ExpressionError, evaluate
from cgscale.deck.templates import Template
from cgscale.parse import BOUNDARY_COLUMN, RUN_COLUMN
from cgscale.scaling.rules import get_rule
from cgscale.verify.errors import GROWTH_PHASE, RELATIVE_FLOOR, VerifyError


@dataclass(frozen=True)
class Column:
    """What a thermo column is: a named quantity (None: a pure number) and its floor."""

    quantity: str | None
    plane: bool = False
    floor: float = 0.0
    """Absolute floor of the denominator, in the column's h = 1 SI unit."""


def thermo_columns(
    template: Template, parameters: dict[str, float] | None = None
) -> dict[str, Column]:
    """The template's thermo columns (``thermo:`` of template.yaml) as :class:`Column`.

    A ``floor`` may be an expression over the h = 1 run's ``parameters``
    (``1e-3 * some_stress``); without them such a floor counts as 0.
    """
    out: dict[str, Column] = {}
    for name, decl in template.thermo.items():
        floor = decl.get("floor", 0.0)
        if isinstance(floor, str):
            try:
                floor = evaluate(floor, parameters) if parameters is not None else 0.0
            except ExpressionError as exc:
                raise VerifyError(
                    str(template.path / "template.yaml"), f"thermo.{name}.floor: {exc}"
                ) from None
        out[name] = Column(
            quantity=decl.get("quantity"),
            plane=bool(decl.get("plane", False)),
            floor=float(floor),
        )
    return out


@dataclass(frozen=True)
class ThermoComparison:
    deviations: dict[str, float]
    rows: int
    match: str
    """``step`` (equal Step) or ``time`` (equal scaled time, h = 1 interpolated)."""

    @property
    def worst(self) -> tuple[str | None, float]:
        if not self.deviations:
            return None, math.nan
        column = max(self.deviations, key=lambda c: self.deviations[c])
        return column, self.deviations[column]


def growth_rows(
    log: pd.DataFrame, phase: float = GROWTH_PHASE, phase_column: str = "phase"
) -> pd.DataFrame:
    """Thermo rows of the horizon phase, boundary rows dropped, one per step."""
    rows = log[(log[phase_column] == phase) & ~log[BOUNDARY_COLUMN].astype(bool)]
    return rows.drop_duplicates("Step", keep="last").sort_values("Step").reset_index(drop=True)


def _deviation(x1: np.ndarray, xh: np.ndarray, floor: float) -> float:
    both_nan = np.isnan(x1) & np.isnan(xh)
    scale = np.nanmax(np.abs(x1)) if np.isfinite(x1).any() else 0.0
    denominator = np.maximum(np.abs(x1), max(floor, RELATIVE_FLOOR * scale, 1e-300))
    with np.errstate(invalid="ignore"):
        d = np.abs(xh - x1) / denominator
    d = np.where(both_nan, 0.0, np.where(np.isnan(d), np.inf, d))
    return float(d.max()) if d.size else math.nan


def compare_thermo(
    reference: pd.DataFrame,
    twin: pd.DataFrame,
    factors: dict[str, float],
    columns: dict[str, Column],
    time_factor: float,
    horizon: int | None = None,
) -> ThermoComparison:
    """Max relative deviation per column of ``twin / factor`` from ``reference``.

    Both frames hold the rows to compare (the growth phase). Rows are matched at equal
    ``Step`` when both have the same steps, else at equal scaled time ``Time / time_factor``
    (the reference interpolated, only inside its time range). Only reference rows up to
    step ``horizon`` (and twin rows up to the same step, or the same scaled time) count.
    """
    same_steps = set(reference["Step"]) == set(twin["Step"])
    if horizon is not None:
        reference = reference[reference["Step"] <= horizon]
        if same_steps:
            twin = twin[twin["Step"] <= horizon]
    names = [c for c in columns if c in reference.columns and c in twin.columns and c != "Step"]
    if same_steps:
        ref = reference.set_index("Step").sort_index()
        tw = twin.set_index("Step").loc[ref.index]
        data = {c: (ref[c].to_numpy(float), tw[c].to_numpy(float) / factors[c]) for c in names}
        match, rows = "step", len(ref)
    else:
        t1 = reference["Time"].to_numpy(float)
        th = twin["Time"].to_numpy(float) / time_factor
        inside = (th >= t1.min() - 1e-12 * abs(t1.max())) & (th <= t1.max() * (1 + 1e-12))
        th = np.clip(th[inside], t1.min(), t1.max())
        data = {
            c: (
                np.interp(th, t1, reference[c].to_numpy(float)),
                twin[c].to_numpy(float)[inside] / factors[c],
            )
            for c in names
        }
        match, rows = "time", int(inside.sum())
    deviations = {c: _deviation(x1, xh, columns[c].floor) for c, (x1, xh) in data.items()}
    return ThermoComparison(deviations=deviations, rows=rows, match=match)


def column_factors(rule: str, h: float, columns: dict[str, Column]) -> dict[str, float]:
    r = get_rule(rule)
    return {
        name: 1.0 if col.quantity is None else r.factor(col.quantity, h, plane=col.plane)
        for name, col in columns.items()
    }


def check_columns(
    log: pd.DataFrame,
    template: Template,
    path: Path,
    parameters: dict[str, float] | None = None,
) -> dict[str, Column]:
    """The column table of the template; every thermo column of the log must be in it."""
    columns = thermo_columns(template, parameters)
    unknown = [
        c for c in log.columns if c not in columns and c not in (RUN_COLUMN, BOUNDARY_COLUMN)
    ]
    if unknown:
        raise VerifyError(
            path,
            f"thermo column(s) {', '.join(unknown)} have no entry in the thermo: section of "
            f"{template.path / 'template.yaml'}; declare them there",
        )
    phase_column = str(template.curve.get("phase_column", "phase"))
    missing = [c for c in ("Step", phase_column, "Time") if c not in log.columns]
    if missing:
        raise VerifyError(path, f"thermo output lacks {', '.join(missing)}")
    return columns
