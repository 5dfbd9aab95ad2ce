"""One run or one packing: ``cgscale run-one`` and ``cgscale pack``."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape

from cgscale.cli.base import (
    JsonOption,
    OptionError,
    at_least,
    command,
    log_campaign,
    number_or_text,
    print_json,
    reporting,
    stderr,
)
from cgscale.errors import UnitError
from cgscale.layout import RunDir


@command("run-one", example='cgscale run-one runs/smoke/runs/<run_id> --timeout "10 min"')
def run_one_command(
    run_dir: Annotated[Path, typer.Argument(help="A rendered run directory.")],
    timeout: Annotated[
        str | None,
        typer.Option(help="Wall-time limit (e.g. '30 min'); default: the campaign's."),
    ] = None,
    mpi_ranks: Annotated[
        int | None, typer.Option(help="MPI ranks; default: the campaign's execution.mpi_ranks.")
    ] = None,
    liggghts: Annotated[str, typer.Option(help="The LIGGGHTS executable.")] = "liggghts",
    as_json: Annotated[bool, typer.Option("--json", help="Print the record as JSON.")] = False,
) -> None:
    """Run LIGGGHTS for one run; write DONE.json or FAILED.json. Exit 0 only if done."""
    from cgscale.dispatch.run_one import run_one
    from cgscale.layout import campaign_launcher
    from cgscale.units import parse_quantity

    with reporting():
        if (run_dir.parent.parent / "campaign.json").is_file():
            log_campaign(run_dir.parent.parent)
        settings: dict[str, Any] = {}
        statepoint = run_dir / RunDir.STATEPOINT
        if statepoint.is_file():
            try:
                settings = json.loads(statepoint.read_text()).get("execution") or {}
            except (json.JSONDecodeError, AttributeError):
                settings = {}
        limit = settings.get("timeout_s")
        if timeout is not None:
            try:
                limit = parse_quantity(number_or_text(timeout), "s")
            except UnitError as exc:
                raise OptionError("--timeout", str(exc)) from None
            if not limit > 0:
                raise OptionError("--timeout", f"must be a positive duration, got {timeout!r}")
        at_least("--mpi-ranks", mpi_ranks, 1)
        ranks = mpi_ranks if mpi_ranks is not None else int(settings.get("mpi_ranks") or 1)
        outcome = run_one(
            run_dir,
            liggghts=liggghts,
            mpi_ranks=ranks,
            timeout=limit,
            launcher=campaign_launcher(run_dir.parent.parent),
        )
    if as_json:
        print_json(outcome.record)
    elif outcome.ok:
        reused = " (already done)" if outcome.reused else ""
        rec = outcome.record
        typer.echo(
            f"{run_dir}: done{reused}, {rec.get('steps')} steps in {rec.get('wall_s', 0):.1f} s"
        )
    else:
        stderr.print(
            f"[red]failed:[/red] {escape(str(run_dir))}: {escape(str(outcome.reason))}",
            highlight=False,
        )
    if not outcome.ok:
        raise typer.Exit(1)


@command(
    "pack",
    example="cgscale pack --width 6 --height 12 --porosity 0.2 --rmin 0.02 --rmax 0.04 "
    "--out pack.txt",
)
def pack(
    width: Annotated[str, typer.Option(help="Sample width (a bare number is metres).")],
    height: Annotated[str, typer.Option(help="Sample height.")],
    porosity: Annotated[float, typer.Option(help="Target porosity, in (0, 1).")],
    rmin: Annotated[str, typer.Option(help="Smallest radius at h = 1.")],
    rmax: Annotated[str, typer.Option(help="Largest radius at h = 1.")],
    out: Annotated[Path, typer.Option(help="Packing file to write (refused if it exists).")],
    factor: Annotated[float, typer.Option(help="Scale factor h.")] = 1.0,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    mode: Annotated[
        str, typer.Option(help="coarse_grain: radii x h, domain kept; exact: every length x h.")
    ] = "coarse_grain",
    distribution: Annotated[str, typer.Option(help="gaussian or uniform.")] = "gaussian",
    template: Annotated[
        str | None,
        typer.Option(
            help="The template whose packing.generate hook makes the packing (a name or a "
            "folder), given the values width, height and porosity; default: the first "
            "built-in template with a packing."
        ),
    ] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing file.")] = False,
    as_json: JsonOption = False,
) -> None:
    """Generate a template's packing (the built-in default's: a loose, non-overlapping packing
    at the target porosity, radii grown to target in LIGGGHTS)."""
    import math

    from cgscale.deck import hooks
    from cgscale.errors import SpecError, UnknownNameError
    from cgscale.packing import RadiusDistribution
    from cgscale.scaling.engine import Mode
    from cgscale.units import parse_quantity

    def length(text: str, key: str) -> float:
        try:
            value = parse_quantity(number_or_text(text), "m")
        except UnitError as exc:
            raise SpecError("command line", f"--{key}", str(exc)) from None
        if value <= 0:
            raise SpecError("command line", f"--{key}", f"must be > 0, got {value:g} m")
        return value

    with reporting():
        w, ht = length(width, "width"), length(height, "height")
        r_lo, r_hi = length(rmin, "rmin"), length(rmax, "rmax")
        if not 0 < porosity < 1:
            raise SpecError("command line", "--porosity", f"must lie in (0, 1), got {porosity}")
        if not math.isfinite(factor) or factor <= 0:
            raise SpecError("command line", "--factor", f"must be finite and > 0, got {factor}")
        if r_lo > r_hi:
            raise SpecError(
                "command line", "--rmin", f"{r_lo:g} m is larger than --rmax {r_hi:g} m"
            )
        if mode not in {m.value for m in Mode}:
            raise UnknownNameError("mode", mode, [m.value for m in Mode])
        if distribution not in ("gaussian", "uniform"):
            raise UnknownNameError("distribution", distribution, ["gaussian", "uniform"])
        if out.exists() and not force:
            raise SpecError("command line", "--out", f"{out} exists; pass --force to overwrite")
        dist = RadiusDistribution(kind=distribution, rmin=r_lo, rmax=r_hi)  # type: ignore[arg-type]
        chosen = _packing_template(template)
        values = {"width": w, "height": ht, "porosity": porosity}
        start = time.perf_counter()
        try:
            if mode == Mode.EXACT.value:
                packing = hooks.generate(chosen, values, dist, seed).scaled(factor)
            else:
                packing = hooks.generate(chosen, values, dist.scaled(factor), seed)
        except hooks.HookFailed as exc:
            raise SpecError("command line", "--porosity", exc.reason) from None
        seconds = time.perf_counter() - start
        out.parent.mkdir(parents=True, exist_ok=True)
        packing.write(out)
    record = hooks.summary_record(packing, seconds)  # the summary, seconds, the extent
    summary = {k: record[k] for k in (*packing.summary(), "seconds")}
    if as_json:
        print_json(summary)
        return
    porous = f"porosity {summary['porosity']:.4f}, " if "porosity" in summary else ""
    typer.echo(
        f"{out}: {summary['n_particles']} particles, {porous}"
        f"radii {summary['rmin']:.4g}-{summary['rmax']:.4g} m (mean {summary['mean_radius']:.4g}),"
        f" {seconds:.2f} s"
    )


def _packing_template(name: str | None) -> Any:
    """The template ``cgscale pack`` asks: the one named (a name or a folder), else the first
    built-in template, by name, that has a ``packing:`` section."""
    from cgscale.deck.templates import available, load_template, load_template_dir
    from cgscale.errors import SpecError

    if name is not None:
        chosen = load_template(name)
        if not chosen.packing:
            raise SpecError("command line", "--template", f"{chosen.name} has no packing")
        return chosen
    for found in available():
        if found.source == "builtin":
            chosen = load_template_dir(found.path, found.source)
            if chosen.packing:
                return chosen
    raise SpecError("command line", "--template", "no built-in template has a packing")
