"""``cgscale report``: rebuild a campaign's results/ from its run directories.

Registered on :data:`cgscale.cli.app` when this module is imported (``cgscale.cli`` imports
it). Only argument parsing and printing live here; the work is
:func:`cgscale.stats.build_report`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from cgscale.cli.base import command, log_campaign, reporting


@command("report", example="cgscale report runs/smoke --measure deviator_stress --no-figures")
def report(
    campaign_dir: Annotated[
        Path, typer.Argument(help="A rendered campaign directory (OUT/<campaign>).")
    ],
    measure: Annotated[
        str | None,
        typer.Option(
            help="Primary measure (of the template's measures: `cgscale templates show NAME`); "
            "default: the template's first."
        ),
    ] = None,
    series: Annotated[
        str | None,
        typer.Option(
            help="Series of the primary measure to use alone (e.g. dump or thermo); "
            "default: its first, with the others as fallbacks."
        ),
    ] = None,
    figures: Annotated[
        bool, typer.Option("--figures/--no-figures", help="Draw Figures 4-6.")
    ] = True,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Rebuild even if results/ was built from the same inputs (results/inputs.json).",
        ),
    ] = False,
) -> None:
    """Rebuild CAMPAIGN_DIR/results/ (Table 3, errors, Figures 4-6) from the runs; idempotent."""
    from cgscale.stats import build_report

    with reporting():
        log_campaign(campaign_dir)
        summary = build_report(
            campaign_dir, measure=measure, series=series, figures=figures, force=force
        )
    typer.echo(
        f"{summary.results_dir}: {summary.n_used} runs used, {len(summary.excluded)} excluded, "
        f"measure {summary.measure}"
        + (" (unchanged inputs: kept as built; --force rebuilds)" if summary.cached else "")
    )
    for entry in summary.excluded:
        typer.echo(
            f"  excluded {entry.run_id} (h={entry.h:g} seed={entry.seed}): "
            f"{entry.status}: {entry.reason}"
        )
    for note in summary.notes:
        typer.echo(f"  note: {note}")
    for path in summary.files:
        typer.echo(f"  {path}")
