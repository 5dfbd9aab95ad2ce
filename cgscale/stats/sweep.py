"""The report of a swept campaign: one study per sweep point, and the tables side by side.

Every point is reported on its own into ``results/points/<label>/`` (all the files of an
unswept campaign, its theory values from its own h = 1 samples); the top of ``results/``
holds every table of every point concatenated (``curves.csv.gz`` too), with one column per
swept key named by the dotted key (``material.friction``) in front, and ``summary.json``
lists the points, their folders and every h_max with its point.
"""

from __future__ import annotations

import gzip
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from cgscale import __version__
from cgscale.spec.sweep import label
from cgscale.stats.curve import write_csv, write_text
from cgscale.stats.errors import NothingToReport

POINTS_DIR = "points"
#: every loading curve, as an unswept campaign's (cgscale.stats.report.CURVES_ARCHIVE)
CURVES = "curves.csv.gz"
#: Tables set side by side across points, with the point's keys in front.
COMBINED = (
    "samples.csv",
    "table3.csv",
    "errors.csv",
    "trend.csv",
    "rules.csv",
    "bias.csv",
    "hmax.csv",
    "state.csv",
    "windows.csv",
    "measures.csv",
    "cost.csv",
)


def _combined_curves(
    summaries: list[tuple[dict[str, Any], Any, Path]], keys: list[str]
) -> bytes | None:
    """Every point's ``curves.csv.gz`` in one, the point's keys in front (gzip without a time
    stamp: the same curves give the same bytes); None where no point has curves."""
    frames = []
    for point, _, folder in summaries:
        path = folder / CURVES
        if not path.is_file():
            continue
        frame = pd.read_csv(path)
        for position, key in enumerate(keys):
            frame.insert(position, key, point.get(key))
        frames.append(frame)
    if not frames:
        return None
    text = pd.concat(frames, ignore_index=True).to_csv(
        index=False, float_format="%.12g", lineterminator="\n"
    )
    return gzip.compress(text.encode(), mtime=0)


POOLED_CSV = "hmax_pooled.csv"
POOLED_MD = "hmax_pooled.md"
POOLED_NOTE = (
    "# h_max(eps) pooled over the sweep points\n\n"
    "Every point's samples in one fit, each divided by its own point's h = 1 mean; the points "
    "share their seeds (and so, where the swept key does not change the packing, their "
    "packings), so the bootstrap resamples whole seeds with all their samples at every point "
    "(a cluster bootstrap). The answer averaged over the swept values: each point's own is in "
    "hmax.csv.\n"
)


def _pooled_hmax(summaries: list[tuple[dict[str, Any], Any, Path]]) -> pd.DataFrame | None:
    """h_max of every measure and rule over all points (cluster bootstrap by seed), or None
    with fewer than two points."""
    from cgscale.stats.bias import HMAX_COLUMNS, study_h_max
    from cgscale.stats.bias_model import Study

    if len(summaries) < 2:
        return None
    first = summaries[0][2] / "measures"
    if not first.is_dir():
        return None
    rows = []
    for measure in sorted(p.name for p in first.iterdir() if p.is_dir()):
        frames = []
        tolerance = 0.05
        for point, _, folder in summaries:
            where = folder / "measures" / measure
            if not (where / "samples.csv").is_file() or not (where / "table3.csv").is_file():
                continue
            samples = pd.read_csv(where / "samples.csv")
            table = pd.read_csv(where / "table3.csv")
            value = next(
                c
                for c in samples.columns
                if c.startswith("gradient") and not c.startswith(("gradient_se", "gradient_thermo"))
            )
            lam = {(r.rule, float(r.h)): float(r.lambda_F) for r in table.itertuples()}
            frame = samples[["rule", "h", "seed"]].assign(
                gradient=samples[value],
                factor=[
                    lam.get((r, float(h)), float("nan"))
                    for r, h in zip(samples["rule"], samples["h"], strict=True)
                ],
                point=label(point),
            )
            frames.append(frame)
            hmax = folder / "hmax.csv"
            if hmax.is_file():
                tolerance = float(pd.read_csv(hmax)["tolerance"].iloc[0])
        if len(frames) < 2:
            continue
        pooled = pd.concat(frames, ignore_index=True)
        for rule, group in pooled.groupby("rule", sort=True):
            study = Study.of(
                group, group["factor"].to_numpy(float), reference="point", cluster="seed"
            )
            rows.append(study_h_max(study, str(rule), measure, tolerance))
    return pd.DataFrame(rows, columns=list(HMAX_COLUMNS)) if rows else None


def _json_rows(frame: pd.DataFrame) -> list[dict[str, Any]]:
    from cgscale.stats.build import _records

    return _records(frame)


def sweep_points(index: dict[str, Any]) -> list[dict[str, Any]]:
    """The sweep points of a campaign's runs, in order; ``[]`` for an unswept campaign."""
    seen: list[dict[str, Any]] = []
    for run in index.get("runs") or []:
        point = run.get("point") or {}
        if point and point not in seen:
            seen.append(point)
    return seen


def build_swept(
    campaign_dir: Path,
    results: Path,
    points: list[dict[str, Any]],
    build_one: Callable[..., Any],
    options: dict[str, Any],
) -> Any:
    """Report every point into ``results/points/<label>/``, then combine their tables; the
    figures of every point are drawn together (:class:`cgscale.stats.drawing.Drawing`)."""
    from cgscale.stats.drawing import Drawing

    if not options.get("figures", True):
        return _build_swept(campaign_dir, results, points, build_one, options, None)
    with Drawing() as drawing:
        return _build_swept(campaign_dir, results, points, build_one, options, drawing)


def _build_swept(
    campaign_dir: Path,
    results: Path,
    points: list[dict[str, Any]],
    build_one: Callable[..., Any],
    options: dict[str, Any],
    drawing: Any,
) -> Any:
    from cgscale.stats import campaign as cs

    index = cs.load_index(campaign_dir)
    keys = list(dict.fromkeys(k for p in points for k in p))
    summaries: list[tuple[dict[str, Any], Any, Path]] = []
    skipped: list[str] = []
    for point in points:
        only = {str(r["run_id"]) for r in index["runs"] if (r.get("point") or {}) == point}
        folder = results / POINTS_DIR / label(point)
        try:
            summaries.append(
                (
                    point,
                    build_one(
                        campaign_dir, folder, only=only, point=point, drawing=drawing, **options
                    ),
                    folder,
                )
            )
        except NothingToReport:
            skipped.append(label(point))
    if not summaries:
        raise NothingToReport(campaign_dir, ["no sweep point has a finished run"])
    files: list[Path] = [f for _, s, _ in summaries for f in s.files]
    for name in COMBINED:
        frames = []
        for point, _, folder in summaries:
            path = folder / name
            if not path.is_file():
                continue
            try:
                frame = pd.read_csv(path)
            except pd.errors.EmptyDataError:
                continue
            for position, key in enumerate(keys):
                frame.insert(position, key, point.get(key))
            frames.append(frame)
        if frames:
            write_csv(pd.concat(frames, ignore_index=True), results / name)
            files.append(results / name)
    curves = _combined_curves(summaries, keys)
    if curves is not None:
        (results / CURVES).write_bytes(curves)
        files.append(results / CURVES)
    if drawing is not None and (results / "bias.csv").is_file():
        bias = pd.read_csv(results / "bias.csv")
        path = results / "fig_points_bias_vs_scale.png"
        files.append(drawing.draw("fig_points_bias", bias, keys, path))
    pooled = _pooled_hmax(summaries)
    if pooled is not None:
        from cgscale.stats.bias import hmax_markdown

        write_csv(pooled, results / POOLED_CSV)
        write_text(results / POOLED_MD, POOLED_NOTE + hmax_markdown(pooled).split("\n", 1)[1])
        files += [results / POOLED_CSV, results / POOLED_MD]
    per_point = []
    h_max = []
    for point, summary, folder in summaries:
        data = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        per_point.append(
            {
                "point": point,
                "directory": str(folder.relative_to(results)),
                "runs_used": len(summary.used),
            }
        )
        h_max += data.get("h_max") or []
    top = {
        "cgscale_version": __version__,
        "campaign": str(index.get("campaign", campaign_dir.name)),
        "swept_keys": keys,
        "points": per_point,
        "points_without_runs": skipped,
        "h_max": h_max,
        "h_max_pooled": [] if pooled is None else _json_rows(pooled),
    }
    write_text(
        results / "summary.json", json.dumps(top, indent=2, sort_keys=True, allow_nan=False) + "\n"
    )
    files.append(results / "summary.json")
    from cgscale.stats.page import write_pages

    if drawing is not None:
        drawing.wait()
    files += write_pages(top["campaign"], results)
    first = summaries[0][1]
    notes = tuple(f"sweep point {s} has no finished run" for s in skipped)
    from dataclasses import replace

    return replace(
        first,
        results_dir=results,
        used=tuple(u for _, s, _ in summaries for u in s.used),
        excluded=tuple(e for _, s, _ in summaries for e in s.excluded),
        files=tuple(files),
        notes=(*notes, *first.notes),
    )
