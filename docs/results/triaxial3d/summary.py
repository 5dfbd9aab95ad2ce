"""The triaxial study's answer per measure, from the committed report files, in one table.

    .venv/bin/python docs/results/triaxial3d/summary.py

Reads ``hmax.csv`` and ``measures/<measure>/{samples,bias}.csv`` (this folder: the report of
``campaigns/triaxial3d.yaml``, run directories not committed) and writes ``summary.md``: per
measure its h = 1 mean and spread, the slope of the signed error e = a (h - 1) with its
95 % interval (the h = 1 reference's uncertainty counted), h_max(5 %) and its lower bound,
the smallest slope the data detect, and the signed bias of the mean at every h with its
95 % interval (the reference counted).
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from cgscale.stats.bias_model import smallest_detectable
from cgscale.stats.columns import value_column

HERE = Path(__file__).resolve().parent


def main() -> None:
    hmax = pd.read_csv(HERE / "hmax.csv").set_index("measure")
    lines = [
        "# The triaxial study per measure",
        "",
        "Written by `docs/results/triaxial3d/summary.py` from `hmax.csv` and",
        "`measures/*/{samples,bias}.csv`. Slope a of e = a (h - 1), its 95 % interval (delta",
        "method and bootstrap, the wider; the h = 1 reference counted), h_max(5 %) = 1 + 0.05 /",
        "|a| and its lower bound, the smallest |a| the data detect (5 % test, power 80 %);",
        "'extrapolated': past h = 3, the largest h tested.",
        "",
        "| measure | h = 1 mean +- sd (unit) | slope a [95 %] | h_max(5 %) | at least | "
        "smallest detectable a |",
        "|---|---|---|---|---|---|",
    ]
    bias_lines = [
        "",
        "Signed bias of the 20-sample mean against the theory (lambda = 1: every measure but",
        "the contact force is system-level; the force's lambda is h^2), 95 % interval with the",
        "h = 1 reference counted:",
        "",
    ]
    header_done = False
    for measure, row in hmax.iterrows():
        samples = pd.read_csv(HERE / "measures" / str(measure) / "samples.csv")
        column = value_column(samples)
        unit = column.removeprefix("gradient").removeprefix("_") or "1"
        ref = samples.loc[samples.h == 1, column]
        lo = min(row.slope_lo, row.slope_boot_lo)
        hi = max(row.slope_hi, row.slope_boot_hi)
        extrapolated = " (extrapolated)" if bool(row.extrapolated) else ""
        lines.append(
            f"| {measure} | {ref.mean():.4g} +- {ref.std(ddof=1):.2g} ({unit}) | "
            f"{row.slope:+.4f} [{lo:+.4f}, {hi:+.4f}] | {row.h_max:.2f}{extrapolated} | "
            f"{row.h_max_lower:.2f} | {smallest_detectable(row.slope_se):.4f} |"
        )
        bias = pd.read_csv(HERE / "measures" / str(measure) / "bias.csv")
        bias = bias[bias.h != 1]
        if not header_done:
            hs = [f"h = {h:g}" for h in bias.h]
            bias_lines += ["| measure | " + " | ".join(hs) + " |", "|---|" + "---|" * len(hs)]
            header_done = True
        cells = [
            f"{b.bias:+.1%} [{b.bias_total_lo:+.1%}, {b.bias_total_hi:+.1%}]"
            for b in bias.itertuples()
        ]
        bias_lines.append(f"| {measure} | " + " | ".join(cells) + " |")
    text = "\n".join(lines + bias_lines) + "\n"
    (HERE / "summary.md").write_text(text, "utf-8")
    print(f"wrote {HERE / 'summary.md'}")


if __name__ == "__main__":
    main()
