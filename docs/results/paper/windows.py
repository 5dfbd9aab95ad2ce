"""The paper study reanalysed over other strain windows, from the committed curves alone.

    .venv/bin/python docs/results/paper/windows.py [--tolerance 0.05]

Reads ``curves.csv.gz`` (every loading curve of the 180 runs) and, for each strain window
and series of the average contact force (the exact mean of the contact dump, every 0.05 %
of strain; the deck's thermo mean, every 0.01 %), fits every run's gradient with cgscale's
own fit (:func:`cgscale.stats.curve.fit_measure`), then the signed bias per h and h_max
(:mod:`cgscale.stats.bias`); a series with fewer than 3 points in a window is left out.
Writes ``windows.csv`` and ``windows.md`` beside this file.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from cgscale.deck.templates import resolve_template
from cgscale.stats.bias import bias_table, h_max
from cgscale.stats.campaign import Measure, Settings
from cgscale.stats.columns import curve_units, without_units
from cgscale.stats.curve import fit_measure, number_or_dash
from cgscale.stats.errors import StatsError

HERE = Path(__file__).resolve().parent
WINDOWS = ((0.0, 0.0005), (0.0, 0.001), (0.0, 0.002), (0.0, 0.005))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tolerance", type=float, default=0.05)
    args = parser.parse_args()
    template = resolve_template("biaxial2d")
    # by the bare names the measures' series use (the archive names them with their units)
    curves = without_units(
        pd.read_csv(HERE / "curves.csv.gz"), curve_units(template.analysis_record())
    )
    state = pd.read_csv(HERE / "samples.csv")[["run_id", "n_particles"]]
    # the measure as the paper campaign's template declares it (quantity, series, columns)
    name = "average_contact_force"
    decl = template.measures[name].to_json()
    measure = Measure.from_json(name, decl, "coarse_grain")
    spec = measure.spec
    rows, table = [], []
    for window in WINDOWS:
        for series in spec.series:
            fits = []
            try:
                fit_measure(
                    curves[curves["run_id"] == curves["run_id"].iloc[0]],
                    spec,
                    window,
                    series=series,
                )
            except StatsError:
                continue  # too few points of this series in this window
            for (run_id, rule, h, seed), curve in curves.groupby(
                ["run_id", "rule", "h", "seed"], sort=False
            ):
                fit = fit_measure(curve.reset_index(drop=True), spec, window, series=series)
                fits.append(
                    {
                        "run_id": run_id,
                        "rule": rule,
                        "h": h,
                        "seed": seed,
                        "gradient": fit.value,
                        "r2": fit.r2,
                        "n_points": fit.n_points,
                    }
                )
            samples = pd.DataFrame(fits).merge(state, on="run_id")
            hs = tuple(sorted(set(samples["h"])))
            settings = Settings(
                window, (5, 10, 20), ("exact",), hs, measure, series, args.tolerance
            )
            bias = bias_table(samples, settings)
            fit = h_max(samples, settings, args.tolerance, "exact")
            at = bias.set_index("h")
            rows.append(
                {
                    "window_lo": window[0],
                    "window_hi": window[1],
                    "series": series,
                    "points_per_curve": int(samples["n_points"].median()),
                    "r2_mean": float(samples["r2"].mean()),
                    "sd_ratio_h1": float(at.loc[1.0, "ratio_sd"]),
                    "sd_ratio_h4": float(at.loc[4.0, "ratio_sd"]),
                    "bias_h2": float(at.loc[2.0, "bias"]),
                    "bias_h4": float(at.loc[4.0, "bias"]),
                    "bias_h4_lo": float(at.loc[4.0, "bias_total_lo"]),
                    "bias_h4_hi": float(at.loc[4.0, "bias_total_hi"]),
                    "slope": fit["slope"],
                    "slope_se": fit["slope_se"],
                    "h_max": fit["h_max"],
                    "h_max_lower": fit["h_max_lower"],
                    "extrapolated": fit["extrapolated"],
                    "mean_gradient_h1_N": float(samples[samples["h"] == 1.0]["gradient"].mean()),
                }
            )
    table = pd.DataFrame(rows)
    table.to_csv(HERE / "windows.csv", index=False, float_format="%.6g")

    f = number_or_dash

    lines = [
        "# The average contact force's gradient over other strain windows",
        "",
        "Written by `windows.py` from `curves.csv.gz`; signed bias with the h = 1 reference's "
        "uncertainty, h_max of e = a (h - 1) over the 160 samples with h > 1.",
        "",
        "| window | series | points | mean R^2 | G(h = 1) [N] | sd G/G_th h = 1 / 4 | bias h = 2 | "
        "bias h = 4 [95 %] | slope a +- se | h_max(5 %) | h_max_lower |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table.itertuples():
        lines.append(
            f"| [{r.window_lo:g}, {r.window_hi:g}] | {r.series} | {r.points_per_curve} | "
            f"{r.r2_mean:.3f} | {r.mean_gradient_h1_N:.4g} | {r.sd_ratio_h1:.3f} / "
            f"{r.sd_ratio_h4:.3f} | {r.bias_h2:+.4f} | {r.bias_h4:+.4f} [{r.bias_h4_lo:+.3f}, "
            f"{r.bias_h4_hi:+.3f}] | {r.slope:+.4f} +- {r.slope_se:.4f} | {f(r.h_max, '.2f')}"
            f"{' (extrapolated)' if r.extrapolated else ''} | {f(r.h_max_lower, '.2f')} |"
        )
    (HERE / "windows.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
