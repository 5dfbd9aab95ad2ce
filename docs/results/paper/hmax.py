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
import math
from pathlib import Path

import numpy as np
import pandas as pd

from cgscale.stats.bias import bias_table, h_max, hmax_markdown, residuals
from cgscale.stats.campaign import Measure, Settings
from cgscale.stats.columns import with_gradient_units, without_gradient_units

HERE = Path(__file__).resolve().parent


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
    for r in bias.itertuples():

        def f(v: float, spec: str = "+.4f") -> str:
            return "-" if not math.isfinite(v) else format(v, spec)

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
