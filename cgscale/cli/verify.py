"""``cgscale verify``: the exact-scaled twin against the original, on :data:`cgscale.cli.app`.

Importing this module registers the command (``cgscale.cli`` imports it). It parses the
arguments, draws progress and prints; the work is :class:`cgscale.verify.Verification`.
Exit codes: 0 verified, 1 beyond the tolerance (or a run failed), 2 bad input, 130/143
interrupted.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape
from rich.table import Table

from cgscale.cli.base import (
    CampaignArgument,
    JsonOption,
    LiggghtsOption,
    OptionError,
    WorkersOption,
    YesOption,
    at_least,
    command,
    executable,
    load_spec,
    log_campaign,
    reporting,
    stderr,
    stdout,
    stop_on_signals,
)

if TYPE_CHECKING:
    from cgscale.verify import VerifyResult


def _sci(value: float | None, digits: int = 2) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    return f"{value:.{digits}e}"


def _fixed(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    return f"{value:.4f}"


@command("verify", example="cgscale verify campaigns/verify.yaml --out runs --factors 2")
def verify(
    campaign: CampaignArgument,
    out: Annotated[
        Path, typer.Option("--out", help="Output directory; runs go to OUT/<campaign>-verify/.")
    ] = Path("runs"),
    factors: Annotated[
        str | None,
        typer.Option(
            "--factors",
            help="Scale factors H1,H2,...; default: the campaign's. h = 1 is always added.",
        ),
    ] = None,
    tolerance: Annotated[
        float,
        typer.Option(help="T: allowed |mean r - 1| of the gradient ratio (plus 2 SE)."),
    ] = 0.1,
    workers: WorkersOption = None,
    horizon: Annotated[
        int | None,
        typer.Option(
            help="Deterministic horizon: compare thermo rows of the growth phase up to this "
            "step of the h = 1 run; default cgscale.verify.HORIZON_STEPS (2500)."
        ),
    ] = None,
    as_json: JsonOption = False,
    liggghts: LiggghtsOption = "liggghts",
    yes: YesOption = False,
) -> None:
    """Run the campaign's exact-scaled twin (mode exact) at each h and at h = 1, and check
    that it reproduces the original: every thermo column over its factor in the growth phase
    (<= 1e-6) and the gradient ratio G_h / (lambda_F G_1) over seeds (|mean - 1| <= T + 2 SE).
    """
    from cgscale.cli.progress import CampaignDisplay
    from cgscale.verify import Verification, VerifyInputError, parse_factors

    console = stderr if as_json else stdout
    with reporting():
        at_least("--workers", workers, 1)
        at_least("--horizon", horizon, 1)
        if not (math.isfinite(tolerance) and tolerance > 0):
            raise OptionError("--tolerance", f"must be finite and > 0, got {tolerance}")
        spec = load_spec(campaign, yes)
        try:
            chosen = parse_factors(factors) if factors is not None else None
        except VerifyInputError as exc:
            raise OptionError("--factors", exc.problem) from None
        display = CampaignDisplay(console, quiet=as_json or not sys.stdout.isatty())
        verification = Verification(
            spec,
            out,
            factors=chosen,
            tolerance=tolerance,
            workers=workers,
            liggghts=executable("--liggghts", liggghts),
            on_event=display.handle,
            **({} if horizon is None else {"horizon_steps": horizon}),
        )

        if not as_json:
            for note in verification.notes:
                stdout.print(f"[yellow]note:[/yellow] {escape(note)}", highlight=False)

        log_campaign(verification.root)
        with stop_on_signals(verification.stop) as received, display:
            verdict, campaign_result = verification.run()
    if campaign_result is not None and not as_json:
        display.summary(campaign_result)
    if received:
        raise typer.Exit(128 + received[0])
    if as_json:
        sys.stdout.write(json.dumps(verdict.to_json(), indent=2) + "\n")
    else:
        _print_verdict(verdict, verification.notes)
    if not verdict.passed:
        raise typer.Exit(1)


def _print_verdict(verdict: VerifyResult, notes_before: list[str]) -> None:
    for note in verdict.notes[len(notes_before) :]:
        stdout.print(f"[yellow]note:[/yellow] {escape(note)}", highlight=False)
    table = Table(
        title=f"{verdict.campaign_dir}: exact-scaled twin vs h = 1 (thermo: growth phase, "
        f"steps <= {verdict.horizon_steps})"
    )
    for column in ("rule", "seed", "h", "thermo max dev", "column", "rows", "ratio r", "status"):
        table.add_column(column, justify="left" if column in ("rule", "column") else "right")
    for p in verdict.pairs:
        status = "ok" if p.ok else f"failed: {p.reason}"
        table.add_row(
            p.rule,
            str(p.seed),
            f"{p.h:g}",
            _sci(p.thermo_max),
            p.thermo_column or "-",
            f"{p.thermo_rows} by {p.match}" if p.thermo_rows else "-",
            _fixed(p.ratio),
            escape(status),
        )
    stdout.print(table)
    for s in verdict.summaries:
        word = "[green]PASS[/green]" if s.passed else "[red]FAIL[/red]"
        thermo = "<=" if s.thermo_pass else ">"
        grad = "<=" if s.gradient_pass else ">"
        dev = abs(s.mean_ratio - 1.0) if math.isfinite(s.mean_ratio) else math.nan
        line = (
            f"rule {s.rule} h={s.h:g}: thermo max {_sci(s.thermo_max)} ({s.thermo_column})"
            f" {thermo} {verdict.thermo_tolerance:g}; gradient ratio {_fixed(s.mean_ratio)}"
            f" +- {_fixed(s.se_ratio)} ({s.n_ok}/{s.n_seeds} seeds), |r - 1| = {_fixed(dev)}"
            f" {grad} T + 2 SE = {_fixed(s.bound)}"
        )
        if not s.n_ok:
            line = f"rule {s.rule} h={s.h:g}: no seed could be compared"
        if s.reason:
            line += f"; {s.reason}"
        stdout.print(f"{word} {escape(line)}", highlight=False)
    overall = "passed" if verdict.passed else "FAILED"
    stdout.print(
        escape(
            f"verify {overall}: {sum(s.passed for s in verdict.summaries)} of "
            f"{len(verdict.summaries)} (rule, h) within tolerance T = {verdict.tolerance:g}; "
            f"{verdict.campaign_dir / 'verify.json'}"
        ),
        highlight=False,
    )
