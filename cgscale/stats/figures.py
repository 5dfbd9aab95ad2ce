"""Figures 4-6 of the paper from the statistics tables (matplotlib, Agg, fixed style).

Each figure is drawn once per file: its margins are set from the sizes of its labels
(:func:`_layout`, no layout pass that draws the figure first, as ``tight_layout`` does), its
PNG and SVG are each one draw. :class:`cgscale.stats.drawing.Drawing` calls these functions
in worker processes, which set the style once (:func:`use_style`); called in any other
process a figure sets it for itself and leaves the caller's ``rcParams`` as they were.
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path

import matplotlib
import matplotlib.style
import numpy as np
import pandas as pd
from matplotlib import ticker
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from cgscale.stats.bias_model import slope_range
from cgscale.stats.campaign import Settings, is_reference

STYLE = {
    "figure.dpi": 100,
    "savefig.dpi": 120,
    "font.size": 9,
    "font.family": "DejaVu Sans",
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.0,
    # titles at the top of their axes (no ticks up there): matplotlib then does not measure
    # every tick label of the figure again to place them
    "axes.titley": 1.0,
}
#: SVG ids from a fixed salt, so reruns give the same bytes.
SVG_STYLE = {"svg.hashsalt": "cgscale"}
#: PNG metadata: no software version or date, so reruns give the same bytes.
METADATA = {"Software": None}
#: zlib level of the PNGs: 3 compresses as fast as 1 and 3 % larger than the default 6,
#: which takes 1.7 times as long (the report's 30 PNGs)
PNG_OPTIONS = {"compress_level": 3}
#: Points of the strain grid on which the h = 1 mean curve is taken for the theory markers.
THEORY_POINTS = 11

_style_set = False


def use_style() -> None:
    """Set the figures' style in this process's ``rcParams`` for good (a worker process of
    :class:`~cgscale.stats.drawing.Drawing`): the figures then skip setting it each time."""
    global _style_set
    matplotlib.style.use("default")
    matplotlib.rcParams.update({**STYLE, **SVG_STYLE})
    _style_set = True


@contextlib.contextmanager
def _style() -> Iterator[None]:
    """The figures' style for one figure, unless :func:`use_style` set it for the process."""
    if _style_set:
        yield
        return
    with matplotlib.style.context("default"), matplotlib.rc_context(STYLE):
        yield


def _save(fig: Figure, path: Path) -> Path:
    """Save through the Agg canvas (no pyplot: no global figure state)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png", metadata=METADATA, pil_kwargs=PNG_OPTIONS)
    return path


#: SVG metadata: no date, so reruns give the same bytes.
SVG_METADATA = {"Date": None, "Creator": None}


#: The figures written as a PNG and an SVG (by :func:`_save_png_svg`).
PNG_AND_SVG = frozenset({"fig_bias_vs_scale", "fig_points_bias", "fig_hmax", "fig_windows"})
#: What :func:`_save_png_svg` writes: both, or one (a worker drawing the PNG of a figure
#: while another draws its SVG: :class:`~cgscale.stats.drawing.Drawing`).
_formats: tuple[str, ...] = ("png", "svg")


@contextlib.contextmanager
def only(*formats: str) -> Iterator[None]:
    """Figures drawn in this block write only ``formats`` of their PNG and SVG."""
    global _formats
    before, _formats = _formats, tuple(formats)
    try:
        yield
    finally:
        _formats = before


def _save_png_svg(fig: Figure, path: Path) -> Path:
    """The PNG at ``path`` and a vector SVG beside it (same name, ``.svg``)."""
    if "png" in _formats:
        _save(fig, path)
    if "svg" in _formats:
        path.parent.mkdir(parents=True, exist_ok=True)
        with contextlib.nullcontext() if _style_set else matplotlib.rc_context(SVG_STYLE):
            fig.savefig(path.with_suffix(".svg"), format="svg", metadata=SVG_METADATA)
    return path


# ------------------------------------------------------------------ margins without a draw

#: Heights of one line of text in units of its font size, as matplotlib measures them in
#: DejaVu Sans: digits (tick labels), and words with brackets or descenders (axis labels); a
#: title stands on its baseline, the cap height above it.
_DIGITS_LINE, _WORDS_LINE, _CAP = 1.05, 1.15, 0.8
#: Text is drawn at whole pixels (hinted): a little wider than its advance widths.
_HINTING = 1.05


@functools.lru_cache(maxsize=1)
def _font():  # the FT2Font of the style's font: an instance of its own, not matplotlib's
    from matplotlib import font_manager
    from matplotlib.ft2font import FT2Font

    return FT2Font(font_manager.findfont(font_manager.FontProperties()))


@functools.lru_cache(maxsize=512)
def _advance(char: str) -> float:
    """The advance width of ``char`` in em (its font's, kerning left out)."""
    font = _font()
    font.set_size(100.0, 72.0)  # 100 pt at 72 dpi: an advance of 1 pt = 1 % of an em
    return font.load_char(ord(char)).linearHoriAdvance / 65536.0 / 100.0


def _width(text: str, size: float) -> float:
    """The width in points of one line of plain text (mathtext: its characters, roughly)."""
    if "$" in text:
        text = text.replace("\\mathdefault", "").translate(str.maketrans("", "", "${}^_\\"))
    return _HINTING * size * sum(_advance(c) for c in text)


def _size(key: str) -> float:
    from matplotlib.font_manager import FontProperties

    return FontProperties(size=matplotlib.rcParams[key]).get_size_in_points()


def _ticks(axis: matplotlib.axis.Axis, limits: tuple[float, float]) -> list[tuple[float, str]]:
    """The major ticks the axis will label inside its view ``limits``: (location, label)."""
    lo, hi = sorted(limits)
    span = (hi - lo) * 1e-9
    locs = [x for x in axis.get_majorticklocs() if lo - span <= x <= hi + span]
    labels = axis.get_major_formatter().format_ticks(locs)
    return [(x, t) for x, t in zip(locs, labels, strict=True) if t]


def _needs(ax: Axes, width: float | None) -> dict[str, float]:
    """The room ``ax`` needs outside its box, in points, on each side (``width``: the box's
    width in points, for how far its first and last x tick labels stick out; None: by half
    their width)."""
    rc = matplotlib.rcParams
    tick = _size("xtick.labelsize")
    x_on = ax.xaxis.get_tick_params(which="major").get("labelbottom", True)
    y_on = ax.yaxis.get_tick_params(which="major").get("labelleft", True)
    x_ticks = _ticks(ax.xaxis, ax.get_xlim()) if x_on else []
    y_ticks = _ticks(ax.yaxis, ax.get_ylim()) if y_on else []
    left = rc["ytick.major.size"] + (
        rc["ytick.major.pad"] + max(_width(t, tick) for _, t in y_ticks) if y_ticks else 0.0
    )
    ylabel = ax.yaxis.label
    if ylabel.get_text():
        left += rc["axes.labelpad"] + _WORDS_LINE * ylabel.get_fontsize()
    bottom = rc["xtick.major.size"]
    if x_ticks:
        bottom += rc["xtick.major.pad"] + _DIGITS_LINE * tick
        if ax.xaxis.get_major_formatter().get_offset():
            bottom += _DIGITS_LINE * tick
    xlabel = ax.xaxis.label
    if xlabel.get_text():
        bottom += rc["axes.labelpad"] + _WORDS_LINE * xlabel.get_fontsize()
    top = 0.0
    if ax.title.get_text():
        top = rc["axes.titlepad"] + _CAP * ax.title.get_fontsize()
    if y_ticks and ax.yaxis.get_major_formatter().get_offset():
        top = max(top, _DIGITS_LINE * tick + rc["ytick.major.pad"])
    # the first and the last x tick label are centred on their ticks: what sticks out
    out = {"left": 0.0, "right": 0.0}
    to_axes = ax.transScale + ax.transLimits
    for (x, label), side in ((x_ticks[0], "left"), (x_ticks[-1], "right")) if x_ticks else ():
        half = _width(label, tick) / 2
        if width is None:
            out[side] = half
            continue
        at = float(to_axes.transform((x, 0.0))[0])
        inside = (at if side == "left" else 1.0 - at) * width
        out[side] = max(0.0, half - inside)
    return {"left": max(left, out["left"]), "right": out["right"], "bottom": bottom, "top": top}


def _layout(fig: Figure) -> None:
    """Margins and spacing from the sizes of the figure's labels, as ``tight_layout`` sets
    them (its padding: 1.08 font sizes), but from text widths alone: nothing is drawn. Twice:
    the second time with the boxes' widths the first gave (for the x tick labels at the
    boxes' ends)."""
    axes = [ax for ax in fig.axes if ax.get_subplotspec() is not None]
    if not axes:
        return
    widths: dict[int, float | None] = {id(ax): None for ax in axes}
    for _ in range(2):
        _adjust(fig, axes, widths)
        fig_width = float(fig.get_size_inches()[0]) * 72.0
        widths = {id(ax): ax.get_position().width * fig_width for ax in axes}


def _adjust(fig: Figure, axes: list[Axes], widths: dict[int, float | None]) -> None:
    grid = axes[0].get_subplotspec().get_gridspec()
    rows, cols = grid.get_geometry()
    pad = 1.08 * matplotlib.rcParams["font.size"]
    width, height = (float(v) * 72.0 for v in fig.get_size_inches())
    sides = ("left", "right", "top", "bottom")
    need = {side: [[0.0] * cols for _ in range(rows)] for side in sides}
    for ax in axes:
        spec = ax.get_subplotspec()
        for side, value in _needs(ax, widths[id(ax)]).items():
            r = spec.rowspan.start if side == "top" else spec.rowspan.stop - 1
            c = spec.colspan.start if side == "left" else spec.colspan.stop - 1
            need[side][r][c] = max(need[side][r][c], value)

    def column(side: str, c: int) -> float:
        return max(need[side][r][c] for r in range(rows))

    def row(side: str, r: int) -> float:
        return max(need[side][r][c] for c in range(cols))

    left = pad + column("left", 0)
    right = pad + column("right", cols - 1)
    top = pad + row("top", 0)
    bottom = pad + row("bottom", rows - 1)
    gap_w = max(
        (column("right", c) + column("left", c + 1) + pad for c in range(cols - 1)), default=0.0
    )
    gap_h = max((row("bottom", r) + row("top", r + 1) + pad for r in range(rows - 1)), default=0.0)
    inner_w = max(width - left - right, 1.0)
    inner_h = max(height - top - bottom, 1.0)
    # GridSpec: a gap of s points between n cells in t points is wspace = s n / (t - s (n - 1))
    wspace = gap_w * cols / max(inner_w - gap_w * (cols - 1), 1.0)
    hspace = gap_h * rows / max(inner_h - gap_h * (rows - 1), 1.0)
    fig.subplots_adjust(
        left=left / width,
        right=1.0 - right / width,
        bottom=bottom / height,
        top=1.0 - top / height,
        wspace=wspace,
        hspace=hspace,
    )


def fig_bias_vs_scale(bias: pd.DataFrame, settings: Settings, path: Path) -> Path:
    """Signed bias (mean of (G_i - G_th) / G_th) against h with its 95 % t-interval (and the
    interval including the uncertainty of the h = 1 reference), a line per rule; zero line."""
    with _style():
        fig = Figure(figsize=(5.6, 3.6))
        ax = fig.subplots()
        for i, rule in enumerate(sorted(set(bias["rule"]))):
            r = bias[bias["rule"] == rule].sort_values("h")
            lo = (r["bias"] - r["bias_lo"]).to_numpy(np.float64)
            hi = (r["bias_hi"] - r["bias"]).to_numpy(np.float64)
            ax.errorbar(
                r["h"],
                r["bias"],
                yerr=[np.nan_to_num(lo), np.nan_to_num(hi)],
                fmt="o-",
                capsize=3,
                color=_colour(i),
                label=f"{rule} (t-interval)",
            )
            tlo = (r["bias"] - r["bias_total_lo"]).to_numpy(np.float64)
            thi = (r["bias_total_hi"] - r["bias"]).to_numpy(np.float64)
            ax.errorbar(
                r["h"] + 0.01 * (i + 1),
                r["bias"],
                yerr=[np.nan_to_num(tlo), np.nan_to_num(thi)],
                fmt="none",
                capsize=2,
                color=_colour(i),
                alpha=0.4,
            )
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.set_xlabel("scale factor h [-]")
        ax.set_ylabel("signed bias (G - G_th) / G_th [-]")
        ax.set_title(f"{settings.measure.name}: signed bias vs h (95 % intervals)", fontsize=8)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
        _layout(fig)
        return _save_png_svg(fig, path)


def fig_points_bias(bias: pd.DataFrame, keys: list[str], path: Path) -> Path:
    """The primary measure's signed bias against h, a line per sweep point (and rule), with
    its 95 % t-interval; one panel per rule, one shared y axis; a zero line."""
    rules = sorted(set(bias["rule"])) if len(bias) else []
    with _style():
        fig = Figure(figsize=(4.2 * max(1, len(rules)), 3.4))
        axes = fig.subplots(1, max(1, len(rules)), squeeze=False, sharey=True)[0]
        for ax, rule in zip(axes, rules, strict=False):
            of_rule = bias[bias["rule"] == rule]
            groups = of_rule.groupby(keys, sort=False) if keys else [((), of_rule)]
            for i, (values, group) in enumerate(groups):
                values = values if isinstance(values, tuple) else (values,)
                name = ", ".join(f"{k} = {v}" for k, v in zip(keys, values, strict=True))
                r = group.sort_values("h")
                lo = np.nan_to_num((r["bias"] - r["bias_lo"]).to_numpy(np.float64))
                hi = np.nan_to_num((r["bias_hi"] - r["bias"]).to_numpy(np.float64))
                ax.errorbar(
                    r["h"],
                    r["bias"],
                    yerr=[lo, hi],
                    fmt="o-",
                    capsize=3,
                    color=_colour(i),
                    label=name,
                )
            ax.axhline(0.0, color="0.3", lw=0.8)
            ax.set_title(f"{rule}: signed bias per sweep point", fontsize=8)
            ax.set_xlabel("scale factor h [-]")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
        axes[0].set_ylabel("signed bias (G - G_th) / G_th [-]")
        _layout(fig)
        return _save_png_svg(fig, path)


def fig_hmax(
    panels: list[tuple[str, pd.DataFrame, list[dict], dict[str, pd.DataFrame]]], path: Path
) -> Path:
    """Per measure: every sample's signed error against h - 1 with the fitted line
    e = a (h - 1) and its 95 % band (the wider of the delta and bootstrap intervals, the h = 1
    reference counted), the step model e = b (dotted, with its interval) and +-eps; below it
    the mean residual of the line per h (the check of the model); each panel its own y axis."""
    with _style():
        k = max(1, len(panels))
        fig = Figure(figsize=(3.4 * k, 5.2))
        axes = fig.subplots(2, k, squeeze=False, height_ratios=[2, 1])
        for j, (name, points, fits, res) in enumerate(panels):
            top, bottom = axes[0][j], axes[1][j]
            for i, fit in enumerate(fits):
                rule = fit["rule"]
                pts = points[points["rule"] == rule]
                top.plot(pts["h"] - 1.0, pts["e"], ".", color=_colour(i), alpha=0.5)
                if math.isfinite(fit["slope"]):
                    xmax = max(float(pts["h"].max() - 1.0), 1e-9)
                    xx = np.linspace(0.0, xmax * 1.1, 20)
                    lo, hi = slope_range(fit)
                    top.plot(xx, fit["slope"] * xx, "-", color=_colour(i), label=f"{rule}: line")
                    top.fill_between(xx, lo * xx, hi * xx, color=_colour(i), alpha=0.15)
                    step = fit.get("step_bias", math.nan)
                    if math.isfinite(step):
                        # the step model: one bias for every h > 1, with its delta interval
                        xs = np.array(
                            [max(float(pts["h"][pts["h"] > 1].min() - 1.0), 0.0), xmax * 1.1]
                        )
                        top.plot(
                            xs, [step, step], ":", color=_colour(i), lw=1.4, label=f"{rule}: step"
                        )
                        top.fill_between(
                            xs,
                            fit["step_bias_lo"],
                            fit["step_bias_hi"],
                            color=_colour(i),
                            alpha=0.08,
                            hatch="//",
                            lw=0,
                        )
                    eps = fit["tolerance"]
                    top.axhline(eps, color="0.5", ls="--", lw=0.8)
                    top.axhline(-eps, color="0.5", ls="--", lw=0.8)
                r = res.get(rule)
                if r is not None and len(r):
                    bottom.errorbar(
                        r["h"] - 1.0,
                        r["residual"],
                        yerr=np.nan_to_num(r["residual_se"].to_numpy(np.float64)),
                        fmt="o",
                        capsize=3,
                        color=_colour(i),
                    )
            top.axhline(0.0, color="0.3", lw=0.8)
            bottom.axhline(0.0, color="0.3", lw=0.8)
            top.set_title(name, fontsize=8)
            bottom.set_xlabel("h - 1 [-]")
            if top.get_legend_handles_labels()[0]:
                top.legend(fontsize=7)
        axes[0][0].set_ylabel("signed error e [-]")
        axes[1][0].set_ylabel("mean residual [-]")
        _layout(fig)
        return _save_png_svg(fig, path)


def fig_windows(table: pd.DataFrame, settings: Settings, path: Path) -> Path:
    """The primary measure's answer against the end of the strain window: the slope a of
    e = a (h - 1) (top) and the signed bias at the largest h (bottom), each with its 95 %
    interval, one line per rule and series; the campaign's window marked."""
    with _style():
        fig = Figure(figsize=(6.4, 5.6))
        top, bottom = fig.subplots(2, 1, sharex=True)
        styles = ("-", "--", ":", "-.")
        groups = list(table.groupby(["rule", "series"], sort=True))
        rules = sorted(set(table["rule"]))
        series = sorted(set(table["series"]))
        for (rule, name), group in groups:
            colour = _colour(rules.index(rule))
            ls = styles[series.index(name) % len(styles)]
            x = group["window_hi"].to_numpy(np.float64)
            for ax, (mid, lo, hi) in (
                (top, ("slope", "slope_lo", "slope_hi")),
                (bottom, ("bias_largest", "bias_largest_lo", "bias_largest_hi")),
            ):
                ax.plot(x, group[mid], ls, color=colour, label=f"{rule}, {name}")
                ax.fill_between(x, group[lo], group[hi], color=colour, alpha=0.12)
        for ax in (top, bottom):
            ax.axhline(0.0, color="0.3", lw=0.8)
            ax.axvline(settings.window[1], color="0.5", ls="--", lw=0.8)
        eps = settings.tolerance
        bottom.axhline(eps, color="0.6", ls=":", lw=0.8)
        bottom.axhline(-eps, color="0.6", ls=":", lw=0.8)
        bottom.set_xlabel(f"end of the window of {settings.measure.x} [-] (dashed: the campaign's)")
        top.set_ylabel("slope a of e = a (h - 1) [-]")
        largest = table["h_largest"].max() if len(table) else math.nan
        bottom.set_ylabel(f"signed bias at h = {largest:g} [-]")
        top.set_title(f"{settings.measure.name}: every window (95 % intervals)", fontsize=9)
        if top.get_legend_handles_labels()[0]:
            top.legend(fontsize=7)
        _layout(fig)
        return _save_png_svg(fig, path)


def _column(samples: pd.DataFrame, run_id: str, settings: Settings) -> str:
    """The curve column of the series a sample's measure was obtained from."""
    declared = settings.measure.series
    series = samples.loc[samples["run_id"] == run_id, "series"]
    name = series.iloc[0] if len(series) and series.iloc[0] in declared else None
    return declared[name] if name else next(iter(declared.values()))


def _x(settings: Settings) -> str:
    return settings.measure.x


def _curve_xy(curve: pd.DataFrame, column: str, x: str = "strain") -> tuple[np.ndarray, np.ndarray]:
    rows = curve[curve[column].notna() & curve[x].notna()]
    return rows[x].to_numpy(np.float64), rows[column].to_numpy(np.float64)


def fig4_force_strain(
    samples: pd.DataFrame,
    curves: dict[str, pd.DataFrame],
    settings: Settings,
    path: Path,
    x_unit: str = "-",
) -> Path:
    """Every sample's force-strain curve, one panel per (rule, h); theory as red circles:
    the h = 1 mean curve times lambda_F(h)."""
    rules = sorted(set(samples["rule"])) or list(settings.rules)
    hs = sorted(set(samples["h"])) or list(settings.scale_factors)
    unit = settings.measure.unit or "-"
    with _style():
        fig = Figure(figsize=(3.2 * max(1, len(hs)), 2.8 * len(rules)))
        axes = fig.subplots(len(rules), max(1, len(hs)), squeeze=False, sharex=True)
        for i, rule in enumerate(rules):
            of_rule = samples[samples["rule"] == rule]
            ref = of_rule.loc[of_rule["h"].map(is_reference).astype(bool)]
            grid, ref_mean = _reference_curve(ref, curves, settings)
            for j, h in enumerate(hs):
                ax = axes[i][j]
                group = of_rule[of_rule["h"] == h].sort_values("seed")
                for run_id in group["run_id"]:
                    x, y = _curve_xy(
                        curves[run_id], _column(samples, run_id, settings), _x(settings)
                    )
                    ax.plot(x, y, lw=0.8, alpha=0.8)
                if ref_mean is not None:
                    ax.plot(
                        grid,
                        settings.measure.factor(rule, h) * ref_mean,
                        "o",
                        mfc="none",
                        mec="red",
                        ms=4,
                        label="theory",
                    )
                    ax.legend(loc="upper left", fontsize=7)
                else:
                    ax.text(
                        0.5,
                        0.9,
                        "no h = 1 runs: no theory",
                        transform=ax.transAxes,
                        ha="center",
                        fontsize=7,
                    )
                ax.axvspan(*settings.window, color="0.9", zorder=0)
                ax.set_title(f"{rule}, h = {h:g} ({len(group)} samples)")
                ax.set_xlabel(f"{_x(settings).replace('_', ' ')} [{x_unit}]")
                if j == 0:
                    ax.set_ylabel(f"{settings.measure.name} [{unit}]")
        _layout(fig)
        return _save(fig, path)


def _reference_curve(
    ref: pd.DataFrame, curves: dict[str, pd.DataFrame], settings: Settings
) -> tuple[np.ndarray, np.ndarray | None]:
    xs = []
    for run_id in ref["run_id"]:
        xs.append(_curve_xy(curves[run_id], _column(ref, run_id, settings), _x(settings)))
    xs = [(x, y) for x, y in xs if x.size >= 2]
    if not xs:
        return np.empty(0), None
    top = min(float(x.max()) for x, _ in xs)
    bottom = max(0.0, max(float(x.min()) for x, _ in xs))
    grid = np.linspace(bottom, top, THEORY_POINTS)
    mean = np.mean([np.interp(grid, x, y) for x, y in xs], axis=0)
    return grid, mean


def _panels(settings: Settings) -> tuple[Figure, list[Axes]]:
    k = len(settings.sample_counts)
    fig = Figure(figsize=(3.4 * k, 3.0))
    axes = fig.subplots(1, k, squeeze=False)
    return fig, list(axes[0])


def fig5_error_vs_scale(
    errors: pd.DataFrame, trends: pd.DataFrame, settings: Settings, path: Path
) -> Path:
    """Mean relative error vs h, one panel per n: bootstrap CI as bars, the OLS trend."""
    with _style():
        fig, axes = _panels(settings)
        for ax, n in zip(axes, settings.sample_counts, strict=True):
            rows = errors[(errors["n"] == n) & ~errors["reference"].astype(bool)]
            used = sorted(set(rows["n_used"])) if len(rows) else []
            for rule in sorted(set(rows["rule"])):
                r = rows[rows["rule"] == rule].sort_values("h")
                y = r["mean_err"].to_numpy(np.float64)
                lo = np.nan_to_num(y - r["ci_lo"].to_numpy(np.float64))
                hi = np.nan_to_num(r["ci_hi"].to_numpy(np.float64) - y)
                ax.errorbar(r["h"], y, yerr=[lo, hi], fmt="o", capsize=3, label=rule)
                t = trends[(trends["rule"] == rule) & (trends["n"] == n)]
                if len(t) and math.isfinite(float(t["slope"].iloc[0])):
                    hh = np.array([r["h"].min(), r["h"].max()])
                    ax.plot(
                        hh,
                        float(t["intercept"].iloc[0]) + float(t["slope"].iloc[0]) * hh,
                        "--",
                        lw=0.8,
                        label=f"{rule} trend",
                    )
            if not len(rows):
                ax.text(
                    0.5,
                    0.5,
                    "no errors (no theory or no h > 1)",
                    transform=ax.transAxes,
                    ha="center",
                    fontsize=8,
                )
            note = "" if not used or used == [n] else f" (used {', '.join(map(str, used))})"
            ax.set_title(f"n = {n}{note}")
            ax.set_xlabel("scale factor h [-]")
            ax.set_ylabel("mean relative error [-]")
            if len(rows):
                ax.legend(fontsize=7)
        _layout(fig)
        return _save(fig, path)


def fig6_variance_vs_scale(errors: pd.DataFrame, settings: Settings, path: Path) -> Path:
    """Variance of the per-sample relative errors vs h, one panel per n."""
    with _style():
        fig, axes = _panels(settings)
        for ax, n in zip(axes, settings.sample_counts, strict=True):
            rows = errors[(errors["n"] == n) & ~errors["reference"].astype(bool)]
            for rule in sorted(set(rows["rule"])):
                r = rows[rows["rule"] == rule].sort_values("h")
                ax.plot(r["h"], r["var_err"], "o-", label=rule)
            if not len(rows) or rows["var_err"].isna().all():
                ax.text(
                    0.5,
                    0.5,
                    "no variance (fewer than 2 samples)",
                    transform=ax.transAxes,
                    ha="center",
                    fontsize=8,
                )
            ax.set_title(f"n = {n}")
            ax.set_xlabel("scale factor h [-]")
            ax.set_ylabel("variance of relative error [-]")
            if len(rows):
                ax.legend(fontsize=7)
        _layout(fig)
        return _save(fig, path)


def _colour(i: int) -> str:
    return f"C{i % 10}"


def _spans_decades(values: np.ndarray) -> bool:
    positive = values[np.isfinite(values) & (values > 0)]
    return positive.size >= 2 and float(positive.max() / positive.min()) >= 10.0


def fig_rules_error_vs_scale(rules: pd.DataFrame, settings: Settings, path: Path) -> Path:
    """Mean relative error vs h, one line per rule, bootstrap CI bars; log y over decades.

    h = 1 is drawn with open markers: there the "error" is the scatter of the reference
    samples about their own mean, the noise floor the errors at h > 1 are compared with.
    The rules are dodged sideways by 1 % of the h range so that their bars do not overlap.
    """
    n = max(settings.sample_counts)
    names = sorted(set(rules["rule"]))
    span = float(rules["h"].max() - rules["h"].min()) if len(rules) else 0.0
    dodge = 0.01 * (span or 1.0)
    with _style():
        fig = Figure(figsize=(5.6, 3.8))
        ax = fig.subplots()
        rows = rules[rules["mean_err"].notna()]
        for i, rule in enumerate(names):
            r = rows[rows["rule"] == rule].sort_values("h")
            if not len(r):
                continue
            x = r["h"].to_numpy(np.float64) + (i - (len(names) - 1) / 2) * dodge
            y = r["mean_err"].to_numpy(np.float64)
            lo = np.nan_to_num(y - r["ci_lo"].to_numpy(np.float64))
            hi = np.nan_to_num(r["ci_hi"].to_numpy(np.float64) - y)
            ref = r["reference"].astype(bool).to_numpy()
            used = sorted(set(r["n_used"]))
            label = f"{rule} ({r['factor'].iloc[0]}; n = {', '.join(map(str, used))})"
            ax.errorbar(
                x[~ref],
                y[~ref],
                yerr=[lo[~ref], hi[~ref]],
                fmt="o-",
                color=_colour(i),
                capsize=3,
                label=label,
            )
            if ref.any():
                ax.errorbar(
                    x[ref],
                    y[ref],
                    yerr=[lo[ref], hi[ref]],
                    fmt="o",
                    mfc="none",
                    color=_colour(i),
                    capsize=3,
                )
        if not len(rows):
            ax.text(
                0.5,
                0.5,
                "no errors (no rule has finished h = 1 runs)",
                transform=ax.transAxes,
                ha="center",
                fontsize=8,
            )
        elif _spans_decades(rows["mean_err"].to_numpy(np.float64)):
            ax.set_yscale("log")
            ax.yaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
        ax.set_title(
            f"{settings.measure.name}: error vs scale factor per rule "
            f"(open: h = 1 scatter; n <= {n})",
            fontsize=8,
        )
        ax.set_xlabel("scale factor h [-]")
        ax.set_ylabel("mean relative error, 95 % CI [-]")
        if len(rows):
            ax.legend(fontsize=7)
        _layout(fig)
        return _save(fig, path)


def fig_measures_error_vs_scale(frame: pd.DataFrame, path: Path) -> Path:
    """Signed error of the mean, (mean - theory) / theory, vs h: one panel per measure, a
    line per rule, bootstrap interval of the mean per-sample error as a grey band; a zero
    line. One shared y axis, so the measures compare at a glance."""
    measures = list(dict.fromkeys(frame["measure"])) if len(frame) else []
    with _style():
        k = max(1, len(measures))
        fig = Figure(figsize=(3.2 * k, 3.0))
        axes = fig.subplots(1, k, squeeze=False, sharey=True)[0]
        for ax, name in zip(axes, measures, strict=False):
            of = frame[frame["measure"] == name]
            for i, rule in enumerate(sorted(set(of["rule"]))):
                r = of[of["rule"] == rule].sort_values("h")
                signed = (r["mean"] - r["theory"]) / r["theory"]
                ax.plot(r["h"], signed, "o-", color=_colour(i), label=rule)
            ax.axhline(0.0, color="0.3", lw=0.8)
            level = of["level"].iloc[0] if len(of) else ""
            ax.set_title(f"{name} ({level})", fontsize=8)
            ax.set_xlabel("scale factor h [-]")
        axes[0].set_ylabel("(mean - theory) / theory [-]")
        if measures:
            axes[0].legend(fontsize=7)
        else:
            axes[0].text(0.5, 0.5, "no finished runs", transform=axes[0].transAxes, ha="center")
        _layout(fig)
        return _save(fig, path)


#: The panels of the sample-state figure: (title, y label, [(quantity, label), ...]).
STATE_PANELS = (
    ("porosity", "porosity [-]", (("porosity_bulk", "bulk"), ("porosity_global", "global"))),
    (
        "coordination",
        "contacts per particle [-]",
        (("coordination", "all"), ("coordination_mechanical", "mechanical")),
    ),
    ("overlap", "overlap / mean radius [-]", (("overlap_mean", "mean"), ("overlap_max", "max"))),
    ("preparation", "preparation share of steps [-]", (("preparation_share", "share"),)),
)


def fig_state_vs_scale(table: pd.DataFrame, path: Path) -> Path:
    """The tested state against h: mean +- sd over the samples, a line per rule and quantity."""
    with _style():
        fig = Figure(figsize=(3.2 * len(STATE_PANELS), 3.0))
        axes = fig.subplots(1, len(STATE_PANELS), squeeze=False)[0]
        rules = sorted(set(table["rule"])) if len(table) else []
        for ax, (title, ylabel, quantities) in zip(axes, STATE_PANELS, strict=True):
            k = 0
            for rule in rules:
                for quantity, label in quantities:
                    rows = table[(table["rule"] == rule) & (table["quantity"] == quantity)]
                    rows = rows.sort_values("h")
                    if rows.empty or not np.isfinite(rows["mean"]).any():
                        continue
                    ax.errorbar(
                        rows["h"],
                        rows["mean"],
                        yerr=np.nan_to_num(rows["sd"].to_numpy(np.float64)),
                        fmt="o-",
                        capsize=3,
                        color=_colour(k),
                        label=f"{rule} {label}" if len(rules) > 1 else label,
                    )
                    k += 1
            ax.set_title(title, fontsize=8)
            ax.set_xlabel("scale factor h [-]")
            ax.set_ylabel(ylabel)
            if k:
                ax.legend(fontsize=6)
        _layout(fig)
        return _save(fig, path)


def fig_cost_vs_scale(cost: pd.DataFrame, path: Path) -> Path:
    """Wall time per run vs h (log-log): measured means (+- 1 sd) and the engine's cost law
    anchored at the rule's measured h = 1 wall time."""
    with _style():
        fig = Figure(figsize=(5.6, 3.8))
        ax = fig.subplots()
        drawn = False
        for i, rule in enumerate(sorted(set(cost["rule"]))):
            r = cost[cost["rule"] == rule].sort_values("h")
            m = r[r["mean_wall_s"].notna()]
            if len(m):
                sd = np.nan_to_num(m["sd_wall_s"].to_numpy(np.float64))
                ax.errorbar(
                    m["h"],
                    m["mean_wall_s"],
                    yerr=sd,
                    fmt="o",
                    color=_colour(i),
                    capsize=3,
                    label=f"{rule} measured",
                )
                drawn = True
            ref = r[r["h"].map(is_reference).astype(bool) & r["mean_wall_s"].notna()]
            if len(ref) and len(r) > 1:
                wall1 = float(ref["mean_wall_s"].iloc[0])
                hh = np.geomspace(float(r["h"].min()), float(r["h"].max()), 50)
                first = r.iloc[0]
                exponent = float(
                    Fraction(first["particles_exponent"]) + Fraction(first["steps_exponent"])
                )
                ax.plot(
                    hh,
                    wall1 * hh**exponent,
                    "--",
                    color=_colour(i),
                    lw=0.9,
                    label=f"{rule} theory {r['cost_law'].iloc[0]}",
                )
        if drawn:
            ax.set_xscale("log")
            ax.set_yscale("log")
            hs = sorted(set(cost["h"]))
            ax.set_xticks(hs, [f"{h:g}" for h in hs])
            ax.xaxis.set_minor_locator(ticker.NullLocator())
            ax.yaxis.set_major_locator(ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
            ax.yaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
            ax.yaxis.set_minor_formatter(ticker.NullFormatter())
            ax.legend(fontsize=7)
        else:
            ax.text(0.5, 0.5, "no finished runs", transform=ax.transAxes, ha="center")
        mode = str(cost["mode"].iloc[0]) if len(cost) else ""
        ax.set_title(f"cost per run vs scale factor ({mode})", fontsize=8)
        ax.set_xlabel("scale factor h [-]")
        ax.set_ylabel("wall time per run [s]")
        _layout(fig)
        return _save(fig, path)


__all__ = [
    "fig4_force_strain",
    "fig5_error_vs_scale",
    "fig6_variance_vs_scale",
    "fig_bias_vs_scale",
    "fig_cost_vs_scale",
    "fig_hmax",
    "fig_measures_error_vs_scale",
    "fig_points_bias",
    "fig_rules_error_vs_scale",
    "fig_state_vs_scale",
    "fig_windows",
]
