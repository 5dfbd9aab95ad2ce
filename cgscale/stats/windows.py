"""The primary measure's bias against the end of the strain window, for every window.

A gradient's window is an analysis choice, and a window chosen after seeing the answer is a
forking path. So the report computes the answer for every window the runs' curves allow and
shows it beside the campaign's own: for each series of the primary measure (``thermo``,
``dump``...) and each end of the window at a point of that series (the window's start is the
campaign's), every run's gradient over [start, end] by least squares, then per rule the line
e = a (h - 1) with its delta-method interval (the h = 1 reference counted,
:mod:`cgscale.stats.bias_model`; no bootstrap, to keep a scan of a hundred windows cheap)
and the signed bias at the largest h with the reference's uncertainty. A window with fewer
than :data:`cgscale.stats.curve.MIN_POINTS` points in a run leaves that run out.

Written as ``windows.csv``, ``windows.md`` and ``fig_windows.png`` / ``.svg``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from cgscale.stats.bias import study_h_max
from cgscale.stats.bias_model import Study, t_quantile
from cgscale.stats.campaign import Settings, is_reference
from cgscale.stats.curve import MIN_POINTS, WINDOW_TOLERANCE
from cgscale.stats.markdown import number_or_dash
from cgscale.stats.markdown import table as markdown_table

if TYPE_CHECKING:
    from cgscale.stats.drawing import Drawing

WINDOW_COLUMNS = (
    "rule",
    "series",
    "window_lo",
    "window_hi",
    "campaign_window",
    "n",
    "points_median",
    "slope",
    "slope_se",
    "slope_lo",
    "slope_hi",
    "h_max",
    "h_max_lower",
    "h_largest",
    "bias_largest",
    "bias_largest_lo",
    "bias_largest_hi",
)


def _prefix_fits(x: np.ndarray, y: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Least-squares slopes of y on x over the first ``k`` points, for every k of ``counts``
    (prefix sums about the first point, so the cancellation is that of the data's spread)."""
    dx, dy = x - x[0], y - y[0]
    sx = np.concatenate([[0.0], np.cumsum(dx)])
    sy = np.concatenate([[0.0], np.cumsum(dy)])
    sxx = np.concatenate([[0.0], np.cumsum(dx * dx)])
    sxy = np.concatenate([[0.0], np.cumsum(dx * dy)])
    k = counts.astype(np.float64)
    c = np.minimum(counts, x.size)
    with np.errstate(invalid="ignore", divide="ignore"):
        den = k * sxx[c] - sx[c] ** 2
        slope = (k * sxy[c] - sx[c] * sy[c]) / den
    return np.where((counts >= MIN_POINTS) & (den > 0), slope, np.nan)


def _series_points(
    curve: pd.DataFrame, x: str, column: str, start: float
) -> tuple[np.ndarray, np.ndarray]:
    """The (x, y) points of one series from ``start`` on, sorted by x."""
    if column not in curve.columns or x not in curve.columns:
        return np.empty(0), np.empty(0)
    xs = curve[x].to_numpy(np.float64)
    ys = curve[column].to_numpy(np.float64)
    keep = np.isfinite(xs) & np.isfinite(ys) & (xs >= start - WINDOW_TOLERANCE)
    xs, ys = xs[keep], ys[keep]
    order = np.argsort(xs, kind="stable")
    return xs[order], ys[order]


def window_ends(points: list[np.ndarray], campaign_end: float) -> np.ndarray:
    """Every end a window can have: the x of each point of the series in the run with the
    fewest points, from where every run has :data:`MIN_POINTS` points on, and the
    campaign's own end if every run has them by then."""
    sizes = [p.size for p in points]
    if not sizes or min(sizes) < MIN_POINTS:
        return np.empty(0)
    first = max(float(p[MIN_POINTS - 1]) for p in points)  # every run has enough from here
    fewest = points[int(np.argmin(sizes))]
    ends = fewest[fewest >= first - WINDOW_TOLERANCE]
    if first - WINDOW_TOLERANCE <= campaign_end:
        ends = np.append(ends, campaign_end)
    return np.unique(np.append(ends, first))


def window_scan(
    samples: pd.DataFrame, curves: Mapping[str, pd.DataFrame], settings: Settings
) -> pd.DataFrame:
    """Per rule, series and window end: the slope with its interval, h_max and the bias at
    the largest h (:data:`WINDOW_COLUMNS`); empty unless the measure is a gradient."""
    measure = settings.measure
    if measure.method != "gradient" or measure.window is not None:
        return pd.DataFrame(columns=list(WINDOW_COLUMNS))
    start, campaign_end = settings.window
    runs = samples[samples["run_id"].isin(list(curves))]
    runs = runs[["run_id", "rule", "h"]].reset_index(drop=True)
    rows: list[dict[str, Any]] = []
    for series, column in measure.series.items():
        points = [_series_points(curves[r], measure.x, column, start) for r in runs["run_id"]]
        ends = window_ends([p[0] for p in points], campaign_end)
        if not ends.size:
            continue
        values = np.full((len(runs), ends.size), np.nan)
        counts = np.zeros((len(runs), ends.size))
        for i, (xs, ys) in enumerate(points):
            if xs.size >= MIN_POINTS:
                counts[i] = np.searchsorted(xs, ends + WINDOW_TOLERANCE, side="right")
                values[i] = _prefix_fits(xs, ys, counts[i].astype(np.int64))
        for rule in sorted(set(runs["rule"])):
            mask = (runs["rule"] == rule).to_numpy()
            of_rule = runs[mask].assign(gradient=1.0)
            factor = np.array(
                [settings.measure.factor(rule, float(h)) for h in of_rule["h"]], dtype=np.float64
            )
            base = Study.of(of_rule, factor)
            for j, end in enumerate(ends):
                value = values[mask, j]
                finite = np.isfinite(value)
                study = Study(
                    value=value[finite],
                    factor=base.factor[finite],
                    h=base.h[finite],
                    reference=base.reference[finite],
                    group=base.group[finite],
                    cluster=np.arange(int(finite.sum())),
                )
                row = _window_row(study, settings, rule, float(end))
                row.update(
                    series=series,
                    campaign_end=campaign_end,
                    points_median=float(np.median(counts[mask, j])),
                )
                rows.append(row)
    table = pd.DataFrame(rows)
    if table.empty:
        return pd.DataFrame(columns=list(WINDOW_COLUMNS))
    table["window_lo"] = start
    table["campaign_window"] = np.isclose(table["window_hi"], campaign_end, rtol=1e-9, atol=0)
    return table[list(WINDOW_COLUMNS)].reset_index(drop=True)


def _window_row(study: Study, settings: Settings, rule: str, end: float) -> dict[str, Any]:
    fit = study_h_max(study, rule, settings.measure.name, settings.tolerance, bootstrap=False)
    largest = float(study.h.max()) if study.h.size else math.nan
    row: dict[str, Any] = {
        "rule": rule,
        "window_hi": end,
        "n": int(study.value.size),
        **{k: fit[k] for k in ("slope", "slope_se", "slope_lo", "slope_hi", "h_max")},
        "h_max_lower": fit["h_max_lower"],
        "h_largest": largest,
        "bias_largest": math.nan,
        "bias_largest_lo": math.nan,
        "bias_largest_hi": math.nan,
    }
    if not math.isfinite(largest) or is_reference(largest) or not study.reference.any():
        return row
    e = study.errors()
    at = e[study.h == largest]
    ref = study.value[study.reference]
    if at.size < 2 or ref.size < 2:
        return row
    bias = float(at.mean())
    v_h = float(at.var(ddof=1)) / at.size
    v_1 = (1.0 + bias) ** 2 * float(ref.var(ddof=1)) / ref.size / float(ref.mean()) ** 2
    dof = (v_h + v_1) ** 2 / (v_h**2 / (at.size - 1) + v_1**2 / (ref.size - 1))
    half = t_quantile(dof) * math.sqrt(v_h + v_1)
    row.update(bias_largest=bias, bias_largest_lo=bias - half, bias_largest_hi=bias + half)
    return row


def windows_markdown(frame: pd.DataFrame, settings: Settings) -> str:
    """``windows.md``: every window and series the scan computed."""
    f = number_or_dash
    unit = settings.measure.x
    lines = [
        f"# {settings.measure.name}: the answer against the end of the window",
        "",
        f"Every window [{settings.window[0]:g}, end] of {unit} the runs' curves allow, for "
        "every series of the measure: each run's gradient by least squares over the window, "
        "then the line e = a (h - 1) with its 95 % delta-method interval (the h = 1 "
        "reference's uncertainty counted) and the signed bias at the largest h with the "
        "reference's uncertainty. '*': the campaign's own window. No window is chosen here; "
        "the campaign's is the one its analysis keys named before the runs.",
        "",
    ]
    head = ["rule", "series", "window end", "samples", "points (median)", "slope a [95 %]"]
    head += ["h_max", "h_max_lower", "bias at largest h [95 %]"]
    rows = [
        [
            r.rule,
            r.series,
            f"{r.window_hi:.6g}" + (" *" if r.campaign_window else ""),
            r.n,
            f"{r.points_median:g}",
            f"{f(r.slope, '+.4f')} [{f(r.slope_lo, '+.4f')}, {f(r.slope_hi, '+.4f')}]",
            f(r.h_max, ".2f"),
            f(r.h_max_lower, ".2f"),
            f"h = {f(r.h_largest, 'g')}: {f(r.bias_largest, '+.4f')} "
            f"[{f(r.bias_largest_lo, '+.4f')}, {f(r.bias_largest_hi, '+.4f')}]",
        ]
        for r in frame.itertuples(index=False)
    ]
    lines += markdown_table(head, rows)
    return "\n".join(lines) + "\n"


def write_windows(
    samples: pd.DataFrame,
    curves: Mapping[str, pd.DataFrame],
    settings: Settings,
    out: Path,
    *,
    figures: bool = True,
    drawing: Drawing | None = None,
) -> list[Path]:
    """Scan every window and write ``windows.csv``, ``windows.md`` (and the figure: queued on
    ``drawing`` if given, else drawn here) into ``out``; nothing when the primary measure is
    not a gradient."""
    table = window_scan(samples, curves, settings)
    if drawing is not None:
        draw_windows(table, settings, out, drawing)
    elif figures and not table.empty:
        from cgscale.stats.figures import fig_windows

        fig_windows(table, settings, out / "fig_windows.png")
    return write_window_tables(table, settings, out, figures=figures or drawing is not None)


def draw_windows(table: pd.DataFrame, settings: Settings, out: Path, drawing: Drawing) -> None:
    """Queue the figure of a :func:`window_scan` (none for an empty one)."""
    if not table.empty:
        drawing.draw("fig_windows", table, settings, out / "fig_windows.png")


def write_window_tables(
    table: pd.DataFrame, settings: Settings, out: Path, *, figures: bool
) -> list[Path]:
    """``windows.csv`` and ``windows.md`` of a :func:`window_scan` in ``out``; their paths and
    (``figures``) the figure's."""
    from cgscale.stats.curve import write_csv, write_text

    if table.empty:
        return []
    write_csv(table, out / "windows.csv")
    write_text(out / "windows.md", windows_markdown(table, settings))
    files = [out / "windows.csv", out / "windows.md"]
    return files + ([out / "fig_windows.png"] if figures else [])
