"""The report's tables and figures, built from the run directories (:func:`build_into`).

:func:`cgscale.stats.report.build_report` decides whether ``results/`` must be rebuilt and
calls this module only then (it imports pandas, scipy and matplotlib). The tables are written
here, in this process; the figures are drawn by :class:`cgscale.stats.drawing.Drawing` in
worker processes meanwhile, from data prepared here, and waited for before the pages that
show them.
"""

from __future__ import annotations

import gzip
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from cgscale import __version__
from cgscale.fileio import write_bytes_atomic as write_bytes
from cgscale.layout import RunDir
from cgscale.stats import campaign as cs
from cgscale.stats.bias import (
    HMAX_COLUMNS,
    bias_table,
    hmax_markdown,
    residuals,
    signed_errors,
)
from cgscale.stats.bias import h_max as hmax_fit
from cgscale.stats.columns import curve_units, value_unit, with_gradient_units, with_units
from cgscale.stats.compare import rules_markdown, rules_table
from cgscale.stats.cost import COST_READING, cost_markdown, cost_table
from cgscale.stats.curve import (
    FLOAT_FORMAT,
    STATEPOINT_FILE,
    analysis_declarations,
    write_csv,
    write_curve,
    write_text,
)
from cgscale.stats.drawing import Drawing
from cgscale.stats.errors import NothingToReport
from cgscale.stats.markdown import number_or_dash
from cgscale.stats.markdown import table as markdown_table
from cgscale.stats.page import write_pages
from cgscale.stats.precision import error_tables
from cgscale.stats.report import CURVES_ARCHIVE, MEASURES_DIR, ReportSummary
from cgscale.stats.state import state_markdown, state_table, write_state
from cgscale.stats.windows import draw_windows, window_scan, write_window_tables

#: Columns of ``measures.csv``: every measure's error of the mean per rule and h; ``unit`` is
#: the unit of its ``theory`` and ``mean`` (the gradient's, which differs between measures).
MEASURES_COLUMNS = (
    "measure",
    "quantity",
    "level",
    "unit",
    "rule",
    "h",
    "n",
    "n_used",
    "theory",
    "mean",
    "err_of_mean",
    "mean_err",
    "ci_lo",
    "ci_hi",
)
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
    "A gradient is the least-squares slope of the measure's first series (a curve column) "
    "against x over analysis.strain_window; its series named 'thermo', where it has one, is "
    "reported beside it as gradient_thermo; the next series are used only when the first has "
    "fewer than 3 points in the window (the series column says which). What each series is: "
    "the measure's doc."
)


def curves_archive(
    samples: pd.DataFrame, curves: dict[str, pd.DataFrame], units: dict[str, str] | None = None
) -> bytes:
    """The loading curve of every sample of ``samples``, one CSV with its ``run_id``, ``rule``,
    ``h`` and ``seed`` (and swept keys) first, rows in the order of ``samples.csv``, curve
    columns named with their ``units`` (:func:`cgscale.stats.columns.curve_units`);
    gzip-compressed with a zero time stamp, so that the same curves give the same bytes."""
    keys = [c for c in ("run_id", "rule", "h", "seed") if c in samples.columns]
    keys += [c for c in samples.columns if "." in c]  # swept keys (dotted), if any
    frames = []
    for row in samples[keys].to_dict("records"):
        curve = curves.get(str(row["run_id"]))
        if curve is None:
            continue
        head = pd.DataFrame({k: [row[k]] * len(curve) for k in keys})
        frames.append(pd.concat([head, curve.reset_index(drop=True)], axis=1))
    table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=keys)
    table = with_units(table, units or {})
    text = table.to_csv(index=False, float_format="%.12g", lineterminator="\n")
    return gzip.compress(text.encode(), mtime=0)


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
    return number_or_dash(value, spec)


def table3_markdown(table: pd.DataFrame, settings: cs.Settings, notes: list[str]) -> str:
    """Table 3 as Markdown: one row per rule and h, a column per sample count."""
    m = settings.measure
    lines = [
        f"# Table 3: {m.name}",
        "",
        f"Measure: {m.name} (quantity {m.quantity}, {m.level} level, {m.convention}); window "
        f"[{settings.window[0]:g}, {settings.window[1]:g}]; theory = lambda(h) x mean h = 1 "
        "value.",
        *([f"{m.doc}"] if m.doc else []),
        "",
    ]
    for rule in sorted(set(table["rule"])):
        lines.append(f"- rule {rule}: {m.describe(rule)}")
    lines.append("")
    head = ["rule", "h", "lambda_F", "samples", "theoretical value"]
    head += [f"average of {n}" for n in settings.sample_counts]
    rows = []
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
        rows.append(cells)
    lines += markdown_table(head, rows)
    if notes:
        lines += ["", "Notes:", ""] + [f"- {note}" for note in notes]
    return "\n".join(lines) + "\n"


def first_statepoint(campaign_dir: Path, entries: list[cs.RunEntry]) -> dict[str, Any] | None:
    """The ``statepoint.json`` of the campaign's first rendered run (None if there is none):
    what the report reads of the template the runs were rendered with."""
    for entry in entries:
        path = Path(campaign_dir) / "runs" / entry.run_id / RunDir.STATEPOINT
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(record, dict):
            return record
    return None


def particle_dimension(record: dict[str, Any] | None) -> int:
    """How many dimensions a campaign's particles fill, for the cost law: the template's
    ``run.dimension`` where it gives one, else 3 where its sample state is a cell in three
    dimensions (``state.cell`` with ``zlo`` and ``zhi``), else 2 (a monolayer); ``record``
    is a run's ``statepoint.json`` (its template and resolved state), 2 without one."""
    from cgscale.deck.expressions import evaluate
    from cgscale.deck.templates import load_template_dir
    from cgscale.errors import CgscaleError

    if record is None:
        return 2
    try:
        text = load_template_dir(Path(record["template_path"])).run.get("dimension")
    except (KeyError, TypeError, CgscaleError):
        text = None
    if text is not None:
        return int(evaluate(str(text), {}))
    cell = (record.get("state") or {}).get("cell") or {}
    return 3 if {"zlo", "zhi"} <= set(cell) else 2


def _measure_catalogue(campaign_dir: Path, entries: list[cs.RunEntry]) -> dict[str, Any]:
    """The measures the runs' template declares (from the first rendered run)."""
    for entry in entries:
        run_dir = RunDir.of(campaign_dir, entry.run_id).path
        if not (run_dir / STATEPOINT_FILE).is_file():
            continue
        measures = analysis_declarations(run_dir).get("measures")
        if isinstance(measures, dict) and measures:
            return measures
    return {}


def measures_table(per_measure: dict[str, Any]) -> pd.DataFrame:
    """Every measure's error of the mean per rule and h, at the largest sample count."""
    rows: list[dict[str, Any]] = []
    for name, record in per_measure.items():
        errors = record["errors"]
        if not errors:
            continue
        n_max = max(int(e["n"]) for e in errors)
        for e in errors:
            if int(e["n"]) != n_max:
                continue
            rows.append(
                {
                    "measure": name,
                    "quantity": record["quantity"],
                    "level": record["level"],
                    "unit": record["_value_unit"] or "1",
                    "rule": e["rule"],
                    "h": e["h"],
                    "n": e["n"],
                    "n_used": e["n_used"],
                    "theory": e["theory"],
                    "mean": e["mean_gradient"],
                    "err_of_mean": e["err_of_mean"],
                    "mean_err": e["mean_err"],
                    "ci_lo": e["ci_lo"],
                    "ci_hi": e["ci_hi"],
                }
            )
    frame = pd.DataFrame(rows, columns=list(MEASURES_COLUMNS))
    return frame.astype({"h": float}).sort_values(["measure", "rule", "h"], kind="stable")


def measures_markdown(frame: pd.DataFrame, settings: cs.Settings) -> str:
    """``measures.md``: the error of the mean of every measure per rule and h."""
    lines = [
        "# Every measure: error of the mean vs scale factor",
        "",
        f"Window [{settings.window[0]:g}, {settings.window[1]:g}]; theory = lambda(h) x mean "
        "h = 1 value (lambda = 1 for a system-level measure in mode coarse_grain); the largest "
        "sample count; mean per-sample error with its bootstrap 95 % interval beside the "
        "error of the mean.",
        "",
    ]
    head = ["measure", "level", "rule", "h", "n", "theory", "mean", "error of the mean"]
    head.append("mean per-sample error [95 % CI]")
    rows = [
        [
            r.measure,
            r.level,
            r.rule,
            f"{r.h:g}",
            r.n_used,
            _fmt(r.theory),
            _fmt(r.mean),
            _fmt(r.err_of_mean, ".4f"),
            f"{_fmt(r.mean_err, '.4f')} [{_fmt(r.ci_lo, '.4f')}, {_fmt(r.ci_hi, '.4f')}]",
        ]
        for r in frame.itertuples(index=False)
    ]
    lines += markdown_table(head, rows)
    return "\n".join(lines) + "\n"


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


def _curve_units(campaign_dir: Path, samples: pd.DataFrame) -> dict[str, str]:
    """The unit of each curve column, from the declarations of the first sample's run (one
    template per campaign); none without samples."""
    if samples.empty:
        return {}
    return curve_units(
        analysis_declarations(RunDir.of(campaign_dir, str(samples["run_id"].iloc[0])).path)
    )


@dataclass
class _Measure:
    """One measure's tables, computed (:func:`_measure_tables`), to write into any folder."""

    settings: cs.Settings
    samples: pd.DataFrame
    entries: list[cs.RunEntry]
    notes: list[str]
    record: dict[str, Any]
    tables: list[tuple[str, pd.DataFrame]]
    texts: list[tuple[str, str]]
    figures: list[tuple[str, tuple[Any, ...], dict[str, Any]]]


def _measure_tables(
    campaign_dir: Path,
    entries: list[cs.RunEntry],
    settings: cs.Settings,
    curves: dict[str, pd.DataFrame],
    *,
    states: dict[str, dict[str, Any]] | None = None,
    point: dict[str, Any] | None = None,
) -> _Measure:
    """One measure's samples, Table 3, errors, trend, rules table and the data of its figures
    4-6 (``curves`` and ``states`` filled on the way, for the next measure)."""
    samples, built, entries = cs.analyse_runs(
        campaign_dir, entries, settings, write=False, curves_cache=curves, states=states
    )
    curves.update(built)
    units = _curve_units(campaign_dir, samples)
    m = settings.measure
    unit = value_unit(m.unit, m.method, m.x, units)
    samples = cs.with_errors(samples, settings)
    table = cs.table3(samples, settings)
    errors, trends = error_tables(samples, settings)
    rules = rules_table(table, errors, entries, settings)
    notes = _notes(settings, samples, table, entries)
    bias = bias_table(samples, settings)
    fits = [
        hmax_fit(samples, settings, settings.tolerance, rule)
        for rule in sorted(set(samples["rule"]))
    ]
    tables = [
        (name, with_gradient_units(frame, unit))
        for name, frame in (
            ("samples.csv", samples),
            ("table3.csv", table),
            ("errors.csv", errors),
            ("trend.csv", trends),
            ("rules.csv", rules),
            ("bias.csv", bias),
        )
    ]
    texts = [
        ("table3.md", table3_markdown(table, settings, notes)),
        ("rules.md", rules_markdown(rules, entries, settings)),
    ]
    used = {run_id: curves[run_id] for run_id in samples["run_id"]}
    figures = [
        ("fig4_force_strain", (samples, used, settings), {"x_unit": units.get(m.x, "-")}),
        ("fig5_error_vs_scale", (errors, trends, settings), {}),
        ("fig6_variance_vs_scale", (errors, settings), {}),
        ("fig_rules_error_vs_scale", (rules, settings), {}),
        ("fig_bias_vs_scale", (bias, settings), {}),
    ]
    record = {
        "name": m.name,
        "quantity": m.quantity,
        "level": m.level,
        "convention": m.convention,
        "unit": m.unit,
        "doc": m.doc,
        "factor": {r: m.factor_text(r) for r in sorted(set(settings.rules) | set(samples["rule"]))},
        "samples": _records(samples),
        "table3": _records(table),
        "errors": _records(errors),
        "trend": _records(trends),
        "rules": _records(rules),
        "bias": _records(bias),
        "h_max": [{**_records(pd.DataFrame([f]))[0], "point": dict(point or {})} for f in fits],
        "notes": list(notes),  # as computed: the caller may add to ``notes``
        # for the h_max figure: every sample's signed error and the residuals of each fit
        "_points": samples.assign(e=signed_errors(samples, settings))[["rule", "h", "e"]],
        "_residuals": {f["rule"]: residuals(samples, settings, f) for f in fits},
        "_fits": fits,
        "_value_unit": unit,
    }
    return _Measure(settings, samples, entries, notes, record, tables, texts, figures)


def _write_measure(measure: _Measure, out: Path) -> list[Path]:
    """The measure's tables written into ``out``; their paths."""
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    for name, frame in measure.tables:
        write_csv(frame, out / name)
        files.append(out / name)
    for name, text in measure.texts:
        write_text(out / name, text)
        files.append(out / name)
    return files


def _draw_measure(
    measure: _Measure, out: Path, drawing: Drawing | None, copy_to: Path | None = None
) -> list[Path]:
    """The measure's figures queued on ``drawing`` (to be drawn into ``out`` and copied into
    ``copy_to`` too); their paths (none without a drawing)."""
    if drawing is None:
        return []
    return [
        drawing.draw(figure, *args, out / f"{figure}.png", copy_to=copy_to, **kwargs)
        for figure, args, kwargs in measure.figures
    ]


def _build_report(
    campaign_dir: Path,
    results: Path,
    *,
    measure: str | None = None,
    window: tuple[float, float] | None = None,
    sample_counts: tuple[int, ...] | None = None,
    series: str | None = None,
    figures: bool = True,
    only: set[str] | None = None,
    point: dict[str, Any] | None = None,
    drawing: Drawing | None = None,
) -> ReportSummary:
    """Build the results of ``campaign_dir`` into ``results`` (and every run's ``curve.csv``).

    ``measure`` (default: the template's first) is the primary measure, whose tables are
    written at the top of ``results/``; every measure the template declares gets the same
    tables and figures under ``results/measures/<name>/``. ``window`` and ``sample_counts``
    override the campaign's; ``series`` names the series of the primary measure to use alone.
    The figures are drawn on ``drawing`` (a :class:`Drawing` of its own if None), each as
    soon as its data is ready, and waited for before the pages that show them (a sweep
    point's: by :func:`cgscale.stats.sweep.build_swept`, which writes the pages).
    """
    if figures and drawing is None:
        with Drawing() as own:
            return _build_report(
                campaign_dir,
                results,
                measure=measure,
                window=window,
                sample_counts=sample_counts,
                series=series,
                figures=figures,
                only=only,
                point=point,
                drawing=own,
            )
    if not figures:
        drawing = None
    index = cs.load_index(campaign_dir)
    entries, extra = cs.discover_runs(campaign_dir, index)
    if only is not None:  # one sweep point: its runs alone, its own h = 1 reference
        entries = [e for e in entries if e.run_id in only]
        extra = []
    catalogue = _measure_catalogue(campaign_dir, entries)
    settings = cs.settings_from(
        index,
        measure=measure,
        window=window,
        sample_counts=sample_counts,
        series=series,
        measures=catalogue,
    )
    mode = str(index["spec"].get("mode") or "coarse_grain")
    record = first_statepoint(campaign_dir, entries)
    dimension = particle_dimension(record)
    cost = cost_table(
        entries,
        mode=mode,
        rules=settings.rules,
        scale_factors=settings.scale_factors,
        dimension=dimension,
    )
    curves: dict[str, pd.DataFrame] = {}
    states: dict[str, dict[str, Any]] = {}
    primary = _measure_tables(campaign_dir, entries, settings, curves, states=states, point=point)
    samples, analysed, notes = primary.samples, primary.entries, primary.notes
    if samples.empty:
        raise NothingToReport(campaign_dir, [e.status for e in analysed])
    # Every table computed first, each figure queued as soon as its data is ready (the
    # workers draw while the rest is computed); the files are written after, in order.
    top: list[Path] = []  # the figures of the top of results/, in the order they are listed
    state = state_table(samples, states)
    if drawing is not None:
        top.append(drawing.draw("fig_cost_vs_scale", cost, results / "fig_cost_vs_scale.png"))
        top.append(drawing.draw("fig_state_vs_scale", state, results / "fig_state_vs_scale.png"))
    windows = window_scan(samples, curves, settings)
    if drawing is not None:
        draw_windows(windows, settings, results, drawing)
    measures: dict[str, _Measure] = {}
    figures_of: dict[str, list[Path]] = {}
    for name in catalogue:
        other = cs.settings_from(
            index,
            measure=name,
            window=window,
            sample_counts=sample_counts,
            series=settings.series if name == settings.measure.name else None,
            measures=catalogue,
        )
        # the primary measure's tables are computed once (the same settings, the same tables)
        measures[name] = (
            primary
            if other == settings
            else _measure_tables(campaign_dir, entries, other, curves, states=states, point=point)
        )
        copy_to = results if name == settings.measure.name else None
        folder = results / MEASURES_DIR / name
        figures_of[name] = _draw_measure(measures[name], folder, drawing, copy_to)
    per_measure = {name: m.record for name, m in measures.items()}
    hmax = pd.DataFrame(
        [f for record in per_measure.values() for f in record["_fits"]],
        columns=list(HMAX_COLUMNS),
    )
    overview = measures_table(per_measure)
    if drawing is not None:
        path = results / "fig_measures_error_vs_scale.png"
        measures_figure = drawing.draw("fig_measures_error_vs_scale", overview, path)
        panels = [
            (name, r["_points"], r["_fits"], r["_residuals"]) for name, r in per_measure.items()
        ]
        top.insert(2, drawing.draw("fig_hmax", panels, results / "fig_hmax.png"))
        top.append(measures_figure)

    files = _write_measure(primary, results)
    units = _curve_units(campaign_dir, samples)
    for run_id, curve in curves.items():
        write_curve(RunDir.of(campaign_dir, run_id).path, curve, units)
    write_bytes(results / CURVES_ARCHIVE, curves_archive(samples, curves, units))
    files.append(results / CURVES_ARCHIVE)
    for run_id, run_state in states.items():
        if "error" not in run_state:
            write_state(RunDir.of(campaign_dir, run_id).path, run_state)
    basis = next((str(v.get("porosity_basis")) for v in states.values() if "error" not in v), "-")
    write_csv(state, results / "state.csv")
    porosity_by = ((record or {}).get("state") or {}).get("porosity")
    write_text(results / "state.md", state_markdown(state, basis, porosity_by))
    files += [results / "state.csv", results / "state.md"]
    files += write_window_tables(windows, settings, results, figures=drawing is not None)
    unrecorded = sorted(k for k, v in states.items() if "error" in v)
    if unrecorded:
        notes.append(
            f"{len(unrecorded)} runs without a recorded sample state (state columns empty): "
            + states[unrecorded[0]]["error"]
        )
    for name, computed in measures.items():
        files += _write_measure(computed, results / MEASURES_DIR / name) + figures_of[name]
    write_csv(cost, results / "cost.csv")
    files.append(results / "cost.csv")
    planned: dict[tuple[str, float], int] = {}
    for entry in analysed:
        planned[(entry.rule, entry.h)] = planned.get((entry.rule, entry.h), 0) + 1
    write_text(results / "cost.md", cost_markdown(cost, planned, dimension))
    files.append(results / "cost.md")
    write_csv(hmax, results / "hmax.csv")
    write_text(results / "hmax.md", hmax_markdown(hmax))
    files += [results / "hmax.csv", results / "hmax.md"]
    write_csv(overview, results / "measures.csv")
    write_text(results / "measures.md", measures_markdown(overview, settings))
    files += [results / "measures.csv", results / "measures.md"]

    used = tuple(samples["run_id"])
    excluded = tuple(e for e in analysed if e.status != "done")
    summary = {
        "cgscale_version": __version__,
        "campaign": str(index.get("campaign", campaign_dir.name)),
        "measure": {
            k: primary.record[k] for k in ("name", "quantity", "level", "convention", "factor")
        },
        "strain_window": list(settings.window),
        "sample_counts": list(settings.sample_counts),
        "force_series": settings.series or "first declared",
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
            "planned": len(analysed),
            "used": sorted(used),
            "excluded": [e.to_json() for e in excluded],
            "not_in_campaign_json": extra,
        },
        **{k: primary.record[k] for k in ("samples", "table3", "errors", "trend", "rules")},
        "cost": _records(cost),
        "state": {"porosity_basis": basis, "table": _records(state)},
        "measures": {
            name: {k: v for k, v in record.items() if k != "samples" and not k.startswith("_")}
            for name, record in per_measure.items()
        },
        "h_max": [f for record in per_measure.values() for f in record["h_max"]],
        "tolerance": settings.tolerance,
        "notes": notes,
    }
    write_text(
        results / "summary.json",
        json.dumps(summary, indent=2, sort_keys=True, allow_nan=False) + "\n",
    )
    files.append(results / "summary.json")
    if drawing is not None:
        # the primary measure's figures, copied here once drawn (by _write_measure)
        for name in (
            "fig4_force_strain.png",
            "fig5_error_vs_scale.png",
            "fig6_variance_vs_scale.png",
            "fig_rules_error_vs_scale.png",
            "fig_bias_vs_scale.png",
            "fig_bias_vs_scale.svg",
        ):
            files.append(results / name)
        files += top
    if point is None:  # one page per campaign (a swept one: at its top, by build_swept)
        if drawing is not None:
            drawing.wait()
        files += write_pages(summary["campaign"], results)
    return ReportSummary(
        campaign=summary["campaign"],
        results_dir=results,
        measure=settings.measure.name,
        used=used,
        excluded=excluded,
        files=tuple(files),
        notes=tuple(notes),
    )
