"""What causes the coarse-graining error: the signed bias and h_max of every setting.

    .venv/bin/python docs/results/causes/analyze.py [--tolerance 0.05]

Reads the committed loading curves of every setting (``curves.csv.gz``, and ``samples.csv``
for the particle counts):

- ``size/``, ``periodic/``, ``hooke/``: the ``results/`` of ``campaigns/causes_size.yaml``,
  ``causes_periodic.yaml`` and ``causes_hooke.yaml`` (W 3 x H 6 m), copied without their run
  directories;
- ``../paper/dynamic/``: the paper study at 0.025 1/s (W 6 x H 12 m), its h = 1, 2 and 4
  samples only, so that every setting is analysed over the same scale factors;

fits every run's gradient of each measure over the same window and series (the nearly linear
part, [0, 0.1 %] of axial strain, the deck's thermo series; cgscale's own fit,
:func:`cgscale.stats.curve.fit_measure`), and writes beside this file ``causes.csv`` (per
setting, measure and h: n, the signed bias with its 95 % t-interval and the interval with the
h = 1 reference's uncertainty, the spread of G_i / G_th and its N^-1/2 expectation),
``hmax.csv`` (per setting and measure: the slope of e = a (h - 1), h_max and h_max_lower),
``effects.csv`` (the difference in bias between two settings that differ in one cause only,
with a cluster bootstrap interval over the seeds, which the W 3 m settings' packings share,
and the smallest effect the comparison could detect), ``causes.md`` (the tables) and
``fig_causes_bias.png`` / ``.svg``.
Every statistic is cgscale's (:mod:`cgscale.stats.bias`).
"""

from __future__ import annotations

import argparse
import functools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from cgscale.deck.templates import resolve_template
from cgscale.stats.bias import bias_table, h_max
from cgscale.stats.bias_model import bias_difference, slope_range
from cgscale.stats.campaign import Settings
from cgscale.stats.columns import curve_units, gradient_unit, without_units
from cgscale.stats.curve import fit_measure
from cgscale.stats.figures import _save_png_svg as save_png_svg
from cgscale.stats.markdown import number_or_dash

HERE = Path(__file__).resolve().parent
PAPER = HERE.parent / "paper" / "dynamic"  # the study these causes were measured beside
SCALES = (1.0, 2.0, 4.0)

WINDOW = (0.0, 0.001)
SERIES = "thermo"
#: the measures compared, as biaxial2d declares them (quantity, level, unit, series columns)
MEASURES = {
    name: resolve_template("biaxial2d").measures[name]  # in mode coarse_grain
    for name in ("average_contact_force", "deviator_stress", "volumetric_strain")
}
WALLS_W6 = "walls, Hertz, W 6 m (paper study)"
#: (label, boundary, contact law, width in m, folder of its results)
SETTINGS = [
    ("walls, Hertz, W 3 m", "walls", "hertz", 3.0, HERE / "size"),
    (WALLS_W6, "walls", "hertz", 6.0, PAPER),
    ("periodic, Hertz, W 3 m", "periodic", "hertz", 3.0, HERE / "periodic"),
    ("walls, Hooke, W 3 m", "walls", "hooke", 3.0, HERE / "hooke"),
]
#: (cause, setting with it, setting without it): they differ in that cause only
CONTRASTS = [
    ("walls (vs periodic cell), W 3 m", "walls, Hertz, W 3 m", "periodic, Hertz, W 3 m"),
    ("small sample (W 3 m vs 6 m)", "walls, Hertz, W 3 m", WALLS_W6),
    ("Hertz (vs Hooke), W 3 m", "walls, Hertz, W 3 m", "walls, Hooke, W 3 m"),
]


@functools.cache
def curves_of(folder: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The setting's loading curves at h = 1, 2 and 4, and its samples' state (read once)."""
    # by the bare names the measures' series use (the archive names them with their units)
    units = curve_units(resolve_template("biaxial2d").analysis_record())
    curves = without_units(pd.read_csv(folder / "curves.csv.gz"), units)
    curves = curves[curves["h"].round(6).isin(SCALES)]
    state = pd.read_csv(folder / "samples.csv")[["run_id", "n_particles", "porosity"]]
    return curves, state


def samples_of(folder: Path, measure: str) -> pd.DataFrame:
    """The setting's per-run gradients of ``measure`` at h = 1, 2 and 4, over WINDOW."""
    curves, state = curves_of(folder)
    rows = []
    for (run_id, rule, h, seed), curve in curves.groupby(["run_id", "rule", "h", "seed"]):
        fit = fit_measure(curve.reset_index(drop=True), MEASURES[measure], WINDOW, series=SERIES)
        rows.append(
            {
                "run_id": run_id,
                "rule": rule,
                "h": float(h),
                "seed": int(seed),
                "gradient": fit.value,
                "r2": fit.r2,
                "n_points": fit.n_points,
            }
        )
    return pd.DataFrame(rows).merge(state, on="run_id").sort_values(["h", "seed"])


def settings_for(measure: str, tolerance: float) -> Settings:
    return Settings(WINDOW, (5, 10, 20), ("exact",), SCALES, MEASURES[measure], SERIES, tolerance)


def _f(value: float, spec: str = "+.4f") -> str:
    return number_or_dash(value, spec)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tolerance", type=float, default=0.05)
    args = parser.parse_args()

    bias_rows, hmax_rows = [], []
    per_setting: dict[tuple[str, str], pd.DataFrame] = {}
    for label, boundary, law, width, folder in SETTINGS:
        for measure in MEASURES:
            samples = samples_of(folder, measure)
            per_setting[(label, measure)] = samples
            settings = settings_for(measure, args.tolerance)
            bias = bias_table(samples, settings)
            bias.insert(0, "setting", label)
            bias.insert(1, "boundary", boundary)
            bias.insert(2, "contact", law)
            bias.insert(3, "width_m", width)
            bias.insert(4, "measure", measure)
            bias.insert(5, "unit", gradient_unit(MEASURES[measure].unit) or "1")  # of theory
            by_h = samples.groupby("h")
            bias["porosity"] = by_h["porosity"].mean().reindex(bias["h"]).to_numpy()
            bias["r2_mean"] = by_h["r2"].mean().reindex(bias["h"]).to_numpy()
            bias_rows.append(bias)
            fit = h_max(samples, settings, args.tolerance, "exact")
            hmax_rows.append(
                {"setting": label, "boundary": boundary, "contact": law, "width_m": width, **fit}
            )
    bias = pd.concat(bias_rows, ignore_index=True)
    bias["halfwidth"] = bias["bias_hi"] - bias["bias"]
    hmax = pd.DataFrame(hmax_rows)
    bias.to_csv(HERE / "causes.csv", index=False, float_format="%.6g")
    hmax.to_csv(HERE / "hmax.csv", index=False, float_format="%.6g")

    # one cause at a time: the difference in bias between two settings; the seeds are
    # resampled jointly (the W 3 m settings share their generated packings seed by seed)
    effects = []
    for number, (cause, with_, without) in enumerate(CONTRASTS):
        for measure in MEASURES:
            for h in SCALES[1:]:
                a = bias[
                    (bias["setting"] == with_) & (bias["measure"] == measure) & (bias["h"] == h)
                ].iloc[0]
                b = bias[
                    (bias["setting"] == without) & (bias["measure"] == measure) & (bias["h"] == h)
                ].iloc[0]
                contrast = bias_difference(
                    per_setting[(with_, measure)],
                    per_setting[(without, measure)],
                    h,
                    MEASURES[measure].factor("exact", h),
                    seed=number * 1000 + int(h * 10),
                )
                effects.append(
                    {
                        "cause": cause,
                        "measure": measure,
                        "h": h,
                        "with": with_,
                        "without": without,
                        "bias_with": float(a["bias"]),
                        "bias_without": float(b["bias"]),
                        **contrast,
                    }
                )
    effects = pd.DataFrame(effects)
    effects.to_csv(HERE / "effects.csv", index=False, float_format="%.6g")

    lines = [
        "# What causes the coarse-graining error: the tables",
        "",
        "Written by `analyze.py` from the committed curves; exact scaling, h = 1, 2, 4; "
        "gradients over [0, 0.1 %] of axial strain, thermo series.",
        "",
    ]
    for measure, unit in ((m.name, m.unit) for m in MEASURES.values()):
        lines += [
            f"## Signed bias of the {measure} gradient [{unit}] (95 % intervals)",
            "",
            "| setting | h | n | porosity | mean R^2 | signed bias [t-interval] | with the h = 1 "
            "reference's uncertainty | sd of G/G_th | expected (N^-1/2) |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for r in bias[bias["measure"] == measure].itertuples():
            lines.append(
                f"| {r.setting} | {r.h:g} | {r.n} | {r.porosity:.4f} | {r.r2_mean:.3f} | "
                f"{_f(r.bias)} [{_f(r.bias_lo)}, {_f(r.bias_hi)}] | "
                f"[{_f(r.bias_total_lo)}, {_f(r.bias_total_hi)}] | "
                f"{_f(r.ratio_sd, '.3f')} | {_f(r.ratio_sd_expected, '.3f')} |"
            )
        lines.append("")
    lines += [
        f"## h_max({args.tolerance:g}) per setting: e = a (h - 1) through the origin, "
        "h > 1 samples",
        "",
        "The slope's 95 % interval counts the h = 1 reference's uncertainty (the wider of the "
        "delta-method and bootstrap intervals, cgscale.stats.bias_model); h_max_lower from it.",
        "",
        "| setting | measure | n | slope a [95 % interval] | se(a) (independent) | h_max | "
        "h_max_lower | extrapolated | line / step lack-of-fit p |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in hmax.itertuples():
        lo, hi = slope_range(r._asdict())
        lines.append(
            f"| {r.setting} | {r.measure} | {r.n} | {_f(r.slope)} [{_f(lo)}, {_f(hi)}] | "
            f"{_f(r.slope_se, '.4f')} ({_f(r.slope_se_independent, '.4f')}) | "
            f"{_f(r.h_max, '.2f')} | {_f(r.h_max_lower, '.2f')} | "
            f"{'yes' if r.extrapolated else 'no'} | {_f(r.line_lack_of_fit_p, '.2f')} / "
            f"{_f(r.step_lack_of_fit_p, '.2f')} |"
        )
    lines += [
        "",
        "## One cause at a time: difference in signed bias (with minus without)",
        "",
        "95 % cluster bootstrap interval: the seeds of both settings resampled jointly, so a "
        "packing both share moves in both (correlation: of the paired gradients at that h, "
        "over the seeds both have). Where the interval includes zero the difference is not "
        "detected; 'smallest detectable' is the effect a 5 % test would find four times in "
        "five, 2.8 times the difference's standard error.",
        "",
        "| cause | measure | h | bias with | bias without | difference [interval] | "
        "correlation | smallest detectable | reading |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in effects.itertuples():
        detected = r.difference_lo > 0 or r.difference_hi < 0
        reading = (
            "detected"
            if detected
            else f"not detected, smallest detectable {100 * r.smallest_detectable:.1f} %"
        )
        lines.append(
            f"| {r.cause} | {r.measure} | {r.h:g} | {_f(r.bias_with)} | {_f(r.bias_without)} | "
            f"{_f(r.difference)} [{_f(r.difference_lo)}, {_f(r.difference_hi)}] | "
            f"{_f(r.correlation, '.2f')} | {_f(r.smallest_detectable, '.4f')} | {reading} |"
        )
    (HERE / "causes.md").write_text("\n".join(lines) + "\n", encoding="utf-8")

    # the figure: bias against h per setting, a panel per measure, intervals, zero line
    fig, axes = plt.subplots(1, len(MEASURES), figsize=(13, 4.2), sharey=True)
    for ax, (measure, unit) in zip(
        axes, ((m.name, m.unit) for m in MEASURES.values()), strict=True
    ):
        for i, (label, boundary, law, _, _) in enumerate(SETTINGS):
            r = bias[(bias["setting"] == label) & (bias["measure"] == measure)].sort_values("h")
            lo = np.nan_to_num((r["bias"] - r["bias_total_lo"]).to_numpy(np.float64))
            hi = np.nan_to_num((r["bias_total_hi"] - r["bias"]).to_numpy(np.float64))
            style = (
                "o-"
                if boundary == "walls" and law == "hertz"
                else ("s--" if boundary == "periodic" else "^:")
            )
            ax.errorbar(
                r["h"] + 0.03 * (i - 3),
                r["bias"],
                yerr=[lo, hi],
                fmt=style,
                capsize=3,
                color=f"C{i}",
                label=label,
            )
        ax.axhline(0.0, color="0.3", lw=0.8)
        ax.set_xlabel("scale factor h [-]")
        ax.set_title(f"{measure} gradient [{unit}]", fontsize=9)
    axes[0].set_ylabel("signed bias (G - G_th) / G_th [-]")
    axes[0].legend(fontsize=7)
    fig.suptitle(
        "Signed coarse-graining bias by setting (exact scaling, 95 % intervals "
        "incl. the h = 1 reference)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.set_dpi(130)
    save_png_svg(fig, HERE / "fig_causes_bias.png")  # cgscale's: the same figure, the same bytes
    print("\n".join(lines))


if __name__ == "__main__":
    main()
