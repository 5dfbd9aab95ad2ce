"""The campaign commands: ``expand``, ``render``, ``run``, ``status``, ``clean``, ``init``."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table
from rich.text import Text

from cgscale.cli.base import (
    CampaignArgument,
    JsonOption,
    LiggghtsOption,
    OptionError,
    OutOption,
    WorkersOption,
    YesOption,
    at_least,
    command,
    executable,
    load_spec,
    log_campaign,
    print_json,
    reporting,
    stderr,
    stdout,
    stop_on_signals,
    warn_not_quasi_static,
)


@command("expand", example="cgscale expand campaigns/smoke.yaml --json")
def expand(
    campaign: CampaignArgument,
    as_json: JsonOption = False,
    yes: YesOption = False,
) -> None:
    """Expand a campaign into its run matrix (one row per rule x scale factor x seed)."""
    from cgscale.expand import expand as expand_runs

    with reporting():
        spec = load_spec(campaign, yes)
        plans = expand_runs(spec)
    warn_not_quasi_static(plans)
    if as_json:
        print_json(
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


def _expand_table(spec: Any, plans: list[Any]) -> None:
    distinct = len({p.run_id for p in plans})
    shared = ""
    if distinct < len(plans):
        shared = f", {distinct} distinct: rules with the same parameters share a run"
    table = Table(title=f"campaign {spec.campaign}: {len(plans)} runs ({spec.mode.value}{shared})")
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
            str(p.n_particles) if p.n_particles else "-",  # LIGGGHTS inserts them: unknown
            f"{p.timestep:.4g}",
            str(p.planned_steps),
            "-" if p.inertial_number != p.inertial_number else f"{p.inertial_number:.2e}",
        )
    stdout.print(table)


@command("render", example="cgscale render campaigns/smoke.yaml --out runs")
def render(
    campaign: CampaignArgument,
    out: OutOption = Path("runs"),
    yes: YesOption = False,
) -> None:
    """Render every run's deck, walls and data file into OUT/<campaign>/runs/<run_id>/."""
    from cgscale.deck.render import render_campaign

    with reporting():
        spec = load_spec(campaign, yes)
        log_campaign(out / spec.campaign)
        rendered = render_campaign(spec, out)
    warn_not_quasi_static([r.plan for r in rendered])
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
    campaign: CampaignArgument,
    out: OutOption = Path("runs"),
    workers: WorkersOption = None,
    retries: Annotated[int, typer.Option(help="Rerun a failed run up to K more times.")] = 0,
    keep_going: Annotated[
        bool,
        typer.Option(
            "--keep-going",
            help="Run every run even when the first ones fail alike (by default the campaign "
            "stops starting runs after its first 2 fail for the same reason).",
        ),
    ] = False,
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
    from cgscale.cli.progress import CampaignDisplay
    from cgscale.dispatch.local import LocalCampaign
    from cgscale.stats.report import Preparation, build_report

    with reporting():
        at_least("--workers", workers, 1)
        at_least("--retries", retries, 0)
        if as_json and not dry_run:
            raise OptionError("--json", "goes with --dry-run (a run prints its progress)")
        spec = load_spec(campaign, yes)
        if dry_run:
            if spec.analysis.target_halfwidth is not None:
                from cgscale.dispatch.adaptive import load_plan

                spec._seed_counts = load_plan(out / spec.campaign)  # the seeds added so far
            _print_plan(spec, out, as_json)
            return
        log_campaign(out / spec.campaign)
        display = CampaignDisplay(stdout, quiet=quiet or not sys.stdout.isatty())
        binary = executable("--liggghts", liggghts)
        current: list[LocalCampaign] = []
        stopped: list[bool] = []
        # the report's code loaded while the first runs go on (the code of now: a long run
        # must not end on newer code) and each run parsed as it finishes; a rerun with
        # nothing to run loads none of it
        preparing: list[Preparation] = []

        def on_event(event: Any) -> None:
            if event.kind == "started" and not preparing:
                preparing.append(Preparation())
            elif event.kind == "done" and preparing:
                preparing[0].run_done(event.run.run_dir)
            display.handle(event)

        def runner_for(round_spec: Any) -> LocalCampaign:
            runner = LocalCampaign(
                round_spec,
                out,
                workers=workers,
                retries=retries,
                liggghts=binary,
                on_event=on_event,
                keep_going=keep_going,
            )
            current[:] = [runner]
            if stopped:
                runner.stop()
            return runner

        def stop() -> None:
            stopped.append(True)
            for runner in current:
                runner.stop()

        decisions: list[Any] = []
        with stop_on_signals(stop) as received, display:
            if spec.analysis.target_halfwidth is not None:
                from cgscale.dispatch.adaptive import adaptive_campaign

                result, decisions = adaptive_campaign(spec, out, runner_for)
            else:
                result = runner_for(spec).run()
    display.summary(result)
    if result.stopped:
        typer.secho(f"error: {result.campaign_dir}: {result.stopped}", fg="red", err=True)
    if decisions:
        from cgscale.dispatch.adaptive import summary_lines

        for line in summary_lines(decisions, spec.analysis.target_halfwidth):
            typer.echo(f"seeds: {line}")
    if received:
        raise typer.Exit(128 + received[0])
    for preparation in preparing:
        preparation.finish()
    if any(r.status == "done" for r in result.results):
        with reporting():
            report = build_report(result.campaign_dir)
        kept = ", unchanged inputs: kept" if report.cached else ""
        typer.echo(f"report: {report.results_dir} ({len(report.files)} files{kept})")
    if not result.all_done:
        raise typer.Exit(1)


def _print_plan(spec: Any, out: Path, as_json: bool) -> None:
    from cgscale.dispatch.plan import plan_campaign, plan_counts

    planned = plan_campaign(spec, out)
    if as_json:
        print_json(
            {
                "campaign_dir": str(out / spec.campaign),
                "counts": plan_counts(planned),
                "runs": [p.to_json() for p in planned],
            }
        )
        return
    table = Table(title=f"{out / spec.campaign}: the plan of `cgscale run` (dry run)")
    prepared = any(p.prepared for p in planned)
    columns = ["run id", "action", "state", "rule", "h", "seed", "reason"]
    if prepared:
        columns.insert(3, "prepared")
    for column in columns:
        table.add_column(column, overflow="fold")
    for p in planned:
        table.add_row(
            p.run_id,
            p.action,
            p.state,
            *([p.prepared or ""] if prepared else []),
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
    if prepared:
        make = sum(p.prepared == "make" for p in planned)
        reuse = sum(p.prepared == "reuse" for p in planned)
        typer.echo(
            f"prepared states: {make} to make, {reuse} runs would reuse one "
            "(stored, or made by an earlier run of this plan)"
        )
    typer.echo(
        f"dry run: {n['run']} would run" + (f" ({why})" if why else "") + f", {n['done']} done, "
        f"{n['stale']} stale, {n['running']} running, {n['error']} with an invalid record; "
        "nothing rendered or run"
    )


@command("clean", example="cgscale clean runs/smoke --stale --yes")
def clean(
    directory: Annotated[Path, typer.Argument(help="OUT dir or OUT/<campaign> directory.")],
    stale: Annotated[
        bool, typer.Option("--stale", help="Remove the run directories of stale runs.")
    ] = False,
    yes: Annotated[bool, typer.Option("--yes", "-y", help="Do not ask before removing.")] = False,
) -> None:
    """Remove the run directories of stale runs and the prepared states no run needs (listed
    first; asks unless --yes)."""
    from cgscale.dispatch.state import clean_stale, find_campaign_dir

    def confirm(paths: list[Path]) -> bool:
        for path in paths:
            typer.echo(f"  {path}")
        if yes:
            return True
        return typer.confirm(f"remove these {len(paths)} stale directories?", default=False)

    with reporting():
        if not stale:
            raise OptionError("clean", "say what to remove: --stale (the stale runs' directories)")
        root = find_campaign_dir(directory)
        log_campaign(root)
        removed = clean_stale(root, confirm)
    if removed is None:
        typer.echo("nothing removed")
        raise typer.Exit(1)
    runs = [p for p in removed if p.parent.name == "runs"]
    states = len(removed) - len(runs)
    typer.echo(
        f"{root}: removed {len(runs)} stale run directories"
        + (f" and {states} stale or partial prepared states" if states else "")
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
    as_json: JsonOption = False,
) -> None:
    """Counts and per-run state (pending, running, done, failed, interrupted, stale)."""
    from cgscale.dispatch.state import (
        campaign_status,
        counts,
        find_campaign_dir,
        prepared_summary,
    )

    with reporting():
        root = find_campaign_dir(directory)
        log_campaign(root)
        statuses = campaign_status(root)
        batch = _slurm_states(root)
        seeds = _seed_plan(root)
        prepared = prepared_summary(root, statuses)
    if as_json:
        print_json(
            {
                "campaign_dir": str(root),
                **({"seeds": seeds} if seeds else {}),
                **({"prepared": prepared.to_json()} if prepared else {}),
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
    if prepared:
        columns.insert(2, "prepared")
    if batch:
        columns.insert(2, "slurm")
    for column in columns:
        table.add_column(column, overflow="fold")
    for s in statuses:
        slurm_cell = [_state_value(batch, s.run_id) or ""] if batch else []
        prepared_cell = [s.prepared or ""] if prepared else []
        table.add_row(
            s.run_id,
            s.state.value,
            *slurm_cell,
            *prepared_cell,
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
    if prepared:
        typer.echo(prepared.line())
    for decision in (seeds or {}).get("decisions", []):
        point = ", ".join(f"{k} = {v}" for k, v in (decision.get("point") or {}).items())
        hw = decision.get("halfwidth")
        typer.echo(
            f"seeds: {decision['rule']}{f' ({point})' if point else ''} h = {decision['h']:g}: "
            f"{decision['n']} seeds, half-width {'-' if hw is None else format(hw, '.4f')}: "
            f"{decision['status']}"
            + (f", {decision['planned']} planned" if decision["status"] == "more seeds" else "")
        )


def _seed_plan(root: Path) -> dict[str, Any] | None:
    """Adaptive seeding's plan (``seeds.json``), if the campaign has one."""
    from cgscale.dispatch.adaptive import SEEDS_FILE
    from cgscale.fileio import read_json_object
    from cgscale.stats.errors import StatsError

    return read_json_object(root / SEEDS_FILE, StatsError)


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
