"""h_max(eps) and the signed bias of the paper study, from the committed samples and curves.

    .venv/bin/python docs/results/paper/dynamic/hmax.py [--tolerance 0.05]

Reads ``samples.csv`` and ``curves.csv.gz`` (this folder: every one of the 180 runs), the
previous replicate's ``previous/samples.csv`` and the paper's Table 3 (``../paper_table3.csv``),
and writes beside them:

- ``hmax.csv``, the h_max entries of ``summary.json`` and ``fig_hmax``: every measure refitted
  from the curves (:func:`cgscale.stats.archive.refit_hmax`), the slope's interval with the
  h = 1 reference's uncertainty (delta method and bootstrap), the step model and the
  lack-of-fit tests (:mod:`cgscale.stats.bias_model`);
- ``hmax.md``: those, the two replicates (pooled by a cluster bootstrap over the seeds they
  share), the paper's own averages under the same model, and the signed bias per h;
- ``bias.csv``: the signed bias per h of the primary measure.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from cgscale.stats.archive import refit_hmax
from cgscale.stats.bias import bias_table, h_max, hmax_markdown, residuals
from cgscale.stats.bias_model import slope_range
from cgscale.stats.campaign import Measure, Settings
from cgscale.stats.columns import with_gradient_units, without_gradient_units
from cgscale.stats.markdown import number_or_dash

HERE = Path(__file__).resolve().parent


def replicates(samples: pd.DataFrame, settings: Settings, tolerance: float) -> list[str]:
    """This study, the previous replicate (``previous/samples.csv``) and both pooled, and
    how much the same packing's gradient moves between the two.

    The replicates are the same 180 packings (seeds) loaded twice, so they are not two
    independent studies: pooled, every sample keeps its own replicate's h = 1 reference, and
    the interval comes from a cluster bootstrap that resamples the seeds, each with all its
    samples in both replicates.
    """
    path = HERE / "previous" / "samples.csv"
    if not path.is_file():
        return []
    previous = without_gradient_units(pd.read_csv(path), "N")
    pooled = pd.concat(
        [samples.assign(replicate="this"), previous.assign(replicate="previous")],
        ignore_index=True,
    )
    lines = [
        "## Two replicates on the same packings",
        "",
        "This study and the previous one (`previous/samples.csv`: the campaign loaded to 1 %).",
        "The same seeds give the same packings, but the loading starts at the next multiple of",
        "the dump interval (5 % of the loading's steps, so another interval in each), i.e. after",
        "preparations up to 1,400 steps apart, and from there the trajectories differ. They",
        "share their packings, so they are one study measured twice, not two: pooled, each",
        "sample is divided by its own replicate's h = 1 mean and the interval resamples the",
        "seeds (cluster bootstrap). How far an independent study (other packings) would move",
        "cannot be read from them.",
        "",
        "| replicate | samples | slope a | se(a): delta / bootstrap | 95 % interval (wider) | "
        "interval | h_max | h_max_lower |",
        "|---|---|---|---|---|---|---|---|",
    ]
    f = number_or_dash
    for label, frame, options in (
        ("this study", samples, {}),
        ("previous", previous, {}),
        ("pooled", pooled, {"reference": "replicate", "cluster": "seed"}),
    ):
        fit = h_max(frame, settings, tolerance, "exact", **options)
        lo, hi = slope_range(fit)
        lines.append(
            f"| {label} | {fit['n']} | {fit['slope']:+.4f} | {f(fit['slope_se'], '.4f')} / "
            f"{f(fit['slope_se_bootstrap'], '.4f')} | "
            f"[{lo:+.4f}, {hi:+.4f}] | {fit['interval_method']} | {fit['h_max']:.2f} | "
            f"{fit['h_max_lower']:.2f} |"
        )
    lines += [
        "",
        "The same packing (seed) in both, tested after a slightly different delay: per h, the",
        "correlation of the paired gradients, the spread of their ratio, and the spread between",
        "samples of this study.",
        "",
        "| h | pairs | correlation | sd of G / G_previous | sd of G_i / mean G (this study) |",
        "|---|---|---|---|---|",
    ]
    pairs = samples.merge(previous, on=["h", "seed"], suffixes=("", "_previous"))
    for h, group in pairs.groupby("h"):
        ratio = group["gradient"] / group["gradient_previous"]
        corr = float(np.corrcoef(group["gradient"], group["gradient_previous"])[0, 1])
        spread = float((group["gradient"] / group["gradient"].mean()).std(ddof=1))
        lines.append(
            f"| {h:g} | {len(group)} | {corr:.2f} | {ratio.std(ddof=1):.3f} | {spread:.3f} |"
        )
    return [*lines, ""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tolerance", type=float, default=0.05)
    args = parser.parse_args()
    samples = without_gradient_units(pd.read_csv(HERE / "samples.csv"), "N")
    measure = Measure("average_contact_force", "contact_force", level="particle")
    hs = tuple(sorted(set(samples["h"])))
    settings = Settings((0.0, 0.005), (5, 10, 20), ("exact",), hs, measure, None, args.tolerance)
    bias = bias_table(samples, settings)
    with_gradient_units(bias, "N").to_csv(HERE / "bias.csv", index=False, float_format="%.6g")
    table = refit_hmax(HERE, "biaxial2d", markdown=False)
    fit = h_max(samples, settings, args.tolerance, "exact")
    res = residuals(samples, settings, fit).set_index("h")

    paper = pd.read_csv(HERE.parent / "paper_table3.csv")
    paper = paper[paper["h"] > 1]
    x = paper["h"].to_numpy(np.float64) - 1.0
    theory = paper["theory_N_per_m"]
    e = ((paper["avg20_N_per_m"] - theory) / theory).to_numpy(np.float64)
    a = float((x * e).sum() / (x * x).sum())
    lines = [hmax_markdown(table).rstrip(), ""]
    lines += replicates(samples, settings, args.tolerance)
    lines += [
        "## The paper's Table 3, the same model on its 20-sample averages",
        "",
        f"slope a = {a:+.4f} per unit h - 1, h_max({args.tolerance:g}) = "
        f"{1 + args.tolerance / abs(a):.2f} (no interval: the paper gives no samples)",
        "",
        "## Signed bias per h (ours, 20 samples each)",
        "",
        "| h | n | signed bias [95 % t-interval] | with the h = 1 reference's uncertainty | "
        "sd of G/G_th | expected from h = 1 (N^-1/2) | residual of the model +- se |",
        "|---|---|---|---|---|---|---|",
    ]

    def f(v: float, spec: str = "+.4f") -> str:
        return number_or_dash(v, spec)

    for r in bias.itertuples():
        lines.append(
            f"| {r.h:g} | {r.n} | {f(r.bias)} [{f(r.bias_lo)}, {f(r.bias_hi)}] | "
            f"[{f(r.bias_total_lo)}, {f(r.bias_total_hi)}] | {f(r.ratio_sd, '.4f')} | "
            f"{f(r.ratio_sd_expected, '.4f')} | "
            f"{f(res.loc[r.h, 'residual'])} +- {f(res.loc[r.h, 'residual_se'], '.4f')} |"
        )
    # does the spread grow as N^-1/2? the power of the particle count it follows
    spread = bias[np.isfinite(bias["ratio_sd"])]
    lines += [
        "",
        "The spread of G_i / G_th against the mean particle count N, a power law fitted by least",
        "squares on log axes (counting predicts N^-0.5):",
        "",
        "| scale factors | power of N |",
        "|---|---|",
    ]
    largest = float(spread["h"].max())
    for label, part in (
        (f"h < {largest:g}", spread[spread["h"] < largest]),
        ("all", spread),
    ):
        power = np.polyfit(np.log(part["n_particles"]), np.log(part["ratio_sd"]), 1)[0]
        lines.append(f"| {label} | {power:+.2f} |")
    (HERE / "hmax.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
