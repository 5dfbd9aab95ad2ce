"""A results folder as the input of a new analysis: its measures refitted from its curves.

``results/curves.csv.gz`` holds every run's loading curve, ``samples.csv`` the rule, h, seed
and particle count of every run, and ``summary.json`` the report's window, series,
tolerance and measures. With the template's declarations that is enough to fit every
measure of every run again and rebuild the h_max tables without the run directories (which
are not committed): what the study scripts under ``docs/results/`` do, and what a user does
to reanalyse an archived study with a newer cgscale.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from cgscale.deck.templates import resolve_template
from cgscale.stats.bias import HMAX_COLUMNS, h_max, hmax_markdown, residuals, signed_errors
from cgscale.stats.build import _records as json_records
from cgscale.stats.campaign import Settings
from cgscale.stats.columns import curve_units, without_units
from cgscale.stats.curve import fit_measure, write_csv, write_text
from cgscale.stats.errors import StatsError

CURVES = "curves.csv.gz"
SAMPLES = "samples.csv"
SUMMARY = "summary.json"
#: the columns of samples.csv that identify a run and its state (kept beside a refit value)
RUN_COLUMNS = ("run_id", "rule", "h", "seed", "n_particles")


@dataclass(frozen=True)
class Archive:
    """One results folder: its curves (bare column names), samples, summary and template."""

    folder: Path
    template: Any
    curves: pd.DataFrame
    samples: pd.DataFrame
    summary: dict[str, Any]

    @classmethod
    def read(cls, folder: str | Path, template: str) -> Archive:
        folder = Path(folder)
        tpl = resolve_template(template)
        for name in (CURVES, SAMPLES, SUMMARY):
            if not (folder / name).is_file():
                raise StatsError(folder / name, "missing: not a results folder with its curves")
        curves = without_units(pd.read_csv(folder / CURVES), curve_units(tpl.analysis_record()))
        samples = pd.read_csv(folder / SAMPLES)
        summary = json.loads((folder / SUMMARY).read_text(encoding="utf-8"))
        return cls(folder, tpl, curves, samples, summary)

    @property
    def mode(self) -> str:
        cost = self.summary.get("cost") or [{}]
        return str(cost[0].get("mode") or "coarse_grain")

    @property
    def window(self) -> tuple[float, float]:
        lo, hi = self.summary["strain_window"]
        return float(lo), float(hi)

    @property
    def measure_names(self) -> list[str]:
        return list(self.summary.get("measures") or self.template.measures)

    @property
    def primary(self) -> str:
        return str(self.summary["measure"]["name"])

    def settings(self, name: str, window: tuple[float, float] | None = None) -> Settings:
        """The report's settings for one measure (the campaign's series for the primary)."""
        series = self.summary.get("force_series")
        if name != self.primary or series in (None, "first declared"):
            series = None
        measure = self.template.measures[name].in_mode(self.mode)
        hs = tuple(sorted(set(self.samples["h"].astype(float))))
        return Settings(
            window or self.window,
            tuple(int(n) for n in self.summary.get("sample_counts") or (5,)),
            tuple(sorted(set(self.samples["rule"]))),
            hs,
            measure,
            series,
            float(self.summary.get("tolerance") or 0.05),
        )

    def measure_samples(self, settings: Settings) -> pd.DataFrame:
        """Every run's value of the settings' measure, fitted from its curve, with the run's
        identity (:data:`RUN_COLUMNS`); ``gradient`` is the value, as in the report."""
        rows = []
        # a run shared by rules (the same parameters) has its curve once per rule
        keys = [k for k in ("run_id", "rule") if k in self.curves.columns]
        for key, curve in self.curves.groupby(keys, sort=False):
            fit = fit_measure(
                curve.reset_index(drop=True),
                settings.measure,
                settings.window,
                series=settings.series,
            )
            rows.append(
                {
                    **dict(zip(keys, key if isinstance(key, tuple) else (key,), strict=True)),
                    "gradient": fit.value,
                    "r2": fit.r2,
                    "n_points": fit.n_points,
                    "series": fit.series,
                }
            )
        runs = self.samples[[c for c in RUN_COLUMNS if c in self.samples.columns]]
        return runs.merge(pd.DataFrame(rows), on=keys, how="inner")


def refit_hmax(
    folder: str | Path,
    template: str,
    *,
    markdown: bool = True,
    figures: bool = True,
    check: bool = True,
) -> pd.DataFrame:
    """Rebuild ``hmax.csv`` (and ``hmax.md`` unless ``markdown=False``, the h_max entries of
    ``summary.json``, ``fig_hmax``) of a results folder from its curves.

    ``check``: the primary measure refitted must give the committed ``samples.csv`` values
    (to 1e-9 relative), or the folder's curves are not those its tables were built from.
    """
    archive = Archive.read(folder, template)
    fits: list[dict[str, Any]] = []
    panels = []
    for name in archive.measure_names:
        settings = archive.settings(name)
        samples = archive.measure_samples(settings)
        if check and name == archive.primary:
            column = _value_column(archive.samples)
            keys = [k for k in ("run_id", "rule") if k in samples.columns]
            merged = samples.merge(archive.samples[[*keys, column]], on=keys)
            # to 1e-9 of each value, or of the largest where a value is a zero of round-off
            # (a clogged silo's rate: one fit's 0 is another's 1e-17)
            scale = float(np.nanmax(np.abs(merged[column]))) if len(merged) else 0.0
            if len(merged) != len(archive.samples) or not np.allclose(
                merged["gradient"], merged[column], rtol=1e-9, atol=1e-9 * scale
            ):
                raise StatsError(
                    archive.folder / SAMPLES, "the curves do not give these samples' values"
                )
        measure_fits = [
            h_max(samples, settings, settings.tolerance, rule)
            for rule in sorted(set(samples["rule"]))
        ]
        fits += measure_fits
        points = samples.assign(e=signed_errors(samples, settings))[["rule", "h", "e"]]
        res = {f["rule"]: residuals(samples, settings, f) for f in measure_fits}
        panels.append((name, points, measure_fits, res))
    table = pd.DataFrame(fits, columns=list(HMAX_COLUMNS))
    out = archive.folder
    write_csv(table, out / "hmax.csv")
    if markdown:
        write_text(out / "hmax.md", hmax_markdown(table))
    summary = dict(archive.summary)
    summary["h_max"] = [{**record, "point": {}} for record in json_records(table)]
    for name, record in (summary.get("measures") or {}).items():
        record["h_max"] = [e for e in summary["h_max"] if e["measure"] == name]
    write_text(out / SUMMARY, json.dumps(summary, indent=2, sort_keys=True, allow_nan=False) + "\n")
    if figures:
        from cgscale.stats.figures import fig_hmax

        fig_hmax(panels, out / "fig_hmax.png")
    return table


def _value_column(samples: pd.DataFrame) -> str:
    """samples.csv's value column: ``gradient`` named with its unit (``gradient_N``)."""
    for column in samples.columns:
        if column == "gradient" or (
            column.startswith("gradient_")
            and not column.startswith(("gradient_se", "gradient_thermo"))
        ):
            return column
    raise StatsError(SAMPLES, "no gradient column")
