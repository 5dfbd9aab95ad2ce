"""``build_report``: rebuild ``<campaign>/results/`` from the run directories alone.

Files (CSV: fixed float format ``%.12g``, NaN as an empty field, rows sorted; JSON: sorted
keys, NaN as ``null``; nothing time-dependent, so reruns on the same inputs give the same
bytes):

- ``samples.csv``: one row per usable done run (:data:`~cgscale.stats.campaign.SAMPLE_COLUMNS`);
- ``table3.csv`` / ``table3.md``: theory value and mean gradients per rule and h;
- ``errors.csv``: relative errors per rule, h and n (:data:`~cgscale.stats.campaign.ERROR_COLUMNS`);
- ``trend.csv``: error-vs-h trend per rule and n;
- ``rules.csv`` / ``rules.md``: error vs h of every rule in one table
  (:mod:`cgscale.stats.compare`);
- ``cost.csv`` / ``cost.md``: wall time, particles and steps per rule and h, measured and
  from the scaling engine (:mod:`cgscale.stats.cost`);
- ``summary.json``: all of the above plus provenance;
- ``fig4_force_strain.png``, ``fig5_error_vs_scale.png``, ``fig6_variance_vs_scale.png``,
  ``fig_rules_error_vs_scale.png``, ``fig_cost_vs_scale.png``.

Each run's ``curve.csv`` is (re)written into its run directory.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from cgscale import __version__
from cgscale.stats import campaign as cs
from cgscale.stats.compare import rules_markdown, rules_table
from cgscale.stats.cost import COST_READING, cost_markdown, cost_table
from cgscale.stats.curve import FLOAT_FORMAT, STATEPOINT_FILE, write_csv, write_text
from cgscale.stats.errors import StatsError
from cgscale.stats.precision import error_tables

RESULTS_DIR = "results"
EQ36_READING = (
    "Eq. 36 is applied per sample: err_i = |G_theory - G_i| / G_theory; mean_err is the mean "
    "of the err_i over the first n samples (ordered by seed) and var_err their sample "
    "variance (ddof = 1), as Figs. 5 and 6 plot; err_of_mean is Eq. 36 read literally with "
    "G_average the mean gradient of the n samples."
)
THEORY_READING = (
    "G_theory(h) = lambda_F(h) x mean gradient of all finished h = 1 samples of the same "
    "rule; lambda_F is the scaling engine's factor of the measure's quantity (Eqs. 34-35)."
)
SERIES_READING = (
    "The gradient is the least-squares slope of the exact arithmetic mean of |f_n| from the "
    "contact dump (series 'dump') over analysis.strain_window; the deck's thermo fn_mean is "
    "weighted by centre distance and is reported as gradient_thermo (used only when the window "
    "holds fewer than 3 dump frames, series 'thermo')."
)


@dataclass(frozen=True)
class ReportSummary:
    """What :func:`build_report` did."""

    campaign: str
    results_dir: Path
    measure: str
    used: tuple[str, ...]
    excluded: tuple[cs.RunEntry, ...]
    files: tuple[Path, ...]
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def n_used(self) -> int:
        return len(self.used)


def _number(value: Any) -> Any:
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            return None
        return float(FLOAT_FORMAT % value)
    return value


def _records(frame: pd.DataFrame) -> list[dict[str, Any]]:
    out = []
    for row in frame.astype(object).itertuples(index=False):
        rec = {}
        for key, value in zip(frame.columns, row, strict=True):
            if value is pd.NA:
                value = None
            elif hasattr(value, "item"):
                value = value.item()
            rec[str(key)] = _number(value)
        out.append(rec)
    return out


def _fmt(value: float, spec: str = ".4E") -> str:
    return "-" if value is None or not math.isfinite(value) else format(value, spec)


def table3_markdown(table: pd.DataFrame, settings: cs.Settings, notes: list[str]) -> str:
    """Table 3 as Markdown: one row per rule and h, a column per sample count."""
    m = settings.measure
    lines = [
        "# Table 3: gradient of the average contact force vs axial strain",
        "",
        f"Measure: {m.name} (quantity {m.quantity}, {m.convention}); strain window "
        f"[{settings.window[0]:g}, {settings.window[1]:g}]; theory = lambda_F(h) x mean h = 1 "
        "gradient.",
        "",
    ]
    for rule in sorted(set(table["rule"])):
        lines.append(f"- rule {rule}: {m.describe(rule)}")
    lines.append("")
    head = ["rule", "h", "lambda_F", "samples", "theoretical value"]
    head += [f"average of {n}" for n in settings.sample_counts]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "|".join(["---"] * len(head)) + "|")
    for row in table.itertuples(index=False):
        r = row._asdict()
        theory = _fmt(r["theory"]) if math.isfinite(r["theory"]) else "no h = 1: no theory"
        cells = [r["rule"], f"{r['h']:g}", f"{r['lambda_F']:.6g}", str(r["n_samples"]), theory]
        for n in settings.sample_counts:
            used = r[f"used_n{n}"]
            text = _fmt(r[f"mean_n{n}"])
            if 0 < used < n:
                text += f" ({used} of {n})"
            cells.append(text)
        lines.append("| " + " | ".join(cells) + " |")
    if notes:
        lines += ["", "Notes:", ""] + [f"- {note}" for note in notes]
    return "\n".join(lines) + "\n"


def _measure_catalogue(campaign_dir: Path, entries: list[cs.RunEntry]) -> dict[str, Any]:
    for entry in entries:
        path = campaign_dir / "runs" / entry.run_id / STATEPOINT_FILE
        if not path.is_file():
            continue
        try:
            measures = json.loads(path.read_text(encoding="utf-8")).get("force_measures")
        except (OSError, json.JSONDecodeError) as exc:
            raise StatsError(path, f"unreadable JSON ({exc})") from exc
        if isinstance(measures, dict) and measures:
            return measures
    return dict(cs.DEFAULT_MEASURES)


def _notes(
    settings: cs.Settings, samples: pd.DataFrame, table: pd.DataFrame, entries: list[cs.RunEntry]
) -> list[str]:
    notes: list[str] = []
    means = cs.reference_means(samples)
    rules = sorted(set(settings.rules) | set(samples["rule"]))
    for rule in rules:
        if rule not in means:
            notes.append(f"rule {rule}: no finished h = 1 run, so no theory value and no errors")
    for row in table.itertuples(index=False):
        r = row._asdict()
        short = [n for n in settings.sample_counts if r[f"used_n{n}"] < n]
        if short:
            notes.append(
                f"rule {r['rule']}, h = {r['h']:g}: only {r['n_samples']} samples, fewer than "
                f"n = {', '.join(map(str, short))}; those means use all {r['n_samples']}"
            )
    excluded = [e for e in entries if e.status != "done"]
    if excluded:
        notes.append(
            f"{len(excluded)} runs excluded (failed, missing, pending or unusable): "
            "see runs.excluded in summary.json"
        )
    if any(cs.is_reference(h) for h in samples["h"]):
        notes.append(
            "errors at h = 1 are the scatter of the h = 1 samples about their own mean "
            "(the theory is built from them); they are not part of the trend"
        )
    return notes


def build_report(
    campaign_dir: str | Path,
    *,
    measure: str | None = None,
    window: tuple[float, float] | None = None,
    sample_counts: tuple[int, ...] | None = None,
    series: str = "dump",
    figures: bool = True,
) -> ReportSummary:
    """Rebuild ``campaign_dir/results/`` (and every run's ``curve.csv``); idempotent.

    ``measure`` (default ``average_contact_force``, the 3D force; ``average_contact_force_2d``
    gives the paper's per-thickness numbers), ``window`` and ``sample_counts`` override the
    campaign's; ``series`` is ``"dump"`` (exact mean, default) or ``"thermo"``.
    """
    campaign_dir = Path(campaign_dir)
    index = cs.load_index(campaign_dir)
    entries, extra = cs.discover_runs(campaign_dir, index)
    settings = cs.settings_from(
        index,
        measure=measure,
        window=window,
        sample_counts=sample_counts,
        series=series,
        measures=_measure_catalogue(campaign_dir, entries),
    )
    mode = str(index["spec"].get("mode") or "coarse_grain")
    cost = cost_table(
        entries, mode=mode, rules=settings.rules, scale_factors=settings.scale_factors
    )
    samples, curves, entries = cs.analyse_runs(campaign_dir, entries, settings)
    samples = cs.with_errors(samples, settings)
    table = cs.table3(samples, settings)
    errors, trends = error_tables(samples, settings)
    rules = rules_table(table, errors, entries, settings)
    notes = _notes(settings, samples, table, entries)

    results = campaign_dir / RESULTS_DIR
    results.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    for name, frame in (
        ("samples.csv", samples),
        ("table3.csv", table),
        ("errors.csv", errors),
        ("trend.csv", trends),
        ("rules.csv", rules),
        ("cost.csv", cost),
    ):
        write_csv(frame, results / name)
        files.append(results / name)
    planned: dict[tuple[str, float], int] = {}
    for entry in entries:
        planned[(entry.rule, entry.h)] = planned.get((entry.rule, entry.h), 0) + 1
    for name, text in (
        ("table3.md", table3_markdown(table, settings, notes)),
        ("rules.md", rules_markdown(rules, entries, settings)),
        ("cost.md", cost_markdown(cost, planned)),
    ):
        write_text(results / name, text)
        files.append(results / name)

    used = tuple(samples["run_id"])
    excluded = tuple(e for e in entries if e.status != "done")
    summary = {
        "cgscale_version": __version__,
        "campaign": str(index.get("campaign", campaign_dir.name)),
        "measure": {
            "name": settings.measure.name,
            "quantity": settings.measure.quantity,
            "convention": settings.measure.convention,
            "factor": {
                r: settings.measure.factor_text(r)
                for r in sorted(set(settings.rules) | set(samples["rule"]))
            },
        },
        "strain_window": list(settings.window),
        "sample_counts": list(settings.sample_counts),
        "force_series": settings.series,
        "readings": {
            "eq36": EQ36_READING,
            "theory": THEORY_READING,
            "series": SERIES_READING,
            "cost": COST_READING,
        },
        "bootstrap": {
            "resamples": cs.BOOTSTRAP_RESAMPLES,
            "seed": cs.BOOTSTRAP_SEED,
            "confidence": cs.CONFIDENCE,
            "method": "percentile",
        },
        "runs": {
            "planned": len(entries),
            "used": sorted(used),
            "excluded": [e.to_json() for e in excluded],
            "not_in_campaign_json": extra,
        },
        "samples": _records(samples),
        "table3": _records(table),
        "errors": _records(errors),
        "trend": _records(trends),
        "rules": _records(rules),
        "cost": _records(cost),
        "notes": notes,
    }
    write_text(
        results / "summary.json",
        json.dumps(summary, indent=2, sort_keys=True, allow_nan=False) + "\n",
    )
    files.append(results / "summary.json")
    if figures:
        from cgscale.stats import figures as fg

        files.append(
            fg.fig4_force_strain(samples, curves, settings, results / "fig4_force_strain.png")
        )
        files.append(
            fg.fig5_error_vs_scale(errors, trends, settings, results / "fig5_error_vs_scale.png")
        )
        files.append(
            fg.fig6_variance_vs_scale(errors, settings, results / "fig6_variance_vs_scale.png")
        )
        files.append(
            fg.fig_rules_error_vs_scale(rules, settings, results / "fig_rules_error_vs_scale.png")
        )
        files.append(fg.fig_cost_vs_scale(cost, results / "fig_cost_vs_scale.png"))
    return ReportSummary(
        campaign=summary["campaign"],
        results_dir=results,
        measure=settings.measure.name,
        used=used,
        excluded=excluded,
        files=tuple(files),
        notes=tuple(notes),
    )
