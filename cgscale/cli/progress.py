"""How ``cgscale run`` shows its progress: a rich progress bar, or plain lines for CI logs."""

from __future__ import annotations

import time

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table
from rich.text import Text

from cgscale.dispatch.local import CampaignResult, Event


def _duration(seconds: float | None) -> str:
    if seconds is None:
        return "?"
    seconds = max(0.0, seconds)
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class CampaignDisplay:
    """Receives the campaign's events; a context manager around the run."""

    def __init__(self, console: Console, *, quiet: bool) -> None:
        self.console = console
        self.quiet = quiet
        self.progress: Progress | None = None
        self.task = None
        self.t0 = time.monotonic()

    def __enter__(self) -> CampaignDisplay:
        if not self.quiet:
            self.progress = Progress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[counts]}"),
                TextColumn("ETA {task.fields[eta]}"),
                TimeElapsedColumn(),
                console=self.console,
                transient=False,
            )
            self.progress.start()
            self.task = self.progress.add_task("runs", total=None, counts="", eta="?")
        return self

    def __exit__(self, *exc: object) -> None:
        if self.progress is not None:
            self.progress.stop()

    def handle(self, event: Event) -> None:
        p = event.progress
        counts = f"done {p.already_done + p.done}  failed {p.failed}  running {p.running}" + (
            f"  interrupted {p.interrupted}" if p.interrupted else ""
        )
        eta = _duration(p.eta_s())
        if self.progress is not None and self.task is not None:
            self.progress.update(
                self.task, total=p.total, completed=p.finished, counts=counts, eta=eta
            )
            if event.kind in ("failed", "retry") and event.outcome is not None:
                self.progress.console.print(self._line(event), highlight=False)
            return
        if event.kind == "resumed":
            line = (
                f"{p.total} runs: {p.already_done} already done, "
                f"{p.total - p.already_done - p.failed} to run"
            )
            self.console.print(escape(line), highlight=False)
        elif event.kind != "started":
            self.console.print(
                self._line(event) + escape(f"  [{p.finished}/{p.total}, {counts}, ETA {eta}]"),
                highlight=False,
            )

    @staticmethod
    def _line(event: Event) -> str:
        plan = event.run.plan
        what = f"{plan.run_id} h={plan.factor:g} seed={plan.seed} rule={plan.rule}"
        record = event.outcome.record if event.outcome is not None else {}
        wall = record.get("wall_s")
        took = f" ({wall:.1f} s)" if isinstance(wall, int | float) else ""
        reason = f": {event.outcome.reason}" if event.outcome and event.outcome.reason else ""
        color = {"done": "green", "failed": "red", "retry": "yellow"}.get(event.kind, "cyan")
        return f"[{color}]{event.kind:<11}[/{color}] " + escape(f"{what}{took}{reason}")

    def summary(self, result: CampaignResult) -> None:
        done = sum(r.status == "done" for r in result.results)
        failures = result.failures
        if failures:
            table = Table(title=f"{len(failures)} failed runs")
            for column in ("run id", "h", "seed", "rule", "attempts", "reason"):
                table.add_column(column, overflow="fold")
            for r in failures:
                plan = r.run.plan
                table.add_row(
                    plan.run_id,
                    f"{plan.factor:g}",
                    str(plan.seed),
                    plan.rule,
                    str(r.attempts),
                    Text(r.reason or ""),
                )
            self.console.print(table)
        if result.took_over_from:
            owner = result.took_over_from
            self.console.print(
                escape(
                    f"note: took over the lock of pid {owner.get('pid')} on {owner.get('host')}"
                    " (no longer running)"
                ),
                highlight=False,
            )
        state = "interrupted" if result.interrupted else "finished"
        self.console.print(
            escape(
                f"{result.campaign_dir}: {state}: {done} of {result.total} runs done, "
                f"{len(failures)} failed, in {_duration(result.wall_s)}"
            ),
            highlight=False,
        )
