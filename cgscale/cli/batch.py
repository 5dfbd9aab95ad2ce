"""``cgscale submit`` and ``cgscale run-task``: Slurm job arrays, on :data:`cgscale.cli.app`.

Importing this module registers the commands (``cgscale.cli`` imports it). It only parses
arguments and calls :mod:`cgscale.dispatch.slurm`.
"""

from __future__ import annotations

import signal
import threading
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape

from cgscale.cli.base import (
    CampaignArgument,
    LiggghtsOption,
    OutOption,
    YesOption,
    at_least,
    command,
    executable,
    load_spec,
    log_campaign,
    reporting,
    stderr,
    stop_on_signals,
    warn_not_quasi_static,
)
from cgscale.layout import RunDir


@command("submit", example="cgscale submit campaigns/smoke.yaml --out runs --throttle 2 --dry-run")
def submit_command(
    campaign: CampaignArgument,
    out: OutOption = Path("runs"),
    partition: Annotated[
        str | None, typer.Option(help="Slurm partition; default: the cluster's default.")
    ] = None,
    time: Annotated[
        str | None,
        typer.Option(
            help="Time limit per run: a Slurm time (90, 1:30:00, 1-00:00:00) or '90 min'; "
            "default: the campaign's execution.timeout + 5 min."
        ),
    ] = None,
    array_limit: Annotated[
        int | None,
        typer.Option(help="Most tasks per array; default: Slurm's MaxArraySize - 1 (or 1000)."),
    ] = None,
    throttle: Annotated[
        int | None, typer.Option(help="At most K tasks of an array at once (--array=...%K).")
    ] = None,
    sbatch_option: Annotated[
        list[str] | None,
        typer.Option("--sbatch", help="Extra sbatch option, repeatable (--sbatch=--mem=2G)."),
    ] = None,
    dry_run: Annotated[
        bool,
        typer.Option(
            "--dry-run", help="Print the scripts and sbatch commands; write and submit nothing."
        ),
    ] = False,
    resubmit_failed: Annotated[
        bool,
        typer.Option(
            "--resubmit-failed",
            help="Submit only runs that failed or have no record and are not queued or running.",
        ),
    ] = False,
    runs_per_task: Annotated[
        int,
        typer.Option(
            help="K runs in one array task, one after the other (each with its own record): "
            "for campaigns of many short runs."
        ),
    ] = 1,
    liggghts: LiggghtsOption = "liggghts",
    yes: YesOption = False,
) -> None:
    """Render the campaign and submit its unfinished runs to Slurm as job arrays."""
    from cgscale.dispatch.errors import DispatchError
    from cgscale.dispatch.slurm import (
        Execution,
        SlurmOptions,
        active_runs,
        parse_time_limit,
        runs_to_submit,
        submit,
    )

    with reporting():
        at_least("--array-limit", array_limit, 1)
        at_least("--throttle", throttle, 1)
        at_least("--runs-per-task", runs_per_task, 1)
        # the default is looked up on the nodes, which may differ from this host
        liggghts_path = None if liggghts == "liggghts" else executable("--liggghts", liggghts)
        spec = load_spec(campaign, yes)
        options = SlurmOptions(
            partition=partition,
            time=parse_time_limit(time) if time is not None else None,
            array_limit=array_limit,
            throttle=throttle,
            extra=tuple(sbatch_option or ()),
            runs_per_task=runs_per_task,
            liggghts=liggghts_path,
        )
        execution = Execution(mpi_ranks=spec.execution.mpi_ranks, timeout_s=spec.execution.timeout)
        root = out / spec.campaign
        log_campaign(root)
        if dry_run:  # nothing rendered: the run ids come from the run matrix
            from cgscale.expand import expand, unique_runs

            plans = unique_runs(expand(spec))
        else:
            from cgscale.deck.render import render_campaign

            plans = [r.plan for r in render_campaign(spec, out)]
        warn_not_quasi_static(plans)
        all_ids = [p.run_id for p in plans]
        chosen = runs_to_submit(root, all_ids, resubmit_failed)
        if not resubmit_failed and chosen:
            busy = active_runs(root, chosen)
            if busy:
                first = ", ".join(f"{r} ({s.value})" for r, s in list(busy.items())[:3])
                raise DispatchError(
                    f"{len(busy)} of these runs are already queued or running in Slurm "
                    f"({first}); wait for them, or pass --resubmit-failed to submit only the "
                    "failed and missing runs that are not"
                )
        if not chosen:
            typer.echo(f"{root}: nothing to submit ({_summary(root, all_ids)})")
            return
        result = submit(root, chosen, options, dry_run=dry_run, execution=execution)

    if dry_run:
        for array in result.arrays:
            typer.echo(f"# ---- {array.plan.script} (would be written)")
            typer.echo(array.script_text, nl=False)
            typer.echo(f"# ---- {array.plan.list_file} (would be written)")
            typer.echo("".join(f"{r}\n" for r in array.plan.run_ids), nl=False)
            typer.echo(f"# ---- submit command\n{array.command_line}")
        typer.echo(
            f"dry run: {len(chosen)} of {len(all_ids)} runs in {len(result.arrays)} array(s); "
            "nothing rendered, written or submitted"
        )
        return
    typer.echo(
        f"{root}: submitted {len(chosen)} of {len(all_ids)} runs in {len(result.arrays)} array(s)"
    )
    for array in result.arrays:
        cluster = f" on cluster {array.cluster}" if array.cluster else ""
        typer.echo(
            f"  job {array.job_id}{cluster}: {len(array.plan.run_ids)} runs, {array.plan.script}"
        )


def _summary(root: Path, run_ids: list[str]) -> str:
    done = sum(RunDir.of(root, r).done.exists() for r in run_ids)
    rest = len(run_ids) - done
    return f"{done} of {len(run_ids)} runs done" + (
        f", {rest} queued or running in Slurm" if rest else ""
    )


@command("run-task", example="cgscale run-task runs/smoke --list LIST_FILE --index 0")
def run_task_command(
    campaign_dir: Annotated[Path, typer.Argument(help="The campaign directory OUT/<campaign>.")],
    list_file: Annotated[Path, typer.Option("--list", help="The array's run-id list file.")],
    index: Annotated[int, typer.Option("--index", help="The array task id (0-based).")],
    runs_per_task: Annotated[
        int, typer.Option(help="K: this task runs lines K*INDEX+1 .. K*INDEX+K, one after another.")
    ] = 1,
    liggghts: Annotated[str, typer.Option(help="The LIGGGHTS executable.")] = "liggghts",
) -> None:
    """One array task: run its run(s) of the list file, each with its own record; exit 0 if
    every one is done, 1 if not.

    SIGTERM (scancel, the job's time limit) stops the run with an INTERRUPTED.json record and
    starts none of the task's remaining runs."""
    from cgscale.dispatch.errors import TaskError
    from cgscale.dispatch.run_one import run_one
    from cgscale.dispatch.slurm import task_run_ids
    from cgscale.layout import STATEPOINT, campaign_launcher, run_execution

    failed = 0
    with reporting():
        at_least("--index", index, 0)
        at_least("--runs-per-task", runs_per_task, 1)
        log_campaign(campaign_dir)
        run_ids = task_run_ids(list_file, index, runs_per_task)
        launcher = campaign_launcher(campaign_dir)
        # scancel and Slurm's time limit send SIGTERM: stop LIGGGHTS and leave a record
        cancel = threading.Event()
        with stop_on_signals(cancel.set, (signal.SIGTERM,)):
            for line, run_id in enumerate(run_ids, start=index * runs_per_task + 1):
                if cancel.is_set():
                    break
                run_dir = RunDir.of(campaign_dir, run_id).path
                if not (run_dir / STATEPOINT).is_file():
                    raise TaskError(
                        run_dir, f"run {run_id} (line {line} of {list_file}) is not rendered"
                    )
                settings = run_execution(run_dir)
                outcome = run_one(
                    run_dir,
                    liggghts=liggghts,
                    mpi_ranks=int(settings.get("mpi_ranks") or 1),
                    timeout=settings.get("timeout_s"),
                    cancel=cancel,
                    launcher=launcher,
                )
                failed += not _report_task_run(index, run_dir, outcome, cancel.is_set())
    if failed or cancel.is_set():
        raise typer.Exit(1)


def _report_task_run(index: int, run_dir: Path, outcome: Any, cancelled: bool) -> bool:
    rec = outcome.record
    if outcome.ok:
        reused = " (already done)" if outcome.reused else ""
        typer.echo(
            f"run-task {index}: {run_dir}: done{reused}, {rec.get('steps')} steps in "
            f"{rec.get('wall_s', 0):.1f} s"
        )
        return True
    # Slurm signals every process of the task, LIGGGHTS too, which may record its own error
    why = "SIGTERM from Slurm (scancel or time limit); " if cancelled else ""
    stderr.print(
        f"[red]{outcome.status}:[/red] {escape(str(run_dir))}: {why}{escape(str(outcome.reason))}",
        highlight=False,
    )
    return False
