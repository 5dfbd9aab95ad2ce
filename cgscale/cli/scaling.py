"""``cgscale rules`` and ``cgscale scale``: the scaling engine on the command line."""

from __future__ import annotations

from typing import Annotated

import typer
from rich.table import Table
from rich.text import Text

from cgscale.cli.base import (
    JsonOption,
    command,
    print_json,
    reporting,
    stdout,
)
from cgscale.errors import UnitError


@command("rules", example="cgscale rules --json")
def rules(
    as_json: JsonOption = False,
) -> None:
    """List the scaling rules with their base factors, overrides and citations."""
    from cgscale.scaling.rules import all_rules

    with reporting():
        found = all_rules()
    if as_json:
        print_json(
            {
                "rules": [
                    {
                        "name": r.name,
                        "title": r.title,
                        "citation": r.citation,
                        "reading": r.reading,
                        "base": {k: str(v) for k, v in r.base_declared.items()},
                        "exponents": {
                            "L": str(r.base.L),
                            "rho": str(r.base.rho),
                            "T": str(r.base.T),
                        },
                        "overrides": {k: str(v) for k, v in r.overrides.items()},
                    }
                    for r in found.values()
                ]
            }
        )
        return
    table = Table(title="Scaling rules (factor = h^exponent)", show_lines=True)
    for column in ("rule", "L, rho, T", "overrides", "citation"):
        table.add_column(column, overflow="fold")
    for r in found.values():
        overrides = ", ".join(f"{k} {v}" for k, v in r.overrides.items()) or "-"
        table.add_row(
            Text(f"{r.name}\n{r.title}"),
            Text(f"{r.base.L}, {r.base.rho}, {r.base.T}"),
            Text(overrides),
            Text(r.citation),
        )
    stdout.print(table)


@command("scale", example='cgscale scale --rule exact --factor 2 --unit "N/m"')
def scale(
    rule: Annotated[str, typer.Option("--rule", help="Rule name (see `cgscale rules`).")],
    factor: Annotated[float, typer.Option("--factor", help="Scale factor h > 0.")],
    plane: Annotated[
        bool,
        typer.Option("--plane", help="2D convention: extensive quantities per unit thickness."),
    ] = False,
    unit: Annotated[
        str | None, typer.Option("--unit", help="Print only the factor of this unit's dimension.")
    ] = None,
    as_json: JsonOption = False,
) -> None:
    """Print the scale factor of every named quantity (or of one unit) under a rule."""
    import math

    from cgscale.scaling.engine import scale_table
    from cgscale.scaling.quantities import catalogue
    from cgscale.scaling.rules import get_rule
    from cgscale.units import Dimension

    with reporting():
        if not math.isfinite(factor) or factor <= 0:
            raise UnitError(str(factor), "--factor must be a finite number > 0")
        chosen = get_rule(rule)
        if unit is not None:
            dimension = Dimension.of_unit(unit)
            exponent = chosen.exponent_of_dimension(dimension)
            value = chosen.factor_of_dimension(dimension, factor)
            if as_json:
                print_json(
                    {
                        "rule": chosen.name,
                        "factor": factor,
                        "unit": unit,
                        "dimension": str(dimension),
                        "exponent": str(exponent),
                        "value": value,
                    }
                )
            else:
                typer.echo(f"{unit} {dimension}: h^{exponent} = {value:.10g}")
            return
        factors = scale_table(chosen, factor, plane=plane)
    if as_json:
        print_json({"rule": chosen.name, "factor": factor, "plane": plane, "quantities": factors})
        return
    kinds = catalogue()
    convention = "plane (per unit thickness)" if plane else "3D"
    table = Table(title=f"rule {chosen.name}, h = {factor:g}, {convention}")
    for column in ("quantity", "dimension", "exponent", "factor", ""):
        table.add_column(column)
    for name, value in factors.items():
        kind = kinds[name]
        mark = "override" if chosen.is_overridden(name) else ""
        table.add_row(
            name,
            Text(str(kind.dimension_in(plane))),
            str(chosen.exponent(name, plane=plane)),
            f"{value:.6g}",
            mark,
        )
    stdout.print(table)
