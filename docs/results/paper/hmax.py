"""h_max(eps) and the signed bias of the paper study, from the committed samples alone.

    .venv/bin/python docs/results/paper/hmax.py [--tolerance 0.05]

Reads ``samples.csv`` (this folder: the gradient of every one of the 180 runs) and the
paper's Table 3 (``paper_table3.csv``), and writes ``hmax.md`` and ``bias.csv`` beside them:

- ours: the signed bias per h with its 95 % t-interval (and the h = 1 reference's uncertainty
  propagated), and h_max(eps) of the model e = a (h - 1) fitted through the origin over every
  sample with h > 1, with h_max_lower from a + t se(a) (cgscale.stats.bias);
- the paper's: the same model fitted to its 20-sample averages (it gives no samples, so no
  interval), e_h = (average of 20 - theory) / theory.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from cgscale.stats.bias import bias_table, h_max, hmax_markdown, residuals
from cgscale.stats.campaign import Measure, Settings
from cgscale.stats.columns import with_gradient_units, without_gradient_units
from cgscale.stats.curve import number_or_dash

HERE = Path(__file__).resolve().parent


def replicates(samples: pd.DataFrame, settings: Settings, tolerance: float) -> list[str]:
    """This study, the previous replicate (``previous/samples.csv``) and both pooled, and
    how much the same packing's gradient moves between the two.

    Pooled, every sample keeps its own replicate's reference: the previous replicate's
    gradients are rescaled so that its h = 1 mean equals this one's (e_i = G_i / (h^2 G_1) - 1
    does not change under a common factor), then one fit runs over all 320 samples with h > 1.
    """
    path = HERE / "previous" / "samples.csv"
    if not path.is_file():
        return []
    previous = without_gradient_units(pd.read_csv(path), "N")
    h1 = samples["h"] == 1.0
    factor = (
        samples.loc[h1, "gradient"].mean() / previous.loc[previous["h"] == 1.0, "gradient"].mean()
    )
    pooled = pd.concat(
        [samples, previous.assign(gradient=previous["gradient"] * factor)], ignore_index=True
    )
    lines = [
        "## Two replicates",
        "",
        "This study and the previous one (`previous/samples.csv`: the campaign loaded to 1 %),",
        "and both pooled, each sample against its own replicate's h = 1 reference. The same",
        "seeds give the same packings, but the loading starts at the next multiple of the dump",
        "interval (5 % of the loading's steps, so another interval in each), i.e. after",
        "preparations up to 1,400 steps apart, and from there the trajectories differ.",
        "",
        "| replicate | samples | slope a +- se | h_max | h_max_lower |",
        "|---|---|---|---|---|",
    ]
    for label, frame in (("this study", samples), ("previous", previous), ("pooled", pooled)):
        fit = h_max(frame, settings, tolerance, "exact")
        lines.append(
            f"| {label} | {fit['n']} | {fit['slope']:+.4f} +- {fit['slope_se']:.4f} | "
            f"{fit['h_max']:.2f} | {fit['h_max_lower']:.2f} |"
        )
    lines += [
        "",
        "The same packing (seed) in both, tested after a slightly different delay (the loading",
        "starts at a multiple of the dump interval): per h, the correlation of the paired",
        "gradients, the spread of their ratio, and the spread between samples of this study.",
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
    fit = h_max(samples, settings, args.tolerance, "exact")
    ours = pd.DataFrame([fit])
    res = residuals(samples, settings, fit).set_index("h")

    paper = pd.read_csv(HERE / "paper_table3.csv")
    paper = paper[paper["h"] > 1]
    x = paper["h"].to_numpy(np.float64) - 1.0
    theory = paper["theory_N_per_m"]
    e = ((paper["avg20_N_per_m"] - theory) / theory).to_numpy(np.float64)
    a = float((x * e).sum() / (x * x).sum())
    lines = [hmax_markdown(ours).rstrip(), ""]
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
    (HERE / "hmax.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
