"""The ``cgscale`` command line. It parses arguments and calls the core; nothing more.

This is the one place where the project's errors become a red one-line message
on stderr and an exit code (2 for bad input, 1 for other failures).
"""

from __future__ import annotations

import contextvars
import functools
import json
import sys
import time
from collections.abc import Callable, Iterator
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

#: -h beside --help, for every command
CONTEXT = {"help_option_names": ["-h", "--help"]}

app = typer.Typer(
    name="cgscale",
    help="Coarse-graining studies with the discrete element method (LIGGGHTS).",
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    context_settings=CONTEXT,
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
        state = _LOG_STATE.get()
        if state is not None:
            state["error"] = message
        stderr.print(f"[red]error:[/red] {escape(message)}", markup=True, highlight=False)
        raise typer.Exit(exc.exit_code) from None


_LOG_STATE: contextvars.ContextVar[dict[str, Any] | None] = contextvars.ContextVar(
    "cgscale_log", default=None
)


def log_campaign(campaign_dir: Path) -> None:
    """Record this command in ``campaign_dir/cgscale.log`` when it ends (see :func:`command`)."""
    state = _LOG_STATE.get()
    if state is not None:
        state["dir"] = Path(campaign_dir)


def _logged(fn: Callable[..., Any], name: str) -> Callable[..., Any]:
    """Run a command; if it named its campaign (:func:`log_campaign`), log how it ended."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from cgscale.layout import append_log

        state: dict[str, Any] = {"dir": None, "error": None}
        token = _LOG_STATE.set(state)
        t0 = time.monotonic()
        code, why = 0, None
        try:
            return fn(*args, **kwargs)
        except typer.Exit as exc:
            code = exc.exit_code
            raise
        except KeyboardInterrupt:
            code, why = 130, "interrupted"
            raise
        except BaseException as exc:
            code, why = 1, f"{type(exc).__name__}: {exc}"
            raise
        finally:
            _LOG_STATE.reset(token)
            if state["dir"] is not None:
                why = state["error"] or why
                outcome = f"exit {code}" + (f": {why}" if why else "")
                outcome += f" ({time.monotonic() - t0:.1f} s)"
                append_log(state["dir"], name, kwargs, outcome)

    return wrapper


def command(
    name: str | None = None, *, example: str, on: typer.Typer | None = None
) -> Callable[[Callable[..., Any]], Callable[..., Any]]:
    """Register a command on the app, with one example in its help, logged on its campaign."""

    def register(fn: Callable[..., Any]) -> Callable[..., Any]:
        target = app if on is None else on
        words = ["cgscale", *([] if on is None else [str(on.info.name)]), name or fn.__name__]
        target.command(name, epilog=f"Example: {example}")(_logged(fn, " ".join(words)))
        return fn

    return register


def load_spec(campaign: Path, yes: bool = False) -> Any:
    """The validated campaign; ``yes`` lifts the limit on the number of runs."""
    from cgscale.spec.load import MAX_RUNS, load_campaign

    return load_campaign(campaign, max_runs=None if yes else MAX_RUNS)


def executable(option: str, name: str) -> str:
    """The absolute path of the executable ``name`` (on the PATH or a path), or exit 2."""
    import shutil

    found = shutil.which(name)
    if found is None:
        raise OptionError(option, f"{name!r} is not an executable (on the PATH or at that path)")
    return str(Path(found).absolute())


LiggghtsOption = Annotated[
    str,
    typer.Option(
        "--liggghts", help="The LIGGGHTS executable (a name on the PATH or a path).", metavar="PATH"
    ),
]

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


@command("rules", example="cgscale rules --json")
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


@command("expand", example="cgscale expand campaigns/smoke.yaml --json")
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


@command("render", example="cgscale render campaigns/smoke.yaml --out runs")
def render(
    campaign: Annotated[Path, typer.Argument(help="Campaign YAML file.")],
    out: Annotated[Path, typer.Option("--out", help="Output directory.")] = Path("runs"),
    yes: YesOption = False,
) -> None:
    """Render every run's deck, walls and data file into OUT/<campaign>/runs/<run_id>/."""
    from cgscale.deck.render import render_campaign

    with reporting():
        spec = load_spec(campaign, yes)
        log_campaign(out / spec.campaign)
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


@command("run", example="cgscale run campaigns/smoke.yaml --out runs --workers 2")
def run_command(
    campaign: Annotated[Path, typer.Argument(help="Campaign YAML file.")],
    out: Annotated[Path, typer.Option("--out", help="Output directory.")] = Path("runs"),
    workers: Annotated[
        int | None, typer.Option(help="Concurrent LIGGGHTS runs; default execution.workers.")
    ] = None,
    retries: Annotated[int, typer.Option(help="Rerun a failed run up to K more times.")] = 0,
    quiet: Annotated[bool, typer.Option("--quiet", help="Plain lines, no progress bar.")] = False,
    dry_run: Annotated[
        bool,
        typer.Option(
            "--dry-run",
            help="Print the plan (what would run, what is done, what is stale); "
            "render and run nothing.",
        ),
    ] = False,
    as_json: Annotated[
        bool, typer.Option("--json", help="With --dry-run: the plan as JSON.")
    ] = False,
    liggghts: LiggghtsOption = "liggghts",
    yes: YesOption = False,
) -> None:
    """Render and run every run of a campaign that is not done yet, then report."""
    from cgscale.cli_progress import CampaignDisplay
    from cgscale.dispatch.local import LocalCampaign
    from cgscale.stats import build_report  # now: a long run must not end on newer code

    with reporting():
        at_least("--workers", workers, 1)
        at_least("--retries", retries, 0)
        if as_json and not dry_run:
            raise OptionError("--json", "goes with --dry-run (a run prints its progress)")
        spec = load_spec(campaign, yes)
        if dry_run:
            _print_plan(spec, out, as_json)
            return
        log_campaign(out / spec.campaign)
        display = CampaignDisplay(stdout, quiet=quiet or not sys.stdout.isatty())
        runner = LocalCampaign(
            spec,
            out,
            workers=workers,
            retries=retries,
            liggghts=executable("--liggghts", liggghts),
            on_event=display.handle,
        )
        with stop_on_signals(runner.stop) as received, display:
            result = runner.run()
    display.summary(result)
    if received:
        raise typer.Exit(128 + received[0])
    if any(r.status == "done" for r in result.results):
        with reporting():
            report = build_report(result.campaign_dir)
        typer.echo(f"report: {report.results_dir} ({len(report.files)} files)")
    if not result.all_done:
        raise typer.Exit(1)


def _print_plan(spec: Any, out: Path, as_json: bool) -> None:
    from cgscale.dispatch.plan import plan_campaign, plan_counts

    planned = plan_campaign(spec, out)
    if as_json:
        _print_json(
            {
                "campaign_dir": str(out / spec.campaign),
                "counts": plan_counts(planned),
                "runs": [p.to_json() for p in planned],
            }
        )
        return
    table = Table(title=f"{out / spec.campaign}: the plan of `cgscale run` (dry run)")
    for column in ("run id", "action", "state", "rule", "h", "seed", "reason"):
        table.add_column(column, overflow="fold")
    for p in planned:
        table.add_row(
            p.run_id,
            p.action,
            p.state,
            p.rule or "",
            "" if p.factor is None else f"{p.factor:g}",
            "" if p.seed is None else str(p.seed),
            Text(p.reason or ""),
        )
    stdout.print(table)
    n = plan_counts(planned)
    states = {p.state for p in planned if p.action == "run"}
    why = ", ".join(
        f"{sum(p.state == s and p.action == 'run' for p in planned)} {s}" for s in sorted(states)
    )
    typer.echo(
        f"dry run: {n['run']} would run" + (f" ({why})" if why else "") + f", {n['done']} done, "
        f"{n['stale']} stale, {n['running']} running, {n['error']} with an invalid record; "
        "nothing rendered or run"
    )


@contextmanager
def stop_on_signals(
    stop: Callable[[], None], signals: tuple[int, ...] | None = None
) -> Iterator[list[int]]:
    """Call ``stop`` on SIGINT/SIGTERM (or ``signals``) while inside; yields the signals got.

    The one place where commands handle signals: the handlers are restored on the way out.
    """
    import signal

    received: list[int] = []

    def handler(signum: int, _frame: object) -> None:
        received.append(signum)
        stop()

    chosen = signals if signals is not None else (signal.SIGINT, signal.SIGTERM)
    previous = {sig: signal.signal(sig, handler) for sig in chosen}
    try:
        yield received
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


@command("clean", example="cgscale clean runs/smoke --stale --yes")
def clean(
    directory: Annotated[Path, typer.Argument(help="OUT dir or OUT/<campaign> directory.")],
    stale: Annotated[
        bool, typer.Option("--stale", help="Remove the run directories of stale runs.")
    ] = False,
    yes: Annotated[bool, typer.Option("--yes", "-y", help="Do not ask before removing.")] = False,
) -> None:
    """Remove the run directories of stale runs (listed first; asks unless --yes)."""
    from cgscale.dispatch.state import clean_stale, find_campaign_dir

    def confirm(paths: list[Path]) -> bool:
        for path in paths:
            typer.echo(f"  {path}")
        if yes:
            return True
        return typer.confirm(f"remove these {len(paths)} stale run directories?", default=False)

    with reporting():
        if not stale:
            raise OptionError("clean", "say what to remove: --stale (the stale runs' directories)")
        root = find_campaign_dir(directory)
        log_campaign(root)
        removed = clean_stale(root, confirm)
    if removed is None:
        typer.echo("nothing removed")
        raise typer.Exit(1)
    typer.echo(
        f"{root}: removed {len(removed)} stale run directories"
        if removed
        else f"{root}: no stale runs"
    )


@command("init", example="cgscale init mystudy")
def init(
    directory: Annotated[Path, typer.Argument(help="Folder to write the campaign into.")],
    from_: Annotated[
        str, typer.Option("--from", help="The shipped campaign to start from (smoke, paper ...).")
    ] = "smoke",
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing file.")] = False,
) -> None:
    """Write a commented starter campaign DIRECTORY/<name>.yaml to edit and run."""
    from cgscale.starter import write_starter

    with reporting():
        path = write_starter(directory, from_, force=force)
    typer.echo(f"{path}: written; next: cgscale run {path} --out {directory / 'runs'} --dry-run")


@command("status", example="cgscale status runs/smoke --json")
def status(
    directory: Annotated[Path, typer.Argument(help="OUT dir or OUT/<campaign> directory.")],
    as_json: Annotated[bool, typer.Option("--json", help="Machine-readable output.")] = False,
) -> None:
    """Counts and per-run state (pending, running, done, failed, interrupted, stale)."""
    from cgscale.dispatch.state import campaign_status, counts, find_campaign_dir

    with reporting():
        root = find_campaign_dir(directory)
        log_campaign(root)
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
        outcome = run_one(
            run_dir,
            liggghts=liggghts,
            mpi_ranks=ranks,
            timeout=limit,
            launcher=campaign_launcher(run_dir.parent.parent),
        )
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


@command(
    "pack",
    example="cgscale pack --width 6 --height 12 --porosity 0.2 --rmin 0.02 --rmax 0.04 "
    "--out pack.txt",
)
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
    app(prog_name="cgscale")  # also under `python -m cgscale`: its help and completion


if __name__ == "__main__":
    main()
