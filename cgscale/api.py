"""The public Python interface: what the CLI does, without the CLI.

>>> import cgscale
>>> spec = cgscale.load_campaign("campaigns/smoke.yaml")     # validated, or SpecError
>>> plans = cgscale.expand_runs(spec)                         # one RunPlan per run
>>> outcome = cgscale.run_campaign(spec, "runs", workers=2)   # run, resume, then report
>>> results = cgscale.load_results("runs/smoke")               # the tables as DataFrames
>>> results.samples[["h", "seed", "gradient"]]
>>> results.measures["deviator_stress"].errors

Everything raises :class:`cgscale.errors.CgscaleError` subclasses with one-line messages,
exactly as the CLI reports them.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from cgscale.dispatch.adaptive import adaptive_campaign
from cgscale.dispatch.local import CampaignResult, Event, LocalCampaign
from cgscale.errors import PathProblem
from cgscale.expand import RunPlan
from cgscale.expand import expand as _expand
from cgscale.layout import RunDir
from cgscale.spec.load import load_campaign as _load_campaign
from cgscale.spec.models import CampaignSpec
from cgscale.stats.report import MEASURES_DIR, RESULTS_DIR, build_report

__all__ = [
    "MeasureResults",
    "Results",
    "expand_runs",
    "load_campaign",
    "load_results",
    "report",
    "run_campaign",
]

_TABLES = ("samples", "table3", "errors", "trend", "rules")


class ResultsError(PathProblem, FileNotFoundError):
    """A directory without the results a call asked for."""

    exit_code = 2


def load_campaign(path: str | Path) -> CampaignSpec:
    """Read and validate a campaign file (its template found relative to it)."""
    return _load_campaign(path)


def expand_runs(spec: CampaignSpec) -> list[RunPlan]:
    """Every row of the run matrix (sweep point x rule x h x seed), fully determined: ids,
    scaled parameters, step counts. Rows of rules that give a run the same parameters share
    its ``run_id`` (every rule's h = 1 run of a seed); :func:`cgscale.expand.unique_runs`
    gives each run once."""
    return _expand(spec)


def run_campaign(
    spec: CampaignSpec,
    out: str | Path = "runs",
    *,
    workers: int | None = None,
    retries: int = 0,
    liggghts: str = "liggghts",
    on_event: Callable[[Event], None] | None = None,
    report: bool = True,
) -> CampaignResult:
    """Render and run every run not done yet (resumable), then rebuild the results.

    With ``analysis.target_halfwidth`` the campaign adds seeds where they are needed
    (:mod:`cgscale.dispatch.adaptive`) and returns the last round's result.
    """

    def runner_for(current: CampaignSpec) -> LocalCampaign:
        return LocalCampaign(
            current,
            Path(out),
            workers=workers,
            retries=retries,
            liggghts=liggghts,
            on_event=on_event,
        )

    if spec.analysis.target_halfwidth is not None:
        result, _ = adaptive_campaign(spec, Path(out), runner_for)
        return result
    result = runner_for(spec).run()
    if report and any(r.status == "done" for r in result.results):
        build_report(result.campaign_dir)
    return result


def report(campaign_dir: str | Path, **options: Any) -> Results:
    """Rebuild ``campaign_dir/results/`` (see :func:`cgscale.stats.build_report`) and load it."""
    build_report(campaign_dir, **options)
    return load_results(campaign_dir)


@dataclass(frozen=True)
class MeasureResults:
    """One measure's tables (``results/measures/<name>/``)."""

    name: str
    samples: pd.DataFrame
    table3: pd.DataFrame
    errors: pd.DataFrame
    trend: pd.DataFrame
    rules: pd.DataFrame


@dataclass(frozen=True)
class Results:
    """A campaign's ``results/``: the primary measure's tables, every measure's, the summary."""

    directory: Path
    summary: dict[str, Any]
    samples: pd.DataFrame
    table3: pd.DataFrame
    errors: pd.DataFrame
    trend: pd.DataFrame
    rules: pd.DataFrame
    cost: pd.DataFrame
    overview: pd.DataFrame
    """``measures.csv``: every measure's error of the mean per rule and h."""
    measures: dict[str, MeasureResults] = field(default_factory=dict)

    def curve(self, run_id: str) -> pd.DataFrame:
        """One run's loading curve (``runs/<run_id>/curve.csv``)."""
        path = RunDir.of(self.directory.parent, run_id).curve
        if not path.is_file():
            raise ResultsError(path, "no such curve (`cgscale report` writes it for done runs)")
        return pd.read_csv(path)


def _csv(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise ResultsError(path, "missing; run `cgscale report` on the campaign directory")
    try:
        return pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


def load_results(campaign_dir: str | Path) -> Results:
    """The tables of a reported campaign (``OUT/<campaign>``) as pandas DataFrames."""
    root = Path(campaign_dir) / RESULTS_DIR
    summary_path = root / "summary.json"
    if not summary_path.is_file():
        raise ResultsError(root, "no summary.json: not a reported campaign (`cgscale report`)")
    summary = json.loads(summary_path.read_text(encoding="utf-8"))
    measures = {}
    for name in summary.get("measures") or {}:
        folder = root / MEASURES_DIR / name
        measures[name] = MeasureResults(
            name=name, **{t: _csv(folder / f"{t}.csv") for t in _TABLES}
        )
    return Results(
        directory=root,
        summary=summary,
        cost=_csv(root / "cost.csv"),
        overview=_csv(root / "measures.csv"),
        measures=measures,
        **{t: _csv(root / f"{t}.csv") for t in _TABLES},
    )
