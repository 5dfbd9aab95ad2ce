"""How the paper campaign's gradient depends on the loading rate, from the committed curves.

    python docs/results/paper/dynamic/rate_check/rate_check.py

Reads ``curves.csv.gz`` and ``samples.csv`` of ``rate_check.yaml`` (this folder) and, where
present, of ``slow.yaml`` (``slow/``), and writes ``rate_check.md``, ``rate_check.csv`` and
``fig_rate_check.png`` / ``.svg`` beside this file: per rate, the mean gradient of the average
contact force (thermo series) over [0, 0.1 %] and [0, 0.2 %] of axial strain with its 95 %
t-interval over the seeds, the fits' mean R^2, the axial stress at the first recorded step
of loading over the confining stress (the impact of the plate's start), the preparation's
steps; and, for ``slow/``, the signed bias per h next to the paper study's at 0.025 1/s over
the same window, and the ratio of the fast to the slow mean gradient per h
(``fast_slow_ratio.csv``).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from scipy import stats as sps

from cgscale.deck.templates import resolve_template
from cgscale.spec.load import load_campaign
from cgscale.stats.bias import bias_table
from cgscale.stats.bias_model import ratio_of_means
from cgscale.stats.campaign import Settings
from cgscale.stats.columns import curve_units, without_units
from cgscale.stats.curve import fit_measure
from cgscale.stats.figures import _save_png_svg as save_png_svg
from cgscale.stats.markdown import number_or_dash

HERE = Path(__file__).resolve().parent
PAPER = HERE.parent
WINDOWS = ((0.0, 0.001), (0.0, 0.002))
SLOW_WINDOWS = ((0.0, 0.001), (0.0, 0.0015))  # slow.yaml loads to 0.15 %
SERIES = "thermo"
RATE = "loading.axial_strain_rate"
TEMPLATE = resolve_template("biaxial2d")
MEASURE = TEMPLATE.measures["average_contact_force"]  # in mode coarse_grain
UNITS = curve_units(TEMPLATE.analysis_record())
CAMPAIGN = load_campaign(HERE / "rate_check.yaml")
SIGMA_C = CAMPAIGN.loading.confining_stress  # Pa
HEIGHT = CAMPAIGN.sample.height  # m: the top plate moves at rate x height


def read_curves(folder: Path) -> pd.DataFrame:
    """A study's curves by the bare names the measure's series use."""
    return without_units(pd.read_csv(folder / "curves.csv.gz"), UNITS)


def gradients(curves: pd.DataFrame, window: tuple[float, float], keys: list[str]) -> pd.DataFrame:
    rows = []
    for key, curve in curves.groupby(keys, sort=False):
        fit = fit_measure(curve.reset_index(drop=True), MEASURE, window, series=SERIES)
        first = curve[curve["s_top"].notna()].sort_values("strain").iloc[0]
        rows.append(
            {
                **dict(zip(keys, key, strict=True)),
                "gradient": fit.value,
                "r2": fit.r2,
                "s_top_start": float(first["s_top"]) / SIGMA_C,
            }
        )
    return pd.DataFrame(rows)


def interval(values: pd.Series) -> tuple[float, float]:
    """Mean and the half-width of its 95 % t-interval."""
    n = len(values)
    half = sps.t.ppf(0.975, n - 1) * values.std(ddof=1) / math.sqrt(n) if n > 1 else math.nan
    return float(values.mean()), float(half)


def rate_table() -> pd.DataFrame:
    curves = read_curves(HERE)
    state = pd.read_csv(HERE / "samples.csv")[["run_id", "steps_preparation", "steps_loading"]]
    rows = []
    fits = {w: gradients(curves, w, ["run_id", RATE, "seed"]) for w in WINDOWS}
    for rate, _ in curves.groupby(RATE, sort=False):
        row: dict[str, object] = {"rate_per_s": float(str(rate).split()[0])}
        for w, fit in fits.items():
            at = fit[fit[RATE] == rate]
            tag = f"{100 * w[1]:g}pct"
            mean, half = interval(at["gradient"])
            row[f"gradient_{tag}_N"] = mean
            row[f"halfwidth_{tag}_N"] = half
            row[f"r2_{tag}"] = float(at["r2"].mean())
            row["n"] = len(at)
        start = fits[WINDOWS[0]]
        row["s_top_start"] = float(start[start[RATE] == rate]["s_top_start"].mean())
        ids = set(start[start[RATE] == rate]["run_id"])
        row["steps_preparation"] = float(
            state[state["run_id"].isin(ids)]["steps_preparation"].mean()
        )
        rows.append(row)
    return pd.DataFrame(rows).sort_values("rate_per_s", ascending=False)


def slow_bias() -> tuple[pd.DataFrame, pd.DataFrame] | None:
    """Signed bias per h of ``slow/`` beside the paper study's, over each window, and the
    ratio of the fast to the slow mean gradient per h and window."""
    if not (HERE / "slow" / "curves.csv.gz").is_file():
        return None
    out = []
    gradients_of: dict[tuple[str, float], pd.DataFrame] = {}
    for label, folder in (("0.001 1/s (slow/)", HERE / "slow"), ("0.025 1/s (paper)", PAPER)):
        curves = read_curves(folder)
        curves = curves[curves["h"].round(6).isin((1.0, 2.0, 4.0))]
        state = pd.read_csv(folder / "samples.csv")[["run_id", "n_particles"]]
        for window in SLOW_WINDOWS:
            samples = gradients(curves, window, ["run_id", "rule", "h", "seed"]).merge(
                state, on="run_id"
            )
            gradients_of[(label, window[1])] = samples
            settings = Settings(window, (6,), ("exact",), (1.0, 2.0, 4.0), MEASURE, SERIES)
            bias = bias_table(samples, settings)
            bias.insert(0, "loading", label)
            bias.insert(1, "window_hi", window[1])
            bias["r2_mean"] = samples.groupby("h")["r2"].mean().reindex(bias["h"]).to_numpy()
            bias["gradient_mean_N"] = (
                samples.groupby("h")["gradient"].mean().reindex(bias["h"]).to_numpy()
            )
            out.append(bias)
    ratios = []
    for window in SLOW_WINDOWS:
        slow = gradients_of[("0.001 1/s (slow/)", window[1])]
        fast = gradients_of[("0.025 1/s (paper)", window[1])]
        for h in (1.0, 2.0, 4.0):
            a = fast[fast["h"].round(6) == h]["gradient"]
            b = slow[slow["h"].round(6) == h]["gradient"]
            # the log of the ratio of two independent means, delta method, Welch dof
            ratio = ratio_of_means(
                (a.mean(), a.std(ddof=1), len(a)), (b.mean(), b.std(ddof=1), len(b)), log=True
            )
            ratios.append(
                {
                    "window_hi": window[1],
                    "h": h,
                    "n_fast": len(a),
                    "n_slow": len(b),
                    "ratio": ratio.ratio,
                    "ratio_lo": ratio.lo,
                    "ratio_hi": ratio.hi,
                }
            )
    return pd.concat(out, ignore_index=True), pd.DataFrame(ratios)


def main() -> None:
    f = number_or_dash
    table = rate_table()
    table.to_csv(HERE / "rate_check.csv", index=False, float_format="%.6g")
    lines = [
        "# The paper campaign's gradient against the loading rate (h = 4)",
        "",
        "Written by `rate_check.py` from `curves.csv.gz` (campaign `rate_check.yaml`); mean of",
        "the seeds with its 95 % t-interval; thermo series of the average contact force.",
        "",
        "| rate [1/s] | plate speed [m/s] | n | G over [0, 0.1 %] [N] | R^2 "
        "| G over [0, 0.2 %] [N] | R^2 | s_top / sigma_c at the first step | preparation steps |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table.to_dict("records"):
        lines.append(
            f"| {r['rate_per_s']:g} | {HEIGHT * r['rate_per_s']:.3g} | {r['n']} | "
            f"{f(r['gradient_0.1pct_N'], '.3g')} +- {f(r['halfwidth_0.1pct_N'], '.2g')} | "
            f"{f(r['r2_0.1pct'], '.2f')} | "
            f"{f(r['gradient_0.2pct_N'], '.3g')} +- {f(r['halfwidth_0.2pct_N'], '.2g')} | "
            f"{f(r['r2_0.2pct'], '.2f')} | {f(r['s_top_start'], '.3f')} | "
            f"{r['steps_preparation']:.0f} |"
        )
    slow = slow_bias()
    if slow is not None:
        bias, ratios = slow
        ratios.to_csv(HERE / "fast_slow_ratio.csv", index=False, float_format="%.6g")
        bias.to_csv(HERE / "slow_bias.csv", index=False, float_format="%.6g")
        lines += [
            "",
            "## Signed bias of the coarse-grained samples, fast and slow loading",
            "",
            "Thermo series; G_th = h^2 x the mean h = 1 gradient of the same loading; the",
            "interval with the h = 1 reference's uncertainty.",
            "",
            "| loading | window | h | n | mean G [N] | mean R^2 | signed bias [95 %, with the "
            "reference's] |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in bias.to_dict("records"):
            lines.append(
                f"| {r['loading']} | [0, {100 * r['window_hi']:g} %] | {r['h']:g} | {r['n']} | "
                f"{r['gradient_mean_N']:.4g} | {r['r2_mean']:.2f} | "
                f"{f(r['bias'], '+.3f')} [{f(r['bias_total_lo'], '+.3f')}, "
                f"{f(r['bias_total_hi'], '+.3f')}] |"
            )
        lines += [
            "",
            "## The fast loading's gradient over the slow one's, per h",
            "",
            "Mean gradient at 0.025 1/s (the paper study, 20 seeds) over the mean at 0.001 1/s",
            "(slow/, 6 seeds), thermo series, with a 95 % interval (the log of the ratio of two",
            "means by the delta method, Welch degrees of freedom). If the loading's dynamics",
            "scaled the same at every h, the ratio would be the same at every h.",
            "",
            "| window | h | n fast / slow | fast / slow [95 %] |",
            "|---|---|---|---|",
        ]
        for r in ratios.to_dict("records"):
            lines.append(
                f"| [0, {100 * r['window_hi']:g} %] | {r['h']:g} | {r['n_fast']} / "
                f"{r['n_slow']} | {r['ratio']:.2f} [{r['ratio_lo']:.2f}, {r['ratio_hi']:.2f}] |"
            )
    (HERE / "rate_check.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))

    fig = Figure(figsize=(6.4, 3.6))
    ax = fig.subplots()
    for w, marker in zip(WINDOWS, "os", strict=True):
        tag = f"{100 * w[1]:g}pct"
        ax.errorbar(
            table["rate_per_s"],
            table[f"gradient_{tag}_N"],
            yerr=np.nan_to_num(table[f"halfwidth_{tag}_N"].to_numpy(np.float64)),
            fmt=marker + "-",
            capsize=3,
            label=f"window [0, {100 * w[1]:g} %]",
        )
    ax.set_xscale("log")
    ax.set_xlabel("axial strain rate [1/s]")
    ax.set_ylabel("gradient of the average contact force [N]")
    ax.set_title("h = 4, paper campaign: gradient vs loading rate (95 % CI)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_png_svg(fig, HERE / "fig_rate_check.png")


if __name__ == "__main__":
    main()
