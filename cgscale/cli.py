"""The ``cgscale`` command line. It parses arguments and calls the core; nothing more.

This is the one place where the project's errors become a red one-line message
on stderr and an exit code (2 for bad input, 1 for other failures).
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table
from rich.text import Text

from cgscale import __version__
from cgscale.errors import CgscaleError, UnitError

app = typer.Typer(
    name="cgscale",
    help="Coarse-graining studies with the discrete element method (LIGGGHTS).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

stdout = Console(soft_wrap=True, width=None if sys.stdout.isatty() else 200)
stderr = Console(stderr=True, soft_wrap=True, width=None if sys.stderr.isatty() else 200)


class OptionError(CgscaleError, ValueError):
    """A command-line option out of its range: exit 2, the option named."""

    exit_code = 2

    def __init__(self, option: str, problem: str) -> None:
        super().__init__(option, problem)
        self.option = option
        self.problem = problem

    def __str__(self) -> str:
        return f"{self.option}: {self.problem}"


def at_least(option: str, value: int | float | None, low: int | float) -> None:
    """Refuse ``value < low`` (None: not given) with an :class:`OptionError`."""
    if value is not None and not value >= low:
        raise OptionError(option, f"must be at least {low}, got {value}")


#: What the command line adds to a core error that a flag can lift.
CONFIRM_HINT = "pass --yes to go on"


@contextmanager
def reporting() -> Iterator[None]:
    """Turn a :class:`CgscaleError` into one red line on stderr and its exit code."""
    try:
        yield
    except CgscaleError as exc:
        message = " ".join(str(exc).split())
        if getattr(exc, "confirmable", False):
            message += f"; {CONFIRM_HINT}"
        stderr.print(f"[red]error:[/red] {escape(message)}", markup=True, highlight=False)
        raise typer.Exit(exc.exit_code) from None


def load_spec(campaign: Path, yes: bool = False) -> Any:
    """The validated campaign; ``yes`` lifts the limit on the number of runs."""
    from cgscale.spec.load import MAX_RUNS, load_campaign

    return load_campaign(campaign, max_runs=None if yes else MAX_RUNS)


YesOption = Annotated[
    bool,
    typer.Option("--yes", "-y", help="Go on past the run-count limit (and other questions)."),
]


def _print_json(data: Any) -> None:
    sys.stdout.write(json.dumps(data, indent=2, sort_keys=False) + "\n")


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cgscale {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Coarse-graining studies with the discrete element method (LIGGGHTS)."""


@app.command()
def rules(
    as_json: Annotated[bool, typer.Option("--json", help="Machine-readable output.")] = False,
) -> None:
    """List the scaling rules with their base factors, overrides and citations."""
    from cgscale.scaling.rules import all_rules

    with reporting():
        found = all_rules()
    if as_json:
        _print_json(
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


@app.command()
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
    as_json: Annotated[bool, typer.Option("--json", help="Machine-readable output.")] = False,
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
                _print_json(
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
        _print_json({"rule": chosen.name, "factor": factor, "plane": plane, "quantities": factors})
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


@app.command()
def expand(
    campaign: Annotated[Path, typer.Argument(help="Campaign YAML file.")],
    as_json: Annotated[bool, typer.Option("--json", help="Machine-readable output.")] = False,
    yes: YesOption = False,
) -> None:
    """Expand a campaign into its run matrix (one row per rule x scale factor x seed)."""
    from cgscale.expand import expand as expand_runs

    with reporting():
        spec = load_spec(campaign, yes)
        plans = expand_runs(spec)
    _warn_not_quasi_static(plans)
    if as_json:
        _print_json(
            {
                "campaign": spec.campaign,
                "template": spec.template,
                "mode": spec.mode.value,
                "rules": list(spec.rule),
                "runs": [p.to_json() for p in plans],
            }
        )
        return
    _expand_table(spec, plans)


def _warn_not_quasi_static(plans: list[Any]) -> None:
    from cgscale.expand import QUASI_STATIC_LIMIT

    for plan in plans:
        if not plan.quasi_static:
            stderr.print(
                "[yellow]warning:[/yellow] "
                + escape(
                    f"run {plan.run_id} (h = {plan.factor:g}, seed "
                    f"{plan.seed}): inertial number {plan.inertial_number:.2e} > "
                    f"{QUASI_STATIC_LIMIT:g}, the loading is not quasi-static"
                ),
                highlight=False,
            )


def _expand_table(spec: Any, plans: list[Any]) -> None:
    table = Table(title=f"campaign {spec.campaign}: {len(plans)} runs ({spec.mode.value})")
    columns = ["run id", "rule", "h", "seed", "LIGGGHTS seed", "particles", "dt (s)"]
    columns += ["steps (at most)", "inertial no."]
    for column in columns:
        justify = "left" if column in ("run id", "rule") else "right"
        table.add_column(column, justify=justify)
    for p in plans:
        table.add_row(
            p.run_id,
            p.rule,
            f"{p.factor:g}",
            str(p.seed),
            str(p.liggghts_seed),
            str(p.n_particles),
            f"{p.timestep:.4g}",
            str(p.planned_steps),
            "-" if p.inertial_number != p.inertial_number else f"{p.inertial_number:.2e}",
        )
    stdout.print(table)


@app.command()
def render(
    campaign: Annotated[Path, typer.Argument(help="Campaign YAML file.")],
    out: Annotated[Path, typer.Option("--out", help="Output directory.")] = Path("runs"),
    yes: YesOption = False,
) -> None:
    """Render every run's deck, walls and data file into OUT/<campaign>/runs/<run_id>/."""
    from cgscale.deck.render import render_campaign

    with reporting():
        spec = load_spec(campaign, yes)
        rendered = render_campaign(spec, out)
    _warn_not_quasi_static([r.plan for r in rendered])
    fresh = sum(r.written for r in rendered)
    kept = len(rendered) - fresh
    typer.echo(
        f"{out / spec.campaign}: {len(rendered)} runs rendered"
        + (f" ({kept} finished runs left untouched)" if kept else "")
    )
    for r in rendered:
        typer.echo(f"  {r.run_dir}  h={r.plan.factor:g} seed={r.plan.seed}")


@app.command("run")
def run_command(
    campaign: Annotated[Path, typer.Argument(help="Campaign YAML file.")],
    out: Annotated[Path, typer.Option("--out", help="Output directory.")] = Path("runs"),
    workers: Annotated[
        int | None, typer.Option(help="Concurrent LIGGGHTS runs; default execution.workers.")
    ] = None,
    retries: Annotated[int, typer.Option(help="Rerun a failed run up to K more times.")] = 0,
    quiet: Annotated[bool, typer.Option("--quiet", help="Plain lines, no progress bar.")] = False,
    yes: YesOption = False,
) -> None:
    """Render and run every run of a campaign that is not done yet, then report."""
    import signal

    from cgscale.cli_progress import CampaignDisplay
    from cgscale.dispatch.local import LocalCampaign
    from cgscale.stats import build_report  # now: a long run must not end on newer code

    received: list[int] = []
    with reporting():
        at_least("--workers", workers, 1)
        at_least("--retries", retries, 0)
        spec = load_spec(campaign, yes)
        display = CampaignDisplay(stdout, quiet=quiet or not sys.stdout.isatty())
        runner = LocalCampaign(spec, out, workers=workers, retries=retries, on_event=display.handle)

        def stop(signum: int, _frame: object) -> None:
            received.append(signum)
            runner.stop()

        previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            with display:
                result = runner.run()
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
    display.summary(result)
    if received:
        raise typer.Exit(128 + received[0])
    if any(r.status == "done" for r in result.results):
        with reporting():
            report = build_report(result.campaign_dir)
        typer.echo(f"report: {report.results_dir} ({len(report.files)} files)")
    if not result.all_done:
        raise typer.Exit(1)


@app.command()
def status(
    directory: Annotated[Path, typer.Argument(help="OUT dir or OUT/<campaign> directory.")],
    as_json: Annotated[bool, typer.Option("--json", help="Machine-readable output.")] = False,
) -> None:
    """Counts and per-run state (pending, running, done, failed, interrupted, stale)."""
    from cgscale.dispatch.state import campaign_status, counts, find_campaign_dir

    with reporting():
        root = find_campaign_dir(directory)
        statuses = campaign_status(root)
        batch = _slurm_states(root)
    if as_json:
        _print_json(
            {
                "campaign_dir": str(root),
                "counts": counts(statuses),
                "runs": [
                    {**s.to_json(), **({"slurm": _state_value(batch, s.run_id)} if batch else {})}
                    for s in statuses
                ],
            }
        )
        return
    table = Table(title=f"{root}: {len(statuses)} runs")
    columns = ["run id", "state", "rule", "h", "seed", "attempt", "wall (s)", "reason"]
    if batch:
        columns.insert(2, "slurm")
    for column in columns:
        table.add_column(column, overflow="fold")
    for s in statuses:
        slurm_cell = [_state_value(batch, s.run_id) or ""] if batch else []
        table.add_row(
            s.run_id,
            s.state.value,
            *slurm_cell,
            s.rule or "",
            "" if s.factor is None else f"{s.factor:g}",
            "" if s.seed is None else str(s.seed),
            "" if s.attempt is None else str(s.attempt),
            "" if s.wall_s is None else f"{s.wall_s:.1f}",
            Text(s.reason or ""),
        )
    stdout.print(table)
    summary = ", ".join(f"{n} {k}" for k, n in counts(statuses).items() if n)
    typer.echo(summary or "no runs")


def _slurm_states(root: Path) -> dict[str, Any] | None:
    """Slurm's state of each submitted run, or None if nothing was submitted."""
    if not (root / "slurm" / "jobs.json").is_file():
        return None
    from cgscale.dispatch.errors import ExecutableError, SlurmError
    from cgscale.dispatch.slurm import slurm_states

    try:
        return slurm_states(root)
    except (SlurmError, ExecutableError) as exc:
        stderr.print(
            f"[yellow]warning:[/yellow] {escape(str(exc))}; showing the records only",
            highlight=False,
        )
        return {}


def _state_value(states: dict[str, Any] | None, run_id: str) -> str | None:
    state = (states or {}).get(run_id)
    return None if state is None else str(state.value)


@app.command("run-one")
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
    from cgscale.units import parse_quantity

    with reporting():
        settings: dict[str, Any] = {}
        statepoint = run_dir / "statepoint.json"
        if statepoint.is_file():
            try:
                settings = json.loads(statepoint.read_text()).get("execution") or {}
            except (json.JSONDecodeError, AttributeError):
                settings = {}
        limit = settings.get("timeout_s")
        if timeout is not None:
            try:
                limit = parse_quantity(_number_or_text(timeout), "s")
            except UnitError as exc:
                raise OptionError("--timeout", str(exc)) from None
            if not limit > 0:
                raise OptionError("--timeout", f"must be a positive duration, got {timeout!r}")
        at_least("--mpi-ranks", mpi_ranks, 1)
        ranks = mpi_ranks if mpi_ranks is not None else int(settings.get("mpi_ranks") or 1)
        outcome = run_one(run_dir, liggghts=liggghts, mpi_ranks=ranks, timeout=limit)
    if as_json:
        _print_json(outcome.record)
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


@app.command()
def pack(
    width: Annotated[str, typer.Option(help="Sample width (a bare number is metres).")],
    height: Annotated[str, typer.Option(help="Sample height.")],
    porosity: Annotated[float, typer.Option(help="Target 2D porosity, in (0, 1).")],
    rmin: Annotated[str, typer.Option(help="Smallest radius at h = 1.")],
    rmax: Annotated[str, typer.Option(help="Largest radius at h = 1.")],
    out: Annotated[Path, typer.Option(help="Packing file to write (refused if it exists).")],
    factor: Annotated[float, typer.Option(help="Scale factor h.")] = 1.0,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    mode: Annotated[
        str, typer.Option(help="coarse_grain: radii x h, domain kept; exact: every length x h.")
    ] = "coarse_grain",
    distribution: Annotated[str, typer.Option(help="gaussian or uniform.")] = "gaussian",
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing file.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Machine-readable output.")] = False,
) -> None:
    """Generate a loose, non-overlapping disk packing (radii grown to target in LIGGGHTS)."""
    import math

    from cgscale.errors import SpecError, UnknownNameError
    from cgscale.packing import (
        RadiusDistribution,
        generate_packing,
        packing_summary,
        write_packing,
    )
    from cgscale.scaling.engine import Mode
    from cgscale.units import parse_quantity

    def length(text: str, key: str) -> float:
        try:
            value = parse_quantity(_number_or_text(text), "m")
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
        start = time.perf_counter()
        try:
            if mode == Mode.EXACT.value:
                packing = generate_packing(w, ht, porosity, dist, seed).scaled(factor)
            else:
                packing = generate_packing(w, ht, porosity, dist.scaled(factor), seed)
        except ValueError as exc:
            raise SpecError("command line", "--porosity", str(exc)) from None
        seconds = time.perf_counter() - start
        out.parent.mkdir(parents=True, exist_ok=True)
        write_packing(packing, out)
    summary = packing_summary(packing, seconds)
    if as_json:
        _print_json(summary)
        return
    typer.echo(
        f"{out}: {summary['n_particles']} particles, porosity {summary['porosity']:.4f}, "
        f"radii {summary['rmin']:.4g}-{summary['rmax']:.4g} m (mean {summary['mean_radius']:.4g}),"
        f" {seconds:.2f} s"
    )


def _number_or_text(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


from cgscale import (  # noqa: E402, F401  (register their commands)
    cli_batch,
    cli_report,
    cli_templates,
    cli_verify,
)


def main() -> None:
    app()


if __name__ == "__main__":
    main()
